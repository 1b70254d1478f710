#pragma once
// The plan-based component (PBC) of section 3: local planning on top of the BBC. A pattern calls
// `call(pbc, do(Goal))` (section 4.2: treat_order_beh "calls the PBC"); the PBC turns the goal into an
// HDDL problem from what the agent knows (its world and mental model), plans it with the hierarchical
// planner, compiles the plan into procedure patterns, adds them to the agent's pattern library and
// sends the BBC an activation request for the plan's root. When the plan's pattern fails, control
// returns here and the PBC replans from the current state (the local planning path), up to
// PlanningOptions::max_attempts plans per goal; after that the goal is reported failed with the reason.
//
// The PBC answers the calling layer through the BBC's messages, as section 4.3 has the PBC talk to the
// BBC: `msg(pbc_done(Goal))` or `msg(pbc_failed(Goal, Reason))` during one cycle. Its own view of its
// goals is the mental model: `intends(Goal)` while a goal is pursued.

#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "kb/blackboard.h"
#include "kb/diagnostic.h"
#include "kb/term.h"
#include "planner/hddl.h"
#include "planner/htn_planner.h"
#include "planner/plan_compiler.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"

namespace interrap::planner {

/// Builds the planning problem of a goal from what the agent knows; errors go to `diagnostics`. The
/// problem must be checked against the PBC's domain.
using ProblemBuilder = std::function<std::optional<Problem>(const kb::Term& goal, kb::PlanningView view,
                                                            kb::Diagnostics& diagnostics)>;

struct PlanningOptions {
  double time_limit_seconds = 1.0;     ///< per search
  std::uint64_t node_limit = 200'000;  ///< per search: keeps a run deterministic on a slow machine
  std::uint32_t max_attempts = 8;      ///< plans per goal: the first and the replans
  /// Seconds (of the agent's clock) to wait before replanning after the k-th failed attempt: k times
  /// this. Another robot in the way often moves on; replanning at once would plan into the same
  /// conflict.
  double replan_delay_seconds = 5.0;
  std::string agent = "agent";  ///< names the agent's plans (`plan_<agent>_<n>`)
  /// A goal this returns true for is not given up when its attempts run out: the agent is committed to
  /// it in a way it cannot undo alone (it holds what the goal is about, say), so giving it up would
  /// strand the goal. It goes on being planned with the last attempt's delay. Empty: every goal may be
  /// given up.
  std::function<bool(const kb::Term& goal, kb::PlanningView view)> keep_goal;
};

enum class GoalState : std::uint8_t { running, done, failed, withdrawn };
std::string_view to_string(GoalState state);

/// One goal the PBC was called with, and what became of it.
struct GoalRecord {
  std::uint64_t id = 0;
  kb::Term goal;
  GoalState state = GoalState::running;
  std::uint32_t attempts = 0;  ///< plans made for it
  std::string reason;          ///< why it failed or was withdrawn; why the last plan failed otherwise
  std::uint64_t request = 0;   ///< the activation request of the plan running now; 0 while waiting
  double retry_at = 0.0;       ///< while waiting: the time at which the next attempt is made
  std::string root;            ///< that plan's root pattern
  /// The patterns compiled for that plan: retired (PatternLibrary::retire) when the goal ends or
  /// the next plan for it is made, so that a long run's library holds only the plans that run.
  std::vector<kb::Symbol> patterns;
  std::uint64_t plan_number = 0;  ///< the number in that plan's names (0: none)
};

/// A goal that ended (done, failed or withdrawn), for the layer above.
struct GoalEvent {
  kb::Term goal;
  GoalState state = GoalState::done;
  std::string reason;
};

struct PlanningStatistics {
  std::uint64_t goals = 0;
  std::uint64_t plans = 0;    ///< plans made and handed to the BBC
  std::uint64_t replans = 0;  ///< of those, made after a plan of the same goal failed
  std::uint64_t goals_done = 0;
  std::uint64_t goals_failed = 0;
  std::uint64_t done_after_replanning = 0;  ///< goals done by a plan made after one failed: local planning
  std::uint64_t joint_plans = 0;            ///< make_way calls carried out
  std::uint64_t goals_kept = 0;             ///< times a goal out of attempts was kept (keep_goal)
  std::uint64_t patterns = 0;               ///< compiled patterns added to the library
  std::uint64_t patterns_retired = 0;       ///< of those, retired again when their plan ended
  double planning_seconds = 0.0;
};

class PlanningComponent {
 public:
  /// `domain` (checked), `bindings` (resolved against it), the library the BBC runs (checked; it grows),
  /// the BBC, and the agent's planning view must outlive the component.
  PlanningComponent(const Domain& domain, const BindingTable& bindings, reactor::PatternLibrary& library,
                    reactor::BehaviourComponent& bbc, kb::PlanningView view, ProblemBuilder problems,
                    MotionSubplanner motion = {}, PlanningOptions options = {});

