// Plan and execute: the PBC (planner/planning_component.h) called by a pattern, planning, compiling,
// handing the plan to the BBC, replanning when it fails and reporting; the FORKS planning layer
// (domains/forks/forks_agent.h) on the shipped docks in both worlds; the compiled FORKS plan as golden text;
// a compiled motion subplan driving a KHEPERA robot to its goal.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <ompl/util/RandomNumbers.h>
#include "domains/forks/dock_floor.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/forks_problem.h"
#include "domains/khepera/khepera_interface.h"
#include "domains/khepera/khepera_world.h"
#include "domains/primitives.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/blackboard.h"
#include "kb/parser.h"
#include "kb/printer.h"
#include "planner/hddl_parser.h"
#include "planner/motion_planner.h"
#include "planner/planning_component.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_parser.h"
#include "reactor/pattern_printer.h"
#include "reactor/trace.h"

namespace interrap::planner {
namespace {

using domains::forks_landmarks;
using domains::forks_planning_layers;
using domains::ForksPlanLibrary;
using reactor::ActionStatus;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string source(const std::string& relative) {
  return std::string(INTERRAP_SOURCE_DIR) + "/" + relative;
}

// --- The PBC on a small domain ---------------------------------------------------------------------

// Lighting a lamp: press its switch unless it is on already.
constexpr const char* kLampDomain = R"((define (domain lamp)
  (:requirements :typing :hierarchy :negative-preconditions)
  (:types switch)
  (:predicates (on ?s - switch))
  (:task light :parameters (?s - switch))
  (:method m_lit :parameters (?s - switch) :task (light ?s) :precondition (on ?s) :ordered-subtasks (and))
  (:method m_light :parameters (?s - switch) :task (light ?s) :precondition (not (on ?s))
    :ordered-subtasks (and (t1 (press ?s))))
  (:action press :parameters (?s - switch) :precondition (not (on ?s)) :effect (on ?s)))
)";

// The caller: a message go(S) makes it call the PBC; the PBC's answers are noted as facts.
constexpr const char* kLampPatterns = R"(
(PoB want_light
  :type control
  :args (s)
  :activation msg(go(s))
  :exec_body call(pbc, do(light(s))))

(PoB noted_done
  :type modifier
  :args (s)
  :activation msg(pbc_done(light(s)))
  :exec_body assert lit(s))

(PoB noted_failed
  :type modifier
  :args (s, why)
  :activation msg(pbc_failed(light(s), why))
  :exec_body assert unlit(s, why))
)";

// A world with one primitive, press(S): it succeeds, or fails for the switches in `broken`.
class LampWorld final : public reactor::WorldInterface {
 public:
  std::span<const reactor::PrimitiveSignature> primitives() const override { return table_; }
  ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override {
    const std::string call = kb::to_string(kb::Term::compound(name, arguments));
    presses.push_back(call);
    press_times.push_back(now);
    return broken.contains(call) ? ActionStatus::failure : ActionStatus::success;
  }
  void perceive(kb::FactBase&) override {}
  std::vector<kb::Term> receive() override { return std::exchange(inbox, {}); }

  std::vector<kb::Term> inbox;
  std::vector<std::string> presses;
  std::vector<double> press_times;
  std::set<std::string> broken;
  double now = 0.0;

 private:
  std::vector<reactor::PrimitiveSignature> table_{{"press", 1, "press a switch"}};
};

struct LampAgent {
  explicit LampAgent(const std::string& bindings_text, PlanningOptions options = {}) {
    kb::Diagnostics d;
    domain = parse_domain(kLampDomain, "lamp.hddl", d);
    EXPECT_TRUE(domain) << d.format();
    auto table = parse_binding_table(bindings_text, "lamp.bindings", d);
    EXPECT_TRUE(table && resolve_bindings(*domain, *table, d)) << d.format();
    bindings = *table;
    library.add_text(kLampPatterns, "lamp.pob", d);
    primitives.assign(world.primitives().begin(), world.primitives().end());
    EXPECT_TRUE(library.check(primitives, d)) << d.format();
    bbc = std::make_unique<reactor::BehaviourComponent>(library, blackboard.behaviour_view(), world,
                                                        std::make_unique<reactor::StaticPrioritySelection>());
    pbc = std::make_unique<PlanningComponent>(
        *domain, bindings, library, *bbc, blackboard.planning_view(),
        [this](const kb::Term& goal, kb::PlanningView view, kb::Diagnostics& diagnostics) {
          return problem(goal, view, diagnostics);
        },
        MotionSubplanner{}, options);
  }

  // (light S) from the world model: the switch is on when on(S) holds.
  std::optional<Problem> problem(const kb::Term& goal, kb::PlanningView view, kb::Diagnostics& diagnostics) {
    if (!goal.is_compound() || goal.functor().name() != "light" || no_problem) {
      diagnostics.error("<lamp>", {}, "no problem for " + kb::to_string(goal));
      return std::nullopt;
    }
    const std::string s(goal.arguments()[0].as_symbol().name());
    const bool on = view.world().contains(kb::Term::compound("on", {goal.arguments()[0]}));
    const std::string text = "(define (problem p) (:domain lamp) (:objects " + s + " - switch)\n" +
                             "  (:htn :parameters () :ordered-subtasks (and (t1 (light " + s + "))))\n" +
                             "  (:init " + (on ? "(on " + s + ")" : "") + "))";
    return parse_problem(text, "<lamp problem>", *domain, diagnostics);
  }

  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) {
      world.now += 1.0;
      bbc->run_cycle();
      pbc->step(world.now);
    }
  }
  bool holds(std::string_view fact) {
    kb::Diagnostics d;
    const auto facts = kb::parse_facts(std::string(fact) + ".", d);
    return facts.size() == 1 && blackboard.behaviour_view().world().contains(facts[0]);
  }

  std::optional<Domain> domain;
  BindingTable bindings;
  reactor::PatternLibrary library;
  std::vector<reactor::PrimitiveSignature> primitives;
  kb::Blackboard blackboard;
  LampWorld world;
  std::unique_ptr<reactor::BehaviourComponent> bbc;
  std::unique_ptr<PlanningComponent> pbc;
  bool no_problem = false;
};

