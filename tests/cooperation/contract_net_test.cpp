// The contract net's state machines, branch by branch: award, ties, deadlines, refusals, late bids,
// failure reports under both policies, silent contractors, cancellation, late reports, retransmission,
// and out-of-sequence messages recorded as anomalies.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <stdexcept>

#include "cooperation/contract_net.h"
#include "kb/printer.h"

namespace interrap::cooperation {
namespace {

constexpr double kTick = 0.1;

// A manager, contractors and "peer", an agent the test drives by hand to send what a faulty peer would.
struct Net {
  explicit Net(ManagerPolicy policy = {}, InProcessOptions options = {})
      : transport(options), manager("dispatcher", transport, policy) {
    transport.register_agent("peer");
  }

  ContractNetContractor& add(const std::string& name, CostEstimator estimator, ContractorPolicy policy = {}) {
    contractors.push_back(
        std::make_unique<ContractNetContractor>(name, transport, std::move(estimator), policy));
    manager.add_contractor(name);
    return *contractors.back();
  }
  ContractNetContractor& add_cost(const std::string& name, double cost) {
    return add(name, [cost](const CallForProposals&) { return std::optional<double>(cost); });
  }

  // One tick: the manager, then every contractor not crashed.
  void tick() {
    ++ticks;
    now = static_cast<double>(ticks) * kTick;
    manager.update(now);
    for (auto& c : contractors) {
      if (!crashed.contains(c->name())) c->update(now);
    }
  }
  void run_until(double t) {
    while (now < t - 1e-9)
      tick();
  }
  ContractNetContractor& contractor(std::string_view name) {
    for (auto& c : contractors) {
      if (c->name() == name) return *c;
    }
    throw std::logic_error("no contractor " + std::string(name));
  }
  std::vector<Delivery> peer_inbox() { return transport.receive("peer", now); }
  void peer_send(Performative p, std::string to, std::string conversation, kb::Term content,
                 std::optional<double> reply_by = std::nullopt) {
    Message m;
    m.performative = p;
    m.sender = "peer";
    m.receivers = {std::move(to)};
    m.conversation_id = std::move(conversation);
    m.reply_with = m.conversation_id + "/peer";
    m.reply_by = reply_by;
    m.content = content;
    transport.send(std::move(m), now);
  }
  std::vector<std::string> history() const {
    std::vector<std::string> out;
    for (const auto& e : manager.history())
      out.push_back(e.format());
    return out;
  }
  std::vector<std::string> anomalies() const {
    std::vector<std::string> out;
    for (const auto& a : manager.anomalies())
      out.push_back(a.format());
    return out;
  }

