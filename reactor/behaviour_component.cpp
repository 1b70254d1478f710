#include "reactor/behaviour_component.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <unordered_map>

#include "kb/compiled_query.h"
#include "kb/printer.h"
#include "reactor/pattern_printer.h"

namespace interrap::reactor {

std::string_view to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::success:
      return "success";
    case Outcome::failure:
      return "failure";
    case Outcome::aborted:
      return "aborted";
  }
  return "failure";
}

namespace {

// kMaxInstancesPerActivation: one activation condition may start at most this many instances of its
// pattern in one cycle (one per distinct argument binding); more is almost surely a condition that
// forgot to bind something, and is reported instead of flooding the agent.
constexpr std::size_t kMaxInstancesPerActivation = 1000;

// One level of a pattern's execution frame: a position in a program.
struct Frame {
  const Program* program = nullptr;
  std::uint32_t index = 0;          // next statement
  std::uint32_t sub = 0;            // next call of a sequential activate at `index`
  const Statement* loop = nullptr;  // the while statement whose body this is
  bool block = false;               // a user block { ... }
};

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
  std::optional<std::uint64_t> request;
};

struct Request {
  std::int32_t pattern = -1;
  kb::Term call;
  std::int32_t parent = -1;
  std::uint64_t parent_id = 0;
  bool handler = false;
  std::optional<std::uint64_t> request;
};

}  // namespace

struct BehaviourComponent::Impl {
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
  std::vector<kb::Term> delivered_messages;   // msg(activate(...)) facts asserted this cycle

  std::vector<PlannerCall> planner_calls;
  std::uint64_t reactor_successes = 0;
  std::vector<RequestOutcome> request_outcomes;
  std::vector<RuntimeError> runtime_errors;

  // Indexes: which patterns read which predicate. A flat open-addressing map from a predicate to its
  // entry in `readers`: the journal scan looks every change up, and a node-based map costs a
  // division and a pointer chase per change.
  // A keyed atom as its key sees it: where it is, and the first few of its other ground arguments
  // (position, value), which a new fact must equal to reach it (the rest are left to unification).
  struct KeyedAtom {
    std::int32_t pattern = -1;
    std::int32_t atom = -1;  // index in plans[pattern].atoms
    std::uint32_t test_count = 0;
    std::array<std::pair<std::uint32_t, kb::Term>, 3> tests{};
    bool matches(std::span<const kb::Term> fact) const {
      for (std::uint32_t t = 0; t < test_count; ++t) {
        if (!(fact[tests[t].first] == tests[t].second)) return false;
      }
      return true;
    }
  };
  // Cache-line aligned, with what the journal scan reads and writes for every change in the first
  // line: with many predicates the entries are cold, and the scan should miss once per predicate.
  struct alignas(64) Readers {
    std::uint64_t predicate = 0;
    // The journal position + 1 of the predicate's last retraction this cycle (0: none): a fact
    // asserted before it may be gone again.
    std::uint32_t last_retraction = 0;
    bool delta = false;    // some activation condition reads it in an unkeyed delta atom
    bool keyed = false;    // some activation condition reads it in a keyed delta atom
    bool touched = false;  // listed in touched_readers
    // This cycle's facts of the predicate asserted since the last cycle, in journal order.
    std::vector<std::uint32_t> new_facts;  // offsets into new_fact_terms
    std::vector<std::uint32_t> new_fact_positions;

    std::vector<std::int32_t> guards;
    std::vector<std::int32_t> activations;
    // The keyed delta atoms reading it (those with a ground first argument), by that argument: an
    // open-addressing table of indexes into `keys`, so that a new fact reaches the conditions it can
    // match in one probe and the others never see it.
    struct Key {
      kb::Term first;
      std::vector<KeyedAtom> atoms;
    };
    std::vector<Key> keys;
    std::vector<std::int32_t> key_slots;  // -1 free
    std::int32_t find_key(const kb::Term& first) const {
      if (key_slots.empty()) return -1;
      const std::size_t mask = key_slots.size() - 1;
      for (std::size_t i = kb::TermHash{}(first)&mask;; i = (i + 1) & mask) {
        const std::int32_t k = key_slots[i];
        if (k < 0 || keys[static_cast<std::size_t>(k)].first == first) return k;
      }
    }
    Key& key_for(const kb::Term& first) {
      keyed = true;
      if (const std::int32_t k = find_key(first); k >= 0) return keys[static_cast<std::size_t>(k)];
      keys.emplace_back().first = first;
      if (keys.size() * 2 > key_slots.size()) {
        key_slots.assign(std::max<std::size_t>(16, std::bit_ceil(keys.size() * 4)), -1);
        for (std::size_t k = 0; k < keys.size(); ++k)
          place_key(static_cast<std::int32_t>(k));
      } else {
        place_key(static_cast<std::int32_t>(keys.size() - 1));
      }
      return keys.back();
    }
    void place_key(std::int32_t k) {
      const std::size_t mask = key_slots.size() - 1;
      std::size_t i = kb::TermHash{}(keys[static_cast<std::size_t>(k)].first) & mask;
      while (key_slots[i] >= 0)
        i = (i + 1) & mask;
      key_slots[i] = k;
    }
  };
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
  Readers& readers_for(std::uint64_t predicate) {
    if (const std::int32_t r = find_readers(predicate); r >= 0) return readers[static_cast<std::size_t>(r)];
    std::fill(readers_by_relation.begin(), readers_by_relation.end(), kUnknownReaders);
    readers.emplace_back().predicate = predicate;
    if ((readers.size() + 1) * 2 > reader_slots.size()) {
      reader_slots.assign(std::max<std::size_t>(16, reader_slots.size() * 2), {0, -1});
      for (std::size_t r = 0; r < readers.size(); ++r)
        place_readers(readers[r].predicate, static_cast<std::int32_t>(r));
    } else {
      place_readers(predicate, static_cast<std::int32_t>(readers.size() - 1));
    }
    return readers.back();
  }
  void place_readers(std::uint64_t predicate, std::int32_t index) {
    const std::size_t mask = reader_slots.size() - 1;
    std::size_t i = kb::PredicateKeyHash{}(unpack(predicate)) & mask;
    while (reader_slots[i].second >= 0)
      i = (i + 1) & mask;
    reader_slots[i] = {predicate, index};
  }

  std::vector<std::int32_t> activation_constant;  // given activation conditions that read no predicate
  std::vector<std::uint64_t> guard_dirty;         // per pattern: cycle in which a guard predicate changed
  std::vector<std::int32_t> recheck;  // patterns whose instance ended: their activation may hold again
  std::vector<std::vector<std::int32_t>> instances_of;  // per pattern: active slots

  // Incremental evaluation of activation conditions (semi-naive, as in deductive databases): when a
  // condition reads a predicate only in positive top-level atoms, a solution that is new this cycle
  // must use a fact asserted this cycle, so only those facts need matching; retractions cannot create
  // solutions there. A condition that reads a changed predicate anywhere else is evaluated whole.
  struct DeltaAtom {
    std::uint64_t predicate = 0;
    std::int32_t readers = -1;  // its entry in `readers`
    const kb::Formula* atom = nullptr;
    // Keyed: the first argument is ground, and the cycle hands the atom only the new facts with that
    // first argument (offsets into new_fact_terms and journal positions + 1), not all of them.
    bool keyed = false;
    std::vector<std::uint32_t> keyed_facts;
    std::vector<std::uint32_t> keyed_positions;
    std::unique_ptr<kb::Formula> rest;  // the other conjuncts, in order; on the heap, so rest_query's
                                        // pointers into it survive the plan moving
    kb::CompiledQuery rest_query;
  };
  struct ActivationPlan {
    std::vector<DeltaAtom> atoms;
    std::vector<std::uint64_t> whole;  // predicates that force a whole evaluation
    kb::CompiledQuery query;           // the whole condition
  };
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

