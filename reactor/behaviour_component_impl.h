#pragma once
// The state of the behaviour-based component and the declarations of its phases (private to reactor/).
// One file per phase defines them: reactor/activation_index.cpp (which patterns a change concerns, and
// activation by condition), reactor/instance_lifecycle.cpp (instances created, guarded and ended),
// reactor/interpreter.cpp (stepwise execution of pattern bodies with saved frames) and
// reactor/behaviour_component.cpp (the control cycle, section 4.3).

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "kb/printer.h"
#include "reactor/activation_index.h"
#include "reactor/behaviour_component.h"

namespace interrap::reactor {
namespace detail {

// One level of a pattern's execution frame: a position in a program.
struct Frame {
  const Program* program = nullptr;
  std::uint32_t index = 0;          // next statement
  std::uint32_t sub = 0;            // next call of a sequential activate at `index`
  const Statement* loop = nullptr;  // the while statement whose body this is
  bool block = false;               // a user block { ... }
};

// A pattern instance: a slot of the component's pool, free while its id is 0.
struct Instance {
  std::uint64_t id = 0;  // 0: free slot
  std::int32_t pattern = -1;
  kb::Term call;  // pattern(args)
  kb::Bindings bindings;
  std::int32_t parent = -1;
  std::vector<std::int32_t> children;
  std::vector<Frame> frames;
  std::uint32_t block_depth = 0;
  std::uint32_t waiting = 0;  // activation requests and children not yet ended
  bool handler = false;       // enabled by an exception of the parent
  bool body_done = false;
  bool started = false;
  bool guards_fresh = true;
  bool monitor_ok = true;
  std::vector<std::uint8_t> exception_state;
  std::uint64_t activated_cycle = 0;
  std::uint64_t last_run_cycle = 0;
  std::uint64_t cycles_run = 0;  // cycles its body executed: the resources it consumed (selection.h)
  std::optional<std::uint64_t> request;
};

// An activation request (ACT-REQ) waiting for the next cycle.
struct Request {
  std::int32_t pattern = -1;
  kb::Term call;
  std::int32_t parent = -1;
  std::uint64_t parent_id = 0;
  bool handler = false;
  std::optional<std::uint64_t> request;
};

}  // namespace detail

struct BehaviourComponent::Impl {
  using Frame = detail::Frame;
  using Instance = detail::Instance;
  using Request = detail::Request;
  using KeyedAtom = detail::KeyedAtom;
  using Readers = detail::Readers;
  using DeltaAtom = detail::DeltaAtom;
  using ActivationPlan = detail::ActivationPlan;

  Impl(BehaviourComponent& owner, const PatternLibrary& library, kb::BehaviourView view, WorldInterface& wif,
       BehaviourOptions options)
      : owner(owner), library(library), world(view.world()), wif(wif), options(std::move(options)) {
    index_patterns();
  }

  BehaviourComponent& owner;
  const PatternLibrary& library;
  kb::FactBase& world;
  WorldInterface& wif;
  BehaviourOptions options;

  std::vector<Instance> pool;
  std::vector<std::int32_t> free_slots;
  std::vector<std::int32_t> active;  // slots in activation order
  std::uint64_t next_id = 1;

  std::size_t indexed = 0;                    // library patterns indexed so far
  std::uint64_t seen_library_version = 0;     // PatternLibrary::version() at the last indexing
  std::vector<std::int32_t> forgotten_slots;  // forgotten (or retired) slots, to index when refilled
  std::vector<Request> pending;               // ACT-REQ for the next cycle
  std::vector<kb::Term> posted;               // messages from the upper layers for the next cycle
  std::vector<kb::Term> received;             // messages from the WIF this cycle, for the upper layers
  std::vector<kb::Term> delivered_messages;   // msg(activate(...)) facts asserted this cycle

  std::vector<PlannerCall> planner_calls;
  std::uint64_t reactor_successes = 0;
  std::vector<RequestOutcome> request_outcomes;
  std::vector<RuntimeError> runtime_errors;

  // Indexes: which patterns read which predicate. A flat open-addressing map from a predicate to its
  // entry in `readers`: the journal scan looks every change up, and a node-based map costs a
  // division and a pointer chase per change.
  std::vector<Readers> readers;
  std::vector<std::pair<std::uint64_t, std::int32_t>> reader_slots;  // predicate -> index, -1 free
  std::vector<std::int32_t> touched_readers;                         // entries with new facts this cycle