  InProcessTransport transport;
  ContractNetManager manager;
  std::vector<std::unique_ptr<ContractNetContractor>> contractors;
  std::set<std::string, std::less<>> crashed;
  std::int64_t ticks = 0;
  double now = 0.0;
};

kb::Term id(std::string_view task) {
  return kb::Term::string(task);
}
kb::Term order(int n) {
  return kb::Term::compound("order", {kb::Term::integer(n)});
}
kb::Term c2(std::string_view f, kb::Term a, kb::Term b) {
  return kb::Term::compound(f, {a, b});
}
kb::Term c1(std::string_view f, kb::Term a) {
  return kb::Term::compound(f, {a});
}

// The history keeps the last history_limit events, so a manager that runs for days stays bounded.
TEST(ContractNetTest, TheHistoryKeepsTheLastEventsUpToItsLimit) {
  ManagerPolicy policy;
  policy.history_limit = 3;
  Net net(policy);
  net.add_cost("a", 5.0);
  net.add_cost("b", 3.0);
  ASSERT_TRUE(net.manager.announce("o1", order(1), 0.0));
  net.tick();
  net.tick();
  EXPECT_TRUE(net.contractor("b").report_done("o1", net.now));
  net.tick();
  net.tick();
  ASSERT_EQ(net.manager.task("o1")->state, TaskState::done);
  // announced, two proposals, awarded, done: five events, the first two dropped.
  EXPECT_EQ(net.history(),
            (std::vector<std::string>{"t=0.2 o1#1 proposal b cost 3", "t=0.2 o1#1 awarded b cost 3",
                                      "t=0.30000000000000004 o1#1 done b"}));
  EXPECT_EQ(net.manager.counters().history_dropped, 2u);
}

// A contractor forgets a finished contract between forget_after and twice that after it ended.
TEST(ContractNetTest, AContractorForgetsFinishedContractsAfterAWhile) {
  Net net;
  ContractorPolicy policy;
  policy.forget_after = 10.0;
  net.add(
      "b", [](const CallForProposals&) { return std::optional<double>(3.0); }, policy);
  ASSERT_TRUE(net.manager.announce("o1", order(1), 0.0));
  net.tick();
  net.tick();
  EXPECT_TRUE(net.contractor("b").report_done("o1", net.now));
  net.run_until(15.0);
  ASSERT_EQ(net.manager.task("o1")->state, TaskState::done);
  ASSERT_EQ(net.contractor("b").contracts().size(), 1u);
  EXPECT_EQ(net.contractor("b").contracts().at("o1#1").state, ContractState::acknowledged);
  net.run_until(20.5);
  EXPECT_TRUE(net.contractor("b").contracts().empty());
}

// The manager forgets a task forget_after seconds after it ended, oldest first: a task still open
// keeps the later ones. A message for a forgotten task's round is an anomaly, and the counters keep
// what the records told.
TEST(ContractNetTest, TheManagerForgetsEndedTasksAfterAWhileOldestFirst) {
  ManagerPolicy policy;
  policy.forget_after = 10.0;
  Net net(policy);
  net.add_cost("b", 3.0);
  ASSERT_TRUE(net.manager.announce("o1", order(1), 0.0));
  ASSERT_TRUE(net.manager.announce("o2", order(2), 0.0));
  net.tick();
  net.tick();
  ASSERT_EQ(net.manager.bidding_tasks(), 0u);
  EXPECT_TRUE(net.contractor("b").report_done("o2", net.now));
  net.run_until(12.0);
  ASSERT_NE(net.manager.task("o2"), nullptr);
  EXPECT_EQ(net.manager.task("o2")->state, TaskState::done);
  // o2 ended 10 s ago, but o1, before it, is still open.
  EXPECT_EQ(net.manager.tasks().size(), 2u);
  EXPECT_TRUE(net.contractor("b").report_done("o1", net.now));
  net.run_until(15.0);
  ASSERT_EQ(net.manager.task("o1")->state, TaskState::done);
  EXPECT_EQ(net.manager.tasks().size(), 2u);
  net.run_until(22.5);
  // Now o1 ended 10 s ago: both go, o2 after o1.
  EXPECT_EQ(net.manager.task("o1"), nullptr);
  EXPECT_EQ(net.manager.task("o2"), nullptr);
  EXPECT_TRUE(net.manager.tasks().empty());
  EXPECT_EQ(net.manager.counters().forgotten, 2u);
  EXPECT_EQ(net.manager.counters().done, 2u);
  EXPECT_EQ(net.manager.counters().awards, 2u);
  net.peer_send(Performative::inform_done, "dispatcher", "o1#1", c1("done", id("o1")));
  net.tick();
  ASSERT_FALSE(net.anomalies().empty());
  EXPECT_NE(net.anomalies().back().find("inform-done for an unknown conversation"), std::string::npos)
      << net.anomalies().back();
  // A later task reuses nothing of theirs and runs as before.
  ASSERT_TRUE(net.manager.announce("o3", order(3), net.now));
  net.tick();
  net.tick();
  ASSERT_NE(net.manager.task("o3"), nullptr);
  EXPECT_EQ(net.manager.task("o3")->sequence, 2u);
  EXPECT_EQ(net.manager.task("o3")->state, TaskState::awarded);
  EXPECT_EQ(net.manager.bidding_tasks(), 0u);
}

// A contractor keeps its last anomaly_limit protocol anomalies and counts them all.
TEST(ContractNetTest, AContractorKeepsItsLastAnomaliesUpToItsLimit) {
  Net net;
  ContractorPolicy policy;
  policy.anomaly_limit = 2;
  auto& a = net.add(
      "a", [](const CallForProposals&) { return std::optional<double>(1.0); }, policy);
  for (int i = 1; i <= 3; ++i)
    net.peer_send(Performative::accept_proposal, "a", "x#" + std::to_string(i), order(i));
  net.tick();
  EXPECT_EQ(a.counters().anomalies, 3u);
  ASSERT_EQ(a.anomalies().size(), 2u);
  EXPECT_EQ(a.anomalies().front().conversation_id, "x#2");
  EXPECT_EQ(a.anomalies().back().conversation_id, "x#3");
}

TEST(ContractNetTest, AwardsTheCheapestRejectsTheOthersAndCompletes) {
  Net net;
  net.add_cost("a", 5.0);
  net.add_cost("b", 3.0);
  net.add_cost("c", 7.5);
  ASSERT_TRUE(net.manager.announce("o1", order(1), 0.0));
  net.tick();  // 0.1: the contractors read the cfp and bid
  net.tick();  // 0.2: all answered: the manager awards before its deadline of 1.0
  const TaskRecord* t = net.manager.task("o1");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->state, TaskState::awarded);
  ASSERT_NE(t->current_award(), nullptr);
  EXPECT_EQ(t->current_award()->contractor, "b");
  EXPECT_EQ(t->current_award()->cost, 3.0);
  EXPECT_DOUBLE_EQ(t->current_award()->deadline, 0.2 + 60.0);
  EXPECT_TRUE(net.contractor("b").holds("o1"));
  EXPECT_FALSE(net.contractor("a").holds("o1"));
  EXPECT_TRUE(net.contractor("a").contracts().empty());  // rejected: forgotten
  EXPECT_EQ(net.contractor("a").counters().rejections, 1u);
  EXPECT_EQ(net.contractor("c").counters().rejections, 1u);
  const Contract& held = net.contractor("b").contracts().at("o1#1");
  EXPECT_EQ(held.state, ContractState::awarded);
  EXPECT_EQ(kb::to_string(held.content), "order(1)");
  EXPECT_DOUBLE_EQ(*held.deadline, 60.2);

  EXPECT_TRUE(net.contractor("b").report_done("o1", net.now));
  EXPECT_FALSE(net.contractor("b").report_done("o1", net.now));  // reported already
  net.tick();
  net.tick();
  EXPECT_EQ(t->state, TaskState::done);
  EXPECT_EQ(t->done_by, "b");
  EXPECT_EQ(net.contractor("b").contracts().at("o1#1").state, ContractState::acknowledged);
  EXPECT_EQ(net.manager.open_tasks(), 0u);
  EXPECT_EQ(net.history(), (std::vector<std::string>{
                               "t=0 o1#1 announced invited 3",
                               "t=0.2 o1#1 proposal a cost 5",
                               "t=0.2 o1#1 proposal b cost 3",
                               "t=0.2 o1#1 proposal c cost 7.5",
                               "t=0.2 o1#1 awarded b cost 3",
                               "t=0.30000000000000004 o1#1 done b",
                           }));
  EXPECT_TRUE(net.manager.anomalies().empty());
  // cfp, accept, one reject to two, ack.
  EXPECT_EQ(net.manager.counters().messages_sent, 4u);
  EXPECT_EQ(net.manager.counters().awards, 1u);
  EXPECT_EQ(net.manager.counters().done, 1u);
}

TEST(ContractNetTest, EqualCostsGoToTheSmallestName) {
  Net net;
  net.add_cost("zeta", 2.0);
  net.add_cost("beta", 2.0);
  net.add_cost("alpha", 2.0);
  net.add_cost("gamma", 9.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  EXPECT_EQ(net.manager.task("o1")->current_award()->contractor, "alpha");
}

TEST(ContractNetTest, ASilentBidderMakesTheManagerWaitForTheDeadline) {
  Net net(ManagerPolicy{.bidding_time = 1.0});
  net.add_cost("a", 4.0);
  net.manager.add_contractor("peer");  // never answers
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.9);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::announced);
  net.run_until(1.0);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::awarded);
  EXPECT_EQ(net.manager.history().back().format(), "t=1 o1#1 awarded a cost 4");
}

