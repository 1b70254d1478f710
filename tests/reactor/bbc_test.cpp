// The BBC control cycle of section 4.3 (Fig. 5) on small scripted worlds: det_active_pob, stepwise
// execution with blocks and resumed frames, sequential and parallel activation, guards, clean-ups,
// exceptions, monitors, calls to the PBC, both selection strategies and deterministic traces.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kb/blackboard.h"
#include "kb/parser.h"
#include "kb/printer.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_parser.h"
#include "tests/reactor/grid_fixture.h"

namespace interrap::testing {
namespace {

using reactor::ActionStatus;
using reactor::Outcome;
using Strings = std::vector<std::string>;

kb::Term parse_fact(std::string_view text) {
  kb::Diagnostics diagnostics;
  std::vector<kb::Term> facts = kb::parse_facts(std::string(text) + ".", diagnostics);
  EXPECT_FALSE(diagnostics.has_errors()) << diagnostics.format();
  EXPECT_EQ(facts.size(), 1u) << text;
  return facts.empty() ? kb::Term() : facts[0];
}

Strings messages(const std::vector<reactor::RuntimeError>& errors) {
  Strings out;
  for (const auto& e : errors)
    out.push_back(e.diagnostic.format());
  return out;
}

// A world whose perception is a set of facts the test sets and clears, and whose one primitive
// act(X) logs `act(X)` and succeeds, unless the test listed that call as failing.
class ScriptedWorld final : public reactor::WorldInterface {
 public:
  std::span<const reactor::PrimitiveSignature> primitives() const override { return table_; }

  ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override {
    const std::string call = kb::to_string(kb::Term::compound(name, arguments));
    log.push_back(call);
    return failing.contains(call) ? ActionStatus::failure : ActionStatus::success;
  }

  void perceive(kb::FactBase& world) override {
    reactor::PerceptionWriter writer(world);
    for (const kb::PredicateKey& key : owned_)
      writer.own(key);
    for (const kb::Term& fact : percepts_)
      writer.add(fact);
    writer.commit();
  }

  /// Perceives `fact` from the next cycle on.
  void set(std::string_view text) {
    const kb::Term fact = parse_fact(text);
    const kb::PredicateKey key{fact.functor(), fact.arity()};
    if (std::find(owned_.begin(), owned_.end(), key) == owned_.end()) owned_.push_back(key);
    if (std::find(percepts_.begin(), percepts_.end(), fact) == percepts_.end()) percepts_.push_back(fact);
  }
  /// No longer perceives `fact` from the next cycle on.
  void clear(std::string_view text) {
    const kb::Term fact = parse_fact(text);
    percepts_.erase(std::remove(percepts_.begin(), percepts_.end(), fact), percepts_.end());
  }

  Strings log;
  std::set<std::string> failing;

 private:
  std::vector<reactor::PrimitiveSignature> table_{{"act", 1, "log the argument; succeeds unless scripted"}};
  std::vector<kb::PredicateKey> owned_;
  std::vector<kb::Term> percepts_;
};

// Records what the BBC offers a strategy (the DoS of each candidate) and delegates the choice.
class RecordingSelection final : public reactor::SelectionStrategy {
 public:
  explicit RecordingSelection(std::unique_ptr<reactor::SelectionStrategy> inner) : inner_(std::move(inner)) {}
  std::size_t select(std::span<const reactor::SelectionCandidate> candidates) const override {
    offered.emplace_back(candidates.begin(), candidates.end());
    return inner_->select(candidates);
  }
  bool needs_degree_of_satisfaction() const override { return true; }
  std::string_view name() const override { return "recording"; }
  bool set_parameter(std::string_view name, double value) override {
    return inner_->set_parameter(name, value);
  }

  mutable std::vector<std::vector<reactor::SelectionCandidate>> offered;

 private:
  std::unique_ptr<reactor::SelectionStrategy> inner_;
};

// One agent: a library from inline pattern text, a blackboard, a world and the BBC over them.
template <typename World = ScriptedWorld>
struct Agent {
  reactor::PatternLibrary library;
  kb::Blackboard blackboard;
  World world;
  reactor::MemoryTraceSink trace;
  std::unique_ptr<reactor::BehaviourComponent> bbc;

  template <typename... Args>
  explicit Agent(Args&&... args) : world(std::forward<Args>(args)...) {}

  void load(std::string_view patterns, std::unique_ptr<reactor::SelectionStrategy> selection = nullptr,
            std::uint32_t instruction_limit = reactor::kDefaultInstructionLimit) {
    kb::Diagnostics diagnostics;
    library.add_text(patterns, "inline.pob", diagnostics);
    library.check(world.primitives(), diagnostics);
    // Thrown, not asserted: the test must not go on without a BBC (GoogleTest reports the message).
    if (diagnostics.has_errors())
      throw std::runtime_error("the patterns do not check:\n" + diagnostics.format());
    reactor::BehaviourOptions options;
    options.trace = &trace;
    options.instruction_limit = instruction_limit;
    bbc = std::make_unique<reactor::BehaviourComponent>(library, blackboard.behaviour_view(), world,
                                                        std::move(selection), options);
  }

  void run(int cycles = 1) {
    for (int i = 0; i < cycles; ++i)
      bbc->run_cycle();
  }

  /// `pattern(args)` of every active instance, in activation order.
  Strings active() const {
    Strings names;
    for (const auto& a : bbc->active())
      names.push_back(a.name);
    return names;
  }

  bool holds(std::string_view fact) const {
    return blackboard.layer(kb::Layer::world).contains(parse_fact(fact));
  }
  /// Writes a fact into the world model directly, as a test setting up state would.
  void assert_fact(std::string_view fact) {
    blackboard.behaviour_view().world().assert_fact(parse_fact(fact));
  }

  std::string last_trace() const { return trace.lines.empty() ? std::string() : trace.lines.back(); }
};

// --- det_active_pob ---------------------------------------------------------------------------------

constexpr std::string_view kWatch = R"(
(PoB watch
  :type reactor
  :activation alarm
  :success quiet
  :failure broken
  :exec_body while true do ex(act(tick)) od)
)";

TEST(DetermineActivePatterns, ActivatedInTheCycleItsConditionHolds) {
  Agent a;
  a.load(kWatch);
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.bbc->last_selected(), "");
  EXPECT_EQ(a.bbc->last_instruction(), "");
  a.world.set("alarm");
  a.run();
  EXPECT_EQ(a.active(), Strings{"watch"});
  EXPECT_EQ(a.bbc->last_selected(), "watch#1");
  EXPECT_EQ(a.bbc->last_instruction(), "ex(act(tick))");
  EXPECT_EQ(a.world.log, Strings{"act(tick)"});
  EXPECT_TRUE(a.holds("return_status(watch, running)"));
  EXPECT_TRUE(a.holds("return_status(act, success)"));
}

TEST(DetermineActivePatterns, StaysActiveUntilItsSuccessCondition) {
  Agent a;
  a.load(kWatch);
  a.world.set("alarm");
  a.run();
  a.world.clear("alarm");  // the activation condition is needed only to start
  a.run(3);
  EXPECT_EQ(a.active(), Strings{"watch"});
  EXPECT_EQ(a.bbc->last_selected(), "watch#1");
  EXPECT_EQ(a.world.log.size(), 4u);
  a.world.set("quiet");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.bbc->last_selected(), "");
  EXPECT_EQ(a.world.log.size(), 4u);
  EXPECT_TRUE(a.holds("return_status(watch, success)"));
  EXPECT_NE(a.last_trace().find(R"("outcome":"success","reason":"success condition holds")"),
            std::string::npos)
      << a.last_trace();
  a.run(2);  // alarm is gone: no new instance
  EXPECT_TRUE(a.active().empty());
}