TEST(PlanningComponent, PlansAGoalTheBbcCalledAndRunsThePlan) {
  LampAgent a("");  // press is simulated: the plan asserts on(S) itself
  const std::size_t before = a.library.size();
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(10);
  EXPECT_TRUE(a.holds("on(s1)"));
  EXPECT_TRUE(a.holds("lit(s1)"));
  EXPECT_EQ(a.pbc->statistics().goals, 1u);
  EXPECT_EQ(a.pbc->statistics().plans, 1u);
  EXPECT_EQ(a.pbc->statistics().replans, 0u);
  EXPECT_EQ(a.pbc->statistics().goals_done, 1u);
  // The plan's patterns were added to the library the BBC runs (the root, light and press) and
  // retired when the goal was done: their slots are free, their names unknown.
  ASSERT_EQ(a.library.size(), before + 3);
  EXPECT_EQ(a.library.live_size(), before);
  EXPECT_EQ(a.pbc->statistics().patterns_retired, 3u);
  for (std::size_t i = before; i < before + 3; ++i)
    EXPECT_TRUE(a.library.retired(i)) << i;
  EXPECT_EQ(a.library.find(kb::Symbol::intern("p1_light_1")), -1);
  EXPECT_FALSE(a.holds("return_status(p1_light_1, success)"));
  EXPECT_TRUE(a.pbc->goals().empty());
  EXPECT_FALSE(a.blackboard.planning_view().mental().contains(
      kb::Term::compound("intends", {kb::Term::compound("light", {kb::Term::symbol("s1")})})));
  const auto events = a.pbc->take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state, GoalState::done);
  EXPECT_EQ(kb::to_string(events[0].goal), "light(s1)");
}

// A long run's library holds only the plans that run: the second goal's plan takes the slots the
// first one's left, and the BBC runs it from them.
TEST(PlanningComponent, ThePatternsOfAnEndedPlanAreRetiredAndTheirSlotsReused) {
  LampAgent a("");
  const std::size_t before = a.library.size();
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(10);
  ASSERT_EQ(a.pbc->statistics().goals_done, 1u);
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s2")}));
  a.run(10);
  EXPECT_TRUE(a.holds("lit(s2)"));
  EXPECT_EQ(a.pbc->statistics().goals_done, 2u);
  EXPECT_EQ(a.pbc->statistics().plans, 2u);
  EXPECT_EQ(a.pbc->statistics().patterns_retired, 6u);
  EXPECT_EQ(a.library.size(), before + 3);  // reused, not grown
  EXPECT_EQ(a.library.live_size(), before);
}

TEST(PlanningComponent, AGoalAlreadyReachedGivesAnEmptyPlanThatSucceeds) {
  LampAgent a("");
  a.blackboard.behaviour_view().world().assert_fact(kb::Term::compound("on", {kb::Term::symbol("s2")}));
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s2")}));
  a.run(6);
  EXPECT_TRUE(a.holds("lit(s2)"));
  EXPECT_EQ(a.pbc->statistics().goals_done, 1u);
}

TEST(PlanningComponent, ReplansAfterAFailureWaitingLongerEachTimeThenGivesUp) {
  PlanningOptions options;
  options.max_attempts = 3;
  options.replan_delay_seconds = 5.0;
  LampAgent a("press -> ex(press(?s))", options);
  a.world.broken.insert("press(s1)");
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(60);
  // Three plans, each pressing once: the local planning path, bounded.
  EXPECT_EQ(a.world.presses, (std::vector<std::string>{"press(s1)", "press(s1)", "press(s1)"}));
  ASSERT_EQ(a.world.press_times.size(), 3u);
  EXPECT_GE(a.world.press_times[1] - a.world.press_times[0], 5.0);
  EXPECT_GE(a.world.press_times[2] - a.world.press_times[1], 10.0);
  EXPECT_EQ(a.pbc->statistics().plans, 3u);
  EXPECT_EQ(a.pbc->statistics().replans, 2u);
  EXPECT_EQ(a.pbc->statistics().goals_failed, 1u);
  EXPECT_FALSE(a.holds("on(s1)"));
  const auto events = a.pbc->take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state, GoalState::failed);
  // The third plan reused the first one's number: names are unique among the plans in the library.
  EXPECT_EQ(events[0].reason.rfind("gave up after 3 attempts; last: plan plan_agent_1 failure", 0), 0u)
      << events[0].reason;
  // The caller heard of it, with the reason.
  kb::FactBase& world = a.blackboard.behaviour_view().world();
  bool noted = false;
  for (const kb::Term& f : world.facts())
    noted = noted || (f.is_compound() && f.functor().name() == "unlit");
  EXPECT_TRUE(noted) << kb::format_facts(world);
}