TEST(ContractNetTest, WithoutEarlyCloseTheBiddingRunsToItsDeadline) {
  Net net(ManagerPolicy{.bidding_time = 2.0, .close_when_all_answered = false});
  net.add_cost("a", 4.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(1.9);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::announced);
  net.run_until(2.0);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::awarded);
}

TEST(ContractNetTest, RefusalsReannounceThenFailWithAReason) {
  Net net(ManagerPolicy{.bidding_time = 1.0, .reannounce_delay = 2.0, .max_rounds_without_proposals = 3});
  int calls = 0;
  net.add("a", [&](const CallForProposals& cfp) {
    ++calls;
    EXPECT_EQ(cfp.task_id, "o1");
    EXPECT_EQ(cfp.manager, "dispatcher");
    EXPECT_EQ(kb::to_string(cfp.content), "order(1)");
    return std::optional<double>();
  });
  net.add("b", [](const CallForProposals&) { return std::optional<double>(); });
  std::vector<std::string> finals;
  net.manager.on_final(
      [&](const TaskRecord& t) { finals.push_back(t.id + " " + std::string(to_string(t.state))); });
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.2);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::waiting);
  EXPECT_DOUBLE_EQ(net.manager.task("o1")->next_announcement, 2.2);
  net.run_until(10.0);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::failed);
  EXPECT_EQ(t->reason, "no proposals in 3 rounds");
  EXPECT_EQ(t->round, 3);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(net.manager.counters().refusals, 6u);
  EXPECT_EQ(finals, std::vector<std::string>{"o1 failed"});
  EXPECT_EQ(net.history(), (std::vector<std::string>{
                               "t=0 o1#1 announced invited 2",
                               "t=0.2 o1#1 refusal a",
                               "t=0.2 o1#1 refusal b",
                               "t=0.2 o1#1 no_proposals 2 of 2 answered",
                               "t=2.2 o1#2 announced invited 2",
                               // Announced in the manager's step: the contractors answer in the same tick.
                               "t=2.3000000000000003 o1#2 refusal a",
                               "t=2.3000000000000003 o1#2 refusal b",
                               "t=2.3000000000000003 o1#2 no_proposals 2 of 2 answered",
                               "t=4.4 o1#3 announced invited 2",
                               "t=4.5 o1#3 refusal a",
                               "t=4.5 o1#3 refusal b",
                               "t=4.5 o1#3 no_proposals 2 of 2 answered",
                               "t=4.5 o1#3 failed no proposals in 3 rounds",
                           }));
}

TEST(ContractNetTest, NoContractorsAtAllFailsAfterTheRounds) {
  Net net(ManagerPolicy{.reannounce_delay = 1.0, .max_rounds_without_proposals = 2});
  net.manager.announce("o1", order(1), 0.0);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::waiting);
  net.run_until(3.0);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::failed);
  EXPECT_EQ(net.manager.task("o1")->reason, "no proposals in 2 rounds");
  EXPECT_EQ(net.transport.counters().sends, 0u);
}

TEST(ContractNetTest, ARefusalFirstThenABidInTheNextRound) {
  Net net(ManagerPolicy{.reannounce_delay = 1.0});
  int calls = 0;
  net.add("a",
          [&](const CallForProposals&) { return ++calls == 1 ? std::nullopt : std::optional<double>(1.0); });
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(2.0);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->round, 2);
  EXPECT_EQ(t->rounds_without_proposals, 0);
  EXPECT_EQ(t->current_award()->conversation_id, "o1#2");
}

TEST(ContractNetTest, ANonFiniteCostIsARefusal) {
  Net net;
  net.add("a", [](const CallForProposals&) {
    return std::optional<double>(std::numeric_limits<double>::infinity());
  });
  net.add_cost("b", 8.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  EXPECT_EQ(net.manager.task("o1")->current_award()->contractor, "b");
  EXPECT_EQ(net.contractor("a").counters().refusals, 1u);
}

TEST(ContractNetTest, ALateProposalIsRejectedAsLate) {
  Net net(ManagerPolicy{.bidding_time = 1.0});
  net.add_cost("a", 4.0);
  net.manager.add_contractor("peer");
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(1.0);  // awarded to a at 1.0
  ASSERT_EQ(net.manager.task("o1")->state, TaskState::awarded);
  auto inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 1u);
  EXPECT_EQ(inbox[0]->performative, Performative::cfp);
  EXPECT_EQ(inbox[0]->reply_by, 1.0);
  net.peer_send(Performative::propose, "dispatcher", "o1#1", kb::Term::real(0.5));
  net.tick();
  inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 1u);
  EXPECT_EQ(inbox[0]->performative, Performative::reject_proposal);
  EXPECT_EQ(kb::to_string(inbox[0]->content), "rejected(\"o1\", late)");
  EXPECT_EQ(inbox[0]->in_reply_to, "o1#1/peer");
  EXPECT_EQ(net.manager.counters().late_proposals, 1u);
  EXPECT_EQ(net.history().back(), "t=1.1 o1#1 late_proposal peer cost 0.5");
  EXPECT_EQ(net.manager.task("o1")->current_award()->contractor, "a");  // the cheaper late bid lost
}