TEST(DetermineActivePatterns, StaysActiveUntilItsFailureCondition) {
  Agent a;
  a.load(kWatch);
  a.world.set("alarm");
  a.run();
  a.world.clear("alarm");
  a.world.set("broken");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(watch, failure)"));
  EXPECT_NE(a.last_trace().find(R"("outcome":"failure","reason":"failure condition holds")"),
            std::string::npos)
      << a.last_trace();
}

TEST(DetermineActivePatterns, HoldingConditionThatStopsHoldingFailsThePattern) {
  Agent a;
  a.load(R"(
(PoB lift
  :activation load_ready
  :holding grip
  :exec_body while true do ex(act(lift)) od)
)");
  a.world.set("load_ready");
  a.world.set("grip");
  a.run(3);
  EXPECT_EQ(a.active(), Strings{"lift"});
  a.world.clear("load_ready");
  a.world.clear("grip");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.world.log, (Strings{"act(lift)", "act(lift)", "act(lift)"}));
  EXPECT_TRUE(a.holds("return_status(lift, failure)"));
  EXPECT_NE(a.last_trace().find("holding condition no longer holds"), std::string::npos) << a.last_trace();
}

// Guards apply from the cycle after activation; after the pattern ended, its activation condition
// (still true) activates a new instance in the next cycle.
TEST(DetermineActivePatterns, ReactivatedAfterEndingWhileItsConditionStillHolds) {
  Agent a;
  a.load(kWatch);
  a.world.set("alarm");
  a.world.set("quiet");
  Strings selected;
  for (int i = 0; i < 5; ++i) {
    a.run();
    selected.push_back(a.bbc->last_selected());
  }
  EXPECT_EQ(selected, (Strings{"watch#1", "", "watch#2", "", "watch#3"}));
  EXPECT_EQ(a.world.log, (Strings{"act(tick)", "act(tick)", "act(tick)"}));
}

TEST(DetermineActivePatterns, ReactivatedAfterItsBodyFinished) {
  Agent a;
  a.load(R"(
(PoB once
  :activation bell
  :exec_body ex(act(ring)))
)");
  a.world.set("bell");
  Strings selected;
  for (int i = 0; i < 3; ++i) {
    a.run();
    selected.push_back(a.bbc->last_selected());
    EXPECT_TRUE(a.active().empty()) << "cycle " << i + 1;
  }
  EXPECT_EQ(selected, (Strings{"once#1", "once#2", "once#3"}));
  a.world.clear("bell");
  a.run();
  EXPECT_EQ(a.bbc->last_selected(), "");
  EXPECT_EQ(a.world.log.size(), 3u);
}

TEST(DetermineActivePatterns, OneInstancePerDistinctArgumentBinding) {
  Agent a;
  a.load(R"(
(PoB serve
  :args (Customer)
  :activation order(Customer, Item)
  :exec_body while true do ex(act(Customer)) od)
)");
  a.world.set("order(ann, tea)");
  a.world.set("order(ann, cake)");
  a.world.set("order(bob, tea)");
  a.run();
  EXPECT_EQ(a.active(), (Strings{"serve(ann)", "serve(bob)"}));
  a.world.set("order(cid, soup)");
  a.world.set("order(bob, soup)");
  a.run();
  EXPECT_EQ(a.active(), (Strings{"serve(ann)", "serve(bob)", "serve(cid)"}));
  const auto active = a.bbc->active();
  EXPECT_EQ(active[0].id, 1u);
  EXPECT_EQ(active[1].id, 2u);
  EXPECT_EQ(active[2].id, 3u);
  EXPECT_EQ(active[2].parent, 0u);
  // Static selection among equals: the instance activated first.
  EXPECT_EQ(a.world.log, (Strings{"act(ann)", "act(ann)"}));
}

TEST(DetermineActivePatterns, VariablesOfTheActivationOutsideTheArgumentsComeFromItsSolution) {
  Agent a;
  a.load(R"(
(PoB greet
  :type reactor
  :activation visitor(Who) and badge(Who, Number)
  :exec_body ex(act(Who)); ex(act(Number)))
)");
  a.world.set("visitor(eve)");
  a.world.set("badge(eve, 42)");
  a.world.set("badge(max, 7)");
  a.run(2);
  EXPECT_EQ(a.world.log, (Strings{"act(eve)", "act(42)"}));
}

// --- requests ---------------------------------------------------------------------------------------

constexpr std::string_view kFetch = R"(
(PoB fetch
  :args (Item)
  :activation msg(activate(fetch(Item))) and in_stock(Item, Shelf)
  :exec_body ex(act(Item)); ex(act(Shelf)))

(PoB errand
  :exec_body ex(act(errand)))
)";

TEST(Requests, DeliveredNextCycleAsActivationMessage) {
  Agent a;
  a.load(kFetch);
  ASSERT_TRUE(a.bbc->request_activation(kb::Term::symbol("errand"), 5));
  EXPECT_FALSE(a.holds("msg(activate(errand))"));
  EXPECT_TRUE(a.active().empty());
  a.run();
  EXPECT_TRUE(a.holds("msg(activate(errand))"));
  EXPECT_EQ(a.world.log, Strings{"act(errand)"});
  const auto outcomes = a.bbc->take_request_outcomes();
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].request, 5u);
  EXPECT_EQ(kb::to_string(outcomes[0].call), "errand");
  EXPECT_EQ(outcomes[0].outcome, Outcome::success);
  EXPECT_EQ(outcomes[0].reason, "body finished");
  a.run();
  EXPECT_FALSE(a.holds("msg(activate(errand))"));  // a message lasts one cycle
  EXPECT_TRUE(a.bbc->take_request_outcomes().empty());
  EXPECT_EQ(a.world.log, Strings{"act(errand)"});  // and is not re-read as a new request
}

TEST(Requests, RequestWhoseActivationConditionFailsFailsAtOnce) {
  Agent a;
  a.load(kFetch);
  a.world.set("in_stock(nut, shelf3)");
  ASSERT_TRUE(a.bbc->request_activation(kb::Term::compound("fetch", {kb::Term::symbol("bolt")}), 1));
  ASSERT_TRUE(a.bbc->request_activation(kb::Term::compound("fetch", {kb::Term::symbol("nut")}), 2));
  a.run();
  EXPECT_EQ(a.active(), Strings{"fetch(nut)"});
  auto outcomes = a.bbc->take_request_outcomes();
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].request, 1u);
  EXPECT_EQ(kb::to_string(outcomes[0].call), "fetch(bolt)");
  EXPECT_EQ(outcomes[0].outcome, Outcome::failure);
  EXPECT_EQ(outcomes[0].reason, "activation condition of 'fetch' does not hold");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(nut)", "act(shelf3)"}));
  outcomes = a.bbc->take_request_outcomes();
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].request, 2u);
  EXPECT_EQ(outcomes[0].outcome, Outcome::success);
}

TEST(Requests, UnknownPatternOrWrongArityIsRefused) {
  Agent a;
  a.load(kFetch);
  EXPECT_FALSE(a.bbc->request_activation(kb::Term::symbol("no_such_pattern"), 1));
  EXPECT_FALSE(a.bbc->request_activation(kb::Term::symbol("fetch"), 2));
  EXPECT_FALSE(a.bbc->request_activation(
      kb::Term::compound("fetch", {kb::Term::symbol("a"), kb::Term::symbol("b")}), 3));
  a.run();
  EXPECT_TRUE(a.bbc->take_request_outcomes().empty());
  EXPECT_TRUE(a.active().empty());
}