// While the CC holds the goals (the agent is in a deadlock it resolves with joint plans), failed plans
// do not count: the goal is planned again and again, past max_attempts, and is not given up. Once the
// hold ends, the attempts count again and the goal is given up within max_attempts more plans.
TEST(PlanningComponent, HeldGoalsAreNotGivenUpUntilTheHoldEnds) {
  PlanningOptions options;
  options.max_attempts = 3;
  options.replan_delay_seconds = 1.0;
  LampAgent a("press -> ex(press(?s))", options);
  a.world.broken.insert("press(s1)");
  a.pbc->hold_goals(true);
  EXPECT_TRUE(a.pbc->goals_held());
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(40);
  const std::size_t held_presses = a.world.presses.size();
  EXPECT_GT(held_presses, 2u * options.max_attempts);
  EXPECT_EQ(a.pbc->statistics().goals_failed, 0u);
  EXPECT_TRUE(a.pbc->take_events().empty());
  ASSERT_EQ(a.pbc->goals().size(), 1u);
  EXPECT_LT(a.pbc->goals()[0].attempts, options.max_attempts);

  a.pbc->hold_goals(false);
  a.run(60);
  EXPECT_EQ(a.pbc->statistics().goals_failed, 1u);
  EXPECT_LE(a.world.presses.size() - held_presses, options.max_attempts);
  const auto events = a.pbc->take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state, GoalState::failed);
  EXPECT_EQ(events[0].reason.rfind("gave up after 3 attempts", 0), 0u) << events[0].reason;
}

TEST(PlanningComponent, AGoalWithoutAProblemFailsWithTheBuildersDiagnostic) {
  PlanningOptions options;
  options.max_attempts = 2;
  options.replan_delay_seconds = 1.0;
  LampAgent a("", options);
  a.no_problem = true;
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(10);
  const auto events = a.pbc->take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state, GoalState::failed);
  EXPECT_NE(events[0].reason.find("gave up after 2 attempts"), std::string::npos) << events[0].reason;
  EXPECT_NE(events[0].reason.find("<lamp>: error: no problem for light(s1)"), std::string::npos)
      << events[0].reason;
  EXPECT_EQ(a.pbc->statistics().plans, 0u);
}

TEST(PlanningComponent, AWithdrawnGoalsPlanIsAbortedBeforeItActs) {
  LampAgent a("press -> ex(press(?s))");
  a.world.inbox.push_back(kb::Term::compound("go", {kb::Term::symbol("s1")}));
  a.run(2);  // the call reaches the PBC, which requests the plan's root
  ASSERT_EQ(a.pbc->goals().size(), 1u);
  const kb::Term goal = kb::Term::compound("light", {kb::Term::symbol("s1")});
  EXPECT_EQ(a.pbc->withdraw(goal, "not needed any more"), 1u);
  EXPECT_EQ(a.pbc->withdraw(goal, "twice"), 0u);
  a.run(10);
  EXPECT_TRUE(a.world.presses.empty());
  EXPECT_FALSE(a.holds("lit(s1)"));
  const auto events = a.pbc->take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].state, GoalState::withdrawn);
  EXPECT_EQ(events[0].reason, "not needed any more");
  EXPECT_TRUE(a.bbc->active().empty());
}

TEST(PatternLibraryExtend, RejectsBadPatternsAndAddsNothing) {
  reactor::PatternLibrary library;
  kb::Diagnostics d;
  library.add_text("(PoB a :type procedure :exec_body ex(press(x)))", "a.pob", d);
  const std::vector<reactor::PrimitiveSignature> primitives{{"press", 1, ""}};
  ASSERT_TRUE(library.check(primitives, d)) << d.format();
  kb::Diagnostics bad;
  std::vector<reactor::Pattern> more = reactor::parse_patterns(
      "(PoB b :type procedure :exec_body ex(jump))\n(PoB a :type procedure :exec_body ex(press(y)))", "b.pob",
      bad);
  ASSERT_FALSE(bad.has_errors()) << bad.format();
  EXPECT_FALSE(library.extend(std::move(more), bad));
  EXPECT_EQ(library.size(), 1u);
  EXPECT_NE(bad.format().find("b.pob:1:"), std::string::npos) << bad.format();
  EXPECT_NE(bad.format().find("pattern 'a' is defined twice"), std::string::npos) << bad.format();
  kb::Diagnostics good;
  EXPECT_TRUE(library.extend(
      reactor::parse_patterns("(PoB c :type procedure :exec_body activate([a]))", "c.pob", good), good))
      << good.format();
  EXPECT_EQ(library.size(), 2u);
  EXPECT_EQ(library.find(kb::Symbol::intern("c")), 1);
}

// --- FORKS -------------------------------------------------------------------------------------------

domains::Scenario load_scenario(const std::string& name) {
  kb::Diagnostics d;
  auto s = domains::load_scenario(source("domains/forks/scenarios/" + name), d);
  EXPECT_TRUE(s) << d.format();
  return s ? *s : domains::Scenario{};
}

