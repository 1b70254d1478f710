// Deadlocks found by the agents (cooperation/wait_probe.h): each agent knows only whom it waits for;
// a cycle is found by the probe that goes round it, by its member with the smallest name only.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cooperation/wait_probe.h"
#include "kb/printer.h"

namespace interrap::cooperation {
namespace {

struct Agents {
  explicit Agents(std::vector<std::string> names, InProcessOptions options = {.latency = 0.1})
      : transport(options) {
    for (const std::string& n : names)
      agents.emplace(n, std::make_unique<WaitForProbes>(n, transport, ProbePolicy{.probe_interval = 2.0}));
  }
  WaitForProbes& operator[](const std::string& n) { return *agents.at(n); }
  // Every agent once per 0.1 s up to `until`; the cycles found, as "finder: a b c @time".
  std::vector<std::string> run(double until) {
    std::vector<std::string> found;
    for (; now < until - 1e-9; now += 0.1) {
      for (auto& [name, a] : agents) {
        a->update(now);
        for (const WaitCycle& w : a->take_cycles()) {
          std::string s = name + ":";
          for (const std::string& m : w.cycle)
            s += " " + m;
          found.push_back(s);
        }
      }
    }
    return found;
  }
  InProcessTransport transport;
  std::map<std::string, std::unique_ptr<WaitForProbes>> agents;
  double now = 0.0;
};

// a waits for b, b for c, c for a: a's probe goes round and comes back; b's and c's are dropped by a
// (a smaller name), so the cycle is found once per probe, by a, as the path a -> b -> c.
TEST(WaitProbeTest, TheSmallestMemberFindsACycleOfThree) {
  Agents net({"a", "b", "c"});
  net["b"].wait_for("c", 0.0);
  net["c"].wait_for("a", 0.0);
  net["a"].wait_for("b", 0.0);
  const std::vector<std::string> found = net.run(1.0);
  EXPECT_EQ(found, (std::vector<std::string>{"a: a b c"}));
  EXPECT_EQ(net["a"].counters().cycles_found, 1u);
  EXPECT_GE(net["a"].counters().probes_dropped, 2u);  // b's and c's probes
  EXPECT_EQ(net["b"].counters().cycles_found + net["c"].counters().cycles_found, 0u);
  // Each knows who waits for it: it was told.
  EXPECT_EQ(net["a"].waited_by(), (std::vector<std::string>{"c"}));
  EXPECT_EQ(net["b"].waited_by(), (std::vector<std::string>{"a"}));
}

// The first thing b hears is a telling it that a waits for it, and the probe a sends next.
TEST(WaitProbeTest, TheWaiterTellsWhomItWaitsForAndProbesAlongTheEdge) {
  InProcessTransport t;
  WaitForProbes a("a", t);
  t.register_agent("b");
  a.wait_for("b", 0.0);
  a.step(0.0);
  const std::vector<Delivery> got = t.receive("b", 0.0);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(to_string(*got[0]),
            R"((inform :sender a :receiver (set b) :conversation-id "waits:a" :content waiting_for(a, b)))");
  EXPECT_EQ(
      to_string(*got[1]),
      R"((inform :sender a :receiver (set b) :conversation-id "probe:a#1" :content probe(a, 1, path(a))))");
  a.wait_for(std::nullopt, 1.0);
  const std::vector<Delivery> later = t.receive("b", 1.0);
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(kb::to_string(later[0]->content), "waiting_for(a, nobody)");
}

// A chain ends at an agent that waits for nobody: no cycle, whoever probes.
TEST(WaitProbeTest, AChainIsNoCycle) {
  Agents net({"a", "b", "c"});
  net["a"].wait_for("b", 0.0);
  net["b"].wait_for("c", 0.0);
  EXPECT_TRUE(net.run(10.0).empty());
  EXPECT_GT(net["c"].counters().probes_dropped, 0u);
  EXPECT_EQ(net["c"].waited_by(), (std::vector<std::string>{"b"}));
}

// d waits for b, which is in the cycle b <-> c: the cycle is found by b; d's probe loops at b and is
// dropped, so d (not in the cycle) finds nothing.
TEST(WaitProbeTest, AWaitIntoACycleFindsOnlyTheCycle) {
  Agents net({"b", "c", "d"});
  net["d"].wait_for("b", 0.0);
  net["b"].wait_for("c", 0.0);
  net["c"].wait_for("b", 0.0);
  const std::vector<std::string> found = net.run(1.0);
  EXPECT_EQ(found, (std::vector<std::string>{"b: b c"}));
  EXPECT_EQ(net["d"].counters().cycles_found, 0u);
}

// An edge that is gone when the probe arrives breaks the cycle: b stopped waiting before a's probe
// came, so nothing is found, and nothing later either.
TEST(WaitProbeTest, AnEdgeGoneBeforeTheProbeBreaksTheCycle) {
  Agents net({"a", "b"});
  net["a"].wait_for("b", 0.0);
  net["b"].wait_for("a", 0.0);
  net["b"].wait_for(std::nullopt, 0.0);
  EXPECT_TRUE(net.run(10.0).empty());
}

// With half of the messages lost, the probes that are sent again every probe_interval still find the
// cycle, later.
TEST(WaitProbeTest, LostProbesAreSentAgain) {
  Agents net({"a", "b", "c"}, {.latency = 0.1, .drop_probability = 0.5, .seed = 7});
  net["a"].wait_for("b", 0.0);
  net["b"].wait_for("c", 0.0);
  net["c"].wait_for("a", 0.0);
  const std::vector<std::string> found = net.run(60.0);
  ASSERT_FALSE(found.empty());
  for (const std::string& f : found)
    EXPECT_EQ(f, "a: a b c");
  EXPECT_GT(net["a"].counters().probes_sent, found.size());
}

// What each member says of itself (set_note) travels with the probe: the finder of a cycle learns where
// every member is without asking. The notes are one per agent of the path, and a probe whose agents
// gave none has no notes argument.
TEST(WaitProbeTest, TheFinderLearnsEachMembersNote) {
  Agents net({"a", "b", "c"});
  net["a"].set_note(kb::Term::compound("at", {kb::Term::integer(1)}));
  net["c"].set_note(kb::Term::compound("at", {kb::Term::integer(3)}));
  net["a"].wait_for("b", 0.0);
  net["b"].wait_for("c", 0.0);
  net["c"].wait_for("a", 0.0);
  std::vector<WaitCycle> cycles;
  for (; net.now < 1.0 - 1e-9; net.now += 0.1) {
    for (auto& [name, agent] : net.agents) {
      agent->update(net.now);
      for (WaitCycle& w : agent->take_cycles())
        cycles.push_back(std::move(w));
    }
  }
  ASSERT_EQ(cycles.size(), 1u);
  EXPECT_EQ(cycles[0].cycle, (std::vector<std::string>{"a", "b", "c"}));
  std::vector<std::string> notes;
  for (const kb::Term& n : cycles[0].notes)
    notes.push_back(kb::to_string(n));
  EXPECT_EQ(notes, (std::vector<std::string>{"at(1)", "none", "at(3)"}));
  // b passed the probe on with its note and a's: the text of the probe c sent.
  Message m;
  m.performative = Performative::inform;
  m.content = kb::Term::compound(
      "probe", {kb::Term::symbol("a"), kb::Term::integer(1),
                kb::Term::compound("path", {kb::Term::symbol("a"), kb::Term::symbol("b")}),
                kb::Term::compound(
                    "notes", {kb::Term::compound("at", {kb::Term::integer(1)}), kb::Term::symbol("none")})});
  EXPECT_TRUE(is_wait_probe_message(m));
  EXPECT_EQ(kb::to_string(m.content), "probe(a, 1, path(a, b), notes(at(1), none))");
  // Notes that do not match the path, one per agent, make no probe of this protocol.
  m.content = kb::Term::compound(
      "probe",
      {kb::Term::symbol("a"), kb::Term::integer(1), kb::Term::compound("path", {kb::Term::symbol("a")}),
       kb::Term::compound("notes", {kb::Term::symbol("none"), kb::Term::symbol("none")})});
  EXPECT_FALSE(is_wait_probe_message(m));
}

}  // namespace
}  // namespace interrap::cooperation
