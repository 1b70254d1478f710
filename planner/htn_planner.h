#pragma once
// A total-order HTN planner: depth-first progression search over the task network.
//
// The search is ordered task decomposition as in SHOP2 (Nau, Au, Ilghami, Kuter, Murdock, Wu, Yaman:
// "SHOP2: An HTN Planning System", JAIR 20, 2003): the first task of the network is decomposed, or
// applied when it is primitive and its precondition holds, so every method is chosen in the state in which
// its subtasks start. Method parameters are bound lazily against that state, type-aware, and the state is
// a bitset over the ground atoms.
//
// Loop detection follows the progression planners of IPC 2020 (Höller, Bercher, Behnke, Biundo: "HTN
// Planning as Heuristic Progression Search", JAIR 67, 2020): a visited set of (state, task network)
// hashes prunes a search node seen before. Left recursion (get_to -> get_to drive) makes networks grow
// without a repeated node, so, as HyperTensioN's "dejavu" check does (Magnaguagno, Meneguzzi, de Silva:
// "HyperTensioN: A three-stage compiler for planning", IPC 2020 booklet), a compound task is not
// decomposed again while it is already being decomposed in the same state. Such a prune can lose plans in
// general; it provably loses none when the repeated task, decomposed in that state, never reaches an
// action (Search::resolve in htn_planner.cpp). When a round ends without a plan and some prune is not
// shown harmless, the bound on repetitions is raised and the search repeated, so "no plan exists" is
// only reported when it is proven (up to 64-bit hash collisions in the visited set).
//
// Failures are learnt as nogoods: a compound task whose every decomposition fails in a state before any
// action is applied, and before the rest of the network is reached, fails in that state whatever
// follows it, so the pair (state, task) is remembered and not searched again. For left recursion this
// turns the enumeration of simple paths into a graph search with a closed list. (A failure learnt
// under a recursion prune depends on the tasks above it and counts as a prune where it is used.)
//
// Method ordering: the domain's order, with methods that can recurse into their own task after those
// that cannot (base cases first). Before the search, preconditions are pulled up from subtasks into their
// methods (HyperTensioN's "pullup"): a literal every decomposition of a subtask needs, and that no earlier
// subtask can change, must already hold when the method is chosen; this binds free method parameters
// early (Transport: the package's location) and cuts methods that would fail many steps later. Pulled-up
// literals only prune: applicability is decided by the methods' and actions' own preconditions.
//
// Restarts: after 200,000 nodes the search above is interleaved with a second one that shuffles every
// node's options and restarts after a Luby sequence of node budgets (as SAT solvers do against the heavy
// tails of a fixed order); either may answer. Both count against one node limit, and the turns are
// counted in nodes, so the answer under a node limit does not depend on the machine.
//
// Limits: the time limit counts from PlannerOptions::start and is checked inside long nodes (binding a
// method, quantifiers, forall effects) and while compiling; the memory limit is checked every 16,384
// nodes and before a hash table doubles. Either ends the search with its status, never "no plan
// exists".

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "planner/hddl.h"
#include "planner/ipc_plan.h"

namespace interrap::planner {

namespace detail {
struct CompiledProblem;
}  // namespace detail

/// The default time limit of a search in seconds. Every shared IPC 2020 Transport and Depots problem
/// takes well under a second; a minute leaves room for harder domains and keeps `interrap plan`
/// interactive.
inline constexpr double kDefaultTimeLimitSeconds = 60.0;

/// The default limit of search nodes. The visited set holds one 8-byte hash per node at a load of at
/// most one half, so this bounds it near 1 GB.
inline constexpr std::uint64_t kDefaultNodeLimit = 60'000'000;

/// The most ground atoms a problem may have (one bit each in every state): 2^27 bits are 16 MB. The
/// table of types by objects is held to the same number.
inline constexpr std::uint64_t kMaxGroundAtoms = std::uint64_t{1} << 27;

/// How a search ended, as a value with a printable name (OMPL's PlannerStatus).
class PlanStatus {
 public:
  enum Code : std::uint8_t {
    solved,          ///< a plan was found
    no_plan_exists,  ///< the search space was exhausted: the problem has no solution
    timeout,         ///< the time limit was reached first
    node_limit,      ///< the node limit was reached first
    too_large,       ///< the problem exceeds kMaxGroundAtoms; nothing was searched
    memory_limit,    ///< the memory limit was reached first (or an allocation failed)
  };