TEST(Requests, ChildWhoseActivationConditionFailsFailsItsParent) {
  Agent a;
  a.load(std::string(kFetch) + R"(
(PoB shop
  :activation go
  :exec_body activate([fetch(bolt)]); ex(act(paid)))
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.bbc->last_instruction(), "activate([fetch(bolt)])");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.world.log.empty());
  EXPECT_TRUE(a.holds("return_status(fetch, failure)"));
  EXPECT_TRUE(a.holds("return_status(shop, failure)"));
  EXPECT_NE(a.last_trace().find(R"("outcome":"failure","reason":"'fetch' failed")"), std::string::npos)
      << a.last_trace();
}

// --- execution --------------------------------------------------------------------------------------

TEST(Execution, PrimitivesOutsideABlockEachEndAStep) {
  Agent a;
  a.load(R"(
(PoB chores
  :activation go
  :exec_body ex(act(1)); assert swept; ex(act(2)); retract swept; ex(act(3)))
)");
  a.world.set("go");
  Strings instructions;
  for (int i = 0; i < 5; ++i) {
    a.run();
    a.world.clear("go");
    instructions.push_back(a.bbc->last_instruction());
    if (i == 1) {
      EXPECT_TRUE(a.holds("swept"));
    }
  }
  EXPECT_EQ(instructions,
            (Strings{"ex(act(1))", "assert swept", "ex(act(2))", "retract swept", "ex(act(3))"}));
  EXPECT_EQ(a.world.log, (Strings{"act(1)", "act(2)", "act(3)"}));
  EXPECT_FALSE(a.holds("swept"));
  EXPECT_TRUE(a.active().empty());
}

TEST(Execution, BlockRunsSeveralPrimitivesInOneStep) {
  Agent a;
  a.load(R"(
(PoB atomic
  :activation go
  :exec_body { ex(act(1)); assert noted(1); ex(act(2)) }; ex(act(3)))
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.world.log, (Strings{"act(1)", "act(2)"}));
  EXPECT_TRUE(a.holds("noted(1)"));
  EXPECT_EQ(a.bbc->last_instruction(), "ex(act(2))");
  EXPECT_EQ(a.bbc->last_position(), "inline.pob:4:45");
  EXPECT_EQ(a.active(), Strings{"atomic"});
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(1)", "act(2)", "act(3)"}));
  EXPECT_TRUE(a.active().empty());
}

TEST(Execution, FrameResumesInsideWhileAndIf) {
  Agent a;
  a.load(R"(
(PoB count
  :activation go
  :exec_body
    while counter(N) and N < 3 do
      if odd(N) then ex(act(odd)) else ex(act(even)) fi;
      ex(act(N));
      { retract counter(N); if next(N, M) then assert counter(M) fi }
    od;
    ex(act(done)))
)");
  a.assert_fact("counter(0)");
  a.assert_fact("next(0, 1)");
  a.assert_fact("next(1, 2)");
  a.assert_fact("next(2, 3)");
  a.assert_fact("odd(1)");
  a.world.set("go");
  Strings instructions;
  for (int i = 0; i < 10; ++i) {
    a.run();
    a.world.clear("go");
    instructions.push_back(a.bbc->last_instruction());
  }
  EXPECT_EQ(a.world.log,
            (Strings{"act(even)", "act(0)", "act(odd)", "act(1)", "act(even)", "act(2)", "act(done)"}));
  EXPECT_EQ(instructions, (Strings{"ex(act(even))", "ex(act(N))", "assert counter(M)", "ex(act(odd))",
                                   "ex(act(N))", "assert counter(M)", "ex(act(even))", "ex(act(N))",
                                   "assert counter(M)", "ex(act(done))"}));
  EXPECT_TRUE(a.holds("counter(3)"));
  EXPECT_FALSE(a.holds("counter(2)"));
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(messages(a.bbc->take_runtime_errors()), Strings{});
}

constexpr std::string_view kChildren = R"(
(PoB first
  :exec_body ex(act(first_a)); ex(act(first_b)))

(PoB second
  :class physical
  :exec_body ex(act(second)))

(PoB in_sequence
  :activation go_sequence
  :exec_body activate([first, second]); ex(act(sequence_done)))

(PoB in_parallel
  :activation go_parallel
  :exec_body activate_parallel([first, second]); ex(act(parallel_done)))
)";

TEST(Execution, SequentialActivationWaitsForEachPattern) {
  Agent a;
  a.load(kChildren);
  a.world.set("go_sequence");
  a.run();
  a.world.clear("go_sequence");
  EXPECT_EQ(a.bbc->last_instruction(), "activate([first])");
  a.run();
  EXPECT_EQ(a.active(), (Strings{"in_sequence", "first"}));
  const auto active = a.bbc->active();
  EXPECT_TRUE(active[0].suspended);
  EXPECT_EQ(active[1].parent, active[0].id);
  EXPECT_EQ(a.bbc->last_selected(), "first#2");
  a.run(2);
  EXPECT_EQ(a.bbc->last_instruction(), "activate([second])");
  a.run(2);
  EXPECT_EQ(a.world.log, (Strings{"act(first_a)", "act(first_b)", "act(second)", "act(sequence_done)"}));
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(in_sequence, success)"));
}