TEST(ContractNetTest, ABidDelayedPastTheDeadlineByLatencyIsLate) {
  // 0.6 s each way: the cfp arrives at 0.6 (before its deadline of 1.0), the bid at 1.2 (after).
  Net net(ManagerPolicy{.bidding_time = 1.0}, InProcessOptions{.latency = 0.6});
  net.add_cost("a", 4.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(1.9);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(net.manager.counters().late_proposals, 1u);
  EXPECT_EQ(t->state, TaskState::waiting);
  EXPECT_EQ(t->rounds_without_proposals, 1);
  // The contractor dropped its offer when the late rejection arrived.
  EXPECT_EQ(net.contractor("a").counters().rejections, 1u);
}

TEST(ContractNetTest, AFailureReportReannouncesWithoutTheFailedContractor) {
  Net net;
  net.add_cost("a", 1.0);
  net.add_cost("b", 2.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  ASSERT_EQ(net.manager.task("o1")->current_award()->contractor, "a");
  EXPECT_TRUE(net.contractor("a").report_failure("o1", "pallet jammed", net.now));
  net.run_until(0.8);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->round, 2);
  EXPECT_EQ(t->invited, std::vector<std::string>{"b"});
  EXPECT_EQ(t->excluded, std::vector<std::string>{"a"});
  EXPECT_EQ(t->current_award()->contractor, "b");
  EXPECT_EQ(net.contractor("a").contracts().at("o1#1").state, ContractState::acknowledged);
  EXPECT_EQ(net.manager.counters().failure_reports, 1u);
  bool found = false;
  for (const auto& line : net.history())
    found = found || line == "t=0.4 o1#1 failure_reported a pallet jammed";
  EXPECT_TRUE(found);
  net.contractor("b").report_done("o1", net.now);
  net.run_until(1.2);
  EXPECT_EQ(t->state, TaskState::done);
  EXPECT_EQ(t->done_by, "b");
  EXPECT_EQ(t->awards.size(), 2u);
}

TEST(ContractNetTest, AFailureReportFailsTheTaskWhenThePolicySaysSo) {
  Net net(ManagerPolicy{.reannounce_on_failure = false});
  net.add_cost("a", 1.0);
  net.add_cost("b", 2.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  net.contractor("a").report_failure("o1", "pallet jammed", net.now);
  net.run_until(1.0);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::failed);
  EXPECT_EQ(t->reason, "contractor a reported failure: pallet jammed");
  EXPECT_EQ(t->round, 1);
}

TEST(ContractNetTest, TheAwardLimitEndsARunOfFailures) {
  Net net(ManagerPolicy{.max_awards = 2, .exclude_previous_contractors = false});
  net.add_cost("a", 1.0);
  net.contractor("a").on_award([&](const Contract& c, double now) {
    EXPECT_TRUE(net.contractor("a").report_failure(c.task_id, "battery low", now));
  });
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(2.0);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::failed);
  EXPECT_EQ(t->reason, "contractor a reported failure: battery low; 2 contracts awarded, the limit");
  EXPECT_EQ(t->awards.size(), 2u);
}

TEST(ContractNetTest, ASilentContractorLosesTheContractAndTheTaskMovesOn) {
  Net net(ManagerPolicy{.completion_timeout = 5.0});
  net.add_cost("a", 1.0);
  net.add_cost("b", 2.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  ASSERT_EQ(net.manager.task("o1")->current_award()->contractor, "a");
  net.crashed.insert("a");  // a stops answering
  net.run_until(5.2);
  const TaskRecord* t = net.manager.task("o1");
  ASSERT_EQ(t->awards.size(), 1u);
  net.run_until(5.3);  // the deadline 5.2 passed: cancel, new round without a
  EXPECT_EQ(net.manager.counters().timeouts, 1u);
  EXPECT_EQ(t->excluded, std::vector<std::string>{"a"});
  net.run_until(5.6);
  ASSERT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->current_award()->contractor, "b");
  EXPECT_EQ(t->current_award()->conversation_id, "o1#2");
  bool timed_out = false;
  for (const auto& line : net.history())
    timed_out = timed_out || line == "t=5.2 o1#1 timed_out a silent past its deadline 5.2";
  EXPECT_TRUE(timed_out);
  // The crashed contractor's inbox holds the cancel.
  std::vector<Delivery> crashed_inbox = net.transport.receive("a", net.now);
  ASSERT_EQ(crashed_inbox.size(), 1u);
  EXPECT_EQ(crashed_inbox[0]->performative, Performative::cancel);
  EXPECT_EQ(kb::to_string(crashed_inbox[0]->content), "cancelled(\"o1\", \"no report by the deadline 5.2\")");
}

TEST(ContractNetTest, RenewalsKeepALongTaskAndACrashEndsThem) {
  Net net(ManagerPolicy{.completion_timeout = 5.0});
  auto& a = net.add(
      "a", [](const CallForProposals&) { return std::optional<double>(1.0); },
      ContractorPolicy{.renew_interval = 2.0});
  net.add_cost("b", 2.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  const TaskRecord* t = net.manager.task("o1");
  ASSERT_EQ(t->current_award()->contractor, "a");
  // Three times the completion timeout: a renews every 2 s, so it keeps the task on both sides.
  net.run_until(15.0);
  EXPECT_TRUE(a.holds("o1"));
  EXPECT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->awards.size(), 1u);
  EXPECT_EQ(net.manager.counters().timeouts, 0u);
  EXPECT_EQ(a.counters().renewals_sent, 7u);  // at 2.2, 4.2, ..., 14.2
  EXPECT_EQ(net.manager.counters().renewals, 7u);
  EXPECT_EQ(a.counters().extensions, 7u);
  // The manager's deadline and the contractor's agree: 5 s after the last renewal (14.2, received at
  // 14.3 after the transport's latency).
  EXPECT_NEAR(t->current_award()->deadline, 19.3, 1e-9);
  ASSERT_TRUE(a.contracts().at("o1#1").deadline.has_value());
  EXPECT_NEAR(*a.contracts().at("o1#1").deadline, 19.3, 1e-9);
  EXPECT_TRUE(net.anomalies().empty());
  // a crashes: no more renewals, and the task moves on at the last deadline.
  net.crashed.insert("a");
  net.run_until(19.3);
  EXPECT_EQ(t->awards.size(), 1u);
  net.run_until(19.8);
  EXPECT_EQ(net.manager.counters().timeouts, 1u);
  ASSERT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->current_award()->contractor, "b");
}

