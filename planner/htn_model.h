#pragma once
// The domain and problem compiled for the search of planner/htn_planner.h: objects and types as
// numbers, lifted action and method schemas over numbered variable slots, the layout of the ground
// atoms (one bit each; predicate by predicate, the arguments in mixed radix over the objects of their
// types), the preconditions pulled up into methods, and the ground tasks the search creates. Internal
// to the planner: the public interface is HtnPlanner.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kb/hash.h"
#include "planner/hddl.h"
#include "planner/htn_planner.h"

namespace interrap::planner::detail {

/// Thrown when a limit is reached deep inside compiling or searching; caught by HtnPlanner.
struct Interrupted {
  PlanStatus::Code code;
};

/// The resident memory of this process in bytes (from /proc/self/statm; 0 where it cannot be read).
std::uint64_t resident_bytes();

/// The time and memory limits of one solve, checked cheaply from inner loops.
class Budget {
 public:
  Budget() = default;  // no limits
  Budget(std::chrono::steady_clock::time_point deadline, std::uint64_t memory_limit_bytes)
      : deadline_(deadline), memory_limit_(memory_limit_bytes), limited_(true) {}

  /// Counts one unit of work; reads the clock every 256 calls and the memory every 65536.
  void poll() {
    if (!limited_) return;
    if ((++calls_ & 255U) == 0) check_time();
    if ((calls_ & 65535U) == 0) check_memory(0);
  }
  /// Throws Interrupted{timeout} when the deadline has passed.
  void check_time() const {
    if (limited_ && std::chrono::steady_clock::now() >= deadline_) throw Interrupted{PlanStatus::timeout};
  }
  /// Throws Interrupted{memory_limit} when the resident memory plus `more` bytes exceeds the limit.
  void check_memory(std::uint64_t more) const {
    if (limited_ && memory_limit_ != 0 && resident_bytes() + more > memory_limit_)
      throw Interrupted{PlanStatus::memory_limit};
  }
  bool timed_out() const { return limited_ && std::chrono::steady_clock::now() >= deadline_; }