TEST(Execution, ParallelActivationStartsAllAndWaitsForAll) {
  Agent a;
  a.load(kChildren);
  a.world.set("go_parallel");
  a.run();
  a.world.clear("go_parallel");
  EXPECT_EQ(a.bbc->last_instruction(), "activate_parallel([first, second])");
  a.run();
  // Both started in the same cycle; second, physical, ran first and is already done.
  EXPECT_NE(a.last_trace().find(R"("activated":["first#2","second#3"])"), std::string::npos)
      << a.last_trace();
  EXPECT_EQ(a.bbc->last_selected(), "second#3");
  EXPECT_EQ(a.active(), (Strings{"in_parallel", "first"}));
  EXPECT_TRUE(a.bbc->active()[0].suspended);
  a.run(2);
  EXPECT_EQ(a.world.log, (Strings{"act(second)", "act(first_a)", "act(first_b)"}));
  EXPECT_EQ(a.active(), Strings{"in_parallel"});
  a.run();
  EXPECT_EQ(a.world.log.back(), "act(parallel_done)");
  EXPECT_TRUE(a.active().empty());
}

TEST(Execution, ExceptionForAFailedChildLetsTheSequenceGoOn) {
  Agent a;
  a.load(std::string(kChildren) + std::string(kFetch) + R"(
(PoB robust
  :activation go
  :exceptions [(return_status(fetch) = failure, ex(act(handled)))]
  :exec_body activate([first, fetch(bolt), second]); ex(act(robust_done)))
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  a.run(8);
  EXPECT_EQ(a.world.log,
            (Strings{"act(first_a)", "act(first_b)", "act(handled)", "act(second)", "act(robust_done)"}));
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(robust, success)"));
}

// Inside a block no primitive ends the step (block = true in the step function of section 4.2), so a
// sequential activation there starts all its patterns at once; the pattern waits for them after the
// block.
TEST(Execution, ActivationInsideABlockStartsAllItsPatterns) {
  Agent a;
  a.load(std::string(kChildren) + R"(
(PoB batch
  :activation go
  :exec_body { activate([first, second]); ex(act(batch)) }; ex(act(batch_done)))
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.world.log, Strings{"act(batch)"});
  EXPECT_TRUE(a.bbc->active()[0].suspended);
  a.run();
  EXPECT_NE(a.last_trace().find(R"("activated":["first#2","second#3"])"), std::string::npos)
      << a.last_trace();
  a.run(3);
  EXPECT_EQ(a.world.log,
            (Strings{"act(batch)", "act(second)", "act(first_a)", "act(first_b)", "act(batch_done)"}));
  EXPECT_TRUE(a.active().empty());
}

// A reactor its own activation condition started is adopted by a pattern that activates it, rather
// than started a second time.
TEST(Execution, RunningReactorIsAdoptedByAPatternActivatingIt) {
  Agent a;
  a.load(R"(
(PoB brake :type reactor :class task :activation obstacle :success clear
  :exec_body while true do ex(act(brake)) od)
(PoB drive :class physical :activation go :exec_body activate([brake]); ex(act(drive_on)))
)");
  a.world.set("obstacle");
  a.run();
  EXPECT_EQ(a.active(), Strings{"brake"});
  a.world.clear("obstacle");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.bbc->last_selected(), "drive#2");
  a.run();
  EXPECT_NE(a.last_trace().find(R"({"instance":"brake#1","guard":"adopted"})"), std::string::npos)
      << a.last_trace();
  EXPECT_EQ(a.active(), (Strings{"brake", "drive"}));
  const auto active = a.bbc->active();
  EXPECT_EQ(active[0].parent, active[1].id);
  EXPECT_TRUE(active[1].suspended);
  a.world.set("clear");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(brake)", "act(brake)", "act(drive_on)"}));
  EXPECT_TRUE(a.active().empty());
}

// --- guards and clean-ups ---------------------------------------------------------------------------

TEST(CleanUp, FailureCleanUpRunsOnFailureSuccessCleanUpOnSuccess) {
  constexpr std::string_view kCarry = R"(
(PoB carry
  :activation go
  :failure (dropped, { ex(act(sweep)); assert cleaned })
  :success (arrived, ex(act(park)))
  :exec_body while true do ex(act(carry)) od)
)";
  {
    Agent a;
    a.load(kCarry);
    a.world.set("go");
    a.run();
    a.world.clear("go");
    a.world.set("dropped");
    a.run();
    EXPECT_EQ(a.world.log, (Strings{"act(carry)", "act(sweep)"}));
    EXPECT_TRUE(a.holds("cleaned"));
    EXPECT_TRUE(a.holds("return_status(carry, failure)"));
  }
  {
    Agent a;
    a.load(kCarry);
    a.world.set("go");
    a.run();
    a.world.clear("go");
    a.world.set("arrived");
    a.run();
    EXPECT_EQ(a.world.log, (Strings{"act(carry)", "act(park)"}));
    EXPECT_FALSE(a.holds("cleaned"));
    EXPECT_TRUE(a.holds("return_status(carry, success)"));
  }
}

TEST(CleanUp, SuccessOfAnAncestorAbortsDescendantsFirst) {
  Agent a;
  a.load(R"(
(PoB mission
  :activation go
  :success (reached, ex(act(mission_cleanup)))
  :exec_body activate([leg]))

(PoB leg
  :failure (false, ex(act(leg_cleanup)))
  :success (false, ex(act(leg_success)))
  :exec_body activate([drive]))

(PoB drive
  :failure (false, ex(act(drive_cleanup)))
  :exec_body while true do ex(act(drive)) od)
)");
  a.world.set("go");
  a.run(4);
  a.world.clear("go");
  EXPECT_EQ(a.active(), (Strings{"mission", "leg", "drive"}));
  const auto active = a.bbc->active();
  EXPECT_EQ(active[2].parent, active[1].id);
  EXPECT_EQ(active[1].parent, active[0].id);
  EXPECT_EQ(a.world.log, (Strings{"act(drive)", "act(drive)"}));
  a.world.set("reached");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.world.log, (Strings{"act(drive)", "act(drive)", "act(drive_cleanup)", "act(leg_cleanup)",
                                  "act(mission_cleanup)"}));
  EXPECT_TRUE(a.holds("return_status(mission, success)"));
  EXPECT_TRUE(a.holds("return_status(leg, aborted)"));
  EXPECT_TRUE(a.holds("return_status(drive, aborted)"));
  const std::string last = a.last_trace();
  EXPECT_NE(last.find(R"({"instance":"drive#3","outcome":"aborted","reason":"an ancestor ended"})"),
            std::string::npos)
      << last;
  EXPECT_NE(last.find(R"({"instance":"mission#1","outcome":"success","reason":"success condition holds"})"),
            std::string::npos)
      << last;
}

TEST(Guards, FailureOfASuspendedParentAbortsItsChild) {
  Agent a;
  a.load(R"(
(PoB supervise
  :failure (alarm_off, ex(act(parent_cleanup)))
  :exec_body activate([work]); ex(act(never)))

(PoB work
  :failure (false, ex(act(work_cleanup)))
  :exec_body while true do ex(act(work)) od)
)");
  ASSERT_TRUE(a.bbc->request_activation(kb::Term::symbol("supervise"), 9));
  a.run(3);
  EXPECT_EQ(a.active(), (Strings{"supervise", "work"}));
  EXPECT_TRUE(a.bbc->active()[0].suspended);
  EXPECT_EQ(a.bbc->last_selected(), "work#2");
  a.world.set("alarm_off");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.world.log, (Strings{"act(work)", "act(work)", "act(work_cleanup)", "act(parent_cleanup)"}));
  const auto outcomes = a.bbc->take_request_outcomes();
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].request, 9u);
  EXPECT_EQ(outcomes[0].outcome, Outcome::failure);
  EXPECT_EQ(outcomes[0].reason, "failure condition holds");
}

// --- the instruction limit --------------------------------------------------------------------------

TEST(InstructionLimit, LoopWithoutPrimitivesIsStoppedAndTheAgentGoesOn) {
  Agent a;
  a.load(R"(
(PoB spin
  :activation go
  :exec_body
    while true do { if false then ex(act(never)) fi } od)

(PoB other
  :activation go
  :exec_body while true do ex(act(other)) od)
)",
         nullptr, 50);
  a.world.set("go");
  a.run();
  a.world.clear("go");
  auto errors = a.bbc->take_runtime_errors();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].cycle, 1u);
  EXPECT_EQ(errors[0].diagnostic.message,
            "pattern 'spin' ran more than 50 instructions in one step without ending it (stopped at line 5)");
  EXPECT_EQ(errors[0].diagnostic.format().rfind("inline.pob:5:", 0), 0u) << errors[0].diagnostic.format();
  EXPECT_EQ(a.active(), Strings{"other"});
  EXPECT_TRUE(a.holds("return_status(spin, failure)"));
  EXPECT_NE(a.last_trace().find("instruction limit"), std::string::npos);
  a.run(2);
  EXPECT_EQ(a.world.log, (Strings{"act(other)", "act(other)"}));
  EXPECT_EQ(messages(a.bbc->take_runtime_errors()), Strings{});
}

TEST(InstructionLimit, LoopWhoseOnlyPrimitiveIsNeverReached) {
  Agent a;
  a.load(R"(
(PoB idle
  :activation go
  :exec_body ex(act(start)); while true do if false then ex(act(x)) fi od)
)",
         nullptr, 100);
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(messages(a.bbc->take_runtime_errors()), Strings{});
  a.run();
  auto errors = a.bbc->take_runtime_errors();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].cycle, 2u);
  EXPECT_EQ(
      errors[0].diagnostic.message,
      "pattern 'idle' ran more than 100 instructions in one step without ending it (stopped at line 4)");
  EXPECT_EQ(a.world.log, Strings{"act(start)"});
  EXPECT_TRUE(a.active().empty());
}

TEST(InstructionLimit, BlockThatNeverEnds) {
  Agent a;
  a.load(R"(
(PoB runaway
  :activation go
  :exec_body { while true do ex(act(r)) od })
)",
         nullptr, 30);
  a.world.set("go");
  a.run();
  a.world.clear("go");
  auto errors = a.bbc->take_runtime_errors();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].diagnostic.message.find("pattern 'runaway' ran more than 30 instructions"),
            std::string::npos);
  EXPECT_FALSE(a.world.log.empty());
  EXPECT_LT(a.world.log.size(), 30u);
  EXPECT_TRUE(a.active().empty());
}