TEST(ContractNetTest, ARenewalFromWhoHoldsNoContractIsAnAnomaly) {
  Net net(ManagerPolicy{.completion_timeout = 5.0});
  net.add_cost("a", 1.0);
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  const double deadline = net.manager.task("o1")->current_award()->deadline;
  net.peer_send(Performative::inform, "dispatcher", "o1#1", c1("working", id("o1")));
  net.peer_send(Performative::inform, "dispatcher", "o1#1", c1("working", order(1)));
  net.tick();
  EXPECT_EQ(net.manager.task("o1")->current_award()->deadline, deadline);
  EXPECT_EQ(net.manager.counters().renewals, 0u);
  const std::vector<std::string> anomalies = net.anomalies();
  ASSERT_EQ(anomalies.size(), 2u);
  EXPECT_NE(anomalies[0].find("working from peer, who holds no current contract for task \"o1\""),
            std::string::npos)
      << anomalies[0];
  EXPECT_NE(anomalies[1].find("working(Id)"), std::string::npos) << anomalies[1];
}

TEST(ContractNetTest, AContractorExpiresItsOwnContractAtTheDeadline) {
  Net net;  // the peer plays a manager that never cancels
  auto& a = net.add_cost("a", 1.0);
  int expired = 0;
  a.on_expire([&](const Contract& c, double) {
    ++expired;
    EXPECT_EQ(c.task_id, "p");
  });
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  net.peer_send(Performative::accept_proposal, "a", "p#1", c2("award", id("p"), order(1)), 2.0);
  net.run_until(0.3);
  EXPECT_TRUE(a.holds("p"));
  net.run_until(1.9);
  EXPECT_TRUE(a.holds("p"));
  net.run_until(2.0);
  EXPECT_FALSE(a.holds("p"));
  EXPECT_EQ(expired, 1);
  EXPECT_EQ(a.contracts().at("p#1").state, ContractState::expired);
  EXPECT_FALSE(a.report_done("p", net.now));
  // The manager's cancel crossing the expiry is no anomaly.
  net.peer_send(Performative::cancel, "a", "p#1", c2("cancelled", id("p"), kb::Term::string("late")));
  net.tick();
  EXPECT_TRUE(a.anomalies().empty());
  EXPECT_EQ(a.counters().expirations, 1u);
}

TEST(ContractNetTest, AReportAtTheDeadlineIsTooLate) {
  Net net;
  auto& a = net.add_cost("a", 1.0);
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  net.peer_send(Performative::accept_proposal, "a", "p#1", c2("award", id("p"), order(1)), 0.5);
  net.tick();  // 0.2: awarded
  ASSERT_TRUE(a.holds("p"));
  EXPECT_FALSE(a.report_done("p", 0.5));  // between steps, exactly at the deadline
  EXPECT_EQ(a.contracts().at("p#1").state, ContractState::expired);
}

TEST(ContractNetTest, APerTaskTimeoutOverridesThePolicy) {
  Net net(ManagerPolicy{.completion_timeout = 100.0});
  net.add_cost("a", 1.0);
  net.manager.announce("o1", order(1), 0.0, 3.0);
  net.run_until(0.3);
  EXPECT_DOUBLE_EQ(net.manager.task("o1")->current_award()->deadline, 3.2);
  EXPECT_DOUBLE_EQ(*net.contractor("a").contracts().at("o1#1").deadline, 3.2);
}

TEST(ContractNetTest, CancelDuringTheBidding) {
  Net net(ManagerPolicy{.bidding_time = 5.0});
  net.add_cost("a", 1.0);
  net.manager.add_contractor("peer");
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.2);
  EXPECT_EQ(net.contractor("a").contracts().size(), 1u);
  EXPECT_TRUE(net.manager.cancel("o1", "order withdrawn", net.now));
  EXPECT_FALSE(net.manager.cancel("o1", "again", net.now));
  EXPECT_FALSE(net.manager.cancel("o9", "unknown", net.now));
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::failed);
  EXPECT_EQ(t->reason, "cancelled by the manager: order withdrawn");
  net.run_until(0.4);
  EXPECT_TRUE(net.contractor("a").contracts().empty());
  auto inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 2u);  // the cfp and the cancel
  EXPECT_EQ(inbox[1]->performative, Performative::cancel);
  EXPECT_EQ(kb::to_string(inbox[1]->content),
            "cancelled(\"o1\", \"cancelled by the manager: order withdrawn\")");
  net.run_until(6.0);  // no award after the deadline
  EXPECT_EQ(t->state, TaskState::failed);
  EXPECT_EQ(net.manager.counters().awards, 0u);
}

TEST(ContractNetTest, CancelAnAwardedContract) {
  Net net;
  auto& a = net.add_cost("a", 1.0);
  std::vector<std::string> cancelled;
  a.on_cancel([&](const Contract& c, double) { cancelled.push_back(c.task_id); });
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  ASSERT_TRUE(a.holds("o1"));
  EXPECT_TRUE(net.manager.cancel("o1", "truck left", net.now));
  net.run_until(0.5);
  EXPECT_EQ(cancelled, std::vector<std::string>{"o1"});
  EXPECT_FALSE(a.holds("o1"));
  EXPECT_EQ(a.contracts().at("o1#1").state, ContractState::cancelled);
  EXPECT_FALSE(a.report_done("o1", net.now));
  EXPECT_EQ(net.manager.task("o1")->reason, "cancelled by the manager: truck left");
  EXPECT_EQ(a.forget_finished(), 1u);
  EXPECT_TRUE(a.contracts().empty());
}

TEST(ContractNetTest, ALateReportOfAnEarlierContractCompletesTheTask) {
  Net net(ManagerPolicy{.completion_timeout = 2.0});
  net.manager.add_contractor("peer");
  net.add_cost("b", 5.0);
  net.manager.announce("o1", order(1), 0.0);
  net.tick();
  net.peer_send(Performative::propose, "dispatcher", "o1#1", kb::Term::integer(1));
  net.run_until(0.3);
  ASSERT_EQ(net.manager.task("o1")->current_award()->contractor, "peer");
  net.run_until(2.5);  // peer silent: timed out, b holds round 2
  const TaskRecord* t = net.manager.task("o1");
  ASSERT_EQ(t->state, TaskState::awarded);
  ASSERT_EQ(t->current_award()->contractor, "b");
  net.peer_inbox();
  net.peer_send(Performative::inform_done, "dispatcher", "o1#1", c1("done", id("o1")));
  net.run_until(2.8);
  EXPECT_EQ(t->state, TaskState::done);
  EXPECT_EQ(t->done_by, "peer");
  EXPECT_EQ(net.history().back(), "t=2.6 o1#2 done peer late report on the contract of round 1");
  EXPECT_FALSE(net.contractor("b").holds("o1"));
  EXPECT_EQ(net.contractor("b").contracts().at("o1#2").state, ContractState::cancelled);
  auto inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 1u);
  EXPECT_EQ(inbox[0]->performative, Performative::inform);
  EXPECT_EQ(kb::to_string(inbox[0]->content), "acknowledged(\"o1\")");
}

