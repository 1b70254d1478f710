// The thread contract (docs/knowledge-base.md, "Threads"): agents, each with its own blackboard and
// BBC, share one pattern library read-only and run their cycles on threads of their own, interning
// compound terms every cycle, while another thread collects compound terms. Every agent does what it
// does alone, and ThreadSanitizer (the `tsan` stage of scripts/quickstart.sh) reports nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "kb/blackboard.h"
#include "kb/term.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"

namespace interrap {
namespace {

constexpr int kReadings = 8;
constexpr int kCycles = 400;

const std::vector<reactor::PrimitiveSignature>& primitives() {
  static const std::vector<reactor::PrimitiveSignature> table{{"act", 1, "the test's one action"}};
  return table;
}

// Reactor i runs act(P) when reading(i, P, 1) holds; P is a compound term made anew every cycle.
reactor::PatternLibrary make_library() {
  std::string text;
  for (int i = 0; i < kReadings; ++i) {
    text += "(PoB r" + std::to_string(i) + " :type reactor :activation reading(" + std::to_string(i) +
            ", P, 1) :exec_body ex(act(P)))\n";
  }
  reactor::PatternLibrary library;
  kb::Diagnostics d;
  library.add_text(text, "threaded.pob", d);
  library.check(primitives(), d);
  EXPECT_FALSE(d.has_errors()) << d.format();
  return library;
}

// Perceives kReadings readings a cycle, the hot one moving round; records the cycle each act names.
class World : public reactor::WorldInterface {
 public:
  explicit World(int agent) : agent_(agent) {}
  std::span<const reactor::PrimitiveSignature> primitives() const override { return interrap::primitives(); }
  reactor::ActionStatus execute(kb::Symbol, std::span<const kb::Term> arguments) override {
    const kb::Term& p = arguments[0];  // stamp(agent, cycle)
    acted.push_back(p.arguments()[0].as_integer() == agent_ ? p.arguments()[1].as_integer() : -1);
    return reactor::ActionStatus::success;
  }
  void perceive(kb::FactBase& world) override {
    ++cycle_;
    const kb::Symbol reading = kb::Symbol::intern("reading");
    for (int i = 0; i < kReadings; ++i) {
      const kb::Term old_fact[3]{kb::Term::integer(i), stamp(cycle_ - 1),
                                 kb::Term::integer((cycle_ - 1) % kReadings == i ? 1 : 0)};
      const kb::Term new_fact[3]{kb::Term::integer(i), stamp(cycle_),
                                 kb::Term::integer(cycle_ % kReadings == i ? 1 : 0)};
      world.replace_fact(reading, old_fact, new_fact);
    }
  }

  std::vector<std::int64_t> acted;

 private:
  kb::Term stamp(std::int64_t cycle) const {
    return kb::Term::compound("stamp", {kb::Term::integer(agent_), kb::Term::integer(cycle)});
  }
  int agent_;
  std::int64_t cycle_ = 0;
};

// One agent's run of kCycles cycles: the cycles its actions named, in order.
std::vector<std::int64_t> run_agent(const reactor::PatternLibrary& library, int agent) {
  kb::Blackboard blackboard;
  World world(agent);
  reactor::BehaviourComponent bbc(library, blackboard.behaviour_view(), world,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  for (int c = 0; c < kCycles; ++c)
    bbc.run_cycle();
  return world.acted;
}

TEST(ThreadedAgentsTest, AgentsOnThreadsSharingALibraryActAsAlone) {
  const reactor::PatternLibrary library = make_library();
  constexpr int kAgents = 3;
  std::vector<std::vector<std::int64_t>> alone;
  for (int a = 0; a < kAgents; ++a)
    alone.push_back(run_agent(library, a));
  ASSERT_GE(alone[0].size(), static_cast<std::size_t>(kCycles - 2));
  for (std::size_t k = 1; k < alone[0].size(); ++k)
    EXPECT_EQ(alone[0][k], alone[0][k - 1] + 1) << "action " << k;  // one a cycle, each naming its cycle

  std::vector<std::vector<std::int64_t>> threaded(kAgents);
  std::atomic<int> running{kAgents};
  std::vector<std::thread> threads;
  for (int a = 0; a < kAgents; ++a) {
    threads.emplace_back([&, a] {
      threaded[static_cast<std::size_t>(a)] = run_agent(library, a);
      --running;
    });
  }
  // Collections while the agents run: they free only what no thread holds.
  std::size_t freed = 0;
  while (running > 0) {
    freed += kb::collect_compounds().freed;
    std::this_thread::yield();
  }
  for (auto& t : threads)
    t.join();
  freed += kb::collect_compounds().freed;
  for (int a = 0; a < kAgents; ++a)
    EXPECT_EQ(threaded[static_cast<std::size_t>(a)], alone[static_cast<std::size_t>(a)]) << "agent " << a;
  EXPECT_GE(freed, static_cast<std::size_t>(kAgents * kCycles) / 2);  // the stamps of past cycles
}

// A library pinned for sharing (PatternLibrary::pin_terms): every compound term of its frames and
// bodies is pinned, the non-ground ones its conditions copy every cycle included; the terms a run makes
// (the readings' stamps) are not, and agents on threads over the pinned library act as alone.
TEST(ThreadedAgentsTest, APinnedLibrarysTermsArePinnedAndItsAgentsActAsAlone) {
  reactor::PatternLibrary library;
  kb::Diagnostics d;
  library.add_text(
      "(PoB shared_pin :type reactor :activation msg(pin_request(D, pin_box(3))) and pin_at(D, pin_spot(X))\n"
      "  :failure pin_lost(pin_marker(D))\n"
      "  :exec_body if pin_seen(pin_glimpse(X)) then assert pin_log(pin_entry(D)) fi; ex(act(pin_say(D))))\n",
      "pinned.pob", d);
  ASSERT_TRUE(library.check(primitives(), d)) << d.format();
  const reactor::Pattern& p = library.pattern(0);
  const kb::Term& request = p.activation->formula.conjuncts()[0]->arguments[0];  // pin_request(D, pin_box(3))
  const kb::Term& lost = p.failure->condition.formula.arguments[0];              // pin_lost(pin_marker(D))
  const kb::Term& said = p.body.statements[1].term;                              // act(pin_say(D))
  EXPECT_FALSE(kb::is_pinned(request));
  library.pin_terms();
  EXPECT_TRUE(kb::is_pinned(request));
  EXPECT_TRUE(kb::is_pinned(request.arguments()[1]));  // pin_box(3)
  EXPECT_TRUE(kb::is_pinned(lost));
  EXPECT_TRUE(kb::is_pinned(said));
  EXPECT_TRUE(kb::is_pinned(p.body.statements[0].condition->formula.arguments[0]));  // pin_glimpse(X)
  EXPECT_TRUE(kb::is_pinned(p.body.statements[0].bodies[0].statements[0].term));     // pin_log(...)
  EXPECT_FALSE(kb::is_pinned(kb::Term::compound("pin_box", {kb::Term::integer(4)})));

  const reactor::PatternLibrary readings = make_library();
  std::vector<std::int64_t> alone = run_agent(readings, 0);
  readings.pin_terms();
  std::vector<std::vector<std::int64_t>> threaded(2);
  std::vector<std::thread> threads;
  for (int a = 0; a < 2; ++a)
    threads.emplace_back([&, a] { threaded[static_cast<std::size_t>(a)] = run_agent(readings, a); });
  for (auto& t : threads)
    t.join();
  EXPECT_EQ(threaded[0], alone);
  EXPECT_EQ(threaded[1].size(), alone.size());
}

}  // namespace
}  // namespace interrap