// --- exceptions -------------------------------------------------------------------------------------

TEST(Exceptions, FireWhenTheConditionBecomesTrueNotWhileItStaysTrue) {
  Agent a;
  a.load(R"(
(PoB patrol
  :activation go
  :exceptions [(intruder(Who), ex(act(Who)))]
  :exec_body while true do ex(act(walk)) od)
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  a.world.set("intruder(fox)");
  a.run(3);  // true for three cycles: one firing
  a.world.clear("intruder(fox)");
  a.run();
  a.world.set("intruder(fox)");
  a.run();  // false, then true again: fires again
  EXPECT_EQ(a.world.log, (Strings{"act(walk)", "act(fox)", "act(walk)", "act(walk)", "act(walk)", "act(walk)",
                                  "act(fox)", "act(walk)"}));
  EXPECT_EQ(a.active(), Strings{"patrol"});
}

constexpr std::string_view kRecover = R"(
(PoB deliver
  :activation go
  :exceptions [(return_status(act) = failure, enable(recover))]
  :exec_body ex(act(bump)); ex(act(delivered)))

(PoB recover
  :exec_body ex(act(recover)))
)";

TEST(Exceptions, HandledPrimitiveFailureSuspendsUntilTheHandlerSucceeds) {
  Agent a;
  a.load(kRecover);
  a.world.failing = {"act(bump)"};
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.active(), Strings{"deliver"});
  EXPECT_TRUE(a.bbc->active()[0].suspended);
  a.run();
  EXPECT_EQ(a.bbc->last_selected(), "recover#2");
  EXPECT_NE(a.last_trace().find(R"("ended":[{"instance":"recover#2","outcome":"success")"), std::string::npos)
      << a.last_trace();
  EXPECT_EQ(a.active(), Strings{"deliver"});
  EXPECT_FALSE(a.bbc->active()[0].suspended);
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(bump)", "act(recover)", "act(delivered)"}));
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(deliver, success)"));
}

TEST(Exceptions, ParentFailsWhenItsHandlerFails) {
  Agent a;
  a.load(kRecover);
  a.world.failing = {"act(bump)", "act(recover)"};
  a.world.set("go");
  a.run();
  a.world.clear("go");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(bump)", "act(recover)"}));
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(deliver, failure)"));
  EXPECT_NE(a.last_trace().find("exception handler 'recover' failed"), std::string::npos) << a.last_trace();
}

TEST(Exceptions, UnhandledPrimitiveFailureFailsThePattern) {
  Agent a;
  a.load(R"(
(PoB fragile
  :activation go
  :exec_body ex(act(bump)); ex(act(never)))
)");
  a.world.failing = {"act(bump)"};
  a.world.set("go");
  a.run();
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(act, failure)"));
  EXPECT_TRUE(a.holds("return_status(fragile, failure)"));
  EXPECT_NE(a.last_trace().find(
                R"({"instance":"fragile#1","outcome":"failure","reason":"primitive 'act' failed"})"),
            std::string::npos)
      << a.last_trace();
  a.run();  // its activation condition still holds: a new instance, which fails the same way
  EXPECT_EQ(a.bbc->last_selected(), "fragile#2");
  EXPECT_EQ(a.world.log, (Strings{"act(bump)", "act(bump)"}));
}

// An exception action whose own primitive fails must not handle that failure with itself again.
TEST(Exceptions, FailureInsideAnExceptionActionFailsThePattern) {
  Agent a;
  a.load(R"(
(PoB stubborn
  :activation go
  :exceptions [(return_status(act) = failure, ex(act(retry)))]
  :exec_body ex(act(bump)); ex(act(never)))
)");
  a.world.failing = {"act(bump)", "act(retry)"};
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.world.log, (Strings{"act(bump)", "act(retry)"}));
  EXPECT_TRUE(a.active().empty());
  EXPECT_TRUE(a.holds("return_status(stubborn, failure)"));
}

// --- monitor ----------------------------------------------------------------------------------------

TEST(Monitor, FalseMonitorMakesAPatternUnselectableButKeepsItActive) {
  Agent a;
  a.load(R"(
(PoB gated
  :activation go
  :monitor lights_on
  :exec_body while true do ex(act(gated)) od)
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.active(), Strings{"gated"});
  EXPECT_EQ(a.bbc->last_selected(), "");
  a.world.set("lights_on");
  a.run(2);
  EXPECT_EQ(a.bbc->last_selected(), "gated#1");
  EXPECT_EQ(a.world.log, (Strings{"act(gated)", "act(gated)"}));
  a.world.clear("lights_on");
  a.run(2);
  EXPECT_EQ(a.bbc->last_selected(), "");
  EXPECT_EQ(a.active(), Strings{"gated"});
  EXPECT_EQ(a.world.log.size(), 2u);
}

// --- the PBC ----------------------------------------------------------------------------------------

TEST(PlannerCalls, GoalCarriesTheCallersBindings) {
  Agent a;
  a.load(R"(
(PoB treat_order
  :type control
  :args (Dock)
  :activation order(Dock) and weight(Dock, Kilos)
  :exec_body call(pbc, do(deliver(Dock, Kilos))); ex(act(asked)))
)");
  a.world.set("order(dock2)");
  a.world.set("weight(dock2, 12)");
  a.run();
  a.world.clear("order(dock2)");
  EXPECT_EQ(a.bbc->last_instruction(), "call(pbc, do(deliver(Dock, Kilos)))");
  auto calls = a.bbc->take_planner_calls();
  ASSERT_EQ(calls.size(), 1u);
  EXPECT_EQ(calls[0].instance, 1u);
  EXPECT_EQ(calls[0].cycle, 1u);
  EXPECT_EQ(kb::to_string(calls[0].goal), "deliver(dock2, 12)");
  EXPECT_TRUE(calls[0].goal.is_ground());
  a.run();
  EXPECT_TRUE(a.bbc->take_planner_calls().empty());
  EXPECT_EQ(a.world.log, Strings{"act(asked)"});
}

// --- selection --------------------------------------------------------------------------------------

TEST(StaticSelection, MaslowClassesThenActivationOrder) {
  Agent a;
  a.load(R"(
(PoB explore  :class optimisation :activation go :exec_body ex(act(optimisation)))
(PoB help     :class social       :activation go :exec_body ex(act(social)))
(PoB transport                    :activation go :exec_body ex(act(task)))
(PoB transport2                   :activation go :exec_body ex(act(task2)))
(PoB avoid    :type reactor       :activation go :exec_body ex(act(physical)))
)");
  a.world.set("go");
  a.run();
  a.world.clear("go");
  EXPECT_EQ(a.bbc->last_selected(), "avoid#5");
  a.run(4);
  EXPECT_EQ(a.world.log,
            (Strings{"act(physical)", "act(task)", "act(task2)", "act(social)", "act(optimisation)"}));
  EXPECT_EQ(a.bbc->selection().name(), "static");
}

TEST(StaticSelection, PhysicalPatternPreemptsARunningTask) {
  Agent a;
  a.load(R"(
(PoB transport :activation order :exec_body while true do ex(act(task)) od)
(PoB avoid :type reactor :activation obstacle :exec_body ex(act(swerve)))
)");
  a.world.set("order");
  a.run(2);
  a.world.set("obstacle");
  a.run();
  EXPECT_EQ(a.bbc->last_selected(), "avoid#2");
  a.world.clear("obstacle");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(task)", "act(task)", "act(swerve)", "act(task)"}));
}

constexpr std::string_view kNearAndFar = R"(
(PoB near :activation go :dos 0.9 :exec_body ex(act(near)))
(PoB far  :activation go :dos 0.1 :exec_body ex(act(far)))
)";