TEST(ContractNetTest, WithoutLateDoneALateReportIsAnAnomaly) {
  Net net(ManagerPolicy{.completion_timeout = 2.0, .accept_late_done = false});
  net.manager.add_contractor("peer");
  net.add_cost("b", 5.0);
  net.manager.announce("o1", order(1), 0.0);
  net.tick();
  net.peer_send(Performative::propose, "dispatcher", "o1#1", kb::Term::integer(1));
  net.run_until(2.5);
  net.peer_send(Performative::inform_done, "dispatcher", "o1#1", c1("done", id("o1")));
  net.run_until(2.8);
  EXPECT_EQ(net.manager.task("o1")->state, TaskState::awarded);
  EXPECT_EQ(net.anomalies().back(),
            "t=2.6 from peer inform-done \"o1#1\": inform-done from peer after its contract ended");
}

TEST(ContractNetTest, OutOfSequenceMessagesToTheManagerAreAnomalies) {
  Net net(ManagerPolicy{.bidding_time = 5.0});
  auto& a = net.add_cost("a", 1.0);
  net.manager.add_contractor("peer");
  net.transport.register_agent("quiet");
  net.manager.add_contractor("quiet");  // invited, never answers: the round stays open to its deadline
  net.manager.announce("o1", order(1), 0.0);
  net.tick();
  const auto send = [&](Performative p, std::string conversation, kb::Term content) {
    net.peer_send(p, "dispatcher", std::move(conversation), content);
  };
  send(Performative::propose, "zz#1", kb::Term::integer(1));
  send(Performative::cfp, "o1#1", c2("task", id("o1"), order(1)));
  send(Performative::propose, "o1#1", kb::Term::symbol("cheap"));
  send(Performative::propose, "o1#1", kb::Term::real(std::numeric_limits<double>::infinity()));
  send(Performative::inform_done, "o1#1", c1("done", id("o1")));  // peer holds no contract
  send(Performative::propose, "o1#1", kb::Term::integer(1));
  send(Performative::propose, "o1#1", kb::Term::integer(0));    // second answer
  send(Performative::refuse, "o1#1", c1("refused", id("o1")));  // and a third
  send(Performative::agree, "o1#1", c1("refused", id("o1")));
  net.tick();
  EXPECT_EQ(net.anomalies(),
            (std::vector<std::string>{
                "t=0.2 from peer propose \"zz#1\": propose for an unknown conversation",
                "t=0.2 from peer cfp \"o1#1\": unexpected cfp to the manager",
                "t=0.2 from peer propose \"o1#1\": malformed content: expected a finite number, "
                "the cost, for task \"o1\"",
                "t=0.2 from peer propose \"o1#1\": malformed content: expected a finite number, "
                "the cost, for task \"o1\"",
                "t=0.2 from peer inform-done \"o1#1\": inform-done from peer, who holds no "
                "contract for task \"o1\"",
                "t=0.2 from peer propose \"o1#1\": second answer from peer in this round",
                "t=0.2 from peer refuse \"o1#1\": second answer from peer in this round",
                "t=0.2 from peer agree \"o1#1\": unexpected agree to the manager",
            }));
  EXPECT_EQ(net.manager.counters().anomalies, 8u);
  const TaskRecord* t = net.manager.task("o1");
  EXPECT_EQ(t->state, TaskState::announced);
  EXPECT_EQ(t->answers, 2u);
  ASSERT_EQ(t->proposals.size(), 2u);
  EXPECT_EQ(t->proposals[1].cost, 1.0);  // the first bid counts, not the cheaper second one
  net.run_until(5.0);
  ASSERT_EQ(t->state, TaskState::awarded);
  EXPECT_EQ(t->current_award()->contractor, "a");  // equal costs: the smaller name

  // An uninvited agent's bid in an open round.
  net.transport.register_agent("stranger");
  net.manager.announce("o2", order(2), net.now);
  Message m;
  m.performative = Performative::propose;
  m.sender = "stranger";
  m.receivers = {"dispatcher"};
  m.conversation_id = "o2#1";
  m.content = kb::Term::integer(0);
  net.transport.send(m, net.now);
  net.tick();
  EXPECT_EQ(net.manager.anomalies().back().what, "propose from stranger, who was not invited to this round");

  // Done twice: the second report is acknowledged again (the first ack may be lost) and recorded.
  ASSERT_TRUE(a.report_done("o1", net.now));
  net.tick();
  net.tick();
  ASSERT_EQ(t->state, TaskState::done) << testing::PrintToString(net.anomalies());
  Message again;
  again.performative = Performative::inform_done;
  again.sender = "a";
  again.receivers = {"dispatcher"};
  again.conversation_id = "o1#1";
  again.content = c1("done", id("o1"));
  net.transport.send(again, net.now);
  net.tick();
  EXPECT_EQ(net.manager.anomalies().back().what, "second inform-done for the task");
  EXPECT_EQ(t->state, TaskState::done);
  EXPECT_EQ(net.manager.counters().done, 1u);
  net.tick();
  ASSERT_FALSE(a.anomalies().empty());
  EXPECT_EQ(a.anomalies().back().what, "inform for a contract already acknowledged");
  // A failure after done changes nothing either.
  again.performative = Performative::failure;
  again.content = c2("failed", id("o1"), kb::Term::string("oops"));
  net.transport.send(again, net.now);
  net.tick();
  EXPECT_EQ(net.manager.anomalies().back().what, "failure for a task already done by a");
  EXPECT_EQ(t->state, TaskState::done);
}