 private:
  std::chrono::steady_clock::time_point deadline_{};
  std::uint64_t memory_limit_ = 0;
  bool limited_ = false;
  std::uint64_t calls_ = 0;
};

inline constexpr std::uint32_t kNone = UINT32_MAX;
inline constexpr std::uint64_t kNoAtom = UINT64_MAX;

using kb::mix;

// An argument of a lifted atom or task: a variable slot of its schema, or an object.
struct Arg {
  bool variable = false;
  std::uint32_t value = 0;
  friend bool operator==(const Arg&, const Arg&) = default;
};

// A lifted atom: a predicate over arguments.
struct Atom {
  std::uint32_t predicate = 0;
  std::vector<Arg> args;
  friend bool operator==(const Atom&, const Atom&) = default;
};

// A condition over the slots of a schema (Condition with numbers for names).
struct Formula {
  Condition::Kind kind = Condition::Kind::conjunction;
  Atom atom;
  Arg left, right;
  std::vector<Formula> children;
  std::vector<std::uint32_t> slots;  // quantified variables
};

// An effect over the slots of a schema.
struct EffectNode {
  Effect::Kind kind = Effect::Kind::conjunction;
  Atom atom;
  std::vector<EffectNode> children;
  std::vector<std::uint32_t> slots;
  std::vector<Formula> condition;
};

// A literal of a conjunctive precondition.
struct Literal {
  bool equality = false;
  bool positive = true;
  Atom atom;
  Arg left, right;
  friend bool operator==(const Literal&, const Literal&) = default;
};

// A pulled-up literal that must hold unless its atom is one the earlier subtasks may change.
struct Filter {
  Literal literal;
  std::vector<std::vector<bool>> changeable;  // per argument: objects whose atoms may change
};

// One step of binding a method: match a literal against the state, check one, check a filter,
// enumerate a slot over its type, or evaluate the whole precondition.
struct MatchStep {
  enum class Kind : std::uint8_t { match, check, filter, enumerate, residual };
  Kind kind;
  std::uint32_t index;  // literal, filter or slot
};

// An action; its parameters are slots 0 .. param_count - 1, quantified variables follow.
struct ActionSchema {
  std::string name;
  std::uint32_t param_count = 0;
  std::vector<std::uint32_t> slot_types;
  Formula precondition;
  bool simple_precondition = true;  // a conjunction of literals over the parameters
  std::vector<Literal> literals;    // its top-level literals
  EffectNode effect;
  bool simple_effect = true;  // adds and deletes only
};

// A subtask of a method, or a task of the initial network.
struct Subtask {
  std::uint32_t task = 0;
  std::vector<Arg> args;
};

// A method; its parameters are its first slots, then quantified variables, then the existential
// variables of pulled-up literals.
struct MethodSchema {
  std::string name;
  std::uint32_t task = 0;
  std::uint32_t param_count = 0;
  std::vector<std::uint32_t> slot_types;
  std::uint32_t base_slots = 0;  // parameters and quantified variables, before pulled-up ones
  std::vector<Arg> head;
  bool simple_head = true;  // distinct variables only
  Formula precondition;
  bool residual = false;  // the precondition is more than its top-level literals
  std::vector<Literal> own;
  std::vector<Literal> literals;  // own ones and unconditionally pulled-up ones
  std::vector<Filter> filters;
  bool existentials = false;
  std::vector<Subtask> subtasks;
  std::vector<MatchStep> plan;        // binds with the pulled-up literals and filters
  std::vector<MatchStep> plain_plan;  // binds with the own literals only
  bool recursive = false;
  bool synthetic = false;  // the method of the :htn with parameters
};

// A primitive task (an action) or a compound task with its methods, base cases first.
struct TaskSchema {
  std::string name;
  std::vector<std::uint32_t> param_types;
  bool primitive = false;
  std::uint32_t action = kNone;
  std::vector<std::uint32_t> methods;
};

// Where the atoms of a predicate lie in the state: from `offset`, arguments in mixed radix.
struct PredicateInfo {
  std::string name;
  std::vector<std::uint32_t> param_types;
  std::vector<std::uint64_t> strides;
  std::uint64_t offset = 0;
  bool rigid = true;
};

// The literals that hold whenever a task is decomposed successfully: slots below the task's arity are
// its parameters, the others are existentially quantified with `existential_types`.
struct Necessary {
  std::vector<Literal> literals;
  std::vector<std::uint32_t> existential_types;
  friend bool operator==(const Necessary&, const Necessary&) = default;
};

// Per predicate and argument, the objects whose atoms some action under a task may change.
using Changes = std::vector<std::vector<std::vector<bool>>>;

// The compiled problem. Built once by the constructor; the search adds ground tasks.
struct CompiledProblem {
  // Objects and types.
  std::vector<std::string> object_names;
  std::vector<std::vector<std::uint32_t>> type_objects;
  std::vector<std::vector<std::int32_t>> position_in_type;  // [type][object], -1 when not of the type
  std::vector<PredicateInfo> predicates;
  std::uint64_t atom_count = 0;
  bool too_large = false;
  std::vector<std::uint64_t> initial_state;
  std::vector<TaskSchema> tasks;
  std::vector<ActionSchema> actions;
  std::vector<MethodSchema> methods;
  std::vector<Subtask> initial_network;  // over the slots of the synthetic method, or ground
  Formula goal;
  bool has_goal = false;
  std::uint32_t goal_slots = 0;
  std::vector<std::uint32_t> goal_slot_types;
  std::uint32_t top_task = kNone;  // the synthetic task of an :htn with parameters

  // Ground tasks, interned.
  std::vector<std::uint32_t> ground_task;
  std::vector<std::uint32_t> ground_offset;
  std::vector<std::uint32_t> ground_args;
  std::vector<std::uint64_t> ground_key;
  std::vector<std::uint32_t> ground_table{std::vector<std::uint32_t>(1 << 12, kNone)};

