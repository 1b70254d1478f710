#include "planner/planning_component.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "kb/printer.h"

namespace interrap::planner {

std::string_view to_string(GoalState state) {
  switch (state) {
    case GoalState::running:
      return "running";
    case GoalState::done:
      return "done";
    case GoalState::failed:
      return "failed";
    case GoalState::withdrawn:
      return "withdrawn";
  }
  return "running";
}

namespace {

// The first line of a diagnostics text: what a one-line reason shows.
std::string first_line(const std::string& text) {
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

}  // namespace

PlanningComponent::PlanningComponent(const Domain& domain, const BindingTable& bindings,
                                     reactor::PatternLibrary& library, reactor::BehaviourComponent& bbc,
                                     kb::PlanningView view, ProblemBuilder problems, MotionSubplanner motion,
                                     PlanningOptions options)
    : domain_(domain),
      bindings_(bindings),
      library_(library),
      bbc_(bbc),
      view_(view),
      problems_(std::move(problems)),
      motion_(std::move(motion)),
      options_(std::move(options)) {}

void PlanningComponent::step(double now) {
  now_ = now;
  for (const reactor::PlannerCall& call : bbc_.take_planner_calls()) {
    // call(pbc, do(Goal)): the goal is the argument of do/1; any other term is the goal itself.
    const kb::Term& t = call.goal;
    const bool is_do = t.is_compound() && t.arity() == 1 && t.functor().name() == "do";
    start(is_do ? t.arguments()[0] : t);
  }
  for (const reactor::RequestOutcome& outcome : bbc_.take_request_outcomes()) {
    if (outcome.request != 0 && outcome.request == make_way_request_) {
      // The yield move ended (on the yield field, or it could not be driven): the goals are planned
      // again once the passer had its time.
      make_way_request_ = 0;
      for (GoalRecord& g : goals_) {
        if (g.state == GoalState::running && g.request == 0)
          g.retry_at = std::min(g.retry_at, now_ + make_way_wait_);
      }
      continue;
    }
    auto it = std::find_if(goals_.begin(), goals_.end(), [&](const GoalRecord& g) {
      return g.state == GoalState::running && g.request == outcome.request;
    });
    if (it == goals_.end()) continue;  // a plan of a withdrawn goal
    GoalRecord& record = *it;
    if (outcome.outcome == reactor::Outcome::success) {
      end(record, GoalState::done, {});
      continue;
    }
    record.reason = "plan " + record.root + " " + std::string(reactor::to_string(outcome.outcome)) +
                    (outcome.reason.empty() ? std::string() : ": " + outcome.reason);
    wait_or_give_up(record);
  }
  // The local planning path: plan again, from the state the failure left, once the wait is over.
  for (GoalRecord& record : goals_) {
    if (record.state != GoalState::running || record.request != 0 || record.retry_at > now_) continue;
    if (attempt(record)) {
      if (record.attempts > 1) ++statistics_.replans;
    } else {
      wait_or_give_up(record);
    }
  }
  // Finished goals are kept only as events: the record list holds what runs.
  std::erase_if(goals_, [](const GoalRecord& g) { return g.state != GoalState::running; });
}

void PlanningComponent::start(const kb::Term& goal) {
  ++statistics_.goals;
  GoalRecord record;
  record.id = next_goal_++;
  record.goal = goal;
  view_.mental().assert_fact(kb::Term::compound("intends", {goal}));
  const bool started = attempt(record);
  goals_.push_back(std::move(record));
  if (!started) wait_or_give_up(goals_.back());
}

void PlanningComponent::wait_or_give_up(GoalRecord& record) {
  record.request = 0;
  // Held (hold_goals): the failure does not count, but the next attempt still waits at least one delay.
  if (held_ && record.attempts > 1) --record.attempts;
  if (!held_ && record.attempts >= options_.max_attempts && options_.keep_goal &&
      options_.keep_goal(record.goal, view_)) {
    ++statistics_.goals_kept;
    record.attempts = options_.max_attempts - 1;  // the next failure asks again
    record.retry_at = now_ + options_.replan_delay_seconds * options_.max_attempts;
    return;
  }
  if (!held_ && record.attempts >= options_.max_attempts) {
    end(record, GoalState::failed,
        "gave up after " + std::to_string(record.attempts) + " attempt" + (record.attempts == 1 ? "" : "s") +
            "; last: " + record.reason);
    return;
  }
  record.retry_at = now_ + options_.replan_delay_seconds * record.attempts;
}

void PlanningComponent::retire_plan(GoalRecord& record) {
  if (!record.patterns.empty()) {
    bbc_.forget_patterns(record.patterns);
    statistics_.patterns_retired += library_.retire(record.patterns);
    record.patterns.clear();
  }
  if (record.plan_number != 0) free_plan_numbers_.insert(std::exchange(record.plan_number, 0));
}

bool PlanningComponent::attempt(GoalRecord& record) {
  retire_plan(record);  // the last plan for this goal ended: its patterns are not needed any more
  ++record.attempts;
  const auto began = std::chrono::steady_clock::now();
  auto spent = [&] {
    statistics_.planning_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  };
  kb::Diagnostics diagnostics;
  std::optional<Problem> problem = problems_(record.goal, view_, diagnostics);
  if (!problem || diagnostics.has_errors()) {
    last_error_ = diagnostics.format();
    record.reason =
        "the goal " + kb::to_string(record.goal) + " gives no planning problem: " + first_line(last_error_);
    spent();
    return false;
  }
  // Names unique among the plans in the library: the root is plan_<problem>, every node pattern gets
  // the plan's prefix; the number is the smallest one no plan in the library has.
  std::uint64_t n = 0;
  if (free_plan_numbers_.empty()) {
    n = ++plans_made_;
  } else {
    n = *free_plan_numbers_.begin();
    free_plan_numbers_.erase(free_plan_numbers_.begin());
  }
  record.plan_number = n;
  problem->name = options_.agent + "_" + std::to_string(n);
  PlannerOptions limits;
  limits.time_limit_seconds = options_.time_limit_seconds;
  limits.node_limit = options_.node_limit;
  const PlanResult result = solve(domain_, *problem, limits);
  if (!result) {
    record.reason = "no plan for " + kb::to_string(record.goal) + ": the search ended with '" +
                    std::string(result.status.name()) + "'";
    last_error_ = record.reason;
    spent();
    return false;
  }
  CompileOptions compile;
  compile.plan_file = "<plan " + problem->name + ">";
  compile.pattern_file = "<pbc " + options_.agent + ">";
  compile.name_prefix = "p" + std::to_string(n) + "_";
  compile.motion = motion_;
  std::optional<CompiledPlan> compiled =
      compile_plan(domain_, *problem, result, bindings_, diagnostics, compile);
  std::vector<kb::Symbol> names;
  if (compiled) {
    for (const reactor::Pattern& p : compiled->patterns)
      names.push_back(p.name);
  }
  if (!compiled || !library_.extend(std::move(compiled->patterns), diagnostics)) {
    last_error_ = diagnostics.format();
    record.reason =
        "the plan for " + kb::to_string(record.goal) + " does not compile: " + first_line(last_error_);
    spent();
    return false;
  }
  statistics_.patterns += compiled->actions + compiled->decompositions + 1;
  record.patterns = std::move(names);
  // A joint plan's yield move still running ends: the agent follows its own plan again.
  if (make_way_request_ != 0) bbc_.abort_request(std::exchange(make_way_request_, 0), "planning again");
  const std::uint64_t request = next_request_++;
  if (!bbc_.request_activation(kb::Term::symbol(compiled->root), request)) {
    record.reason = "the BBC refused the plan's root " + std::string(compiled->root.name());
    last_error_ = record.reason;
    spent();
    return false;
  }
  record.request = request;
  record.root = std::string(compiled->root.name());
  ++statistics_.plans;
  spent();
  return true;
}

void PlanningComponent::end(GoalRecord& record, GoalState state, std::string reason) {
  retire_plan(record);
  record.state = state;
  record.reason = reason;
  view_.mental().retract_fact(kb::Term::compound("intends", {record.goal}));
  if (state == GoalState::done) {
    ++statistics_.goals_done;
    if (record.attempts > 1) ++statistics_.done_after_replanning;
    bbc_.post_message(kb::Term::compound("pbc_done", {record.goal}));
  } else if (state == GoalState::failed) {
    ++statistics_.goals_failed;
    bbc_.post_message(kb::Term::compound("pbc_failed", {record.goal, kb::Term::string(reason)}));
  }
  events_.push_back(GoalEvent{record.goal, state, std::move(reason)});
}

std::size_t PlanningComponent::withdraw(const kb::Term& goal, std::string_view reason) {
  std::size_t n = 0;
  for (GoalRecord& record : goals_) {
    if (record.state != GoalState::running || !(record.goal == goal)) continue;
    if (record.request != 0) bbc_.abort_request(record.request, reason);
    end(record, GoalState::withdrawn, std::string(reason));
    ++n;
  }
  std::erase_if(goals_, [](const GoalRecord& g) { return g.state != GoalState::running; });
  return n;
}

bool PlanningComponent::make_way(const kb::Term& call, double wait) {
  if (make_way_request_ != 0) bbc_.abort_request(std::exchange(make_way_request_, 0), "a newer joint plan");
  const std::uint64_t request = next_request_++;
  if (!bbc_.request_activation(call, request)) return false;
  make_way_request_ = request;
  make_way_wait_ = wait;
  for (GoalRecord& record : goals_) {
    if (record.state != GoalState::running) continue;
    if (record.request != 0) {
      // Forgotten before the abort is reported, so the abort is not read as a failed plan.
      const std::uint64_t request = std::exchange(record.request, 0);
      bbc_.abort_request(request, "making way for a joint plan");
      if (record.attempts > 0) --record.attempts;  // the plan did not fail
    }
    // `wait` after the yield move ends; at the latest, the move is aborted and the goal planned again.
    record.retry_at = now_ + kMakeWayLimit * wait;
  }
  ++statistics_.joint_plans;
  return true;
}

std::size_t PlanningComponent::replan_within(double wait) {
  std::size_t n = 0;
  for (GoalRecord& record : goals_) {
    if (record.state != GoalState::running || record.request != 0 || record.retry_at <= now_ + wait) continue;
    record.retry_at = now_ + wait;
    ++n;
  }
  return n;
}

std::vector<GoalEvent> PlanningComponent::take_events() {
  return std::exchange(events_, {});
}

}  // namespace interrap::planner