TEST(ForksLandmarks, AreTheTurnsOfAStraightLineRouteAndAvoidForkliftsWhenTheyCan) {
  const domains::Scenario s = load_scenario("default.yaml");
  FloorGeometry geometry(domains::dock_floor_map(s));
  const auto l = forks_landmarks(geometry, {2, 1}, {18, 8}, {});
  ASSERT_TRUE(l);
  ASSERT_GE(l->size(), 3u);
  EXPECT_EQ(l->front(), (domains::Cell{2, 1}));
  EXPECT_EQ(l->back(), (domains::Cell{18, 8}));
  for (std::size_t i = 1; i < l->size(); ++i)
    EXPECT_TRUE(straight_walkable(geometry, (*l)[i - 1], (*l)[i]));
  // Through the narrow aisle (y = 7) unless a forklift stands in it.
  const auto through = forks_landmarks(geometry, {2, 7}, {11, 7}, {});
  ASSERT_TRUE(through);
  EXPECT_EQ(*through, (std::vector<domains::Cell>{{2, 7}, {11, 7}}));
  const std::vector<domains::Cell> blocked{{7, 7}};
  const auto around = forks_landmarks(geometry, {2, 7}, {11, 7}, blocked);
  ASSERT_TRUE(around);
  EXPECT_GT(around->size(), 2u);
  for (std::size_t i = 1; i < around->size(); ++i) {
    const auto& a = (*around)[i - 1];
    const auto& b = (*around)[i];
    EXPECT_FALSE(a.y == 7 && b.y == 7 && std::min(a.x, b.x) <= 7 && std::max(a.x, b.x) >= 7);
  }
  EXPECT_EQ(geometry.added_count(), 0u);  // the forklifts were obstacles for this route only
  // A route that only exists through a forklift takes it (the forklift may move on).
  const std::vector<domains::Cell> on_route{{18, 7}};
  EXPECT_TRUE(forks_landmarks(geometry, {18, 6}, {18, 8}, on_route));
  EXPECT_FALSE(forks_landmarks(geometry, {2, 1}, {3, 8}, {}));  // a shelf
}

domains::RunSummary run_planned(const domains::Scenario& s, domains::WorldKind world,
                                reactor::TraceSink* trace = nullptr, bool cooperative = false) {
  kb::Diagnostics d;
  reactor::PatternLibrary library;
  EXPECT_TRUE(domains::load_forklift_library(world, library, d, /*planned=*/true)) << d.format();
  static const std::optional<ForksPlanLibrary> plans = [] {
    kb::Diagnostics e;
    auto p = ForksPlanLibrary::load(e);
    EXPECT_TRUE(p) << e.format();
    return p;
  }();
  domains::RunOptions options;
  options.world = world;
  options.trace = trace;
  options.layers = cooperative ? domains::forks_cooperative_layers(*plans) : forks_planning_layers(*plans);
  if (cooperative) options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(s, library, options);
  return simulation.run();
}

double counter(const domains::RunSummary& s, const std::string& name) {
  for (const auto& [n, v] : s.counters) {
    if (n == name) return v;
  }
  return -1;
}

class PlanAndExecute : public ::testing::TestWithParam<domains::WorldKind> {};

// What `interrap run` does by default: planning forklifts, orders allocated by contract net.
TEST_P(PlanAndExecute, CompletesEveryOrderOfTheDefaultDock) {
  for (std::uint64_t seed : {7, 1, 2}) {
    domains::Scenario scenario = load_scenario("default.yaml");
    scenario.seed = seed;
    const domains::RunSummary s = run_planned(scenario, GetParam(), nullptr, /*cooperative=*/true);
    EXPECT_EQ(s.orders_total, 12u);
    EXPECT_EQ(s.orders_done, 12u) << "seed " << seed << ": " << s.to_json();
    EXPECT_EQ(s.orders_failed, 0u);
    EXPECT_GE(counter(s, "plans"), 12.0);
    EXPECT_GE(counter(s, "awards"), 12.0);
  }
}

// Without the CC an order whose PBC gives up fails; most are done all the same.
TEST_P(PlanAndExecute, LocalPlanningAloneDoesMostOrdersOfTheDefaultDock) {
  const domains::RunSummary s = run_planned(load_scenario("default.yaml"), GetParam());
  EXPECT_EQ(s.orders_total, 12u);
  EXPECT_GE(s.orders_done, 11u) << s.to_json();
  EXPECT_GE(counter(s, "plans"), 12.0);
  EXPECT_EQ(counter(s, "awards"), -1.0);  // no contract net
}

TEST_P(PlanAndExecute, TheSameRunGivesTheSameTrace) {
  const domains::Scenario s = load_scenario("tiny.yaml");
  reactor::MemoryTraceSink a, b;
  const auto ra = run_planned(s, GetParam(), &a);
  const auto rb = run_planned(s, GetParam(), &b);
  EXPECT_EQ(ra.orders_done, 2u);
  ASSERT_FALSE(a.lines.empty());
  EXPECT_EQ(a.lines, b.lines);
}

// Parking (docs/planning.md): on tiny.yaml with its second order released late, the forklift's first
// order ends next to the truck's bay; with nothing to do there for 10 s the PBC takes on park(f1, l_1_1)
// (its mental model intends it) and drives it to its home field, the one it started on, where it waits
// for the second order; the order withdraws nothing it still needs, and both are done.
TEST_P(PlanAndExecute, AnIdleForkliftAtTheBayParksOnItsHomeField) {
  domains::Scenario s = load_scenario("tiny.yaml");
  ASSERT_EQ(s.orders.size(), 2u);
  s.orders[1].release = 150.0;
  kb::Diagnostics d;
  reactor::PatternLibrary library;
  ASSERT_TRUE(domains::load_forklift_library(GetParam(), library, d, /*planned=*/true)) << d.format();
  const std::optional<ForksPlanLibrary> plans = ForksPlanLibrary::load(d);
  ASSERT_TRUE(plans) << d.format();
  const domains::AgentLayersFactory planning = forks_planning_layers(*plans);
  domains::AgentContext* context = nullptr;
  domains::RunOptions options;
  options.world = GetParam();
  options.layers = [&](domains::AgentContext& c) {
    context = &c;
    return planning(c);
  };
  domains::Simulation simulation(s, library, options);
  const kb::Term park = kb::Term::compound(
      "intends", {kb::Term::compound("park", {kb::Term::symbol("f1"), kb::Term::symbol("l_1_1")})});
  const kb::Term home = kb::Term::compound("my_pos", {kb::Term::integer(1), kb::Term::integer(1)});
  bool intended = false, left_home = false, parked = false;
  while (simulation.step()) {
    ASSERT_NE(context, nullptr);
    const bool at_home = context->blackboard.layer(kb::Layer::world).contains(home);
    left_home = left_home || !at_home;
    if (context->blackboard.layer(kb::Layer::mental).contains(park)) intended = true;
    // Parked: back home, the park goal reached, before the second order came.
    if (intended && at_home && !context->blackboard.layer(kb::Layer::mental).contains(park)) parked = true;
  }
  const domains::RunSummary summary = simulation.summary();
  EXPECT_TRUE(left_home);
  EXPECT_TRUE(intended);
  EXPECT_TRUE(parked);
  EXPECT_EQ(summary.orders_done, 2u) << summary.to_json();
  EXPECT_EQ(counter(summary, "goals_failed"), 0.0);
}