  /// One PBC step, after a BBC cycle, at time `now` (seconds, never decreasing): the BBC's calls are
  /// planned, the ends of the plans it ran are read, failed plans are replanned once their wait is over.
  void step(double now);

  /// Takes on `goal` as if the BBC had called the PBC with it (call(pbc, do(Goal))): a goal the agent
  /// sets itself in the PBC, such as one it pursues while it has no other. Planned at once; reported
  /// like every other goal.
  void start(const kb::Term& goal);

  /// Gives up every running goal equal to `goal`: its plan is aborted; reported as withdrawn.
  /// Returns the number of goals withdrawn.
  std::size_t withdraw(const kb::Term& goal, std::string_view reason);

  /// Carries out the agent's part of a joint plan (section 3, the cooperative planning path): the plans
  /// running now are aborted, the BBC is asked to run `call` (a ground pattern call, such as
  /// make_way(X, Y) to a yield field), and every goal is planned again `wait` seconds after the call
  /// ended (or at the latest kMakeWayLimit x `wait` after it, when the call is aborted), from wherever the
  /// agent is then. The aborted plans do not count as failed attempts. False when the BBC refuses the
  /// call. A make_way still running from an earlier joint plan is aborted first, and so is one still
  /// running when the next plan is handed to the BBC.
  bool make_way(const kb::Term& call, double wait);
  static constexpr double kMakeWayLimit = 3.0;
  /// The other side of a joint plan: another agent makes way, so every goal waiting to be planned again
  /// is planned at the latest `wait` seconds from now instead of after its replanning delay. Returns the
  /// number of goals brought forward.
  std::size_t replan_within(double wait);
  /// While `held`, the agent is in a conflict its CC works on with joint plans (a deadlock episode):
  /// its plans fail against the robots the joint plans move, so a plan that fails meanwhile does not
  /// count as an attempt and no goal is given up. `false` ends the hold; attempts count again.
  void hold_goals(bool held) { held_ = held; }
  bool goals_held() const { return held_; }
  /// True while the agent's part of a joint plan (make_way) runs.
  bool making_way() const { return make_way_request_ != 0; }

  /// Goals that ended since the last take.
  std::vector<GoalEvent> take_events();
  const std::vector<GoalRecord>& goals() const { return goals_; }
  const PlanningStatistics& statistics() const { return statistics_; }
  /// The diagnostics of the last failed attempt (problem, search or compilation), as text.
  const std::string& last_error() const { return last_error_; }

 private:
  /// Plans and hands over one attempt for `record`; false (with record.reason) when it could not.
  bool attempt(GoalRecord& record);
  void retire_plan(GoalRecord& record);
  void end(GoalRecord& record, GoalState state, std::string reason);
  /// After a failed attempt or plan: wait before the next attempt, or fail the goal when none is left.
  void wait_or_give_up(GoalRecord& record);

  const Domain& domain_;
  const BindingTable& bindings_;
  reactor::PatternLibrary& library_;
  reactor::BehaviourComponent& bbc_;
  kb::PlanningView view_;
  ProblemBuilder problems_;
  MotionSubplanner motion_;
  PlanningOptions options_;
  std::vector<GoalRecord> goals_;
  std::vector<GoalEvent> events_;
  PlanningStatistics statistics_;
  std::string last_error_;
  std::uint64_t next_goal_ = 1;
  std::uint64_t next_request_ = 1;
  std::uint64_t make_way_request_ = 0;  // the request of the last make_way call, aborted by the next
  double make_way_wait_ = 0.0;          // its wait
  std::uint64_t plans_made_ = 0;
  // Numbers of retired plans, for the next plans' names: names (and the terms built from them) are
  // interned for the process's life, so a long run reuses them instead of making new ones.
  std::set<std::uint64_t> free_plan_numbers_;
  double now_ = 0.0;
  bool held_ = false;  // hold_goals
};

}  // namespace interrap::planner
