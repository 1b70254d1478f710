// The synchronous step (RunOptions::agent_threads, domains/world.h): every agent perceives and decides
// on the same world, the world does the kept primitives in agent order. The traces and summaries are
// the same on one thread and on several, in both worlds; the grid settles two forklifts that walk
// into one field in scenario order and tells the loser through poll_status. Label `tsan`: the
// ThreadSanitizer stage (scripts/quickstart.sh tsan) runs it with the cycles on two and three threads.
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "domains/dock_state.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/grid/grid_world.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/fact_base.h"
#include "reactor/trace.h"

namespace interrap::domains {
namespace {

const ForksPlanLibrary& plans() {
  static const ForksPlanLibrary library = [] {
    kb::Diagnostics d;
    auto p = ForksPlanLibrary::load(d);
    EXPECT_TRUE(p) << d.format();
    return std::move(*p);
  }();
  return library;
}

Scenario crowded() {
  kb::Diagnostics d;
  auto s = load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml", d);
  EXPECT_TRUE(s) << d.format();
  return s ? *s : Scenario{};
}

// 300 s of KHEPERA robots: orders done, messages, motion queries on two threads, and short enough for
// ThreadSanitizer (about 12 times slower) to run a test in well under its five minutes.
constexpr std::uint64_t kKheperaSteps = 3000;

struct RunResult {
  std::vector<std::string> trace;
  std::string summary;  // to_json() without what the wall clock measures
  RunSummary raw;
};

// crowded.yaml with the cooperative agents `interrap run` gives it (contract net, PBC, CC) and a lost
// message in ten, so that the message faults' random draws are in the comparison too.
RunResult run(WorldKind world, unsigned threads, std::optional<std::uint64_t> steps = std::nullopt) {
  const Scenario s = crowded();
  kb::Diagnostics d;
  reactor::PatternLibrary library;
  EXPECT_TRUE(load_forklift_library(world, library, d, true)) << d.format();
  reactor::MemoryTraceSink trace;
  RunOptions options;
  options.world = world;
  options.seed = 3;
  options.steps = steps;
  options.trace = &trace;
  options.agent_threads = threads;
  options.layers = forks_cooperative_layers(plans());
  options.allocation = contract_net_allocation();
  std::string error;
  auto drop = parse_fault_option("drop:0.1", s, error);
  EXPECT_TRUE(drop) << error;
  if (drop) options.faults.push_back(*drop);
  Simulation simulation(s, library, options);
  RunResult r;
  r.raw = simulation.run();
  RunSummary clean = r.raw;
  clean.wall_seconds = 0;
  clean.motion_query_seconds.clear();
  for (auto& [name, value] : clean.counters) {
    if (name == "planning_seconds") value = 0;
  }
  r.summary = clean.to_json();
  r.trace = std::move(trace.lines);
  return r;
}

void expect_same(const RunResult& a, const RunResult& b, const std::string& label) {
  EXPECT_EQ(a.summary, b.summary) << label;
  ASSERT_EQ(a.trace.size(), b.trace.size()) << label;
  for (std::size_t i = 0; i < a.trace.size(); ++i)
    ASSERT_EQ(a.trace[i], b.trace[i]) << label << ": trace line " << i + 1;
}

TEST(SynchronousStep, GridIsTheSameOnOneTwoAndThreeThreads) {
  const RunResult one = run(WorldKind::grid, 1);
  const RunResult two = run(WorldKind::grid, 2);
  const RunResult three = run(WorldKind::grid, 3);
  expect_same(one, two, "grid, 1 and 2 threads");
  expect_same(one, three, "grid, 1 and 3 threads");
  // A real run: orders done, messages routed and lost, blocked moves settled.
  EXPECT_GT(one.raw.orders_done, 20u);
  EXPECT_GT(one.raw.messages, 100u);
  EXPECT_GT(one.raw.dropped_messages, 0u);
  EXPECT_GT(one.raw.blocked_moves, 0u);
  EXPECT_EQ(one.trace.size(), one.raw.bbc_cycles);
}

TEST(SynchronousStep, KheperaIsTheSameOnOneAndTwoThreads) {
  const RunResult one = run(WorldKind::khepera, 1, kKheperaSteps);
  const RunResult two = run(WorldKind::khepera, 2, kKheperaSteps);
  expect_same(one, two, "khepera, 1 and 2 threads");
  EXPECT_GT(one.raw.orders_done, 3u);
  EXPECT_GT(one.raw.messages, 100u);
  EXPECT_GT(one.raw.motion_query_seconds.size(), 10u);
}

// Two forklifts walk into the free field between them in one step. Sequentially the first one's move
// blocks the second's at once; synchronously both are told success, the world gives the field to the
// first in scenario order, counts the second's move as blocked, and the second hears of it next cycle.
TEST(SynchronousStep, GridSettlesTwoWalksIntoOneFieldInScenarioOrder) {
  Scenario s;
  s.name = "two walk into one field";
  s.width = 5;
  s.height = 3;
  s.forklifts.push_back(Forklift{"f1", {1, 1}, Heading::east, {}});
  s.forklifts.push_back(Forklift{"f2", {3, 1}, Heading::west, {}});
  DockState dock(s);
  grid::GridWorld w(s, dock);
  w.set_synchronous(true);
  const kb::Symbol walk = kb::Symbol::intern("walk_ahead");
  w.prepare_cycles();
  EXPECT_EQ(w.interface(0).execute(walk, {}), reactor::ActionStatus::success);
  EXPECT_EQ(w.interface(1).execute(walk, {}), reactor::ActionStatus::success);
  // Kept, not done: both still stand where they stood.
  EXPECT_EQ(w.position(0), (Cell{1, 1}));
  EXPECT_EQ(w.position(1), (Cell{3, 1}));
  w.apply_actions();
  EXPECT_EQ(w.position(0), (Cell{2, 1}));
  EXPECT_EQ(w.position(1), (Cell{3, 1}));
  EXPECT_EQ(w.blocked_moves(), 1u);
  EXPECT_EQ(w.blocked_moves(1), 1u);
  EXPECT_EQ(w.collisions(1).caused, 1u);
  EXPECT_EQ(w.collisions(0).suffered, 1u);
  EXPECT_TRUE(w.interface(0).poll_status().empty());
  const auto heard = w.interface(1).poll_status();
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0].first, walk);
  EXPECT_EQ(heard[0].second, reactor::ActionStatus::failure);
  EXPECT_TRUE(w.interface(1).poll_status().empty());  // heard once
  w.step();