  // Indexes the patterns added to the library since the last call (all of them the first time): the
  // library may grow while the agent runs, when the PBC adds the patterns it compiled.
  void index_patterns() {
    const std::size_t first = indexed;
    const std::size_t n = library.size();
    if (library.version() != seen_library_version) {
      // Slots this component forgot that the library has filled again: indexed as new patterns.
      seen_library_version = library.version();
      std::erase_if(forgotten_slots, [&](std::int32_t p) {
        if (static_cast<std::size_t>(p) >= first || library.retired(static_cast<std::size_t>(p)))
          return false;
        index_pattern(static_cast<std::size_t>(p));
        return true;
      });
    }
    if (n == first) return;
    indexed = n;
    guard_dirty.resize(n, 0);
    plans.resize(n);
    evaluation_mode.resize(n, 0);
    instances_of.resize(n);
    for (std::size_t i = first; i < n; ++i)
      pattern_table.push_back(&library.pattern(i));
    for (std::size_t i = first; i < n; ++i) {
      if (library.retired(i)) {
        forgotten_slots.push_back(static_cast<std::int32_t>(i));
      } else {
        index_pattern(i);
      }
    }
  }

  // Lists pattern i among the readers of the predicates its conditions read, in library order.
  static void insert_sorted(std::vector<std::int32_t>& v, std::int32_t i) {
    if (v.empty() || v.back() < i) {
      v.push_back(i);
    } else {
      v.insert(std::lower_bound(v.begin(), v.end(), i), i);
    }
  }

  void index_pattern(std::size_t i) {
    const Pattern& p = library.pattern(i);
    std::vector<kb::PredicateKey> guards;
    auto add = [&](const std::optional<Condition>& c) {
      if (c) c->formula.collect_predicates(guards);
    };
    add(p.monitor);
    add(p.holding);
    if (p.failure) p.failure->condition.formula.collect_predicates(guards);
    if (p.success) p.success->condition.formula.collect_predicates(guards);
    for (const auto& e : p.exceptions)
      e.condition.formula.collect_predicates(guards);
    for (const auto& k : guards)
      insert_sorted(readers_for(k.packed()).guards, static_cast<std::int32_t>(i));
    if (p.activation_given) {
      std::vector<kb::PredicateKey> reads;
      p.activation->formula.collect_predicates(reads);
      build_plan(i, reads);
      if (reads.empty()) insert_sorted(activation_constant, static_cast<std::int32_t>(i));
      // A predicate read only by keyed atoms reaches the pattern through their keys alone.
      const ActivationPlan& plan = plans[i];
      for (const auto& k : reads) {
        const bool through_keys =
            std::find(plan.whole.begin(), plan.whole.end(), k.packed()) == plan.whole.end() &&
            std::none_of(plan.atoms.begin(), plan.atoms.end(),
                         [&](const DeltaAtom& d) { return d.predicate == k.packed() && !d.keyed; });
        if (!through_keys) insert_sorted(readers_for(k.packed()).activations, static_cast<std::int32_t>(i));
      }
      recheck.push_back(static_cast<std::int32_t>(i));  // the first cycle evaluates every activation
    }
  }

  // Forgets the named patterns before their library retires them (BehaviourComponent::forget_patterns):
  // ends their instances as aborted, drops their pending requests, their status facts and every index
  // entry, and frees their plans; the slots are indexed again when the library fills them.
  std::size_t forget(std::span<const kb::Symbol> names) {
    index_patterns();
    std::vector<std::uint8_t> gone(indexed, 0);
    std::vector<std::int32_t> slots;
    for (const kb::Symbol name : names) {
      const std::int32_t p = library.find(name);
      if (p < 0 || static_cast<std::size_t>(p) >= indexed || gone[static_cast<std::size_t>(p)]) continue;
      gone[static_cast<std::size_t>(p)] = 1;
      slots.push_back(p);
    }
    if (slots.empty()) return 0;
    auto is_gone = [&](std::int32_t p) { return p >= 0 && gone[static_cast<std::size_t>(p)] != 0; };
    for (std::int32_t p : slots) {
      auto& instances = instances_of[static_cast<std::size_t>(p)];
      while (!instances.empty())
        end_instance(instances.back(), Outcome::aborted, "its pattern was retired");
    }
    std::erase_if(pending, [&](const Request& r) { return is_gone(r.pattern); });
    for (const auto& [p, a] : touched_atoms) {
      DeltaAtom& d = plans[static_cast<std::size_t>(p)].atoms[static_cast<std::size_t>(a)];
      d.keyed_facts.clear();
      d.keyed_positions.clear();
    }
    touched_atoms.clear();
    for (Readers& r : readers) {
      std::erase_if(r.guards, is_gone);
      std::erase_if(r.activations, is_gone);
      if (!r.keyed) continue;
      bool emptied = false;
      for (auto& k : r.keys) {
        std::erase_if(k.atoms, [&](const KeyedAtom& a) { return is_gone(a.pattern); });
        emptied = emptied || k.atoms.empty();
      }
      if (emptied) {
        // Keys no atom reads any more go, so that unique constants of ended plans do not pile up.
        std::vector<Readers::Key> keys;
        for (auto& k : r.keys) {
          if (!k.atoms.empty()) keys.push_back(std::move(k));
        }
        r.keys.clear();
        r.key_slots.clear();
        r.keyed = false;
        for (auto& k : keys)
          r.key_for(k.first).atoms = std::move(k.atoms);
        r.keyed = !r.keys.empty();
      }
    }
    std::erase_if(activation_constant, is_gone);
    std::erase_if(recheck, is_gone);
    for (std::int32_t p : slots) {
      const kb::Symbol name = pattern_at(p).name;
      if (auto it = status_of.find(name.id()); it != status_of.end()) {
        const std::array<kb::Term, 2> fact{kb::Term::symbol(name), it->second};
        world.retract_fact(return_status, fact);
        status_of.erase(it);
      }
      plans[static_cast<std::size_t>(p)] = ActivationPlan{};
      evaluation_mode[static_cast<std::size_t>(p)] = 0;
      guard_dirty[static_cast<std::size_t>(p)] = 0;
      if (last_pattern == p) {
        last_pattern = -1;
        last_statement = nullptr;
      }
      forgotten_slots.push_back(p);
    }
    return slots.size();
  }

