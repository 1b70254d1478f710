// An INTERRAP agent for a domain of its own, from the installed toolkit alone: a world with two lamps,
// a BBC that hands the wish for light to its PBC, and a PBC that plans it with an HDDL domain and
// compiles the plan into procedure patterns the BBC runs through the world's `press` primitive.
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "kb/blackboard.h"
#include "kb/printer.h"
#include "planner/hddl_parser.h"
#include "planner/plan_compiler.h"
#include "planner/planning_component.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"
#include "reactor/world_interface.h"

namespace {

using namespace interrap;

constexpr const char* kDomain = R"((define (domain lamps)
  (:requirements :typing :hierarchy :negative-preconditions)
  (:types lamp)
  (:predicates (on ?l - lamp))
  (:task light :parameters (?l - lamp))
  (:method m_lit :parameters (?l - lamp) :task (light ?l) :precondition (on ?l) :ordered-subtasks (and))
  (:method m_press :parameters (?l - lamp) :task (light ?l) :precondition (not (on ?l))
    :ordered-subtasks (and (t1 (press ?l))))
  (:action press :parameters (?l - lamp) :precondition (not (on ?l)) :effect (on ?l))))";

constexpr const char* kPatterns = R"(
(PoB want_light
  :type control
  :args (l)
  :activation msg(dark(l))
  :exec_body call(pbc, do(light(l))))
(PoB lit
  :type modifier
  :args (l)
  :activation msg(pbc_done(light(l)))
  :exec_body assert done(l))
)";

// The world: lamps that `press(L)` switches on; the agent perceives on(L) and hears dark(L).
class Lamps final : public reactor::WorldInterface {
 public:
  std::span<const reactor::PrimitiveSignature> primitives() const override { return table_; }
  reactor::ActionStatus execute(kb::Symbol, std::span<const kb::Term> arguments) override {
    on_.insert(kb::to_string(arguments[0]));
    ++presses;
    return reactor::ActionStatus::success;
  }
  void perceive(kb::FactBase& world) override {
    for (const std::string& l : on_) {
      const kb::Term fact = kb::Term::compound("on", {kb::Term::symbol(l)});
      if (!world.contains(fact)) world.assert_fact(fact);
    }
  }
  std::vector<kb::Term> receive() override { return std::exchange(inbox, {}); }

  std::vector<kb::Term> inbox;
  int presses = 0;

 private:
  std::set<std::string> on_;
  std::vector<reactor::PrimitiveSignature> table_{{"press", 1, "switch a lamp on"}};
};

}  // namespace

int main() {
  kb::Diagnostics d;
  auto domain = planner::parse_domain(kDomain, "lamps.hddl", d);
  auto bindings = planner::parse_binding_table("press -> ex(press(?l))", "lamps.bindings", d);
  if (!domain || !bindings || !planner::resolve_bindings(*domain, *bindings, d)) {
    std::cerr << d.format();
    return 1;
  }
  Lamps world;
  reactor::PatternLibrary library;
  library.add_text(kPatterns, "lamps.pob", d);
  const std::vector<reactor::PrimitiveSignature> primitives(world.primitives().begin(),
                                                            world.primitives().end());
  if (!library.check(primitives, d)) {
    std::cerr << d.format();
    return 1;
  }
  kb::Blackboard blackboard;
  reactor::BehaviourComponent bbc(library, blackboard.behaviour_view(), world,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  planner::PlanningComponent pbc(
      *domain, *bindings, library, bbc, blackboard.planning_view(),
      [&](const kb::Term& goal, kb::PlanningView view, kb::Diagnostics& diagnostics) {
        const std::string l = kb::to_string(goal.arguments()[0]);
        const bool on = view.world().contains(kb::Term::compound("on", {goal.arguments()[0]}));
        const std::string text = "(define (problem p) (:domain lamps) (:objects " + l + " - lamp)\n" +
                                 "  (:htn :parameters () :ordered-subtasks (and (t1 (light " + l + "))))\n" +
                                 "  (:init " + (on ? "(on " + l + ")" : "") + "))";
        return planner::parse_problem(text, "<lamps problem>", *domain, diagnostics);
      });
  world.inbox.push_back(kb::Term::compound("dark", {kb::Term::symbol("hall")}));
  for (int cycle = 1; cycle <= 20; ++cycle) {
    bbc.run_cycle();
    pbc.step(cycle);
  }
  const bool done =
      blackboard.behaviour_view().world().contains(kb::Term::compound("done", {kb::Term::symbol("hall")}));
  std::cout << "presses " << world.presses << ", plans " << pbc.statistics().plans << ", done "
            << (done ? "yes" : "no") << "\n";
  return done && world.presses == 1 && pbc.statistics().plans == 1 ? 0 : 1;
}