  // f1 now faces f2 across no field: f2's walk ahead is told failure against the step's world, and
  // stays a failure even though f1 turns away in the same step (it decided on the world it saw).
  w.prepare_cycles();
  EXPECT_EQ(w.interface(0).execute(kb::Symbol::intern("turn_left"), {}), reactor::ActionStatus::success);
  EXPECT_EQ(w.interface(1).execute(walk, {}), reactor::ActionStatus::failure);
  EXPECT_EQ(w.heading(0), Heading::east);
  w.apply_actions();
  EXPECT_EQ(w.heading(0), Heading::north);
  EXPECT_EQ(w.position(1), (Cell{3, 1}));
  EXPECT_EQ(w.blocked_moves(1), 2u);
  EXPECT_TRUE(w.interface(1).poll_status().empty());  // it was told the truth
}

// A forklift's own primitives of one step build on each other: it turns, then walks the new way.
TEST(SynchronousStep, GridPredictsAForkliftsPrimitivesAfterItsOwnEarlierOnes) {
  Scenario s;
  s.name = "turn and walk";
  s.width = 3;
  s.height = 3;
  s.forklifts.push_back(Forklift{"f1", {1, 1}, Heading::east, {}});
  s.forklifts.push_back(Forklift{"f2", {2, 1}, Heading::west, {}});
  DockState dock(s);
  grid::GridWorld w(s, dock);
  w.set_synchronous(true);
  const kb::Symbol walk = kb::Symbol::intern("walk_ahead");
  w.prepare_cycles();
  EXPECT_EQ(w.interface(0).execute(kb::Symbol::intern("turn_left"), {}), reactor::ActionStatus::success);
  EXPECT_EQ(w.interface(0).execute(walk, {}), reactor::ActionStatus::success);  // north is free
  EXPECT_EQ(w.interface(0).execute(walk, {}), reactor::ActionStatus::failure);  // then the dock's edge
  w.apply_actions();
  EXPECT_EQ(w.position(0), (Cell{1, 2}));
  EXPECT_EQ(w.heading(0), Heading::north);
  EXPECT_EQ(w.blocked_moves(0), 1u);
  EXPECT_TRUE(w.interface(0).poll_status().empty());
}

// The sequential step is the default and does not keep anything.
TEST(SynchronousStep, SequentialIsTheDefault) {
  EXPECT_EQ(RunOptions{}.agent_threads, 0u);
  Scenario s;
  s.name = "one";
  s.width = 3;
  s.height = 1;
  s.forklifts.push_back(Forklift{"f1", {0, 0}, Heading::east, {}});
  DockState dock(s);
  grid::GridWorld w(s, dock);
  EXPECT_FALSE(w.synchronous());
  EXPECT_EQ(w.interface(0).execute(kb::Symbol::intern("walk_ahead"), {}), reactor::ActionStatus::success);
  EXPECT_EQ(w.position(0), (Cell{1, 0}));
}

}  // namespace
}  // namespace interrap::domains