INSTANTIATE_TEST_SUITE_P(BothWorlds, PlanAndExecute,
                         ::testing::Values(domains::WorldKind::grid, domains::WorldKind::khepera),
                         [](const auto& info) { return std::string(domains::to_string(info.param)); });

TEST(PlanAndExecute, PlanningAgentsDoMoreThanReactiveOnesOnTheDefaultDock) {
  const domains::Scenario s = load_scenario("default.yaml");
  kb::Diagnostics d;
  reactor::PatternLibrary reactive;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::grid, reactive, d)) << d.format();
  domains::Simulation behaviour_only(s, reactive, domains::RunOptions{});
  const auto r = behaviour_only.run();
  const auto p = run_planned(s, domains::WorldKind::grid);
  EXPECT_GT(p.orders_done, r.orders_done);
  EXPECT_EQ(counter(r, "plans"), -1.0);  // no PBC
  EXPECT_GE(counter(r, "paths.reactive"), 0.0);
}

// Two forklifts head-on in a one-cell aisle (tests/scenarios/aisle.yaml): dodge is not allowed in an
// aisle and replanning finds no other way, so only the cooperative path gets them past each other.
domains::RunSummary run_aisle(const std::string& agents, reactor::TraceSink* trace = nullptr) {
  kb::Diagnostics d;
  auto s = domains::load_scenario(source("tests/scenarios/aisle.yaml"), d);
  EXPECT_TRUE(s) << d.format();
  if (agents == "local") return run_planned(*s, domains::WorldKind::grid, trace);
  return run_planned(*s, domains::WorldKind::grid, trace, /*cooperative=*/true);
}

TEST(JointPlans, AHeadOnAisleDeadlockIsResolvedOnlyByTheCooperativePath) {
  const domains::RunSummary local = run_aisle("local");
  EXPECT_EQ(local.orders_done, 0u) << local.to_json();
  EXPECT_EQ(counter(local, "joint_plans_carried_out"), 0.0);

  reactor::MemoryTraceSink trace;
  const domains::RunSummary coop = run_aisle("cooperative", &trace);
  EXPECT_EQ(coop.orders_done, 2u) << coop.to_json();
  // Every deadlock (the head-on one, and the forklift without an order parked in front of the bay
  // afterwards) was resolved by its first joint plan, which the yielder carried out.
  EXPECT_GE(counter(coop, "deadlocks"), 1.0);
  EXPECT_EQ(counter(coop, "joint_plans"), counter(coop, "deadlocks"));
  EXPECT_EQ(counter(coop, "joint_plans_failed"), 0.0);
  EXPECT_EQ(counter(coop, "joint_plans_carried_out"), counter(coop, "joint_plans"));
  EXPECT_EQ(counter(coop, "paths.cooperative_planning"), counter(coop, "deadlocks"));
  EXPECT_EQ(counter(coop, "deadlocks_unresolved"), 0.0);
  // The yielder's BBC ran the joint plan: a make_way requested by its PBC with no parent (no
  // plan_<agent>_<n> root nor p<n>_ node in the line).
  std::string made_way;
  for (const std::string& line : trace.lines) {
    if (line.find("\"activated\":[\"make_way(") != std::string::npos &&
        line.find("plan_") == std::string::npos)
      made_way = line;
  }
  EXPECT_FALSE(made_way.empty()) << "no make_way outside a plan: the yield move";
  // Same run, same outcome.
  const domains::RunSummary again = run_aisle("cooperative");
  auto orders_of = [](const domains::RunSummary& r) {
    const std::string j = r.to_json();
    const auto from = j.find("\"orders\":[");
    return j.substr(from, j.find(",\"faults\"") - from);
  };
  EXPECT_EQ(orders_of(again), orders_of(coop));
}

