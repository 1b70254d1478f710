// The CC in every forklift (domains/forks/forks_contractor.h): the dock's contract net reaches the
// forklifts only through their WIFs. The test listens to what each agent's BBC hands up from its WIF
// (AgentLayers::receive) and checks who told whom what.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cooperation/message.h"
#include "cooperation/wait_graph.h"
#include "domains/faults.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/printer.h"
#include "reactor/pattern_library.h"
#include "tests/cooperation/aisle_dock.h"

namespace interrap::cooperation {
namespace {

double counter(const domains::RunSummary& s, const std::string& name) {
  for (const auto& [n, v] : s.counters) {
    if (n == name) return v;
  }
  return -1;
}

// An agent's layers with an ear on its WIF: every acl message the BBC hands up is kept, the dock's as
// they come (acl(...)) and other agents' unwrapped from message(Sender, acl(...)) with the WIF's sender
// checked against the message's.
class Listening final : public domains::AgentLayers {
 public:
  Listening(std::unique_ptr<domains::AgentLayers> inner, std::vector<Message>& heard)
      : inner_(std::move(inner)), heard_(heard) {}
  void after_cycle(double now) override { inner_->after_cycle(now); }
  void receive(const kb::Term& m) override {
    if (std::optional<Message> message = message_from_term(m)) heard_.push_back(*message);
    if (m.is_compound() && m.functor().name() == "message" && m.arity() == 2 &&
        m.arguments()[0].is_symbol()) {
      if (std::optional<Message> message = message_from_term(m.arguments()[1])) {
        EXPECT_EQ(message->sender, m.arguments()[0].as_symbol().name());
        heard_.push_back(*message);
      }
    }
    inner_->receive(m);
  }
  std::vector<std::pair<std::string, double>> counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<domains::AgentLayers> inner_;
  std::vector<Message>& heard_;
};

// The aisle (two forklifts, two orders), cooperative agents: every cfp, award and acknowledgement comes
// to a forklift from the dock through its WIF (a cfp to both, an award to one); the award of each
// order goes to the forklift that did it, and only to it; its inform-done reached the dock, which
// acknowledged it. A forklift with a bid out refuses the other order.
TEST(CcInEveryAgent, TheContractNetReachesEachForkliftThroughItsWif) {
  const AisleDock dock;
  ASSERT_TRUE(dock.loaded()) << dock.diagnostics.format();
  std::map<std::string, std::vector<Message>> heard;
  const domains::AgentLayersFactory cooperative = domains::forks_cooperative_layers(*dock.plans);
  domains::RunOptions options;
  options.layers = [&](domains::AgentContext& c) -> std::unique_ptr<domains::AgentLayers> {
    return std::make_unique<Listening>(cooperative(c), heard[c.id]);
  };
  options.allocation = domains::contract_net_allocation();
  options.until_time_limit = true;  // the dock stays open, so the last acknowledgement arrives too
  domains::Simulation simulation(*dock.scenario, dock.library, options);
  const domains::RunSummary summary = simulation.run();
  ASSERT_EQ(summary.orders_done, 2u) << summary.to_json();
  EXPECT_EQ(counter(summary, "awards"), 2.0);
  EXPECT_EQ(counter(summary, "cc_malformed"), 0.0);
  EXPECT_EQ(counter(summary, "cc_anomalies"), 0.0);
  EXPECT_GE(counter(summary, "cc_bids"), 2.0);
  EXPECT_GE(counter(summary, "cc_refusals"), 1.0);
  ASSERT_EQ(heard.size(), 2u);
  for (const domains::OrderRecord& order : summary.orders) {
    for (const auto& entry : heard) {
      // Named copies of the pair's halves: clang before 16 does not capture structured bindings.
      const auto& agent = entry.first;
      const auto& messages = entry.second;
      const auto told = [&](Performative p, const std::string& content) {
        return std::count_if(messages.begin(), messages.end(), [&](const Message& m) {
          return m.sender == "dock" &&
                 std::find(m.receivers.begin(), m.receivers.end(), agent) != m.receivers.end() &&
                 m.performative == p && kb::to_string(m.content) == content;
        });
      };
      const std::string id = "\"" + order.id + "\"";
      EXPECT_GE(told(Performative::cfp, "task(" + id + ", order(" + order.id + ", " + order.goods + ", " +
                                            order.from + ", " + order.to + "))"),
                1)
          << agent << " " << order.id;
      const bool winner = agent == order.forklift;
      EXPECT_EQ(
          told(Performative::accept_proposal, "award(" + id + ", order(" + order.id + ", " + order.goods +
                                                  ", " + order.from + ", " + order.to + "))"),
          winner ? 1 : 0)
          << agent << " " << order.id;
      EXPECT_EQ(told(Performative::inform, "acknowledged(" + id + ")") > 0, winner)
          << agent << " " << order.id;
    }
  }
}

// The messages an agent heard: performative, sender and content, one line each, in the order heard.
std::vector<std::string> lines_of(const std::vector<Message>& messages, bool (*keep)(const Message&)) {
  std::vector<std::string> out;
  for (const Message& m : messages) {
    if (keep(m))
      out.push_back(std::string(to_string(m.performative)) + " " + m.sender + " " + kb::to_string(m.content));
  }
  return out;
}

bool about_deadlocks(const Message& m) {
  if (!m.content.is_compound()) return false;
  const std::string_view f = m.content.functor().name();
  return f == "waiting_for" || f == "idle" || f == "joint_plan" || f == "joint_plan_refused" ||
         f == "in_the_way";
}

// The aisle's deadlocks are the agents' own. Head-on: each forklift tells the other it waits for it
// (through its WIF), f1's probe goes round the cycle (f1 has the smaller name), f1 proposes the joint
// plan from what it believes and f2 agrees; when f1 is free it ends the plan. Later f1, without an order,
// stands in front of the bay f2 drives to: it tells the waiting f2 it is idle, and f2 asks it to make
// way. The dock sends nothing about either: it only runs the contract net.
TEST(CcInEveryAgent, TheAgentsFindAndResolveTheAisleDeadlockByMessages) {
  const AisleDock dock;
  ASSERT_TRUE(dock.loaded()) << dock.diagnostics.format();
  std::map<std::string, std::vector<Message>> heard;
  const domains::AgentLayersFactory cooperative = domains::forks_cooperative_layers(*dock.plans);
  domains::RunOptions options;
  options.layers = [&](domains::AgentContext& c) -> std::unique_ptr<domains::AgentLayers> {
    return std::make_unique<Listening>(cooperative(c), heard[c.id]);
  };
  options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(*dock.scenario, dock.library, options);
  const domains::RunSummary summary = simulation.run();
  ASSERT_EQ(summary.orders_done, 2u) << summary.to_json();
  EXPECT_EQ(counter(summary, "deadlocks"), 2.0);
  EXPECT_EQ(counter(summary, "joint_plans"), 2.0);
  EXPECT_EQ(counter(summary, "joint_plans_refused"), 0.0);
  EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0);
  EXPECT_GE(counter(summary, "probes"), 1.0);
  const std::vector<std::string> f1 = lines_of(heard["f1"], about_deadlocks);
  const std::vector<std::string> f2 = lines_of(heard["f2"], about_deadlocks);
  const auto has = [](const std::vector<std::string>& lines, const std::string& line) {
    return std::find(lines.begin(), lines.end(), line) != lines.end();
  };
  EXPECT_TRUE(has(f1, "inform f2 waiting_for(f2, f1)")) << ::testing::PrintToString(f1) << "\n"
                                                        << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f2, "inform f1 waiting_for(f1, f2)")) << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f2, "request f1 joint_plan(f1, f2, 22, path(34, 35, 22))")) << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f1, "agree f2 joint_plan(f1, f2, 22, path(34, 35, 22))")) << ::testing::PrintToString(f1);
  EXPECT_TRUE(has(f2, "cancel f1 joint_plan(f1, f2, 22, path(34, 35, 22))")) << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f2, "inform f1 idle(f1, cell(11, 2))")) << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f1, "request f2 joint_plan(f2, f1, 24, path(37, 24))")) << ::testing::PrintToString(f1);
  EXPECT_TRUE(has(f2, "agree f1 joint_plan(f2, f1, 24, path(37, 24))")) << ::testing::PrintToString(f2);
  EXPECT_TRUE(has(f1, "cancel f2 joint_plan(f2, f1, 24, path(37, 24))")) << ::testing::PrintToString(f1);
  for (const auto& [agent, messages] : heard) {
    for (const Message& m : messages) {
      if (m.sender == "dock") {
        EXPECT_FALSE(about_deadlocks(m)) << agent << ": " << to_string(m);
      }
    }
  }
}