  void build_plan(std::size_t pattern, const std::vector<kb::PredicateKey>& reads) {
    const kb::Formula& ac = library.pattern(pattern).activation->formula;
    ActivationPlan& plan = plans[pattern];
    const auto parts = ac.conjuncts();
    std::vector<kb::PredicateKey> elsewhere;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (parts[k]->kind != kb::Formula::Kind::atom || parts[k]->arguments.empty()) {
        parts[k]->collect_predicates(elsewhere);
        continue;
      }
      DeltaAtom d;
      d.predicate = parts[k]->predicate.packed();
      d.atom = parts[k];
      d.keyed = parts[k]->arguments[0].is_ground();
      std::vector<kb::Formula> rest;
      for (std::size_t m = 0; m < parts.size(); ++m) {
        if (m != k) rest.push_back(*parts[m]);
      }
      d.rest = std::make_unique<kb::Formula>(rest.empty() ? kb::Formula::truth()
                                                          : kb::Formula::conjunction(std::move(rest)));
      d.rest_query = kb::CompiledQuery(*d.rest, world);
      Readers& r = readers_for(d.predicate);
      if (d.keyed) {
        KeyedAtom keyed;
        keyed.pattern = static_cast<std::int32_t>(pattern);
        keyed.atom = static_cast<std::int32_t>(plan.atoms.size());
        const auto& arguments = parts[k]->arguments;
        for (std::uint32_t a = 1; a < arguments.size() && keyed.test_count < keyed.tests.size(); ++a) {
          if (arguments[a].is_ground()) keyed.tests[keyed.test_count++] = {a, arguments[a]};
        }
        r.key_for(arguments[0]).atoms.push_back(keyed);
      } else {
        r.delta = true;
      }
      d.readers = find_readers(d.predicate);
      plan.atoms.push_back(std::move(d));
    }
    plan.query = kb::CompiledQuery(ac, world);
    for (const auto& k : reads) {
      if (std::find(elsewhere.begin(), elsewhere.end(), k) != elsewhere.end())
        plan.whole.push_back(k.packed());
    }
  }

  std::string display(const Instance& i) const { return kb::to_string(i.call) + "#" + std::to_string(i.id); }
  std::string last_selected_text() const {
    return last_selected_id == 0 ? std::string()
                                 : kb::to_string(last_selected_call) + "#" + std::to_string(last_selected_id);
  }

  // --- conditions ---------------------------------------------------------------------------------

  bool holds(const Condition& c, kb::Bindings& b) {
    const kb::FactSource source(world);
    if (c.fresh_slots.empty()) return kb::holds(c.formula, source, b);
    // Fresh variables are existential here even if the body bound them: save, unbind, restore.
    std::array<kb::Term, 8> saved{};
    std::vector<kb::Term> saved_heap;
    kb::Term* store = saved.data();
    if (c.fresh_slots.size() > saved.size()) {
      saved_heap.resize(c.fresh_slots.size());
      store = saved_heap.data();
    }
    for (std::size_t k = 0; k < c.fresh_slots.size(); ++k) {
      store[k] = b[c.fresh_slots[k]];
      b.set(c.fresh_slots[k], kb::Term());
    }
    const bool r = kb::holds(c.formula, source, b);
    for (std::size_t k = 0; k < c.fresh_slots.size(); ++k)
      b.set(c.fresh_slots[k], store[k]);
    return r;
  }

  // Solves a condition and keeps its bindings (if/while, exception conditions).
  bool solve(const Condition& c, kb::Bindings& b) {
    for (auto s : c.fresh_slots)
      b.set(s, kb::Term());
    const bool r = kb::solve_first(c.formula, kb::FactSource(world), b);
    b.commit();
    return r;
  }

  // --- status facts -------------------------------------------------------------------------------

  void set_status(kb::Symbol name, const kb::Term& value) {
    auto [it, inserted] = status_of.try_emplace(name.id(), value);
    if (!inserted) {
      if (it->second == value) return;
      const std::array<kb::Term, 2> old{kb::Term::symbol(name), it->second};
      world.retract_fact(return_status, old);
      it->second = value;
    }
    const std::array<kb::Term, 2> fact{kb::Term::symbol(name), value};
    world.assert_fact(return_status, fact);
  }

  void set_status(kb::Symbol name, ActionStatus s) {
    set_status(name, status_terms[static_cast<std::size_t>(s)]);
  }

  // --- instances ----------------------------------------------------------------------------------

  std::int32_t allocate() {
    if (!free_slots.empty()) {
      const std::int32_t s = free_slots.back();
      free_slots.pop_back();
      return s;
    }
    pool.emplace_back();
    return static_cast<std::int32_t>(pool.size() - 1);
  }

  // Creates an instance whose bindings are `bindings` (arguments in slots 0..arity-1).
  std::int32_t create(std::int32_t pattern, const kb::Bindings& bindings, std::int32_t parent, bool handler,
                      std::optional<std::uint64_t> request) {
    const std::int32_t slot = allocate();
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    const Pattern& p = pattern_at(pattern);
    inst.id = next_id++;
    inst.pattern = pattern;
    inst.bindings.resize(p.variables.size());
    inst.bindings.reset();
    for (std::uint32_t s = 0; s < p.variables.size() && s < bindings.size(); ++s)
      inst.bindings.set(s, bindings[s]);
    inst.call = kb::Term::compound(p.name, inst.bindings.values().subspan(0, p.arity));
    inst.parent = parent;
    inst.children.clear();
    inst.frames.clear();
    if (p.body_given) inst.frames.push_back(Frame{&p.body, 0, 0, nullptr, false});
    inst.block_depth = 0;
    inst.waiting = 0;
    inst.handler = handler;
    inst.body_done = false;
    inst.started = false;
    inst.guards_fresh = true;
    inst.monitor_ok = !p.monitor.has_value() || holds(*p.monitor, inst.bindings);
    // An exception fires when its condition becomes true while the pattern is active: what already
    // holds at activation (a status left by an earlier instance) does not count.
    inst.exception_state.assign(p.exceptions.size(), 0);
    for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
      inst.exception_state[e] = holds(p.exceptions[e].condition, inst.bindings) ? 1 : 0;
    }
    inst.activated_cycle = cycle();
    inst.last_run_cycle = cycle();
    inst.request = request;
    active.push_back(slot);
    instances_of[static_cast<std::size_t>(pattern)].push_back(slot);
    if (parent >= 0) pool[static_cast<std::size_t>(parent)].children.push_back(slot);
    set_status(p.name, ActionStatus::running);
    if (tracing) trace_activated.push_back(json_string(display(pool[static_cast<std::size_t>(slot)])));
    return slot;
  }

  void remove_from(std::vector<std::int32_t>& v, std::int32_t slot) {
    auto it = std::find(v.begin(), v.end(), slot);
    if (it != v.end()) v.erase(it);
  }

  void end_instance(std::int32_t slot, Outcome outcome, std::string_view reason) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    if (inst.id == 0) return;
    const std::int32_t pattern = inst.pattern;
    const Pattern& p = pattern_at(pattern);
    // Descendants first: an ending pattern deactivates everything it started.
    const std::vector<std::int32_t> children = inst.children;
    for (std::int32_t c : children)
      end_instance(c, Outcome::aborted, "an ancestor ended");
    // Clean-up: the success slot's on success, the failure slot's on failure or abort.
    {
      Instance& me = pool[static_cast<std::size_t>(slot)];
      const GuardSlot* g = outcome == Outcome::success ? (p.success ? &*p.success : nullptr)
                                                       : (p.failure ? &*p.failure : nullptr);
      if (g != nullptr && g->has_cleanup) run_atomic(slot, g->cleanup, /*in_cleanup=*/true);
      (void)me;
    }
    Instance& me = pool[static_cast<std::size_t>(slot)];
    // An aborted pattern neither succeeded nor failed: its status says so, so that an exception
    // testing `return_status(p) = failure` does not mistake a deactivation for a failure.
    if (outcome == Outcome::aborted) {
      set_status(p.name, aborted_term);
    } else {
      set_status(p.name, outcome == Outcome::success ? ActionStatus::success : ActionStatus::failure);
    }
    if (tracing) {
      trace_ended.push_back("{\"instance\":" + json_string(display(me)) + ",\"outcome\":\"" +
                            std::string(to_string(outcome)) + "\",\"reason\":" + json_string(reason) + "}");
    }
    if (outcome == Outcome::success && p.type == PatternType::reactor) ++reactor_successes;
    if (me.request)
      request_outcomes.push_back(RequestOutcome{*me.request, me.call, outcome, std::string(reason)});
    const std::int32_t parent = me.parent;
    const bool handler = me.handler;
    const kb::Symbol name = p.name;
    me.id = 0;
    me.request.reset();
    remove_from(active, slot);
    remove_from(instances_of[static_cast<std::size_t>(pattern)], slot);
    if (parent >= 0) remove_from(pool[static_cast<std::size_t>(parent)].children, slot);
    free_slots.push_back(slot);
    if (p.activation_given) recheck.push_back(pattern);
    if (parent >= 0 && outcome != Outcome::aborted) child_ended(parent, outcome, handler, name);
  }

  // A child (or an activation request that could not start) ended; the parent learns of it.
  void child_ended(std::int32_t parent_slot, Outcome outcome, bool was_handler, kb::Symbol child) {
    Instance& parent = pool[static_cast<std::size_t>(parent_slot)];
    if (parent.id == 0) return;
    if (parent.waiting > 0) --parent.waiting;
    if (outcome == Outcome::success) return;
    if (was_handler) {
      end_instance(parent_slot, Outcome::failure,
                   "exception handler '" + std::string(child.name()) + "' failed");
      return;
    }
    if (handle_failure(parent_slot)) return;
    end_instance(parent_slot, Outcome::failure, "'" + std::string(child.name()) + "' failed");
  }

  // Runs the first exception of the instance whose condition holds now; true when one did. An
  // exception whose action is running (and failed in it) does not handle that failure again.
  bool handle_failure(std::int32_t slot) {
    const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
    for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
      Instance& inst = pool[static_cast<std::size_t>(slot)];
      if (std::find(running_exceptions.begin(), running_exceptions.end(), std::pair{inst.id, e}) !=
          running_exceptions.end())
        continue;
      if (!solve(p.exceptions[e].condition, inst.bindings)) continue;
      inst.exception_state[e] = 1;
      fire_exception(slot, e);
      return true;
    }
    return false;
  }

  void fire_exception(std::int32_t slot, std::size_t e) {
    const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
    if (tracing) {
      trace_guards.push_back("{\"instance\":" + json_string(display(pool[static_cast<std::size_t>(slot)])) +
                             ",\"guard\":\"exception\",\"index\":" + std::to_string(e) + "}");
    }
    running_exceptions.emplace_back(pool[static_cast<std::size_t>(slot)].id, e);
    run_atomic(slot, p.exceptions[e].action, /*in_cleanup=*/false);
    running_exceptions.pop_back();
  }

  // --- requests -----------------------------------------------------------------------------------

  void queue_request(std::int32_t pattern, const kb::Term& call, std::int32_t parent, bool handler,
                     std::optional<std::uint64_t> request) {
    std::uint64_t parent_id = 0;
    if (parent >= 0) {
      Instance& p = pool[static_cast<std::size_t>(parent)];
      parent_id = p.id;
      ++p.waiting;
    }
    pending.push_back(Request{pattern, call, parent, parent_id, handler, request});
  }

  // update_state: activation requests become msg(activate(...)) facts of this cycle.
  void deliver_messages(std::vector<Request>& requests) {
    for (const kb::Term& m : delivered_messages)
      world.retract_fact(msg, std::span<const kb::Term>(&m, 1));
    delivered_messages.clear();
    for (const Request& r : requests) {
      const kb::Term message = kb::Term::compound(activate, std::span<const kb::Term>(&r.call, 1));
      world.assert_fact(msg, std::span<const kb::Term>(&message, 1));
      delivered_messages.push_back(message);
    }
    // Messages from other agents arrive the same way: msg(Content) for one cycle, and so
    // do the messages of the agent's own PBC and CC.
    auto deliver = [&](const kb::Term& m) {
      world.assert_fact(msg, std::span<const kb::Term>(&m, 1));
      delivered_messages.push_back(m);
    };
    for (const kb::Term& m : wif.receive())
      deliver(m);
    for (const kb::Term& m : posted)
      deliver(m);
    posted.clear();
  }

  void start_requested(const Request& r) {
    if (r.parent >= 0) {
      const Instance& parent = pool[static_cast<std::size_t>(r.parent)];
      if (parent.id != r.parent_id) return;  // the requester ended meanwhile
    }
    const Pattern& p = pattern_at(r.pattern);
    auto args = r.call.arguments();
    if (r.parent >= 0) {
      // The pattern already runs on its own (a reactor its activation condition started): the
      // requester adopts that instance instead of starting a second one.
      for (std::int32_t s : instances_of[static_cast<std::size_t>(r.pattern)]) {
        Instance& i = pool[static_cast<std::size_t>(s)];
        if (i.parent >= 0 || i.request || !std::equal(args.begin(), args.end(), i.bindings.values().begin()))
          continue;
        i.parent = r.parent;
        i.handler = r.handler;
        pool[static_cast<std::size_t>(r.parent)].children.push_back(s);
        if (tracing)
          trace_guards.push_back("{\"instance\":" + json_string(display(i)) + ",\"guard\":\"adopted\"}");
        return;
      }
    }
    kb::Bindings b(p.variables.size());
    for (std::uint32_t i = 0; i < p.arity && i < args.size(); ++i)
      b.set(i, args[i]);
    if (kb::solve_first(p.activation->formula, kb::FactSource(world), b)) {
      create(r.pattern, b, r.parent, r.handler, r.request);
      return;
    }
    const std::string reason = "activation condition of '" + std::string(p.name.name()) + "' does not hold";
    if (tracing) {
      trace_ended.push_back("{\"instance\":" + json_string(kb::to_string(r.call)) +
                            ",\"outcome\":\"failure\",\"reason\":" + json_string(reason) + "}");
    }
    set_status(p.name, ActionStatus::failure);
    if (r.request) request_outcomes.push_back(RequestOutcome{*r.request, r.call, Outcome::failure, reason});
    if (r.parent >= 0) child_ended(r.parent, Outcome::failure, r.handler, p.name);
  }

  // Root activation by activation conditions (the first set of the paper's delta).
  // Enumerates the solutions of a pattern's activation condition: all of them, or with `delta` only
  // those that use a fact asserted since the last cycle.
  template <typename Visit>
  void activation_solutions(std::int32_t pattern, bool delta, kb::Bindings& b, Visit&& visit) {
    const ActivationPlan& plan = plans[static_cast<std::size_t>(pattern)];
    if (!delta) {
      plan.query.solve(b, visit);
      return;
    }
    for (const DeltaAtom& d : plan.atoms) {
      const Readers& r = readers[static_cast<std::size_t>(d.readers)];
      const auto& facts = d.keyed ? d.keyed_facts : r.new_facts;
      const auto& positions = d.keyed ? d.keyed_positions : r.new_fact_positions;
      for (std::size_t n = 0; n < facts.size(); ++n) {
        const std::span<const kb::Term> fact(new_fact_terms.data() + facts[n], d.atom->arguments.size());
        const std::size_t mark = b.mark();
        bool ok = true;
        // A keyed atom's first argument is the fact's already.
        for (std::size_t k = d.keyed ? 1 : 0; k < fact.size() && ok; ++k)
          ok = kb::unify(d.atom->arguments[k], fact[k], b);
        // Asserted, then retracted again? Only a retraction later in the journal can have removed it;
        // asked after matching, which most new facts fail.
        if (ok && positions[n] < r.last_retraction && !world.contains(d.atom->predicate.name, fact))
          ok = false;
        if (ok && d.rest_query.solve(b, visit)) return;
        b.undo(mark);
      }
    }
  }

  void activate_by_condition(std::int32_t pattern, bool delta) {
    const Pattern& p = pattern_at(pattern);
    if (p.arity == 0) {
      // Without arguments there is one instance at most: no need to enumerate solutions.
      if (!instances_of[static_cast<std::size_t>(pattern)].empty()) return;
      scratch.resize(p.variables.size());
      scratch.reset();
      bool found = false;
      activation_solutions(pattern, delta, scratch, [&](kb::Bindings&) { return found = true; });
      if (found) create(pattern, scratch, -1, false, std::nullopt);
      return;
    }
    // The distinct argument bindings found, each with the values of every variable (the first
    // solution's), `width` terms apiece; scratch storage reused every cycle.
    const std::size_t width = p.variables.size();
    auto& starts = activation_starts;
    starts.clear();
    std::size_t count = 0;
    bool too_many = false;
    activation_bindings.resize(p.variables.size());
    activation_bindings.reset();
    activation_solutions(pattern, delta, activation_bindings, [&](kb::Bindings& s) {
      const auto values = s.values().first(width);
      for (std::size_t k = 0; k < count; ++k) {
        if (std::equal(values.begin(), values.begin() + p.arity, starts.begin() + k * width)) return false;
      }
      if (count == kMaxInstancesPerActivation) {
        too_many = true;
        return true;
      }
      starts.insert(starts.end(), values.begin(), values.end());
      ++count;
      return false;
    });
    activation_bindings.reset();
    if (too_many) {
      runtime_error(p.file, p.activation->position(),
                    "activation condition of '" + std::string(p.name.name()) + "' has more than " +
                        std::to_string(kMaxInstancesPerActivation) +
                        " solutions in one cycle; the rest are ignored");
    }
    for (std::size_t n = 0; n < count; ++n) {
      const auto values = std::span<const kb::Term>(starts).subspan(n * width, width);
      bool exists = false;
      for (std::int32_t s : instances_of[static_cast<std::size_t>(pattern)]) {
        const Instance& i = pool[static_cast<std::size_t>(s)];
        if (std::equal(i.bindings.values().begin(), i.bindings.values().begin() + p.arity, values.begin())) {
          exists = true;
          break;
        }
      }
      if (exists) continue;
      activation_start.resize(p.variables.size());
      for (std::uint32_t k = 0; k < values.size(); ++k)
        activation_start.set(k, values[k]);
      create(pattern, activation_start, -1, false, std::nullopt);
    }
  }

  void runtime_error(const std::string& file, SourcePosition at, std::string message) {
    if (tracing) trace_errors.push_back(json_string(message));
    runtime_errors.push_back(
        RuntimeError{cycle(), kb::Diagnostic{file, at, kb::Severity::error, std::move(message)}});
  }

  // --- det_active_pob ---------------------------------------------------------------------------

  void determine_active_patterns(const std::vector<Request>& requests) {
    const std::uint64_t now = cycle();
    // What changed since the last cycle marks the patterns whose conditions must be evaluated again.
    std::vector<std::int32_t>& candidates = candidate_patterns;
    candidates.clear();
    // Patterns to recheck (an instance ended, or the first cycle) are evaluated whole; a pattern is
    // listed once, the first time it is marked, and whole evaluation wins over delta.
    auto mark = [&](std::int32_t p, std::uint8_t mode) {
      std::uint8_t& m = evaluation_mode[static_cast<std::size_t>(p)];
      if (m == 0) candidates.push_back(p);
      if (m != 1) m = mode;
    };
    for (std::int32_t p : recheck)
      mark(p, 1);
    recheck.clear();
    for (std::int32_t p : activation_constant)
      mark(p, 1);
    // The asserted facts of the predicates delta atoms read, per predicate in journal order.
    for (std::int32_t r : touched_readers) {
      Readers& entry = readers[static_cast<std::size_t>(r)];
      entry.new_facts.clear();
      entry.new_fact_positions.clear();
      entry.last_retraction = 0;
      entry.touched = false;
    }
    touched_readers.clear();
    for (const auto& [p, a] : touched_atoms) {
      DeltaAtom& d = plans[static_cast<std::size_t>(p)].atoms[static_cast<std::size_t>(a)];
      d.keyed_facts.clear();
      d.keyed_positions.clear();
    }
    touched_atoms.clear();
    new_fact_terms.clear();
    const kb::Journal& journal = world.journal();
    const auto changes = journal.changes();
    std::uint64_t last_predicate = 0;  // packs no predicate: a valid predicate has a symbol
    Readers* last_readers = nullptr;
    for (std::size_t position = 0; position < changes.size(); ++position) {
      const kb::Change& c = changes[position];
      // Perception writes a predicate's facts together, so consecutive changes mostly share one.
      if (c.predicate.packed() != last_predicate) {
        last_predicate = c.predicate.packed();
        const std::int32_t r = readers_of_relation(c.relation, last_predicate);
        last_readers = r >= 0 && (readers[static_cast<std::size_t>(r)].delta ||
                                  readers[static_cast<std::size_t>(r)].keyed)
                           ? &readers[static_cast<std::size_t>(r)]
                           : nullptr;
        if (last_readers != nullptr && !last_readers->touched) {
          last_readers->touched = true;
          touched_readers.push_back(r);
        }
      }
      if (last_readers == nullptr) continue;
      if (c.kind == kb::ChangeKind::retracted) {
        last_readers->last_retraction = static_cast<std::uint32_t>(position + 1);
        continue;
      }
      const auto args = journal.arguments(c);
      const auto offset = static_cast<std::uint32_t>(new_fact_terms.size());
      const auto at = static_cast<std::uint32_t>(position + 1);
      bool used = false;
      if (last_readers->delta) {
        last_readers->new_facts.push_back(offset);
        last_readers->new_fact_positions.push_back(at);
        used = true;
      }
      if (const std::int32_t k = last_readers->keyed ? last_readers->find_key(args[0]) : -1; k >= 0) {
        for (const KeyedAtom& keyed : last_readers->keys[static_cast<std::size_t>(k)].atoms) {
          if (!keyed.matches(args)) continue;
          DeltaAtom& d =
              plans[static_cast<std::size_t>(keyed.pattern)].atoms[static_cast<std::size_t>(keyed.atom)];
          if (d.keyed_facts.empty()) touched_atoms.emplace_back(keyed.pattern, keyed.atom);
          d.keyed_facts.push_back(offset);
          d.keyed_positions.push_back(at);
          mark(keyed.pattern, 2);
          used = true;
        }
      }
      if (used) new_fact_terms.insert(new_fact_terms.end(), args.begin(), args.end());
    }
    const auto changed = journal.changed_predicates();
    const auto changed_relations = journal.changed_relations();
    for (std::size_t n = 0; n < changed.size(); ++n) {
      const kb::PredicateKey& k = changed[n];
      const std::int32_t r = readers_of_relation(changed_relations[n], k.packed());
      if (r < 0) continue;
      const Readers& entry = readers[static_cast<std::size_t>(r)];
      for (std::int32_t p : entry.guards)
        guard_dirty[static_cast<std::size_t>(p)] = now;
      for (std::int32_t p : entry.activations) {
        const auto& whole = plans[static_cast<std::size_t>(p)].whole;
        if (std::find(whole.begin(), whole.end(), k.packed()) != whole.end()) {
          mark(p, 1);
        } else if (!entry.new_facts.empty()) {
          // Delta evaluation only finds solutions that use a new fact: without one it finds nothing.
          mark(p, 2);
        }
      }
    }
    world.begin_cycle();

    // Guards of the patterns active since an earlier cycle, parents before children, so that a
    // parent's success or failure deactivates its descendants before they are checked.
    auto& order = guard_order;
    order.clear();
    for (std::int32_t s : active) {
      if (pool[static_cast<std::size_t>(s)].parent < 0) collect_depth_first(s, order);
    }
    for (const auto& [slot, id] : order) {
      if (pool[static_cast<std::size_t>(slot)].id == id) check_guards(slot);
    }

    // Activation requests from the previous cycle, then activation conditions (the two ways into ACT).
    for (const Request& r : requests)
      start_requested(r);
    // Library order; the candidates usually arrive in it already (readers are listed in it).
    if (!std::is_sorted(candidates.begin(), candidates.end())) {
      // Many candidates come back in order faster from a scan of the marks (a word per 64 patterns
      // of the library) than from a sort; a few are sorted.
      const std::size_t words = (evaluation_mode.size() + 63) / 64;
      if (candidates.size() * 16 >= words) {
        candidate_bits.assign(words, 0);
        for (std::int32_t p : candidates)
          candidate_bits[static_cast<std::size_t>(p) / 64] |= std::uint64_t{1} << (p % 64);
        candidates.clear();
        for (std::size_t w = 0; w < words; ++w) {
          for (std::uint64_t bits = candidate_bits[w]; bits != 0; bits &= bits - 1)
            candidates.push_back(
                static_cast<std::int32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(bits))));
        }
      } else {
        std::sort(candidates.begin(), candidates.end());
      }
    }
    for (std::size_t n = 0; n < candidates.size(); ++n) {
      // With many patterns their plans are cold: ask for the next candidates' memory while this one
      // is evaluated, two levels deep (the plan and pattern, then the plan's atoms).
      if (n + 2 < candidates.size()) prefetch_plan(candidates[n + 2]);
      if (n + 1 < candidates.size()) prefetch_atoms(candidates[n + 1]);
      const std::int32_t p = candidates[n];
      std::uint8_t& mode = evaluation_mode[static_cast<std::size_t>(p)];
      activate_by_condition(p, /*delta=*/mode == 2);
      mode = 0;
    }
  }

  void prefetch_plan(std::int32_t p) const {
    __builtin_prefetch(&plans[static_cast<std::size_t>(p)]);
    __builtin_prefetch(pattern_table[static_cast<std::size_t>(p)]);
    __builtin_prefetch(&instances_of[static_cast<std::size_t>(p)]);
  }
  void prefetch_atoms(std::int32_t p) const {
    const ActivationPlan& plan = plans[static_cast<std::size_t>(p)];
    if (!plan.atoms.empty()) {
      __builtin_prefetch(plan.atoms.data());
      __builtin_prefetch(plan.atoms.front().atom);
    }
  }

  void collect_depth_first(std::int32_t slot, std::vector<std::pair<std::int32_t, std::uint64_t>>& out) {
    const Instance& i = pool[static_cast<std::size_t>(slot)];
    out.emplace_back(slot, i.id);
    for (std::int32_t c : i.children)
      collect_depth_first(c, out);
  }

  void guard_fired(std::int32_t slot, std::string_view guard) {
    if (!tracing) return;
    trace_guards.push_back("{\"instance\":" + json_string(display(pool[static_cast<std::size_t>(slot)])) +
                           ",\"guard\":\"" + std::string(guard) + "\"}");
  }

  void check_guards(std::int32_t slot) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    // Guards apply from the cycle after activation (k > j in the paper's delta).
    if (inst.activated_cycle == cycle()) return;
    if (!inst.guards_fresh && guard_dirty[static_cast<std::size_t>(inst.pattern)] != cycle()) return;
    inst.guards_fresh = false;
    const Pattern& p = pattern_of(inst);
    if (p.failure && holds(p.failure->condition, inst.bindings)) {
      guard_fired(slot, "failure");
      end_instance(slot, Outcome::failure, "failure condition holds");
      return;
    }
    if (p.success && holds(p.success->condition, inst.bindings)) {
      guard_fired(slot, "success");
      end_instance(slot, Outcome::success, "success condition holds");
      return;
    }
    if (p.holding && !holds(*p.holding, inst.bindings)) {
      guard_fired(slot, "holding");
      end_instance(slot, Outcome::failure, "holding condition no longer holds");
      return;
    }
    for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
      Instance& me = pool[static_cast<std::size_t>(slot)];
      if (me.id == 0) return;
      const bool now = holds(p.exceptions[e].condition, me.bindings);
      const bool before = me.exception_state[e] != 0;
      me.exception_state[e] = now ? 1 : 0;
      // An exception fires when its condition becomes true, not in every cycle it stays true.
      if (now && !before) {
        solve(p.exceptions[e].condition, me.bindings);
        fire_exception(slot, e);
      }
    }
    Instance& me = pool[static_cast<std::size_t>(slot)];
    if (me.id != 0 && p.monitor) me.monitor_ok = holds(*p.monitor, me.bindings);
  }

  // --- execute_pob --------------------------------------------------------------------------------

  // Executes one primitive instruction; returns false when the instance ended because of it.
  bool execute_primitive(std::int32_t slot, const Statement& s, Frame& frame, bool atomic, bool in_cleanup) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    const Pattern& p = pattern_of(inst);
    using K = Statement::Kind;
    auto ground = [&](const kb::Term& t, std::string_view what) -> std::optional<kb::Term> {
      kb::Term g = kb::substitute(t, inst.bindings);
      if (!g.is_ground()) {
        runtime_error(p.file, s.position,
                      std::string(what) + " of '" + std::string(p.name.name()) +
                          "' has an unbound variable: " + kb::to_string(g, &p.variables));
        return std::nullopt;
      }
      return g;
    };
    // A parent slot for activation requests: clean-ups run while their pattern ends, so what they
    // activate has no parent.
    const std::int32_t parent = in_cleanup ? -1 : slot;
    switch (s.kind) {
      case K::execute: {
        auto g = ground(s.term, "ex(...)");
        if (!g) {
          end_instance(slot, Outcome::failure, "runtime error");
          return false;
        }
        const ActionStatus status = wif.execute(g->functor(), g->arguments());
        if (tracing) {
          trace_wif.push_back("{\"primitive\":" + json_string(kb::to_string(*g)) + ",\"status\":\"" +
                              std::string(to_string(status)) + "\"}");
        }
        set_status(g->functor(), status);
        if (status == ActionStatus::failure && !in_cleanup) {
          // A failed primitive fails its pattern unless one of the pattern's exceptions handles it.
          if (!handle_failure(slot)) {
            end_instance(slot, Outcome::failure,
                         "primitive '" + std::string(g->functor().name()) + "' failed");
            return false;
          }
        }
        break;
      }
      case K::call_planner: {
        auto g = ground(s.term, "call(pbc, ...)");
        if (!g) {
          end_instance(slot, Outcome::failure, "runtime error");
          return false;
        }
        planner_calls.push_back(PlannerCall{inst.id, *g, cycle()});
        if (tracing) trace_calls.push_back(json_string(kb::to_string(*g)));
        break;
      }
      case K::assert_fact:
      case K::retract_fact: {
        auto g = ground(s.term, s.kind == K::assert_fact ? "assert" : "retract");
        if (!g) {
          end_instance(slot, Outcome::failure, "runtime error");
          return false;
        }
        if (s.kind == K::assert_fact) {
          world.assert_fact(*g);
        } else {
          world.retract_fact(*g);
        }
        break;
      }
      case K::activate:
      case K::activate_parallel:
      case K::enable: {
        const bool sequential = s.kind == K::activate && !atomic;
        const std::size_t first = sequential ? frame.sub : 0;
        const std::size_t last = sequential ? first + 1 : s.calls.size();
        for (std::size_t c = first; c < last; ++c) {
          const PatternCall& call = s.calls[c];
          std::vector<kb::Term> args;
          for (const auto& a : call.arguments)
            args.push_back(kb::substitute(a, inst.bindings));
          kb::Term t = kb::Term::compound(call.name, args);
          if (!t.is_ground()) {
            runtime_error(p.file, call.position,
                          "activation of '" + std::string(call.name.name()) + "' has an unbound argument");
            end_instance(slot, Outcome::failure, "runtime error");
            return false;
          }
          queue_request(call.pattern_index, t, parent, s.kind == K::enable, std::nullopt);
        }
        if (sequential && last < s.calls.size()) {
          frame.sub = static_cast<std::uint32_t>(last);
          return true;  // the same statement continues with the next pattern after this one ends
        }
        frame.sub = 0;
        break;
      }
      default:
        break;
    }
    return true;
  }

  enum class StepEnd { primitive, finished, ended, limit };

  // Runs frames until a primitive instruction outside a block ends the step, the program finishes,
  // the instance ends, or the instruction limit is hit. `atomic` programs (clean-ups, exception
  // actions) run as one block.
  StepEnd run_frames(std::int32_t slot, std::vector<Frame>& frames, std::uint32_t& block_depth, bool atomic,
                     bool in_cleanup) {
    std::uint32_t instructions = 0;
    bool block_ran_primitive = false;  // in the outermost user block being run
    const std::uint64_t id = pool[static_cast<std::size_t>(slot)].id;
    auto alive = [&] { return pool[static_cast<std::size_t>(slot)].id == id; };
    while (!frames.empty()) {
      if (++instructions > options.instruction_limit) {
        const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
        const Frame& f = frames.back();
        const SourcePosition at = f.index < f.program->statements.size()
                                      ? f.program->statements[f.index].position
                                  : f.loop != nullptr ? f.loop->position
                                                      : f.program->position;
        runtime_error(p.file, at,
                      "pattern '" + std::string(p.name.name()) + "' ran more than " +
                          std::to_string(options.instruction_limit) +
                          " instructions in one step without ending it (stopped at line " +
                          std::to_string(at.line) + ")");
        return StepEnd::limit;
      }
      Frame& f = frames.back();
      if (f.index >= f.program->statements.size()) {
        if (f.loop != nullptr) {
          Instance& inst = pool[static_cast<std::size_t>(slot)];
          if (solve(*f.loop->condition, inst.bindings)) {
            f.index = 0;
            continue;
          }
        }
        const bool closes_step = f.block && !atomic && block_depth == 1 && block_ran_primitive;
        if (f.block) --block_depth;
        frames.pop_back();
        // Section 4.3: one execution step is the next primitive instruction or a block of the
        // programmer's, so the outermost block that ran a primitive ends the step.
        if (closes_step) return StepEnd::primitive;
        continue;
      }
      const Statement& s = f.program->statements[f.index];
      using K = Statement::Kind;
      switch (s.kind) {
        case K::block:
          ++f.index;
          if (block_depth == 0) block_ran_primitive = false;
          ++block_depth;
          frames.push_back(Frame{&s.bodies[0], 0, 0, nullptr, true});
          continue;
        case K::while_loop: {
          ++f.index;
          Instance& inst = pool[static_cast<std::size_t>(slot)];
          if (solve(*s.condition, inst.bindings)) frames.push_back(Frame{&s.bodies[0], 0, 0, &s, false});
          continue;
        }
        case K::if_then_else: {
          ++f.index;
          Instance& inst = pool[static_cast<std::size_t>(slot)];
          const Program& branch = solve(*s.condition, inst.bindings) ? s.bodies[0] : s.bodies[1];
          if (!branch.empty()) frames.push_back(Frame{&branch, 0, 0, nullptr, false});
          continue;
        }
        default:
          break;
      }
      // A primitive instruction. Sequential activation keeps the frame on this statement until the
      // last pattern of its list has been activated.
      const std::size_t depth = frames.size();
      if (!atomic) {
        last_statement = &s;
        last_sub = f.sub;
      }
      block_ran_primitive = true;
      const bool ok = execute_primitive(slot, s, f, atomic || block_depth > 0, in_cleanup);
      if (!ok || !alive()) return StepEnd::ended;
      Frame& after = frames[depth - 1];
      if (after.sub == 0) ++after.index;
      if (!atomic && block_depth == 0) return StepEnd::primitive;
    }
    return StepEnd::finished;
  }

  // The instruction that ended the last step, as source text: one call of a sequential activate.
  std::string last_instruction_text() const {
    if (last_statement == nullptr) return {};
    const Pattern& p = pattern_at(last_pattern);
    if (last_statement->kind == Statement::Kind::activate && last_statement->calls.size() > 1) {
      Statement one = *last_statement;
      one.calls = {last_statement->calls[last_sub]};
      return statement_to_string(one, p.variables);
    }
    return statement_to_string(*last_statement, p.variables);
  }

  std::string last_position_text() const {
    if (last_statement == nullptr) return {};
    const Pattern& p = pattern_at(last_pattern);
    return p.file + ":" + std::to_string(last_statement->position.line) + ":" +
           std::to_string(last_statement->position.column);
  }

  void run_atomic(std::int32_t slot, const Program& program, bool in_cleanup) {
    std::vector<Frame> frames{Frame{&program, 0, 0, nullptr, true}};
    std::uint32_t depth = 1;
    const StepEnd end = run_frames(slot, frames, depth, /*atomic=*/true, in_cleanup);
    (void)end;
  }

  void execute_pattern(std::int32_t slot) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    inst.started = true;
    inst.last_run_cycle = cycle();
    const std::uint64_t id = inst.id;
    std::vector<Frame> frames = std::move(inst.frames);
    std::uint32_t depth = inst.block_depth;
    const StepEnd end = run_frames(slot, frames, depth, /*atomic=*/false, /*in_cleanup=*/false);
    Instance& me = pool[static_cast<std::size_t>(slot)];
    if (me.id != id) return;  // ended during the step
    // A pattern whose last instruction just ran is finished now, not one wasted selection later;
    // a loop's condition is the next step's business, so unwinding stops at a loop.
    while (!frames.empty() && frames.back().index >= frames.back().program->statements.size() &&
           frames.back().loop == nullptr) {
      if (frames.back().block) --depth;
      frames.pop_back();
    }
    me.frames = std::move(frames);
    me.block_depth = depth;
    if (end == StepEnd::limit) {
      me.frames.clear();
      end_instance(slot, Outcome::failure, "instruction limit");
      return;
    }
    if (me.frames.empty() && me.waiting == 0) {
      end_instance(slot, Outcome::success, "body finished");
      return;
    }
    if (me.frames.empty()) me.body_done = true;  // ends when the patterns it activated end
  }

  // A pattern whose body is done ends once the patterns it activated have ended.
  void finish_waiting_bodies() {
    for (std::size_t k = 0; k < active.size(); ++k) {
      const std::int32_t s = active[k];
      Instance& i = pool[static_cast<std::size_t>(s)];
      if (i.body_done && i.waiting == 0) {
        end_instance(s, Outcome::success, "body finished");
        k = static_cast<std::size_t>(-1);  // the list changed: start over
      }
    }
  }

  void select_and_execute() {
    auto& candidates = selection_candidates;
    auto& slots = selection_slots;
    candidates.clear();
    slots.clear();
    const bool dos = owner.selection_->needs_degree_of_satisfaction();
    for (std::int32_t s : active) {
      const Instance& i = pool[static_cast<std::size_t>(s)];
      const Pattern& p = pattern_of(i);
      if (i.waiting != 0 || !p.body_given || i.frames.empty() || !i.monitor_ok) continue;
      SelectionCandidate c;
      c.instance = i.id;
      c.pattern = i.pattern;
      c.maslow_class = p.maslow_class;
      c.cycles_waiting = cycle() - i.last_run_cycle;
      if (dos) c.dos = degree_of_satisfaction(s);
      candidates.push_back(c);
      slots.push_back(s);
    }
    last_selected_call = kb::Term();
    last_selected_id = 0;
    last_statement = nullptr;
    if (candidates.empty()) return;
    const std::size_t chosen = owner.selection_->select(candidates);
    const std::int32_t slot = slots[chosen];
    last_selected_call = pool[static_cast<std::size_t>(slot)].call;
    last_selected_id = pool[static_cast<std::size_t>(slot)].id;
    last_pattern = pool[static_cast<std::size_t>(slot)].pattern;
    execute_pattern(slot);
  }

  // The DoS only reads the world: the variables it binds afresh (those no earlier part of the pattern
  // binds) are unbound for it and given back their values afterwards, because the body may hold its
  // own values in them (`while my_pos(X, Y) do ...` beside `:dos my_pos(X, Y) => ...`).
  double degree_of_satisfaction(std::int32_t slot) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    const Pattern& p = pattern_of(inst);
    const std::vector<std::uint32_t>* fresh = nullptr;
    if (p.dos) {
      fresh = p.dos->given ? &p.dos->given->fresh_slots : &p.dos->fresh_slots;
    } else if (p.post) {
      fresh = &p.post->fresh_slots;
    }
    if (fresh == nullptr || fresh->empty()) return unbound_degree_of_satisfaction(inst, p);
    saved_for_dos.clear();
    for (auto s : *fresh) {
      saved_for_dos.push_back(inst.bindings[s]);
      inst.bindings.set(s, kb::Term());
    }
    const double value = unbound_degree_of_satisfaction(inst, p);
    for (std::size_t k = 0; k < fresh->size(); ++k)
      inst.bindings.set((*fresh)[k], saved_for_dos[k]);
    return value;
  }

  double unbound_degree_of_satisfaction(Instance& inst, const Pattern& p) {
    if (p.dos) {
      const std::size_t mark = inst.bindings.mark();
      double value = 0.0;
      bool given = true;
      if (p.dos->given) given = kb::solve_first(p.dos->given->formula, kb::FactSource(world), inst.bindings);
      if (given) {
        if (auto v = kb::evaluate_first(p.dos->value, kb::FactSource(world), inst.bindings);
            v && v->is_number()) {
          value = v->as_number();
        }
      }
      inst.bindings.undo(mark);
      return std::clamp(value, 0.0, 1.0);
    }
    if (p.post) {
      // The fraction of the post condition's conjuncts that hold (section 4.3).
      const auto parts = p.post->formula.conjuncts();
      if (parts.empty()) return 1.0;
      std::size_t satisfied = 0;
      for (const kb::Formula* f : parts) {
        if (kb::holds(*f, kb::FactSource(world), inst.bindings)) ++satisfied;
      }
      return static_cast<double>(satisfied) / static_cast<double>(parts.size());
    }
    return 0.0;
  }

  // --- the cycle ----------------------------------------------------------------------------------

  void run_cycle() {
    tracing = options.trace != nullptr;
    if (tracing) {
      trace_activated.clear();
      trace_ended.clear();
      trace_guards.clear();
      trace_wif.clear();
      trace_calls.clear();
      trace_errors.clear();
    }
    index_patterns();
    // update_state: perception, messages and the activation requests of the last cycle.
    wif.perceive(world);
    for (const auto& [name, status] : wif.poll_status())
      set_status(name, status);
    std::vector<Request> requests;
    requests.swap(pending);
    deliver_messages(requests);
    // det_active_pob
    determine_active_patterns(requests);
    // select_pattern and execute_pob
    select_and_execute();
    finish_waiting_bodies();
    if (tracing) write_trace();
  }

  void write_trace() {
    auto list = [](const std::vector<std::string>& items) {
      std::string out = "[";
      for (std::size_t i = 0; i < items.size(); ++i) {
        if (i) out += ',';
        out += items[i];
      }
      return out + "]";
    };
    std::vector<std::string> names;
    for (std::int32_t s : active)
      names.push_back(json_string(display(pool[static_cast<std::size_t>(s)])));
    std::string line =
        "{\"cycle\":" + std::to_string(cycle()) + ",\"agent\":" + json_string(options.agent) +
        ",\"active\":" + list(names) + ",\"activated\":" + list(trace_activated) +
        ",\"ended\":" + list(trace_ended) + ",\"guards\":" + list(trace_guards) +
        ",\"selected\":" + (last_selected_id == 0 ? std::string("null") : json_string(last_selected_text())) +
        ",\"instruction\":" +
        (last_statement == nullptr ? std::string("null") : json_string(last_instruction_text())) +
        ",\"at\":" + (last_statement == nullptr ? std::string("null") : json_string(last_position_text())) +
        ",\"wif\":" + list(trace_wif) + ",\"planner_calls\":" + list(trace_calls) +
        ",\"errors\":" + list(trace_errors) + "}";
    options.trace->write(line);
  }
};