// The compiled FORKS plan of tiny_o1.hddl with forks.bindings and grid motion subplans, as golden text
// that the pattern checker accepts with the planning forklift's library.
TEST(ForksCompilation, TinyOrderCompilesToGoldenPatternsThatCheck) {
  kb::Diagnostics d;
  const auto library = ForksPlanLibrary::load(d);
  ASSERT_TRUE(library) << d.format();
  const auto problem = parse_problem(read_file(source("domains/forks/plans/tiny_o1.hddl")), "tiny_o1.hddl",
                                     library->domain, d);
  ASSERT_TRUE(problem) << d.format();
  const PlanResult result = solve(library->domain, *problem);
  ASSERT_TRUE(result);
  const domains::Scenario tiny = load_scenario("tiny.yaml");
  FloorGeometry geometry(domains::dock_floor_map(tiny));
  CompileOptions options;
  options.pattern_file = "forks_tiny_o1.pob";
  options.motion = [&](std::span<const kb::Term> args,
                       std::string& error) -> std::optional<std::vector<std::vector<kb::Term>>> {
    const auto from = domains::parse_location(args[0].as_symbol().name());
    const auto to = domains::parse_location(args[1].as_symbol().name());
    const auto l = forks_landmarks(geometry, *from, *to, {});
    if (!l) {
      error = "no route";
      return std::nullopt;
    }
    std::vector<std::vector<kb::Term>> out;
    for (const auto& c : *l)
      out.push_back({kb::Term::integer(c.x), kb::Term::integer(c.y)});
    return out;
  };
  const auto compiled = compile_plan(library->domain, *problem, result, library->bindings, d, options);
  ASSERT_TRUE(compiled) << d.format();
  EXPECT_EQ(compiled->external_patterns,
            (std::vector<std::string>{"take_box/3", "leave_box/2", "goto_landmark/2"}));
  const std::string text = reactor::format_patterns(compiled->patterns);
  const std::string golden_path = source("tests/planner/golden/forks_tiny_o1.pob");
  if (const char* update = std::getenv("INTERRAP_UPDATE_GOLDEN"); update != nullptr && *update == '1') {
    std::ofstream(golden_path, std::ios::binary) << text;
  }
  EXPECT_EQ(text, read_file(golden_path)) << "rewrite with INTERRAP_UPDATE_GOLDEN=1 and read the diff";
  // Round trip, and a check together with the planning forklift's patterns for the grid.
  reactor::PatternLibrary forklift;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::grid, forklift, d, true)) << d.format();
  kb::Diagnostics e;
  EXPECT_TRUE(forklift.extend(reactor::parse_patterns(text, "forks_tiny_o1.pob", e), e)) << e.format();
  EXPECT_FALSE(e.has_errors()) << e.format();
}

// A world interface for one KHEPERA robot with the planning forklift's abstraction on top.
class PlanningKhepera final : public reactor::WorldInterface {
 public:
  PlanningKhepera(domains::khepera::KheperaWorld& world, const domains::Scenario& s)
      : world_(world), inner_(world, 0), abstraction_(s, s.forklifts[0].id) {}
  std::span<const reactor::PrimitiveSignature> primitives() const override { return inner_.primitives(); }
  ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override {
    return inner_.execute(name, arguments);
  }
  void perceive(kb::FactBase& wm) override {
    if (!seeded_) abstraction_.seed(wm);
    seeded_ = true;
    inner_.perceive(wm);
    abstraction_.perceive(wm, {});
  }
  std::vector<std::pair<kb::Symbol, ActionStatus>> poll_status() override { return inner_.poll_status(); }
  void step() { inner_.step(); }

 private:
  domains::khepera::KheperaWorld& world_;
  domains::khepera::KheperaInterface inner_;
  domains::ForksAbstraction abstraction_;
  bool seeded_ = false;
};

TEST(ForksCompilation, ACompiledMotionSubplanDrivesAKheperaRobotToItsGoal) {
  domains::Scenario s = load_scenario("default.yaml");
  s.forklifts.resize(1);  // f1 at (2, 1), heading east
  kb::Diagnostics d;
  const auto library = ForksPlanLibrary::load(d);
  ASSERT_TRUE(library) << d.format();
  const std::string problem_text = R"((define (problem drive) (:domain forks)
    (:objects f1 - forklift l_2_1 l_8_9 - location)
    (:htn :parameters () :ordered-subtasks (and (t1 (go_to f1 l_8_9))))
    (:init (at f1 l_2_1) (empty f1))))";
  const auto problem = parse_problem(problem_text, "drive.hddl", library->domain, d);
  ASSERT_TRUE(problem) << d.format();
  const PlanResult result = solve(library->domain, *problem);
  ASSERT_TRUE(result);
  FloorGeometry geometry(domains::dock_floor_map(s));
  std::vector<domains::Cell> landmarks;
  CompileOptions options;
  options.motion = [&](std::span<const kb::Term> args,
                       std::string&) -> std::optional<std::vector<std::vector<kb::Term>>> {
    const auto l = forks_landmarks(geometry, *domains::parse_location(args[0].as_symbol().name()),
                                   *domains::parse_location(args[1].as_symbol().name()), {});
    landmarks = *l;
    std::vector<std::vector<kb::Term>> out;
    for (const auto& c : *l)
      out.push_back({kb::Term::integer(c.x), kb::Term::integer(c.y)});
    return out;
  };
  auto compiled = compile_plan(library->domain, *problem, result, library->bindings, d, options);
  ASSERT_TRUE(compiled) << d.format();
  EXPECT_EQ(landmarks, (std::vector<domains::Cell>{{2, 1}, {2, 9}, {8, 9}}));

  reactor::PatternLibrary patterns;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::khepera, patterns, d, true)) << d.format();
  ASSERT_TRUE(patterns.extend(std::move(compiled->patterns), d)) << d.format();
  domains::khepera::KheperaWorld world(s);
  PlanningKhepera wif(world, s);
  kb::Blackboard blackboard;
  reactor::BehaviourComponent bbc(patterns, blackboard.behaviour_view(), wif,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  ASSERT_TRUE(bbc.request_activation(kb::Term::symbol(compiled->root), 1));
  std::optional<reactor::RequestOutcome> outcome;
  for (int cycle = 0; cycle < 3000 && !outcome; ++cycle) {
    bbc.run_cycle();
    for (const auto& o : bbc.take_request_outcomes())
      outcome = o;
    world.step();  // one BBC period: 0.1 s, ten physics steps
    wif.step();
  }
  ASSERT_TRUE(outcome) << "the plan did not end within 300 s of simulated time";
  EXPECT_EQ(outcome->outcome, reactor::Outcome::success) << outcome->reason;
  EXPECT_EQ(world.cell_of(0), (domains::Cell{8, 9}));
  EXPECT_TRUE(blackboard.behaviour_view().world().contains(
      kb::Term::compound("at", {kb::Term::symbol("f1"), kb::Term::symbol("l_8_9")})));
  EXPECT_EQ(world.robot_static_collisions(), 0u);
}