  PlanStatus(Code code = no_plan_exists) : code_(code) {}  // NOLINT: a status converts from its code
  Code code() const { return code_; }
  /// True when a plan was found.
  explicit operator bool() const { return code_ == solved; }
  /// "solved", "no plan exists", "timeout", "node limit", "too large" or "memory limit".
  std::string_view name() const;
  friend bool operator==(PlanStatus a, PlanStatus b) { return a.code_ == b.code_; }

 private:
  Code code_;
};

/// The limits and switches of one search.
struct PlannerOptions {
  /// Wall-clock seconds from `start`, compiling included: the clock is read inside long nodes and
  /// while grounding, not only between nodes.
  double time_limit_seconds = kDefaultTimeLimitSeconds;
  std::uint64_t node_limit = kDefaultNodeLimit;  ///< search nodes, summed over restarts
  /// Bind and prune methods with the preconditions pulled up from their subtasks. Off only to measure
  /// what it gains, and in the tests that compare both answers.
  bool pull_up = true;
  /// Remember the (state, compound task) pairs that failed before any action was applied.
  bool learn_failures = true;
  /// Once the systematic search has spent 200,000 nodes, interleave it (40,000 nodes a turn) with a
  /// randomized one (20,000 a turn) that restarts after a Luby sequence of budgets. Deterministic: the
  /// turns are counted in nodes.
  bool restarts = true;
  /// The moment the time limit counts from; the clock's epoch (the default) means when solve() starts.
  /// `interrap plan` passes the start of the process, so that reading the files counts too.
  std::chrono::steady_clock::time_point start{};
  /// Resident memory in bytes at which the search ends with PlanStatus::memory_limit; 0: none. It is
  /// read every few thousand nodes and before a table grows.
  std::uint64_t memory_limit_bytes = 0;
};

/// What a search did.
struct SearchStatistics {
  std::uint64_t nodes = 0;              ///< search nodes expanded
  std::uint64_t duplicates = 0;         ///< nodes pruned by the visited set
  std::uint64_t recursion_prunes = 0;   ///< decompositions pruned by the recursion bound, last round
  std::uint64_t unresolved_prunes = 0;  ///< of those, the ones not shown to lose nothing
  std::uint32_t recursion_bound = 0;    ///< how often a task may recur in one state, last round
  std::uint64_t ground_atoms = 0;
  std::uint64_t ground_tasks = 0;  ///< ground tasks the search created
  double seconds = 0.0;            ///< wall-clock time of compile and search
};

/// The outcome of a search: a status and, when solved, the plan.
struct PlanResult {
  PlanStatus status;
  Plan plan;  ///< empty unless solved
  SearchStatistics statistics;

  explicit operator bool() const { return static_cast<bool>(status); }
};

/// A planner for one checked domain and problem (see planner/hddl_parser.h). The constructor compiles
/// them; it does not keep references to them.
class HtnPlanner {
 public:
  HtnPlanner(const Domain& domain, const Problem& problem);
  /// Compiles within the time and memory limits of `limits`; when they are reached, solve() answers
  /// with that status at once.
  HtnPlanner(const Domain& domain, const Problem& problem, const PlannerOptions& limits);
  ~HtnPlanner();
  HtnPlanner(const HtnPlanner&) = delete;
  HtnPlanner& operator=(const HtnPlanner&) = delete;

  /// Searches within the limits of `options`.
  PlanResult solve(const PlannerOptions& options = {});
  /// Searches for at most `seconds`.
  PlanResult solve(double seconds);

 private:
  std::unique_ptr<detail::CompiledProblem> model_;
  PlanStatus compile_status_ = PlanStatus::solved;  // not solved: compiling was cut by a limit
  double compile_seconds_ = 0.0;
};

/// Compiles and solves in one call.
PlanResult solve(const Domain& domain, const Problem& problem, const PlannerOptions& options = {});

}  // namespace interrap::planner