TEST(DynamicSelection, DosWeightDecidesWhichPatternWins) {
  for (const auto& [weight, winner] : {std::pair{-0.5, "far#2"}, std::pair{0.5, "near#1"}}) {
    Agent a;
    auto selection = std::make_unique<reactor::DynamicPrioritySelection>();
    ASSERT_TRUE(selection->set_parameter("dos_weight", weight));
    a.load(kNearAndFar, std::move(selection));
    a.world.set("go");
    a.run();
    EXPECT_EQ(a.bbc->last_selected(), winner) << "dos_weight " << weight;
    EXPECT_EQ(a.bbc->selection().name(), "dynamic");
  }
}

TEST(DynamicSelection, DefaultWeightFavoursThePatternFarFromItsGoal) {
  Agent a;
  a.load(kNearAndFar, std::make_unique<reactor::DynamicPrioritySelection>());
  a.world.set("go");
  a.run();
  EXPECT_EQ(a.bbc->last_selected(), "far#2");
  ASSERT_TRUE(a.bbc->selection().set_parameter("dos_weight", 2.0));
  a.world.clear("go");
  a.run();
  EXPECT_EQ(a.bbc->last_selected(), "near#1");
}

TEST(DynamicSelection, ParametersAreNamedWithRanges) {
  reactor::DynamicPrioritySelection s;
  Strings names;
  for (const auto& p : s.parameters())
    names.push_back(p.name);
  EXPECT_EQ(names, (Strings{"class_weight.physical", "class_weight.task", "class_weight.social",
                            "class_weight.optimisation", "dos_weight", "resource_weight", "waiting_weight"}));
  const auto dos = s.parameters()[4];
  EXPECT_DOUBLE_EQ(dos.value, -0.5);
  EXPECT_DOUBLE_EQ(dos.lower, -5.0);
  EXPECT_DOUBLE_EQ(dos.upper, 5.0);
  EXPECT_TRUE(s.set_parameter("waiting_weight", 1.5));
  EXPECT_DOUBLE_EQ(s.parameters()[6].value, 1.5);
  EXPECT_TRUE(s.set_parameter("resource_weight", -2.0));
  EXPECT_DOUBLE_EQ(s.parameters()[5].value, -2.0);
  EXPECT_FALSE(s.set_parameter("no_such_parameter", 1.0));
  reactor::SelectionCandidate c;
  c.maslow_class = reactor::MaslowClass::social;
  c.dos = 0.5;
  c.cycles_waiting = 300;  // counted up to 100
  c.cycles_run = 25;
  EXPECT_DOUBLE_EQ(s.priority(c), 1.0 - 0.25 - 2.0 * 0.25 + 1.5);
  reactor::StaticPrioritySelection st;
  EXPECT_TRUE(st.parameters().empty());
  EXPECT_FALSE(st.set_parameter("dos_weight", 1.0));
}

TEST(DynamicSelection, DosFromTheFractionOfPostConjunctsHolding) {
  Agent a;
  auto recording =
      std::make_unique<RecordingSelection>(std::make_unique<reactor::DynamicPrioritySelection>());
  RecordingSelection* record = recording.get();
  a.load(R"(
(PoB stack
  :activation go
  :post on(a, b) and on(b, c) and on(c, table)
  :exec_body while true do ex(act(stack)) od)
)",
         std::move(recording));
  a.world.set("go");
  a.world.set("on(c, table)");
  a.run();
  a.world.set("on(b, c)");
  a.run();
  a.world.set("on(a, b)");
  a.run();
  ASSERT_EQ(record->offered.size(), 3u);
  EXPECT_DOUBLE_EQ(record->offered[0][0].dos, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(record->offered[1][0].dos, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(record->offered[2][0].dos, 1.0);
  // The resources it consumed: the cycles it ran before each offer.
  EXPECT_EQ(record->offered[0][0].cycles_run, 0u);
  EXPECT_EQ(record->offered[1][0].cycles_run, 1u);
  EXPECT_EQ(record->offered[2][0].cycles_run, 2u);
}

// A step with neither :dos nor :post serves its parent's goal: it is offered with the DoS of its
// nearest ancestor that has one (a walk_ahead of a goto_landmark, a step_aside of a dodge), and the
// weight of the DoS then decides between two such steps; one whose ancestors have none is offered 0.
TEST(DynamicSelection, AStepIsOfferedTheDosOfTheNearestAncestorWithOne) {
  constexpr std::string_view kChains = R"(
(PoB near :activation go :dos 0.9 :exec_body activate([step(near)]))
(PoB far  :activation go :exec_body activate([middle]))
(PoB middle :type procedure :dos 0.2 :exec_body activate([step(far)]))
(PoB step :type procedure :args (who) :exec_body while true do ex(act(who)) od)
(PoB plain :activation go :exec_body activate([step(plain)]))
)";
  for (const auto& [weight, winner] : {std::pair{-0.5, "act(plain)"}, std::pair{0.5, "act(near)"}}) {
    Agent a;
    auto recording =
        std::make_unique<RecordingSelection>(std::make_unique<reactor::DynamicPrioritySelection>());
    RecordingSelection* record = recording.get();
    // No DoS weight and no waiting weight first: the activation order decides, as in static
    // selection, until each chain has reached its step.
    ASSERT_TRUE(record->set_parameter("dos_weight", 0.0));
    ASSERT_TRUE(record->set_parameter("waiting_weight", 0.0));
    a.load(kChains, std::move(recording));
    a.world.set("go");
    a.run(8);
    ASSERT_TRUE(record->set_parameter("dos_weight", weight));
    a.run();
    const auto& last = record->offered.back();
    ASSERT_EQ(last.size(), 3u) << "dos_weight " << weight;  // the three steps, each under its chain
    std::vector<double> dos;
    for (const auto& c : last)
      dos.push_back(c.dos);
    std::sort(dos.begin(), dos.end());
    EXPECT_EQ(dos, (std::vector<double>{0.0, 0.2, 0.9})) << "dos_weight " << weight;
    EXPECT_EQ(a.world.log.back(), winner) << "dos_weight " << weight;
  }
}

// The choices the tuned KHEPERA parameters change (domains/forks/scenarios/crowded.khepera.params.yaml:
// classes as static, DoS weight +0.2, resource weight -0.3): a reactor's step whose DoS is 1 takes
// over from the older step of a walk with less progress, and a step that has run for many cycles gives
// way to a fresh one of its class. Static selection keeps the older step in both.
TEST(DynamicSelection, TheTunedWeightsLetAFreshStepTakeOverFromAnOlderOne) {
  constexpr std::string_view kPatterns = R"(
(PoB walk :activation go :dos 0.6 :exec_body activate([step(walk)]))
(PoB dodge :type reactor :activation blocked :dos 1 :exec_body activate([step(dodge)]))
(PoB long :activation go_long :exec_body activate([step(long)]))
(PoB fresh :activation go_fresh :exec_body activate([step(fresh)]))
(PoB step :type procedure :args (who) :exec_body while true do ex(act(who)) od)
)";
  auto tuned = [] {
    auto d = std::make_unique<reactor::DynamicPrioritySelection>();
    for (const auto& [name, value] : {std::pair{"class_weight.physical", 3.0},
                                      {"class_weight.task", 2.0},
                                      {"class_weight.social", 1.0},
                                      {"class_weight.optimisation", 0.0},
                                      {"dos_weight", 0.2},
                                      {"resource_weight", -0.3},
                                      {"waiting_weight", 0.0}})
      EXPECT_TRUE(d->set_parameter(name, value)) << name;
    return d;
  };
  // The last act before `then` is set (after `cycles` with `first`) and the last one 3 cycles after.
  auto acts = [&](bool dynamic, const char* first, int cycles, const char* then) {
    Agent a;
    a.load(kPatterns, dynamic ? std::unique_ptr<reactor::SelectionStrategy>(tuned()) : nullptr);
    a.world.set(first);
    a.run(cycles);
    const std::string before = a.world.log.back();
    a.world.set(then);
    a.run(3);  // the newly activated pattern runs, then its step competes with the older one
    return std::pair<std::string, std::string>{before, a.world.log.back()};
  };
  for (const bool dynamic : {false, true}) {
    const std::string_view which = dynamic ? "dynamic" : "static";
    EXPECT_EQ(acts(dynamic, "go", 5, "blocked"),
              (std::pair<std::string, std::string>{"act(walk)", dynamic ? "act(dodge)" : "act(walk)"}))
        << which;
    EXPECT_EQ(acts(dynamic, "go_long", 60, "go_fresh"),
              (std::pair<std::string, std::string>{"act(long)", dynamic ? "act(fresh)" : "act(long)"}))
        << which;
  }
}