// --- KHEPERA moves as OMPL queries (issue 18) -------------------------------------------------------

// The OMPL landmarks of a KHEPERA move, as the planning layer makes them.
std::vector<domains::Cell> khepera_fields(MotionPlanner& planner, domains::Cell from, domains::Cell to,
                                          std::uint32_t seed) {
  const MotionResult r =
      planner.plan(planner.pose_of(from), planner.pose_of(to), domains::khepera_motion_options(seed));
  EXPECT_TRUE(r) << r.status.name();
  if (!r) return {};
  const auto fields = domains::landmark_fields(planner.geometry(), from, to, r.landmarks);
  EXPECT_TRUE(fields);
  return fields.value_or(std::vector<domains::Cell>{});
}

TEST(KheperaMotion, LandmarkFieldsFollowTheOmplPathInStraightWalkableLegs) {
  const domains::Scenario s = load_scenario("crowded.yaml");
  MotionPlanner planner(domains::dock_floor_map(s));
  // From the south corridor through the one-cell aisles to the north corridor, and across the dock.
  const std::vector<std::pair<domains::Cell, domains::Cell>> queries{
      {{2, 1}, {12, 12}}, {{4, 1}, {7, 9}}, {{22, 2}, {1, 12}}, {{13, 7}, {2, 5}}};
  for (const auto& [from, to] : queries) {
    const std::vector<domains::Cell> fields = khepera_fields(planner, from, to, 3);
    ASSERT_GE(fields.size(), 2u);
    EXPECT_EQ(fields.front(), from);
    EXPECT_EQ(fields.back(), to);
    for (std::size_t i = 1; i < fields.size(); ++i) {
      EXPECT_TRUE(straight_walkable(planner.geometry(), fields[i - 1], fields[i]))
          << domains::location_name(fields[i - 1]) << " to " << domains::location_name(fields[i]);
      EXPECT_FALSE(fields[i - 1] == fields[i]);
      if (i >= 2) {
        const auto& a = fields[i - 2];
        const auto& b = fields[i - 1];
        const auto& c = fields[i];
        EXPECT_FALSE((a.x == b.x && b.x == c.x) || (a.y == b.y && b.y == c.y)) << "a landmark in line";
      }
    }
  }
}

TEST(KheperaMotion, ALocalSeedGivesTheSameLandmarksWhateverRanBefore) {
  const domains::Scenario s = load_scenario("crowded.yaml");
  MotionPlanner planner(domains::dock_floor_map(s));
  const MotionOptions options = domains::khepera_motion_options(42);
  const MotionResult first = planner.plan(planner.pose_of({2, 1}), planner.pose_of({13, 12}), options);
  ASSERT_TRUE(first);
  // Other queries draw from their own generators; OMPL's process-wide one is drawn from in between.
  for (std::uint32_t seed = 1; seed < 6; ++seed)
    planner.plan(planner.pose_of({22, 2}), planner.pose_of({1, 12}), domains::khepera_motion_options(seed));
  ompl::RNG other;
  (void)other.uniform01();
  const MotionResult again = planner.plan(planner.pose_of({2, 1}), planner.pose_of({13, 12}), options);
  ASSERT_TRUE(again);
  ASSERT_EQ(first.raw_path.size(), again.raw_path.size());
  for (std::size_t i = 0; i < first.raw_path.size(); ++i) {
    EXPECT_EQ(first.raw_path[i].x, again.raw_path[i].x);
    EXPECT_EQ(first.raw_path[i].y, again.raw_path[i].y);
  }
  ASSERT_EQ(first.landmarks.size(), again.landmarks.size());
  for (std::size_t i = 0; i < first.landmarks.size(); ++i) {
    EXPECT_EQ(first.landmarks[i].x, again.landmarks[i].x);
    EXPECT_EQ(first.landmarks[i].y, again.landmarks[i].y);
  }
}

