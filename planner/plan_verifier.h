#pragma once
// An independent check of a hierarchical plan: it shares no code with the planner beyond the syntax tree.
//
// The plan is valid when the actions, applied in order from the initial state, are each applicable and
// reach the goal (if the problem has one); the root line lists the tasks of the problem's :htn in order;
// every decomposition names a method of its task whose subtasks, in the method's order and with
// consistent parameters of fitting types, are the listed ones, and whose precondition holds in the state
// in which its first action starts; and the actions are exactly the leaves of that tree, in tree order.

#include <chrono>
#include <optional>
#include <string>

#include "kb/diagnostic.h"
#include "planner/hddl.h"
#include "planner/ipc_plan.h"

namespace interrap::planner {

/// True when `plan` solves `problem`. Otherwise each problem found is reported to `diagnostics`, for the
/// file `plan_file` at the line of the offending entry when the plan was read from text.
bool verify_plan(const Domain& domain, const Problem& problem, const Plan& plan, const std::string& plan_file,
                 kb::Diagnostics& diagnostics);

/// verify_plan, given up at `deadline`: nothing when the check did not end by then (a plan of 10^5
/// steps takes seconds), and then nothing is reported.
std::optional<bool> verify_plan_until(const Domain& domain, const Problem& problem, const Plan& plan,
                                      const std::string& plan_file, kb::Diagnostics& diagnostics,
                                      std::chrono::steady_clock::time_point deadline);

}  // namespace interrap::planner