TEST(ContractNetTest, OutOfSequenceMessagesToAContractorAreAnomalies) {
  Net net;
  auto& a = net.add_cost("a", 1.0);
  const auto send = [&](Performative p, std::string conversation, kb::Term content,
                        std::optional<double> reply_by = std::nullopt) {
    net.peer_send(p, "a", std::move(conversation), content, reply_by);
  };
  send(Performative::accept_proposal, "x#1", c2("award", id("x"), order(1)), 9.0);
  send(Performative::reject_proposal, "x#1", c2("rejected", id("x"), kb::Term::symbol("late")));
  send(Performative::cancel, "x#1", c2("cancelled", id("x"), kb::Term::string("why")));
  send(Performative::propose, "x#1", kb::Term::integer(1));
  send(Performative::cfp, "y#1", kb::Term::symbol("gibberish"), 5.0);
  send(Performative::cfp, "z#1", c2("task", id("z"), order(3)), 5.0);
  send(Performative::cfp, "z#1", c2("task", id("z"), order(3)), 5.0);
  net.tick();
  std::vector<std::string> got;
  for (const auto& x : a.anomalies())
    got.push_back(x.format());
  EXPECT_EQ(got, (std::vector<std::string>{
                     "t=0.1 from peer accept-proposal \"x#1\": accept-proposal for an unknown conversation",
                     "t=0.1 from peer reject-proposal \"x#1\": reject-proposal for an unknown conversation",
                     "t=0.1 from peer cancel \"x#1\": cancel for an unknown conversation",
                     "t=0.1 from peer propose \"x#1\": unexpected propose to a contractor",
                     "t=0.1 from peer cfp \"y#1\": malformed content: expected task(Id, Content)",
                     "t=0.1 from peer cfp \"z#1\": second cfp for the conversation",
                 }));
  EXPECT_FALSE(a.holds("x"));
  EXPECT_EQ(a.contracts().size(), 1u);  // the bid on z
  // A second accept-proposal for the same conversation.
  send(Performative::accept_proposal, "z#1", c2("award", id("z"), order(3)), 9.0);
  send(Performative::accept_proposal, "z#1", c2("award", id("z"), order(3)), 9.0);
  net.tick();
  EXPECT_TRUE(a.holds("z"));
  EXPECT_EQ(a.anomalies().back().what, "accept-proposal for a contract already awarded");
  // Another agent than the manager cannot take the contract back.
  net.transport.register_agent("intruder");
  Message m;
  m.performative = Performative::cancel;
  m.sender = "intruder";
  m.receivers = {"a"};
  m.conversation_id = "z#1";
  m.content = c2("cancelled", id("z"), kb::Term::string("mine"));
  net.transport.send(m, net.now);
  net.tick();
  EXPECT_TRUE(a.holds("z"));
  EXPECT_EQ(a.anomalies().back().what, "cancel from intruder, not the manager peer");
}

TEST(ContractNetTest, AReportIsRepeatedUntilAcknowledged) {
  Net net;
  auto& a = net.add(
      "a", [](const CallForProposals&) { return std::optional<double>(2.0); },
      ContractorPolicy{.report_interval = 1.0, .max_reports = 3});
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  auto inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 1u);
  EXPECT_EQ(inbox[0]->performative, Performative::propose);
  EXPECT_EQ(kb::to_string(inbox[0]->content), "2.0");
  EXPECT_EQ(inbox[0]->in_reply_to, "p#1/peer");
  EXPECT_EQ(inbox[0]->reply_with, "p#1/a");
  net.peer_send(Performative::accept_proposal, "a", "p#1", c2("award", id("p"), order(1)), 50.0);
  net.tick();
  ASSERT_TRUE(a.report_done("p", net.now));
  std::vector<double> report_times;
  for (int i = 0; i < 60; ++i) {
    net.tick();
    for (const auto& d : net.peer_inbox()) {
      EXPECT_EQ(d->performative, Performative::inform_done);
      EXPECT_EQ(kb::to_string(d->content), "done(\"p\")");
      report_times.push_back(d.sent_at);
    }
  }
  // Sent at 0.2, then every second until max_reports, then given up.
  ASSERT_EQ(report_times.size(), 3u);
  EXPECT_NEAR(report_times[0], 0.2, 1e-9);
  EXPECT_NEAR(report_times[1], 1.2, 1e-9);
  EXPECT_NEAR(report_times[2], 2.2, 1e-9);
  EXPECT_EQ(a.contracts().at("p#1").state, ContractState::unacknowledged);
  EXPECT_EQ(a.contracts().at("p#1").reports_sent, 3);
  // A late acknowledgement still settles it.
  net.peer_send(Performative::inform, "a", "p#1", c1("acknowledged", id("p")));
  net.tick();
  EXPECT_EQ(a.contracts().at("p#1").state, ContractState::acknowledged);
}

TEST(ContractNetTest, ACancelAfterTheReportRepeatsTheReport) {
  Net net;
  auto& a = net.add_cost("a", 2.0);
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  net.peer_send(Performative::accept_proposal, "a", "p#1", c2("award", id("p"), order(1)), 50.0);
  net.tick();
  a.report_failure("p", "blocked aisle", net.now);
  net.tick();
  net.peer_inbox();
  net.peer_send(Performative::cancel, "a", "p#1", c2("cancelled", id("p"), kb::Term::string("no report")));
  net.tick();
  auto inbox = net.peer_inbox();
  ASSERT_EQ(inbox.size(), 1u);
  EXPECT_EQ(inbox[0]->performative, Performative::failure);
  EXPECT_EQ(kb::to_string(inbox[0]->content), "failed(\"p\", \"blocked aisle\")");
}

