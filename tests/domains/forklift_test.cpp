// The behaviour-only forklift of domains/forks/patterns at work on the shipped scenarios, in both
// worlds, and the determinism of a run.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/printer.h"
#include "reactor/pattern_library.h"
#include "reactor/trace.h"

namespace interrap::domains {
namespace {

Scenario load(const std::string& name) {
  kb::Diagnostics diagnostics;
  auto s = load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/" + name, diagnostics);
  EXPECT_TRUE(s.has_value()) << diagnostics.format();
  return s ? *s : Scenario{};
}

struct RunResult {
  RunSummary summary;
  std::string trace;
};

RunResult run(const Scenario& scenario, WorldKind world, std::optional<std::uint64_t> seed = std::nullopt) {
  reactor::PatternLibrary library;
  kb::Diagnostics diagnostics;
  EXPECT_TRUE(load_forklift_library(world, library, diagnostics)) << diagnostics.format();
  reactor::MemoryTraceSink trace;
  RunOptions options;
  options.world = world;
  options.trace = &trace;
  options.seed = seed;
  Simulation simulation(scenario, library, options);
  RunResult r{simulation.run(), {}};
  for (const auto& line : trace.lines)
    r.trace += line + "\n";
  return r;
}

class ForkliftInBothWorlds : public ::testing::TestWithParam<WorldKind> {};

TEST_P(ForkliftInBothWorlds, CompletesEveryOrderOfTiny) {
  const RunResult r = run(load("tiny.yaml"), GetParam());
  EXPECT_EQ(r.summary.orders_total, 2u);
  EXPECT_EQ(r.summary.orders_done, 2u) << r.summary.to_json();
  EXPECT_EQ(r.summary.orders_failed, 0u);
  EXPECT_EQ(r.summary.collisions, 0u);
  EXPECT_LT(r.summary.sim_seconds, 300.0);
  for (const auto& o : r.summary.orders)
    EXPECT_EQ(o.forklift, "f1");
}

TEST_P(ForkliftInBothWorlds, TheSameRunGivesTheSameTraceByteForByte) {
  const Scenario s = load("tiny.yaml");
  const RunResult a = run(s, GetParam());
  const RunResult b = run(s, GetParam());
  ASSERT_FALSE(a.trace.empty());
  EXPECT_EQ(a.trace, b.trace);
  EXPECT_EQ(a.summary.sim_seconds, b.summary.sim_seconds);
}

INSTANTIATE_TEST_SUITE_P(Worlds, ForkliftInBothWorlds, ::testing::Values(WorldKind::grid, WorldKind::khepera),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(Forklift, TheGridIgnoresTheSeedAndKheperaCompletesTinyWithOthers) {
  const Scenario s = load("tiny.yaml");
  EXPECT_EQ(run(s, WorldKind::grid, 1).trace, run(s, WorldKind::grid, 2).trace);
  const RunResult a = run(s, WorldKind::khepera, 1), b = run(s, WorldKind::khepera, 2);
  EXPECT_EQ(a.summary.orders_done, 2u);
  EXPECT_EQ(b.summary.orders_done, 2u);
}

TEST(Forklift, DefaultDockRunsToItsTimeLimitAndAccountsForEveryOrder) {
  const RunResult r = run(load("default.yaml"), WorldKind::grid);
  EXPECT_EQ(r.summary.orders_total, 12u);
  EXPECT_EQ(r.summary.orders_done + r.summary.orders_failed, 12u);
  for (const auto& o : r.summary.orders) {
    if (o.state == OrderState::failed) {
      EXPECT_FALSE(o.reason.empty()) << o.id;
    }
  }
}

// An order still waiting when the run ends says what it waited for (one released after the time limit
// never came), and one that no fleet could do is refused at its release and says why: tiny.yaml's dock
// has two boxes of apples and one of pears, so a third load of apples and a second unload of pears can
// never move (domains/order_feasibility.h).
TEST(Forklift, AnOrderThatWaitsToTheEndSaysWhatItWaitedFor) {
  Scenario s = load("tiny.yaml");
  auto order = [&](std::string id, Order::Kind kind, std::string goods, double release) {
    Order o;
    o.id = std::move(id);
    o.kind = kind;
    o.truck = "t1";
    o.goods = std::move(goods);
    o.release = release;
    s.orders.push_back(o);
  };
  order("o3", Order::Kind::load, "apples", 0);
  order("o4", Order::Kind::load, "apples", 0);
  order("o5", Order::Kind::unload, "pears", 5);
  order("o6", Order::Kind::load, "apples", 1000);
  const RunResult r = run(s, WorldKind::grid);
  std::map<std::string, std::string> reasons;
  for (const auto& o : r.summary.orders)
    reasons[o.id] = o.state == OrderState::done ? "done" : o.reason;
  const std::string ended = "the run ended before the order was done: it waited for ";
  EXPECT_EQ(reasons["o1"], "done");
  EXPECT_EQ(reasons["o2"], "done");
  EXPECT_EQ(reasons["o3"], "done");
  EXPECT_EQ(reasons["o4"],
            "no fleet could do it: the shelves never hold more than 2 boxes of apples and this is the 3rd "
            "order to load them");
  EXPECT_EQ(reasons["o5"],
            "no fleet could do it: truck t1 never holds more than 1 box of pears and this is the 2nd order "
            "to unload them");
  EXPECT_EQ(reasons["o6"], ended + "its release, at 1000 s");
  EXPECT_EQ(r.summary.orders_failed, 3u);
  EXPECT_EQ(r.summary.orders_impossible, 2u);
  for (const auto& o : r.summary.orders)
    EXPECT_EQ(o.impossible, o.id == "o4" || o.id == "o5") << o.id;
  // Refused at their release, before any forklift was offered them.
  for (const auto& o : r.summary.orders) {
    if (o.impossible) {
      EXPECT_TRUE(o.holders.empty()) << o.id;
      EXPECT_DOUBLE_EQ(o.finished, o.released) << o.id;
    }
  }
}

// The yield move of a joint plan (plan.pob's make_way) gives up after its third failed attempt and
// cleans up its beliefs: a forklift told to make way past one that does not move must not keep driving
// at it (issue 8: bounded pushing).
class AskOnce final : public AgentLayers {
 public:
  AskOnce(AgentContext& context, kb::Term call, std::vector<reactor::RequestOutcome>& outcomes)
      : context_(context), call_(call), outcomes_(outcomes) {}
  void after_cycle(double) override {
    if (!asked_) asked_ = context_.bbc.request_activation(call_, 1);
    for (auto& o : context_.bbc.take_request_outcomes())
      outcomes_.push_back(std::move(o));
  }

 private:
  AgentContext& context_;
  kb::Term call_;
  std::vector<reactor::RequestOutcome>& outcomes_;
  bool asked_ = false;
};

TEST(Forklift, AYieldMoveThatCannotGetThroughGivesUpAfterThreeAttempts) {
  kb::Diagnostics diagnostics;
  auto loaded = load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/tests/scenarios/aisle.yaml", diagnostics);
  ASSERT_TRUE(loaded.has_value()) << diagnostics.format();
  Scenario scenario = *loaded;
  scenario.orders.resize(1);
  scenario.orders[0].release = 1000;  // after the end: the run goes on to its time limit, f2 stays put
  scenario.time_limit = 120;
  scenario.forklifts[1].start = Cell{6, 2};  // f2 stands in the aisle, in f1's way east
  reactor::PatternLibrary library;
  ASSERT_TRUE(load_forklift_library(WorldKind::grid, library, diagnostics, true)) << diagnostics.format();
  reactor::MemoryTraceSink trace;
  RunOptions options;
  options.world = WorldKind::grid;
  options.trace = &trace;
  const kb::FactBase* f1_world = nullptr;
  std::vector<reactor::RequestOutcome> outcomes;
  options.layers = [&f1_world, &outcomes](AgentContext& c) -> std::unique_ptr<AgentLayers> {
    if (c.id != "f1") return nullptr;
    f1_world = &c.blackboard.behaviour_view().world();
    return std::make_unique<AskOnce>(
        c, kb::Term::compound("make_way", {kb::Term::integer(11), kb::Term::integer(2)}), outcomes);
  };
  Simulation simulation(scenario, library, options);
  const RunSummary summary = simulation.run();
  EXPECT_GE(summary.sim_seconds, 119.0);
  std::size_t attempts = 0;
  for (const auto& line : trace.lines) {
    if (line.find("\"agent\":\"f1\"") != std::string::npos &&
        line.find("\"activated\":[\"goto_landmark(11, 2)#") != std::string::npos)
      ++attempts;
  }
  EXPECT_EQ(attempts, 3u);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(kb::to_string(outcomes[0].call), "make_way(11, 2)");
  EXPECT_EQ(outcomes[0].outcome, reactor::Outcome::failure) << outcomes[0].reason;
  ASSERT_NE(f1_world, nullptr);
  EXPECT_FALSE(f1_world->contains(kb::Term::symbol("making_way")));
  const kb::Relation* failures = f1_world->relation({kb::Symbol::intern("yield_failures"), 1});
  EXPECT_TRUE(failures == nullptr || failures->size() == 0);
}

}  // namespace
}  // namespace interrap::domains