// The DoS reads the world only: variables of :post (or :dos) that the activation does not bind are
// its own, whatever values the body holds in variables of the same name.
TEST(DynamicSelection, DosIgnoresTheBodysBindingsOfItsVariables) {
  Agent a;
  auto recording =
      std::make_unique<RecordingSelection>(std::make_unique<reactor::DynamicPrioritySelection>());
  RecordingSelection* record = recording.get();
  a.load(R"(
(PoB tidy
  :activation go
  :post stacked(B)
  :exec_body while loose(B) do ex(act(B)) od)
)",
         std::move(recording));
  a.assert_fact("loose(a)");
  a.assert_fact("stacked(b)");
  a.world.set("go");
  a.run(3);
  ASSERT_EQ(record->offered.size(), 3u);
  for (const auto& candidates : record->offered)
    EXPECT_DOUBLE_EQ(candidates[0].dos, 1.0);  // some B is stacked, though the body's B (a) is not
  EXPECT_EQ(a.world.log, (Strings{"act(a)", "act(a)", "act(a)"}));
}

// Section 4.3: DoS(goto_landmark(Xd, Yd)) = 1 - dist(current, destination) / dist(start, destination),
// the start being where the robot stood when the pattern was activated.
constexpr std::string_view kGotoLandmark = R"(
(PoB goto
  :type procedure
  :args (destX, destY)
  :activation msg(activate(goto(destX, destY))) and my_pos(SX, SY)
  :success my_pos(destX, destY)
  :dos my_pos(X, Y) => 1 - dist(X, Y, destX, destY) / dist(SX, SY, destX, destY)
  :exec_body while my_pos(X, Y) do ex(walk_ahead); assert visited(X, Y) od)
)";

TEST(DynamicSelection, GotoLandmarkDegreeOfSatisfaction) {
  Agent<GridFixture> a(10, 3, 0, 1, /*east*/ 1);
  auto recording =
      std::make_unique<RecordingSelection>(std::make_unique<reactor::DynamicPrioritySelection>());
  RecordingSelection* record = recording.get();
  a.load(kGotoLandmark, std::move(recording));
  ASSERT_TRUE(
      a.bbc->request_activation(kb::Term::compound("goto", {kb::Term::integer(4), kb::Term::integer(1)}), 1));
  a.run(10);
  std::vector<double> dos;
  for (const auto& candidates : record->offered) {
    ASSERT_EQ(candidates.size(), 1u);
    dos.push_back(candidates[0].dos);
  }
  // walk_ahead and assert take a step each; the success condition ends the pattern on arrival.
  EXPECT_EQ(dos, (std::vector<double>{0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75}));
  EXPECT_EQ(a.world.x(), 4);
  EXPECT_TRUE(a.holds("visited(0, 1)"));
  EXPECT_TRUE(a.holds("visited(2, 1)"));
  EXPECT_FALSE(a.holds("visited(3, 1)"));
  EXPECT_EQ(messages(a.bbc->take_runtime_errors()), Strings{});
  const auto outcomes = a.bbc->take_request_outcomes();
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].outcome, Outcome::success);
  EXPECT_EQ(outcomes[0].reason, "success condition holds");
}

// The start position is that of the activation, not of the moment the pattern is first selected.
TEST(DynamicSelection, GotoLandmarkStartIsThePositionAtActivation) {
  Agent<GridFixture> a(10, 3, 0, 1, /*east*/ 1);
  auto recording =
      std::make_unique<RecordingSelection>(std::make_unique<reactor::DynamicPrioritySelection>());
  RecordingSelection* record = recording.get();
  a.load(kGotoLandmark, std::move(recording));
  ASSERT_TRUE(
      a.bbc->request_activation(kb::Term::compound("goto", {kb::Term::integer(8), kb::Term::integer(1)}), 1));
  a.run(3);
  a.world.place(6, 1);  // carried on: 2 of 8 fields left
  a.run();
  ASSERT_EQ(record->offered.size(), 4u);
  EXPECT_DOUBLE_EQ(record->offered[3][0].dos, 0.75);
}

// --- determinism ------------------------------------------------------------------------------------

std::vector<std::string> traced_run() {
  Agent a;
  a.load(std::string(kChildren) + std::string(kFetch) + R"(
(PoB guard_dog :type reactor :activation intruder(Who) :exceptions [(barking, ex(act(Who)))]
  :success gone(Who) :exec_body while true do ex(act(bark)) od)
)",
         std::make_unique<reactor::DynamicPrioritySelection>());
  a.world.set("go_sequence");
  a.world.set("in_stock(nut, shelf1)");
  a.bbc->request_activation(kb::Term::compound("fetch", {kb::Term::symbol("nut")}), 1);
  for (int i = 0; i < 12; ++i) {
    if (i == 2) a.world.set("intruder(cat)");
    if (i == 3) a.world.set("barking");
    if (i == 5) a.world.set("go_parallel");
    if (i == 7) a.world.set("gone(cat)");
    a.run();
  }
  return a.trace.lines;
}