  std::int32_t find_readers(std::uint64_t predicate) const {
    if (reader_slots.empty()) return -1;
    const std::size_t mask = reader_slots.size() - 1;
    for (std::size_t i = kb::PredicateKeyHash{}(unpack(predicate)) & mask;; i = (i + 1) & mask) {
      if (reader_slots[i].second < 0) return -1;
      if (reader_slots[i].first == predicate) return reader_slots[i].second;
    }
  }
  static kb::PredicateKey unpack(std::uint64_t packed) {
    return kb::PredicateKey{kb::Symbol::from_id(static_cast<std::uint32_t>(packed >> 32)),
                            static_cast<std::uint32_t>(packed)};
  }
  // find_readers by a journal change's relation index: an array read, looked up by hash only the
  // first time a relation shows up (kUnknownReaders), and forgotten when a predicate gains readers.
  static constexpr std::int32_t kUnknownReaders = -2;
  std::vector<std::int32_t> readers_by_relation;
  std::int32_t readers_of_relation(std::uint32_t relation, std::uint64_t predicate) {
    if (relation >= readers_by_relation.size()) readers_by_relation.resize(relation + 1, kUnknownReaders);
    std::int32_t& r = readers_by_relation[relation];
    if (r == kUnknownReaders) r = find_readers(predicate);
    return r;
  }
  Readers& readers_for(std::uint64_t predicate);
  void place_readers(std::uint64_t predicate, std::int32_t index);

  std::vector<std::int32_t> activation_constant;  // given activation conditions that read no predicate
  std::vector<std::uint64_t> guard_dirty;         // per pattern: cycle in which a guard predicate changed
  std::vector<std::int32_t> recheck;  // patterns whose instance ended: their activation may hold again
  std::vector<std::vector<std::int32_t>> instances_of;  // per pattern: active slots

  std::vector<ActivationPlan> plans;
  // The arguments of the facts asserted since the last cycle whose predicates delta atoms read,
  // copied out of the journal (which the cycle clears before it evaluates anything); Readers::new_facts
  // points into it.
  std::vector<kb::Term> new_fact_terms;
  std::vector<std::pair<std::int32_t, std::int32_t>> touched_atoms;  // keyed atoms given facts this cycle
  std::vector<std::uint8_t> evaluation_mode;  // per pattern, scratch: 0 none, 1 whole, 2 delta

  std::unordered_map<std::uint32_t, kb::Term> status_of;  // name symbol id -> current return_status value

  // (instance id, exception index) of the exception actions running now, innermost last.
  std::vector<std::pair<std::uint64_t, std::size_t>> running_exceptions;
  // The values the DoS evaluation unbinds, to give back afterwards.
  std::vector<kb::Term> saved_for_dos;

  // Scratch storage reused every cycle, so that a steady cycle allocates nothing.
  kb::Bindings scratch;
  kb::Bindings activation_bindings, activation_start;
  std::vector<kb::Term> activation_starts;
  std::vector<std::int32_t> candidate_patterns;
  std::vector<std::uint64_t> candidate_bits;
  std::vector<std::pair<std::int32_t, std::uint64_t>> guard_order;
  std::vector<SelectionCandidate> selection_candidates;
  std::vector<std::int32_t> selection_slots;

  kb::Symbol return_status = kb::Symbol::intern("return_status");
  kb::Symbol msg = kb::Symbol::intern("msg");
  kb::Symbol activate = kb::Symbol::intern("activate");
  kb::Term aborted_term = kb::Term::symbol("aborted");
  std::array<kb::Term, 3> status_terms{kb::Term::symbol("running"), kb::Term::symbol("success"),
                                       kb::Term::symbol("failure")};

  // Per-cycle trace material, filled only when tracing.
  bool tracing = false;
  std::vector<std::string> trace_activated, trace_ended, trace_guards, trace_wif, trace_calls, trace_errors;

  // What the last cycle selected and executed.
  kb::Term last_selected_call;
  std::uint64_t last_selected_id = 0;
  std::int32_t last_pattern = -1;
  const Statement* last_statement = nullptr;
  std::uint32_t last_sub = 0;

  // The library's patterns by index. The library keeps them in a deque, which never moves an element
  // it holds but costs a division to index; the hot paths read them through this table instead.
  std::vector<const Pattern*> pattern_table;

  std::uint64_t cycle() const { return owner.cycle_; }
  const Pattern& pattern_at(std::int32_t index) const {
    return *pattern_table[static_cast<std::size_t>(index)];
  }
  const Pattern& pattern_of(const Instance& i) const { return pattern_at(i.pattern); }

  // --- the activation index (reactor/activation_index.cpp) -------------------------------------------

  // Indexes the patterns added to the library since the last call (all of them the first time): the
  // library may grow while the agent runs, when the PBC adds the patterns it compiled.
  void index_patterns();

  // Lists pattern i among the readers of the predicates its conditions read, in library order.
  static void insert_sorted(std::vector<std::int32_t>& v, std::int32_t i);

  void index_pattern(std::size_t i);

  // Forgets the named patterns before their library retires them (BehaviourComponent::forget_patterns):
  // ends their instances as aborted, drops their pending requests, their status facts and every index
  // entry, and frees their plans; the slots are indexed again when the library fills them.
  std::size_t forget(std::span<const kb::Symbol> names);

  void build_plan(std::size_t pattern, const std::vector<kb::PredicateKey>& reads);