TEST(KheperaMotion, TheCompiledMotionContainsTheOmplLandmarksAndDrivesTheRobotThere) {
  domains::Scenario s = load_scenario("crowded.yaml");
  s.forklifts.resize(1);  // f1 at (2, 1), heading east
  kb::Diagnostics d;
  const auto library = ForksPlanLibrary::load(d);
  ASSERT_TRUE(library) << d.format();
  const std::string problem_text = R"((define (problem drive) (:domain forks)
    (:objects f1 - forklift l_2_1 l_7_9 - location)
    (:htn :parameters () :ordered-subtasks (and (t1 (go_to f1 l_7_9))))
    (:init (at f1 l_2_1) (empty f1))))";
  const auto problem = parse_problem(problem_text, "drive.hddl", library->domain, d);
  ASSERT_TRUE(problem) << d.format();
  const PlanResult result = solve(library->domain, *problem);
  ASSERT_TRUE(result);
  MotionPlanner planner(domains::dock_floor_map(s));
  std::vector<domains::Cell> landmarks;
  CompileOptions options;
  options.motion = [&](std::span<const kb::Term> args,
                       std::string&) -> std::optional<std::vector<std::vector<kb::Term>>> {
    landmarks = khepera_fields(planner, *domains::parse_location(args[0].as_symbol().name()),
                               *domains::parse_location(args[1].as_symbol().name()), 11);
    std::vector<std::vector<kb::Term>> out;
    for (const auto& c : landmarks)
      out.push_back({kb::Term::integer(c.x), kb::Term::integer(c.y)});
    return out;
  };
  auto compiled = compile_plan(library->domain, *problem, result, library->bindings, d, options);
  ASSERT_TRUE(compiled) << d.format();
  ASSERT_GE(landmarks.size(), 3u);  // at least one turn: (7, 9) is in the cross aisle
  const std::string text = reactor::format_patterns(compiled->patterns);
  std::string expected = "activate([";
  for (std::size_t i = 0; i < landmarks.size(); ++i)
    expected += (i ? ", " : "") + std::string("goto_landmark(") + std::to_string(landmarks[i].x) + ", " +
                std::to_string(landmarks[i].y) + ")";
  expected += "])";
  EXPECT_NE(text.find(expected), std::string::npos) << expected << "\nnot in\n" << text;

  reactor::PatternLibrary patterns;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::khepera, patterns, d, true)) << d.format();
  ASSERT_TRUE(patterns.extend(std::move(compiled->patterns), d)) << d.format();
  domains::khepera::KheperaWorld world(s);
  PlanningKhepera wif(world, s);
  kb::Blackboard blackboard;
  reactor::BehaviourComponent bbc(patterns, blackboard.behaviour_view(), wif,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  ASSERT_TRUE(bbc.request_activation(kb::Term::symbol(compiled->root), 1));
  std::optional<reactor::RequestOutcome> outcome;
  for (int cycle = 0; cycle < 3000 && !outcome; ++cycle) {
    bbc.run_cycle();
    for (const auto& o : bbc.take_request_outcomes())
      outcome = o;
    world.step();
    wif.step();
  }
  ASSERT_TRUE(outcome) << "the plan did not end within 300 s of simulated time";
  EXPECT_EQ(outcome->outcome, reactor::Outcome::success) << outcome->reason;
  EXPECT_EQ(world.cell_of(0), (domains::Cell{7, 9}));
  EXPECT_EQ(world.robot_static_collisions(), 0u);
}

// A KHEPERA run of the crowded dock plans its moves with OMPL, counts them, and is a pure function of
// its seed: two runs give byte-identical traces.
TEST(KheperaMotion, ACrowdedKheperaRunMakesOmplQueriesAndRepeatsItsTraceExactly) {
  domains::Scenario s = load_scenario("crowded.yaml");
  s.seed = 3;
  auto run = [&](reactor::TraceSink* trace) {
    kb::Diagnostics d;
    reactor::PatternLibrary library;
    EXPECT_TRUE(domains::load_forklift_library(domains::WorldKind::khepera, library, d, true)) << d.format();
    static const std::optional<ForksPlanLibrary> plans = [] {
      kb::Diagnostics e;
      return ForksPlanLibrary::load(e);
    }();
    domains::RunOptions options;
    options.world = domains::WorldKind::khepera;
    options.trace = trace;
    options.steps = 3000;  // 300 s of the dock
    options.layers = domains::forks_cooperative_layers(*plans);
    options.allocation = domains::contract_net_allocation();
    domains::Simulation simulation(s, library, options);
    return simulation.run();
  };
  reactor::MemoryTraceSink a, b;
  const domains::RunSummary ra = run(&a);
  const domains::RunSummary rb = run(&b);
  EXPECT_GE(counter(ra, "motion_queries"), 24.0);
  EXPECT_EQ(counter(ra, "motion_fallbacks"), 0.0);
  EXPECT_EQ(ra.motion_query_seconds.size(), static_cast<std::size_t>(counter(ra, "motion_queries")));
  EXPECT_GE(ra.orders_done, 4u);
  ASSERT_FALSE(a.lines.empty());
  EXPECT_EQ(a.lines, b.lines);
  EXPECT_EQ(ra.orders_done, rb.orders_done);
  EXPECT_EQ(ra.collisions, rb.collisions);
  EXPECT_NE(ra.to_json().find("\"motion\":{\"queries\":"), std::string::npos);
}

TEST(RunSummaryFigures, QuantilesAreNearestRankAndSharesAddUp) {
  domains::RunSummary s;
  EXPECT_EQ(s.motion_query_quantile(0.5), 0.0);
  for (int i = 1; i <= 20; ++i)
    s.motion_query_seconds.push_back(i * 1e-4);
  EXPECT_DOUBLE_EQ(s.motion_query_quantile(0.5), 10e-4);
  EXPECT_DOUBLE_EQ(s.motion_query_quantile(0.95), 19e-4);
  EXPECT_DOUBLE_EQ(s.motion_query_quantile(1.0), 20e-4);
  s.robot_collisions.resize(3);
  s.robot_collisions[0].caused = 3;
  s.robot_collisions[2].caused = 1;
  EXPECT_DOUBLE_EQ(s.collision_share(0), 0.75);
  EXPECT_DOUBLE_EQ(s.collision_share(1), 0.0);
  EXPECT_DOUBLE_EQ(s.collision_share(2), 0.25);
  EXPECT_NE(s.to_json().find("\"collision_share\":0.750"), std::string::npos);
}

}  // namespace
}  // namespace interrap::planner
