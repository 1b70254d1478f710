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
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/printer.h"
#include "tests/cooperation/aisle_dock.h"

namespace interrap::cooperation {
namespace {

double counter(const domains::RunSummary& s, const std::string& name) {
  for (const auto& [n, v] : s.counters) {
    if (n == name) return v;
  }
  return -1;
}

// An agent's layers with an ear on its WIF: every acl message the BBC hands up is kept.
class Listening final : public domains::AgentLayers {
 public:
  Listening(std::unique_ptr<domains::AgentLayers> inner, std::vector<Message>& heard)
      : inner_(std::move(inner)), heard_(heard) {}
  void after_cycle(double now) override { inner_->after_cycle(now); }
  void receive(const kb::Term& m) override {
    if (std::optional<Message> message = message_from_term(m)) heard_.push_back(*message);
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
    for (const auto& [agent, messages] : heard) {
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

}  // namespace
}  // namespace interrap::cooperation