  // Root activation by activation conditions (the first set of the paper's delta).
  // Enumerates the solutions of a pattern's activation condition: all of them, or with `delta` only
  // those that use a fact asserted since the last cycle.
  template <typename Visit>
  void activation_solutions(std::int32_t pattern, bool delta, kb::Bindings& b, Visit&& visit);

  void activate_by_condition(std::int32_t pattern, bool delta);

  void prefetch_plan(std::int32_t p) const;
  void prefetch_atoms(std::int32_t p) const;

  // The patterns whose activation conditions the changes since the last cycle concern, into
  // candidate_patterns (evaluation_mode says whole or delta); marks the guards they make dirty.
  void mark_candidates();
  // Evaluates the activation conditions of candidate_patterns, in library order, and starts the
  // instances they call for.
  void activate_candidates();

  // --- the interpreter (reactor/interpreter.cpp) -----------------------------------------------------

  bool holds(const Condition& c, kb::Bindings& b);

  // Solves a condition and keeps its bindings (if/while, exception conditions).
  bool solve(const Condition& c, kb::Bindings& b);

  // Executes one primitive instruction; returns false when the instance ended because of it.
  bool execute_primitive(std::int32_t slot, const Statement& s, Frame& frame, bool atomic, bool in_cleanup);

  enum class StepEnd { primitive, finished, ended, limit };

  // Runs frames until a primitive instruction outside a block ends the step, the program finishes,
  // the instance ends, or the instruction limit is hit. `atomic` programs (clean-ups, exception
  // actions) run as one block.
  StepEnd run_frames(std::int32_t slot, std::vector<Frame>& frames, std::uint32_t& block_depth, bool atomic,
                     bool in_cleanup);

  // The instruction that ended the last step, as source text: one call of a sequential activate.
  std::string last_instruction_text() const;

  std::string last_position_text() const;

  void run_atomic(std::int32_t slot, const Program& program, bool in_cleanup);

  void execute_pattern(std::int32_t slot);

  // --- instances (reactor/instance_lifecycle.cpp) ----------------------------------------------------

  void set_status(kb::Symbol name, const kb::Term& value);

  void set_status(kb::Symbol name, ActionStatus s);

  std::int32_t allocate();

  // Creates an instance whose bindings are `bindings` (arguments in slots 0..arity-1).
  std::int32_t create(std::int32_t pattern, const kb::Bindings& bindings, std::int32_t parent, bool handler,
                      std::optional<std::uint64_t> request);

  void remove_from(std::vector<std::int32_t>& v, std::int32_t slot);

  void end_instance(std::int32_t slot, Outcome outcome, std::string_view reason);

  // A child (or an activation request that could not start) ended; the parent learns of it.
  void child_ended(std::int32_t parent_slot, Outcome outcome, bool was_handler, kb::Symbol child);

  // Runs the first exception of the instance whose condition holds now; true when one did. An
  // exception whose action is running (and failed in it) does not handle that failure again.
  bool handle_failure(std::int32_t slot);

  void fire_exception(std::int32_t slot, std::size_t e);

  void queue_request(std::int32_t pattern, const kb::Term& call, std::int32_t parent, bool handler,
                     std::optional<std::uint64_t> request);

  void start_requested(const Request& r);

  void collect_depth_first(std::int32_t slot, std::vector<std::pair<std::int32_t, std::uint64_t>>& out);

  void guard_fired(std::int32_t slot, std::string_view guard);

  void check_guards(std::int32_t slot);

  // A pattern whose body is done ends once the patterns it activated have ended.
  void finish_waiting_bodies();

  // --- the control cycle (reactor/behaviour_component.cpp) -------------------------------------------

  std::string display(const Instance& i) const { return kb::to_string(i.call) + "#" + std::to_string(i.id); }
  std::string last_selected_text() const;

  // update_state: activation requests become msg(activate(...)) facts of this cycle.
  void deliver_messages(std::vector<Request>& requests);

  void runtime_error(const std::string& file, SourcePosition at, std::string message);

  // det_active_pob: the guards of the active instances, then the requests of the last cycle, then
  // the activation conditions the changes concern.
  void determine_active_patterns(const std::vector<Request>& requests);

  void select_and_execute();

  // The DoS only reads the world: the variables it binds afresh (those no earlier part of the pattern
  // binds) are unbound for it and given back their values afterwards, because the body may hold its
  // own values in them (`while my_pos(X, Y) do ...` beside `:dos my_pos(X, Y) => ...`).
  // A step that has neither :dos nor :post serves its parent's goal (a walk_ahead of a goto_landmark):
  // its DoS is that of its nearest ancestor with one, 0 when none has.
  double degree_of_satisfaction(std::int32_t slot);

  double unbound_degree_of_satisfaction(Instance& inst, const Pattern& p);

  void run_cycle();

  void write_trace();
};

}  // namespace interrap::reactor