TEST(Determinism, TwoIdenticalRunsGiveIdenticalTraces) {
  const auto first = traced_run();
  const auto second = traced_run();
  ASSERT_EQ(first.size(), 12u);
  EXPECT_EQ(first, second);
  std::string all;
  for (const auto& line : first)
    all += line + "\n";
  // The run exercises what a trace records: requests, children, exceptions and guards.
  EXPECT_NE(all.find(R"("activated":["fetch(nut)#1","in_sequence#2"])"), std::string::npos) << all;
  EXPECT_NE(all.find(R"({"instance":"guard_dog#3","guard":"exception","index":0})"), std::string::npos)
      << all;
  EXPECT_NE(all.find(R"({"instance":"guard_dog#3","guard":"success"})"), std::string::npos) << all;
  EXPECT_EQ(first[0].rfind(R"({"cycle":1,"agent":"agent","active":[)", 0), 0u) << first[0];
}

}  // namespace
}  // namespace interrap::testing

// --- incremental evaluation of activation conditions -----------------------------------------------

namespace interrap::testing {
namespace {

TEST(IncrementalActivation, AJoinActivatesWhenItsSecondAtomArrives) {
  Agent<> a;
  a.load("(PoB pair :type reactor :args (x) :activation left(x) and right(x) :exec_body ex(act(x)))");
  a.world.set("left(1)");
  a.world.set("left(2)");
  a.run();
  EXPECT_TRUE(a.active().empty());
  a.world.set("right(2)");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(2)"}));
}

TEST(IncrementalActivation, RetractingANegatedFactActivates) {
  Agent<> a;
  a.load("(PoB lonely :type reactor :args (x) :activation left(x) and not right(x) :exec_body ex(act(x)))");
  a.world.set("left(1)");
  a.world.set("right(1)");
  a.run(2);
  EXPECT_TRUE(a.world.log.empty());
  a.world.clear("right(1)");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(1)"}));
}

TEST(IncrementalActivation, AFactAssertedAndRetractedWithinACycleActivatesNothing) {
  Agent<> a;
  a.load("(PoB pair :type reactor :args (x) :activation left(x) and right(x) :exec_body ex(act(x)))");
  a.world.set("right(3)");
  a.run();
  a.assert_fact("left(3)");
  a.blackboard.behaviour_view().world().retract_fact(parse_fact("left(3)"));
  a.run();
  EXPECT_TRUE(a.world.log.empty());
}

// Matching only new facts must activate exactly what evaluating the whole condition activates: the same
// random run with a condition the BBC evaluates incrementally and one it must evaluate whole.
TEST(IncrementalActivation, MatchesWholeEvaluationOnARandomRun) {
  Agent<> incremental, whole;
  incremental.load(
      "(PoB pair :type reactor :args (x, y) :activation left(x, y) and right(y) and x < 3 :exec_body "
      "ex(act(x)))");
  // Predicates read under a negation are always evaluated whole; these negations always hold.
  whole.load(
      "(PoB pair :type reactor :args (x, y) :activation left(x, y) and right(y) and x < 3 and "
      "not (left(x, y) and false) and not (right(y) and false) :exec_body ex(act(x)))");
  std::mt19937 random(5);
  for (int cycle = 0; cycle < 300; ++cycle) {
    const std::string left =
        "left(" + std::to_string(random() % 5) + ", " + std::to_string(random() % 3) + ")";
    const std::string right = "right(" + std::to_string(random() % 3) + ")";
    const bool add_left = random() % 2 == 0;
    for (auto* a : {&incremental, &whole}) {
      if (add_left) {
        a->world.set(left);
      } else {
        a->world.clear(left);
      }
      if (cycle % 3 == 0) a->world.set(right);
      if (cycle % 5 == 0) a->world.clear(right);
    }
    // Both agents see the same change: the random draws are made once per cycle.
    incremental.run();
    whole.run();
  }
  EXPECT_FALSE(whole.world.log.empty());
  EXPECT_EQ(incremental.world.log, whole.world.log);
}

// Atoms with a ground first argument are keyed: a new fact reaches only the atoms whose key (and other
// ground arguments) it carries. The same random run as above, with keys, must again activate exactly
// what whole evaluation activates.
TEST(IncrementalActivation, KeyedAtomsMatchWholeEvaluationOnARandomRun) {
  Agent<> incremental, whole;
  const std::string body = " :exec_body ex(act(y)))\n";
  std::string keyed, unkeyed;
  for (int k = 0; k < 12; ++k) {  // more keys than a key table first holds
    const std::string n = std::to_string(k);
    keyed += "(PoB hot" + n + " :type reactor :args (y) :activation reading(" + n + ", y, 1) and limit(" + n +
             ", y)" + body;
    unkeyed += "(PoB hot" + n + " :type reactor :args (y) :activation reading(" + n + ", y, 1) and limit(" +
               n + ", y) and not (reading(" + n + ", y, 1) and false) and not (limit(" + n +
               ", y) and false)" + body;
  }
  incremental.load(keyed);
  whole.load(unkeyed);
  std::mt19937 random(11);
  for (int cycle = 0; cycle < 1200; ++cycle) {
    const std::string key = std::to_string(random() % 13);
    const std::string reading =
        "reading(" + key + ", " + std::to_string(random() % 3) + ", " + std::to_string(random() % 2) + ")";
    const std::string limit =
        "limit(" + std::to_string(random() % 12) + ", " + std::to_string(random() % 3) + ")";
    const unsigned what = random() % 4;
    for (auto* a : {&incremental, &whole}) {
      if (what == 0) a->world.clear(reading);
      if (what != 0) a->world.set(reading);
      if (what == 3) a->world.set(limit);
      if (what == 1 && cycle % 7 == 0) a->world.clear(limit);
    }
    incremental.run();
    whole.run();
  }
  EXPECT_GT(whole.world.log.size(), 10u);
  EXPECT_EQ(incremental.world.log, whole.world.log);
}

TEST(IncrementalActivation, AKeyedAtomIgnoresFactsOfOtherKeysAndValues) {
  Agent<> a;
  a.load("(PoB r3 :type reactor :activation reading(3, C, 1) :exec_body ex(act(3)))");
  a.world.set("reading(2, 0, 1)");  // another key
  a.world.set("reading(3, 0, 0)");  // the key, another flag
  a.run();
  EXPECT_TRUE(a.world.log.empty());
  a.assert_fact("reading(3, 1, 1)");
  a.blackboard.behaviour_view().world().retract_fact(parse_fact("reading(3, 1, 1)"));
  a.run();
  EXPECT_TRUE(a.world.log.empty());  // asserted and retracted within one cycle
  a.world.set("reading(3, 2, 1)");
  a.run();
  EXPECT_EQ(a.world.log, (Strings{"act(3)"}));
}

}  // namespace
}  // namespace interrap::testing

// --- retiring patterns (the patterns of ended plans) -----------------------------------------------

namespace interrap::testing {
namespace {

std::vector<reactor::Pattern> parsed(std::string_view text) {
  kb::Diagnostics d;
  auto patterns = reactor::parse_patterns(text, "more.pob", d);
  EXPECT_FALSE(d.has_errors()) << d.format();
  return patterns;
}

TEST(RetiredPatterns, AreForgottenAndTheirSlotsServeTheNextPatterns) {
  Agent<> a;
  a.load("(PoB base :type reactor :activation start :exec_body ex(act(base)))");
  kb::Diagnostics d;
  ASSERT_TRUE(a.library.extend(
      parsed(
          "(PoB old_r :type reactor :activation reading(1, C, 1) :exec_body while true do ex(act(old)) od)\n"
          "(PoB old_q :type reactor :args (x) :activation left(x) :exec_body ex(act(x)))"),
      d))
      << d.format();
  a.world.set("reading(1, 0, 1)");
  a.run();
  EXPECT_EQ(a.active(), (Strings{"old_r"}));
  // Forgotten while an instance runs: it ends as aborted and leaves no status fact.
  const std::vector<kb::Symbol> names{kb::Symbol::intern("old_r"), kb::Symbol::intern("old_q")};
  EXPECT_EQ(a.bbc->forget_patterns(names), 2u);
  EXPECT_TRUE(a.active().empty());
  EXPECT_EQ(a.library.retire(names), 2u);
  EXPECT_EQ(a.library.live_size(), 1u);
  EXPECT_EQ(a.library.find(kb::Symbol::intern("old_r")), -1);
  EXPECT_FALSE(a.blackboard.behaviour_view().world().contains(parse_fact("return_status(old_r, aborted)")));
  // Their conditions activate nothing any more.
  a.world.log.clear();
  a.world.set("reading(1, 1, 1)");
  a.world.set("left(7)");
  a.run(2);
  EXPECT_TRUE(a.world.log.empty());
  // New patterns take the retired slots (the library does not grow) and run from them, a call between
  // two of them included.
  const std::size_t slots = a.library.size();
  ASSERT_TRUE(a.library.extend(
      parsed("(PoB new_r :type reactor :activation reading(1, C, 1) :exec_body activate([new_child(C)]))\n"
             "(PoB new_child :args (c) :exec_body ex(act(c)))"),
      d))
      << d.format();
  EXPECT_EQ(a.library.size(), slots);
  EXPECT_EQ(a.library.live_size(), 3u);
  a.world.clear("reading(1, 0, 1)");
  a.world.clear("reading(1, 1, 1)");
  a.world.set("reading(1, 2, 1)");
  a.run(3);
  EXPECT_EQ(a.world.log, (Strings{"act(2)"}));
}

}  // namespace
}  // namespace interrap::testing