// crowded.yaml in the grid: a yielder that is committed to another joint plan, or that sees a forklift
// on the yield path, refuses and says why (joint_plan_refused(Plan, Reason)); the finder then proposes
// another plan, to another member or another field, in a new conversation. No deadlock is left
// unresolved, and every order is done.
TEST(CcInEveryAgent, AYielderRefusesWithAReasonAndTheFinderProposesAnotherPlan) {
  kb::Diagnostics d;
  const auto scenario =
      domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml", d);
  ASSERT_TRUE(scenario) << d.format();
  reactor::PatternLibrary library;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::grid, library, d, /*planned=*/true))
      << d.format();
  const auto plans = domains::ForksPlanLibrary::load(d);
  ASSERT_TRUE(plans) << d.format();
  std::map<std::string, std::vector<Message>> heard;
  const domains::AgentLayersFactory cooperative = domains::forks_cooperative_layers(*plans);
  domains::RunOptions options;
  options.seed = 1;
  options.layers = [&](domains::AgentContext& c) -> std::unique_ptr<domains::AgentLayers> {
    return std::make_unique<Listening>(cooperative(c), heard[c.id]);
  };
  options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(*scenario, library, options);
  const domains::RunSummary summary = simulation.run();
  EXPECT_EQ(summary.orders_done, summary.orders_total) << summary.to_json();
  EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0);
  ASSERT_GT(counter(summary, "joint_plans_refused"), 0.0) << summary.to_json();
  std::size_t refusals = 0, followed = 0;
  for (const auto& entry : heard) {
    const auto& finder = entry.first;  // named copies: clang before 16 does not capture bindings
    const auto& messages = entry.second;
    for (std::size_t k = 0; k < messages.size(); ++k) {
      const Message& m = messages[k];
      if (m.performative != Performative::refuse || !m.content.is_compound() ||
          m.content.functor().name() != "joint_plan_refused")
        continue;
      ++refusals;
      ASSERT_EQ(m.content.arity(), 2u);
      const std::optional<JointPlan> plan = JointPlan::from_term(m.content.arguments()[0]);
      ASSERT_TRUE(plan) << to_string(m);
      EXPECT_EQ(plan->yielder, m.sender);
      // The reason: the refuser's commitment to another plan, or the field it sees taken.
      const kb::Term& why = m.content.arguments()[1];
      const std::string reason = kb::to_string(why);
      ASSERT_TRUE(why.is_compound()) << reason;
      if (why.functor().name() == "committed") {
        EXPECT_EQ(why.arity(), 4u);
        EXPECT_EQ(kb::to_string(why.arguments()[0]), m.sender);
        EXPECT_EQ(why.arguments()[1].functor().name(), "yield") << reason;
        EXPECT_NE(std::string(why.arguments()[3].as_string()), m.conversation_id) << reason;
      } else {
        EXPECT_EQ(why.functor().name(), "occupied") << reason;
      }
      // The finder's next plan: a request in a later conversation of its own (joint:<finder>#<n>), to
      // another yielder or another field.
      const auto number = [](const std::string& conversation) {
        return std::stoi(conversation.substr(conversation.rfind('#') + 1));
      };
      const bool next_plan = std::any_of(heard.begin(), heard.end(), [&](const auto& other) {
        return std::any_of(other.second.begin(), other.second.end(), [&](const Message& n) {
          if (n.performative != Performative::request || n.sender != finder ||
              number(n.conversation_id) <= number(m.conversation_id))
            return false;
          const std::optional<JointPlan> next = JointPlan::from_term(n.content);
          return next && (next->yielder != plan->yielder || next->yield.node != plan->yield.node);
        });
      });
      if (next_plan) ++followed;
    }
  }
  // Refusals a finder made itself (it was to yield) are counted but not sent.
  EXPECT_GT(refusals, 0u);
  EXPECT_LE(static_cast<double>(refusals), counter(summary, "joint_plans_refused"));
  EXPECT_GT(followed, 0u);
}