BehaviourComponent::BehaviourComponent(const PatternLibrary& library, kb::BehaviourView view,
                                       WorldInterface& wif, std::unique_ptr<SelectionStrategy> selection,
                                       BehaviourOptions options)
    : selection_(selection ? std::move(selection) : std::make_unique<StaticPrioritySelection>()) {
  assert(library.checked());
  impl_ = std::make_unique<Impl>(*this, library, view, wif, std::move(options));
}

BehaviourComponent::~BehaviourComponent() = default;

void BehaviourComponent::run_cycle() {
  ++cycle_;
  impl_->run_cycle();
}

bool BehaviourComponent::request_activation(const kb::Term& call, std::uint64_t request) {
  if (!call.is_callable() || !call.is_ground()) return false;
  const std::int32_t p = impl_->library.find(call.functor());
  if (p < 0 || impl_->library.pattern(static_cast<std::size_t>(p)).arity != call.arity()) return false;
  impl_->index_patterns();
  impl_->queue_request(p, call, -1, false, request);
  return true;
}

std::size_t BehaviourComponent::forget_patterns(std::span<const kb::Symbol> names) {
  return impl_->forget(names);
}

bool BehaviourComponent::abort_request(std::uint64_t request, std::string_view reason) {
  Impl& m = *impl_;
  // Still waiting for its cycle: dropped, and reported as aborted.
  for (auto it = m.pending.begin(); it != m.pending.end(); ++it) {
    if (it->request == request) {
      m.request_outcomes.push_back(RequestOutcome{request, it->call, Outcome::aborted, std::string(reason)});
      m.pending.erase(it);
      return true;
    }
  }
  for (std::int32_t slot : m.active) {
    if (m.pool[static_cast<std::size_t>(slot)].request == request) {
      m.end_instance(slot, Outcome::aborted, reason);
      return true;
    }
  }
  return false;
}