  struct GroundAction {
    bool ready = false;
    bool impossible = false;
    std::vector<std::uint64_t> positive, negative, add, remove;
  };
  std::vector<std::int32_t> ground_action_index;
  std::vector<GroundAction> ground_actions;

  bool in_type(std::uint32_t type, std::uint32_t object) const { return position_in_type[type][object] >= 0; }

  // Compile ---------------------------------------------------------------------------------------

  // Compiles; `budget`, when given, is polled in the long loops and may throw Interrupted.
  CompiledProblem(const Domain& domain, const Problem& problem, Budget* budget = nullptr);
  Budget* budget = nullptr;  // while compiling only
  void poll() {
    if (budget != nullptr) budget->poll();
  }

  // Collects the top-level literals of `f`; false when `f` has other parts.
  static bool top_literals(const Formula& f, std::vector<Literal>& out);

  static bool simple(const EffectNode& e);

  void mark_changed(const EffectNode& e);

  // A method is recursive when its subtasks can reach its own task.
  void mark_recursive_methods();

  void order_methods();

  // Pull-up -----------------------------------------------------------------------------------------

  // The objects an argument of a schema can stand for.
  std::vector<bool> domain_of(const Arg& a, const std::vector<std::uint32_t>& slot_types) const;

  void add_changes(const EffectNode& e, const ActionSchema& a, Changes& changes) const;

  static bool merge(Changes& into, const Changes& from);

  // Per task, what the actions under it may change.
  std::vector<Changes> task_changes() const;

  enum class Change : std::uint8_t { never, maybe };

  // Whether actions summarised by `changes` may change an atom of `literal`, whose arguments range
  // over `slot_types`; `changeable` receives the per-argument object sets when they may.
  Change may_change(const Literal& literal, const std::vector<std::uint32_t>& slot_types,
                    const Changes& changes, std::vector<std::vector<bool>>* changeable) const;

  // A literal of `necessary` in the slots of method `m`, whose subtask passes `args`; existential slots
  // become new slots of `m` (their numbers in `fresh`).
  Literal rename(const Literal& l, const std::vector<Arg>& args,
                 std::map<std::uint32_t, std::uint32_t>& fresh, const Necessary& necessary, MethodSchema& m,
                 bool& has_fresh) const;

  // Recomputes the pulled-up literals of `m` from the necessary literals of its subtasks.
  void pull_into(MethodSchema& m, const std::vector<Necessary>& necessary,
                 const std::vector<Changes>& changes);

  // The necessary literals of method `m` as seen from its task, or nothing when its head is not simple.
  std::optional<Necessary> necessary_of(const MethodSchema& m, std::size_t arity) const;

  void pull_up();

  // The order in which a method's literals bind its slots, fixed once: literals with most bound
  // arguments first, checks as soon as their slots are bound, parameters nothing binds enumerated last.
  std::vector<MatchStep> plan_match(const MethodSchema& m, const std::vector<Literal>& literals,
                                    const std::vector<Filter>& filters) const;

  // Ground atoms and tasks --------------------------------------------------------------------------

  std::uint64_t atom_index(std::uint32_t predicate, const std::uint32_t* objects) const;

  std::uint64_t atom_index(const Atom& atom, const std::vector<std::uint32_t>& binding) const;

  std::uint64_t ground_hash(std::uint32_t task, const std::uint32_t* args, std::size_t n) const;

  // The ground task (task, args), created on first use.
  std::uint32_t intern(std::uint32_t task, const std::uint32_t* args);

  const std::uint32_t* args_of(std::uint32_t g) const { return ground_args.data() + ground_offset[g]; }

  // The ground subtask `s` under `binding`, or kNone when an argument does not have the task's type.
  std::uint32_t ground_subtask(const Subtask& s, const std::vector<std::uint32_t>& binding);
};

}  // namespace interrap::planner::detail