// The dock learns of a crash from silence, not from the simulator: f2 crashes at 5 s, stops answering
// cfps, and is presumed crashed 15 s after the first cfp it left unanswered; f1 does both orders (the
// one f2 may have won goes to f1 when f2's contract runs out), neither lost nor done twice.
TEST(CcInEveryAgent, TheDockPresumesASilentForkliftCrashed) {
  const AisleDock dock;
  ASSERT_TRUE(dock.loaded()) << dock.diagnostics.format();
  domains::RunOptions options;
  options.layers = domains::forks_cooperative_layers(*dock.plans);
  options.allocation = domains::contract_net_allocation();
  std::string error;
  const std::optional<domains::Fault> crash =
      domains::parse_fault_option("crash:f2@5", *dock.scenario, error);
  ASSERT_TRUE(crash) << error;
  options.faults.push_back(*crash);
  options.until_time_limit = true;  // cfps keep coming only while orders wait: the dock stays open
  domains::Simulation simulation(*dock.scenario, dock.library, options);
  const domains::RunSummary summary = simulation.run();
  ASSERT_EQ(summary.orders_done, 2u) << summary.to_json();
  for (const domains::OrderRecord& order : summary.orders)
    EXPECT_EQ(order.forklift, "f1") << order.id;
  EXPECT_EQ(counter(summary, "forklifts_presumed_crashed"), 1.0) << summary.to_json();
}

// Without a crash nobody is presumed crashed: every forklift answers every cfp.
TEST(CcInEveryAgent, NobodyIsPresumedCrashedWhoAnswers) {
  const AisleDock dock;
  ASSERT_TRUE(dock.loaded()) << dock.diagnostics.format();
  domains::RunOptions options;
  options.layers = domains::forks_cooperative_layers(*dock.plans);
  options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(*dock.scenario, dock.library, options);
  const domains::RunSummary summary = simulation.run();
  ASSERT_EQ(summary.orders_done, 2u) << summary.to_json();
  EXPECT_EQ(counter(summary, "forklifts_presumed_crashed"), 0.0);
}

}  // namespace
}  // namespace interrap::cooperation