std::uint64_t BehaviourComponent::reactor_successes() const {
  return impl_->reactor_successes;
}

void BehaviourComponent::post_message(const kb::Term& message) {
  impl_->posted.push_back(message);
}

std::vector<PlannerCall> BehaviourComponent::take_planner_calls() {
  return std::exchange(impl_->planner_calls, {});
}

std::vector<RequestOutcome> BehaviourComponent::take_request_outcomes() {
  return std::exchange(impl_->request_outcomes, {});
}

std::vector<RuntimeError> BehaviourComponent::take_runtime_errors() {
  return std::exchange(impl_->runtime_errors, {});
}

std::string BehaviourComponent::last_selected() const {
  return impl_->last_selected_text();
}
std::string BehaviourComponent::last_instruction() const {
  return impl_->last_instruction_text();
}
std::string BehaviourComponent::last_position() const {
  return impl_->last_position_text();
}

std::size_t BehaviourComponent::active_count() const {
  return impl_->active.size();
}

std::vector<ActiveInstance> BehaviourComponent::active() const {
  std::vector<ActiveInstance> out;
  for (std::int32_t s : impl_->active) {
    const Instance& i = impl_->pool[static_cast<std::size_t>(s)];
    ActiveInstance a;
    a.id = i.id;
    a.name = kb::to_string(i.call);
    a.pattern = i.pattern;
    a.parent = i.parent >= 0 ? impl_->pool[static_cast<std::size_t>(i.parent)].id : 0;
    a.suspended = i.waiting != 0;
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace interrap::reactor
