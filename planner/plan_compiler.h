#pragma once
// Compiles a solved hierarchical plan into procedure patterns of behaviour (section 4.2 of Müller,
// Pischel, Thiel: "procedure patterns ... can be compiled down from plans"). Every node of the
// decomposition tree becomes one procedure:
//
//   root              plan_<problem>: activates the tasks of the :htn in order; :post is the :goal
//   compound task     <task>_<id>: activates the subtasks of its method in order
//   primitive task    <action>_<id>: its precondition is checked by the :activation condition, the part
//                     of it that the action does not change is kept by :holding, its effects are
//                     :success and :post, and its body runs what the binding table binds the action to:
//                     a WIF primitive, a pattern, or (unbound) the simulation binding, which asserts and
//                     retracts the effects itself.
//
// Patterns take the task's parameters as :args and are activated with the node's ground arguments,
// so the bodies read as the plan does: `activate([drive_0(vehicle_0, city_loc_2, city_loc_1)])`.
// docs/hddl.md gives the scheme, the mapping of HDDL names to kb symbols and the binding table format.

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"
#include "kb/term.h"
#include "planner/binding_table.h"
#include "planner/hddl.h"
#include "planner/htn_planner.h"
#include "planner/ipc_plan.h"
#include "reactor/pattern.h"
#include "reactor/world_interface.h"

namespace interrap::planner {

/// Plans the motion subplan of a `motion` binding at compile time: it gets the ground arguments of the
/// binding's call (`?from`, `?to` of the node) and returns the landmarks to visit in order, each the
/// arguments of one activation of the landmark pattern (`goto_landmark(X, Y)`: two integers), or
/// nothing with the reason in `error`.
using MotionSubplanner = std::function<std::optional<std::vector<std::vector<kb::Term>>>(
    std::span<const kb::Term> arguments, std::string& error)>;

/// The choices of one compilation.
struct CompileOptions {
  std::string plan_file = "<plan>";         ///< names the plan in diagnostics
  std::string pattern_file = "<compiled>";  ///< stored as the file of every pattern built
  /// Put before every node pattern's name (`p1_` gives `p1_drive_0`), so that the patterns of several
  /// plans can share one library; a lower-case letter first, then letters, digits and '_'.
  std::string name_prefix;
  /// Run the plan verifier (planner/plan_verifier.h) first: for plans read from files. The planner's
  /// own plans need not be verified again.
  bool verify = false;
  /// Plans the actions bound to `motion(...)`; without one such a binding is an error.
  MotionSubplanner motion;
};

/// The result of a compilation.
struct CompiledPlan {
  /// The root first, then every node in tree order (depth first, children in order).
  std::vector<reactor::Pattern> patterns;
  kb::Symbol root;  ///< the root pattern: request `root` to run the plan
  /// The WIF primitives the binding table names, with their arities: what the world must offer.
  std::vector<reactor::PrimitiveSignature> primitives;
  /// Patterns the binding table activates that are defined elsewhere, as `name/arity`.
  std::vector<std::string> external_patterns;
  std::size_t actions = 0;         ///< primitive-task nodes compiled
  std::size_t decompositions = 0;  ///< compound-task nodes compiled
};

/// Compiles `plan`, a plan for `problem` (both checked), with `bindings` (resolved here if it was not).
/// A plan whose tree is broken (unknown or repeated ids, names or arities that do not match the
/// domain, unknown objects, nodes outside the tree) is reported to `diagnostics` and gives nothing.
std::optional<CompiledPlan> compile_plan(const Domain& domain, const Problem& problem, const Plan& plan,
                                         const BindingTable& bindings, kb::Diagnostics& diagnostics,
                                         const CompileOptions& options = {});

/// Compiles the plan of a search; a search that found none is the error "no plan to compile".
std::optional<CompiledPlan> compile_plan(const Domain& domain, const Problem& problem,
                                         const PlanResult& result, const BindingTable& bindings,
                                         kb::Diagnostics& diagnostics, const CompileOptions& options = {});

/// The kb symbol of an HDDL object, constant or predicate name: hyphens become underscores (HDDL names
/// are already lower case). Predicates that are words of the execution language, or the BBC's own
/// `msg` and `return_status`, get a trailing underscore (see kb_predicate).
std::string kb_name(std::string_view hddl_name);
/// The kb predicate of an HDDL predicate: kb_name, and a trailing '_' for reserved words.
std::string kb_predicate(std::string_view hddl_predicate);
/// The pattern variable of an HDDL parameter: `?l1` becomes `L1`, `?from-loc` becomes `From_loc`.
std::string kb_variable(std::string_view hddl_variable);

}  // namespace interrap::planner