TEST(ContractNetTest, AnUnansweredOfferLapses) {
  Net net;
  auto& a = net.add(
      "a", [](const CallForProposals&) { return std::optional<double>(2.0); },
      ContractorPolicy{.offer_lifetime = 3.0});
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  EXPECT_EQ(a.contracts().size(), 1u);
  net.run_until(4.0);
  EXPECT_EQ(a.contracts().size(), 1u);
  net.run_until(4.1);
  EXPECT_TRUE(a.contracts().empty());
  EXPECT_EQ(a.counters().lapsed_offers, 1u);
  net.peer_send(Performative::accept_proposal, "a", "p#1", c2("award", id("p"), order(1)), 50.0);
  net.tick();
  EXPECT_FALSE(a.holds("p"));
  EXPECT_EQ(a.anomalies().back().what, "accept-proposal for an unknown conversation");
}

TEST(ContractNetTest, ACfpPastItsDeadlineIsNotAnswered) {
  Net net;
  auto& a = net.add_cost("a", 2.0);
  net.run_until(2.0);
  net.peer_send(Performative::cfp, "a", "p#1", c2("task", id("p"), order(1)), 1.0);
  net.tick();
  EXPECT_EQ(a.counters().late_cfps, 1u);
  EXPECT_TRUE(net.peer_inbox().empty());
}

TEST(ContractNetTest, OtherProtocolsMessagesCanBeRoutedAside) {
  Net net;
  auto& a = net.add_cost("a", 2.0);
  net.peer_send(Performative::request, "a", "jp#1",
                kb::Term::compound("joint_plan", {kb::Term::symbol("x")}));
  std::vector<Delivery> others;
  net.now = 0.1;
  a.update(net.now, &others);
  ASSERT_EQ(others.size(), 1u);
  EXPECT_EQ(others[0]->performative, Performative::request);
  EXPECT_TRUE(a.anomalies().empty());
  EXPECT_TRUE(is_contract_net_message(
      make_reply(*others[0], Performative::inform, "a", c1("acknowledged", id("o")))));
  EXPECT_FALSE(is_contract_net_message(*others[0]));
}

TEST(ContractNetTest, AnnounceAndPoliciesReportBadArguments) {
  Net net;
  std::string error;
  EXPECT_TRUE(net.manager.announce("o1", order(1), 0.0, std::nullopt, &error));
  EXPECT_FALSE(net.manager.announce("o1", order(1), 0.0, std::nullopt, &error));
  EXPECT_EQ(error, "task \"o1\" was already announced");
  EXPECT_FALSE(net.manager.announce("", order(1), 0.0, std::nullopt, &error));
  EXPECT_EQ(error, "a task needs a non-empty id");
  EXPECT_FALSE(net.manager.announce("o2", order(1), 0.0, -1.0, &error));
  EXPECT_EQ(error, "task \"o2\": the completion timeout must be a finite number of seconds > 0, got -1");
  EXPECT_FALSE(net.manager.announce("o3", kb::Term::compound("order", {kb::Term::variable(0)}), 0.0,
                                    std::nullopt, &error));
  EXPECT_EQ(error, "task \"o3\": the content must be ground: it contains a variable");

  InProcessTransport t;
  const auto manager_error = [&](ManagerPolicy p) {
    try {
      ContractNetManager m("m", t, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(manager_error({.bidding_time = -1.0}),
            "ManagerPolicy.bidding_time must be a finite number of seconds >= 0, got -1");
  EXPECT_EQ(manager_error({.completion_timeout = 0.0}),
            "ManagerPolicy.completion_timeout must be a finite number of seconds > 0, got 0");
  EXPECT_EQ(manager_error({.max_awards = 0}), "ManagerPolicy.max_awards must be at least 1, got 0");
  EXPECT_EQ(manager_error({.max_rounds_without_proposals = -2}),
            "ManagerPolicy.max_rounds_without_proposals must be at least 1, got -2");
  try {
    ContractNetContractor c("c", t, nullptr);
    ADD_FAILURE() << "an empty estimator was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ContractNetContractor 'c' needs a cost estimator");
  }
  try {
    ContractNetContractor c(
        "c", t, [](const CallForProposals&) { return std::optional<double>(); },
        ContractorPolicy{.report_interval = 0});
    ADD_FAILURE() << "a zero report interval was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ContractorPolicy.report_interval must be a finite number of seconds > 0, got 0");
  }
}

TEST(ContractNetTest, RemovedContractorsAreNotInvited) {
  Net net;
  net.add_cost("a", 1.0);
  net.add_cost("b", 2.0);
  net.manager.add_contractor("a");  // twice: harmless
  EXPECT_EQ(net.manager.contractors(), (std::vector<std::string>{"a", "b"}));
  net.manager.remove_contractor("a");
  net.manager.announce("o1", order(1), 0.0);
  net.run_until(0.3);
  EXPECT_EQ(net.manager.task("o1")->current_award()->contractor, "b");
  net.manager.add_contractor("a");
  net.manager.announce("o2", order(2), net.now);
  net.run_until(0.6);
  EXPECT_EQ(net.manager.task("o2")->current_award()->contractor, "a");
}

// The manager's owner hears every event as it is recorded, in the order of history(): how the dock acts
// on an award, a failure report and a time-out.
TEST(ContractNetTest, OnEventReportsEveryEventAsTheHistoryRecordsIt) {
  Net net;
  std::vector<std::string> heard;
  net.manager.on_event([&](const ContractEvent& e) { heard.push_back(e.format()); });
  net.add_cost("a", 5.0);
  net.add_cost("b", 3.0);
  ASSERT_TRUE(net.manager.announce("o1", order(1), 0.0));
  net.run_until(0.3);
  EXPECT_TRUE(net.contractor("b").report_failure("o1", "box missing", net.now));
  net.run_until(1.0);
  EXPECT_EQ(heard, net.history());
  ASSERT_GE(heard.size(), 5u);
  EXPECT_EQ(heard[3], "t=0.2 o1#1 awarded b cost 3");
  EXPECT_NE(std::find(heard.begin(), heard.end(), "t=0.4 o1#1 failure_reported b box missing"), heard.end())
      << ::testing::PrintToString(heard);
}

}  // namespace
}  // namespace interrap::cooperation
