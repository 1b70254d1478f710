#include "planner/htn_planner.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <functional>
#include <map>
#include <new>
#include <optional>
#include <random>
#include <set>
#include <unordered_map>
#include <vector>

#include "planner/htn_model.h"

namespace interrap::planner {

std::string_view PlanStatus::name() const {
  switch (code_) {
    case solved:
      return "solved";
    case no_plan_exists:
      return "no plan exists";
    case timeout:
      return "timeout";
    case node_limit:
      return "node limit";
    case too_large:
      return "too large";
    case memory_limit:
      return "memory limit";
  }
  return "no plan exists";
}

namespace {

using namespace detail;

// kClockInterval: the clock is read once per this many nodes. A node costs about a microsecond, a read
// of the clock some tens of nanoseconds; a node that grounds a method with thousands of bindings can
// cost a millisecond, and then the limit is overshot by a few.
constexpr std::uint64_t kClockInterval = 16;
// kMemoryInterval: the resident memory is read once per this many nodes (a read costs microseconds).
constexpr std::uint64_t kMemoryInterval = 1 << 14;

// An insert-only set of 64-bit hashes with open addressing.
class HashSet {
 public:
  HashSet() : table_(1 << 10, 0) {}
  // Checked before the table doubles, the largest single allocation of a search.
  void set_budget(const Budget* budget) { budget_ = budget; }
  // True when `key` was not in the set.
  bool insert(std::uint64_t key) {
    if (key == 0) key = 1;
    if (2 * (size_ + 1) > table_.size()) grow();
    std::size_t mask = table_.size() - 1;
    for (std::size_t i = key & mask;; i = (i + 1) & mask) {
      if (table_[i] == key) return false;
      if (table_[i] == 0) {
        table_[i] = key;
        ++size_;
        return true;
      }
    }
  }
  // True when `key` is not in the set; does not insert it.
  bool lacks(std::uint64_t key) const {
    if (key == 0) key = 1;
    const std::size_t mask = table_.size() - 1;
    for (std::size_t i = key & mask;; i = (i + 1) & mask) {
      if (table_[i] == key) return false;
      if (table_[i] == 0) return true;
    }
  }
  // Empties the set; a large table is given back rather than zeroed (a randomized search restarts every
  // few thousand nodes, and zeroing megabytes each time cost more than the nodes).
  void clear() {
    if (table_.size() > (1U << 14)) {
      std::vector<std::uint64_t>(1 << 10, 0).swap(table_);
    } else {
      std::fill(table_.begin(), table_.end(), 0);
    }
    size_ = 0;
  }
  std::size_t size() const { return size_; }

 private:
  void grow() {
    // Small tables are not worth reading /proc for (tens of microseconds a read).
    if (budget_ != nullptr && table_.size() >= (1U << 17))
      budget_->check_memory(table_.size() * 2 * sizeof(std::uint64_t));
    if (budget_ != nullptr) budget_->check_time();
    std::vector<std::uint64_t> old(table_.size() * 2, 0);
    old.swap(table_);
    const std::size_t mask = table_.size() - 1;
    // Rehashing 16 million keys takes a second on a busy machine: the clock is read as it goes (a
    // timeout leaves the table unusable, but the search ends with it).
    std::size_t moved = 0;
    for (std::uint64_t key : old) {
      if (key == 0) continue;
      if (budget_ != nullptr && (++moved & 0xFFFFU) == 0) budget_->check_time();
      std::size_t i = key & mask;
      while (table_[i] != 0)
        i = (i + 1) & mask;
      table_[i] = key;
    }
  }
  std::vector<std::uint64_t> table_;
  std::size_t size_ = 0;
  const Budget* budget_ = nullptr;
};

// The search ------------------------------------------------------------------------------------------

class Search {
 public:
  using Model = detail::CompiledProblem;

  Search(Model& model, const PlannerOptions& options, Budget& budget)
      : m_(model), limits_(options), budget_(budget) {
    visited_.set_budget(&budget_);
    failed_.set_budget(&budget_);
    failed_in_context_.set_budget(&budget_);
  }

  // A randomized search: the options of every node are shuffled with `seed`, and the search restarts
  // (a new round with a new order) after a Luby sequence of node budgets (Luby, Sinclair, Zuckerman:
  // "Optimal Speedup of Las Vegas Algorithms", 1993). Without it, the systematic search.
  void randomize(std::uint64_t seed) {
    rng_.emplace(seed);
    restart_end_ = kRestartBase;
  }

  // Nodes of every search that shares `total` count against the node limit.
  void share_node_count(std::uint64_t* total) { total_ = total; }

  // Searches on for at most `slice` more nodes: nothing while no answer is known, else how it ended
  // (then result() holds it).
  std::optional<PlanStatus::Code> step(std::uint64_t slice) {
    const std::uint64_t stop = slice > UINT64_MAX - nodes_ ? UINT64_MAX : nodes_ + slice;
    while (true) {
      Step outcome = Step::ended;
      PlanStatus::Code code = PlanStatus::no_plan_exists;
      try {
        if (!in_round_) {
          in_round_ = true;
          if (!begin_round(next_bound_)) return finish(PlanStatus::no_plan_exists);
        }
        outcome = advance(stop, code);
      } catch (const Interrupted& limit) {
        code = limit.code;  // a limit reached inside a node: the search is abandoned where it stands
      }
      if (outcome == Step::sliced) return std::nullopt;
      in_round_ = false;
      if (outcome == Step::restart) {
        ++restarts_;
        rng_->seed(mix(restarts_ + 0x2545f4914f6cdd1dULL));
        restart_end_ = nodes_ + kRestartBase * luby(restarts_ + 1);
        continue;
      }
      result_.statistics.recursion_bound = next_bound_;
      result_.statistics.recursion_prunes = recursion_prunes_;
      result_.statistics.unresolved_prunes = harmful_prunes_;
      if (code != PlanStatus::no_plan_exists || harmful_prunes_ == 0) return finish(code);
      ++next_bound_;
    }
  }

  PlanResult run() {
    step(UINT64_MAX);
    return std::move(result_);
  }

  // The answer once step() has given one; taken, not copied (a plan may have 10^6 entries).
  PlanResult take_result() { return std::move(result_); }

 private:
  struct Entry {
    std::uint32_t ground;
    std::uint32_t instance;
  };
  struct Option {
    std::uint32_t method;
    std::uint32_t begin;  // children in option_children_
    std::uint32_t count;
  };
  struct TrailEntry {
    std::uint32_t instance;
    std::uint32_t ground;
    std::uint32_t method;  // kNone for an action
    std::uint32_t first_child;
    std::uint32_t child_count;
  };
  struct Frame {
    Entry task;
    bool primitive = false;
    std::uint32_t options_begin = 0, options_end = 0, next_option = 0;
    std::uint32_t children_mark = 0;
    std::uint32_t network_size = 0;  // after the task was taken off
    std::uint32_t state_log_size = 0;
    std::uint32_t trail_size = 0;
    std::uint32_t next_instance = 0;
    std::uint32_t context_size = 0;
    std::uint32_t context_start = 0;
    std::uint64_t state_hash = 0, network_hash = 0, context_hash = 0;
    std::uint64_t progress = 0, duplicates = 0;  // the counters when the frame was made
    std::uint32_t pruned_references = 0;         // recursion prunes of a repetition of this task
    std::uint32_t lowest_reference = kNone;      // the oldest frame a prune below this one repeated
  };
  struct ContextEntry {
    std::uint32_t ground;
    std::uint32_t frame;
  };

  bool test(std::uint64_t atom) const { return (state_[atom >> 6] >> (atom & 63)) & 1U; }
  void flip(std::uint64_t atom) {
    state_[atom >> 6] ^= std::uint64_t{1} << (atom & 63);
    state_hash_ ^= mix(atom ^ 0x2545f4914f6cdd1dULL);
    state_log_.push_back(atom);
  }
  std::uint64_t entry_hash(std::uint32_t ground, std::size_t position) const {
    return mix(m_.ground_key[ground] + position * 0x9e3779b97f4a7c15ULL);
  }
  void push_task(Entry e) {
    network_hash_ += entry_hash(e.ground, network_.size());
    network_.push_back(e);
  }
  Entry pop_task() {
    Entry e = network_.back();
    network_.pop_back();
    network_hash_ -= entry_hash(e.ground, network_.size());
    return e;
  }

  // Formulas ----------------------------------------------------------------------------------------

  bool holds(const Formula& f, std::vector<std::uint32_t>& b) const {
    switch (f.kind) {
      case Condition::Kind::atom: {
        const std::uint64_t a = m_.atom_index(f.atom, b);
        return a != kNoAtom && test(a);
      }
      case Condition::Kind::equality:
        return value(f.left, b) == value(f.right, b);
      case Condition::Kind::negation:
        return !holds(f.children[0], b);
      case Condition::Kind::conjunction:
        for (const auto& c : f.children) {
          if (!holds(c, b)) return false;
        }
        return true;
      case Condition::Kind::disjunction:
        for (const auto& c : f.children) {
          if (holds(c, b)) return true;
        }
        return false;
      case Condition::Kind::implication:
        return !holds(f.children[0], b) || holds(f.children[1], b);
      case Condition::Kind::universal:
        return quantified(f, 0, b, true);
      case Condition::Kind::existential:
        return quantified(f, 0, b, false);
    }
    return false;
  }

  bool quantified(const Formula& f, std::size_t k, std::vector<std::uint32_t>& b, bool universal) const {
    budget_.poll();
    if (k == f.slots.size()) return holds(f.children[0], b);
    const std::uint32_t slot = f.slots[k];
    for (auto o : m_.type_objects[slot_types_->at(slot)]) {
      b[slot] = o;
      if (quantified(f, k + 1, b, universal) != universal) {
        b[slot] = kNone;
        return !universal;
      }
    }
    b[slot] = kNone;
    return universal;
  }

  static std::uint32_t value(const Arg& a, const std::vector<std::uint32_t>& b) {
    return a.variable ? b[a.value] : a.value;
  }

  bool literal_holds(const Literal& l, const std::vector<std::uint32_t>& b) const {
    if (l.equality) return (value(l.left, b) == value(l.right, b)) == l.positive;
    const std::uint64_t a = m_.atom_index(l.atom, b);
    return (a != kNoAtom && test(a)) == l.positive;
  }

  void collect(const EffectNode& e, std::vector<std::uint32_t>& b, std::vector<std::uint64_t>& add,
               std::vector<std::uint64_t>& remove) {
    switch (e.kind) {
      case Effect::Kind::add:
      case Effect::Kind::remove: {
        const std::uint64_t a = m_.atom_index(e.atom, b);
        if (a != kNoAtom) (e.kind == Effect::Kind::add ? add : remove).push_back(a);
        return;
      }
      case Effect::Kind::conjunction:
        for (const auto& c : e.children)
          collect(c, b, add, remove);
        return;
      case Effect::Kind::conditional:
        if (holds(e.condition[0], b)) collect(e.children[0], b, add, remove);
        return;
      case Effect::Kind::universal:
        collect_all(e, 0, b, add, remove);
        return;
    }
  }

  void collect_all(const EffectNode& e, std::size_t k, std::vector<std::uint32_t>& b,
                   std::vector<std::uint64_t>& add, std::vector<std::uint64_t>& remove) {
    budget_.poll();
    if (k == e.slots.size()) {
      collect(e.children[0], b, add, remove);
      return;
    }
    for (auto o : m_.type_objects[slot_types_->at(e.slots[k])]) {
      b[e.slots[k]] = o;
      collect_all(e, k + 1, b, add, remove);
    }
    b[e.slots[k]] = kNone;
  }

  // Actions -----------------------------------------------------------------------------------------

  // Applies the ground action `g` when its precondition holds.
  bool apply(std::uint32_t g) {
    const TaskSchema& t = m_.tasks[m_.ground_task[g]];
    const ActionSchema& a = m_.actions[t.action];
    slot_types_ = &a.slot_types;
    std::int32_t& index = m_.ground_action_index[g];
    if (index < 0) {
      index = static_cast<std::int32_t>(m_.ground_actions.size());
      m_.ground_actions.emplace_back();
    }
    Model::GroundAction& ga = m_.ground_actions[index];
    binding_.assign(a.slot_types.size(), kNone);
    std::copy(m_.args_of(g), m_.args_of(g) + a.param_count, binding_.begin());
    if (!ga.ready) {
      ga.ready = true;
      if (a.simple_precondition) {
        for (const auto& l : a.literals) {
          if (l.equality) {
            if ((value(l.left, binding_) == value(l.right, binding_)) != l.positive) ga.impossible = true;
            continue;
          }
          const std::uint64_t atom = m_.atom_index(l.atom, binding_);
          if (atom == kNoAtom) {
            if (l.positive) ga.impossible = true;
            continue;
          }
          (l.positive ? ga.positive : ga.negative).push_back(atom);
        }
      }
      if (a.simple_effect) collect(a.effect, binding_, ga.add, ga.remove);
    }
    if (ga.impossible) return false;
    if (a.simple_precondition) {
      for (auto atom : ga.positive) {
        if (!test(atom)) return false;
      }
      for (auto atom : ga.negative) {
        if (test(atom)) return false;
      }
    } else if (!holds(a.precondition, binding_)) {
      return false;
    }
    const std::vector<std::uint64_t>* add = &ga.add;
    const std::vector<std::uint64_t>* remove = &ga.remove;
    if (!a.simple_effect) {
      add_.clear();
      remove_.clear();
      collect(a.effect, binding_, add_, remove_);
      add = &add_;
      remove = &remove_;
    }
    for (auto atom : *remove) {
      if (test(atom)) flip(atom);
    }
    for (auto atom : *add) {
      if (!test(atom)) flip(atom);
    }
    return true;
  }

  // Methods -----------------------------------------------------------------------------------------

  // Adds an option for every binding of every method of the compound ground task `g`.
  void decompositions(std::uint32_t g) {
    const TaskSchema& t = m_.tasks[m_.ground_task[g]];
    // A copy: interning the subtasks may move the arguments of every ground task.
    task_args_.assign(m_.args_of(g), m_.args_of(g) + t.param_types.size());
    const std::vector<std::uint32_t>& args = task_args_;
    for (auto mi : t.methods) {
      const MethodSchema& m = m_.methods[mi];
      slot_types_ = &m.slot_types;
      binding_.assign(m.slot_types.size(), kNone);
      bool ok = true;
      for (std::size_t i = 0; i < m.head.size() && ok; ++i) {
        const Arg& a = m.head[i];
        if (!a.variable) {
          ok = a.value == args[i];
        } else if (binding_[a.value] == kNone) {
          binding_[a.value] = args[i];
          ok = m_.in_type(m.slot_types[a.value], args[i]);
        } else {
          ok = binding_[a.value] == args[i];
        }
      }
      if (!ok) continue;
      seen_.clear();
      match(m, mi, 0);
    }
  }

  void match(const MethodSchema& m, std::uint32_t mi, std::size_t step) {
    budget_.poll();  // one method may have millions of bindings
    const std::vector<MatchStep>& plan = limits_.pull_up ? m.plan : m.plain_plan;
    const std::vector<Literal>& literals = limits_.pull_up ? m.literals : m.own;
    if (step == plan.size()) {
      emit(m, mi);
      return;
    }
    const MatchStep& s = plan[step];
    switch (s.kind) {
      case MatchStep::Kind::check:
        if (literal_holds(literals[s.index], binding_)) match(m, mi, step + 1);
        return;
      case MatchStep::Kind::filter: {
        const Filter& f = m.filters[s.index];
        bool changeable = true;
        for (std::size_t i = 0; i < f.literal.atom.args.size() && changeable; ++i)
          changeable = f.changeable[i][value(f.literal.atom.args[i], binding_)];
        if (changeable || literal_holds(f.literal, binding_)) match(m, mi, step + 1);
        return;
      }
      case MatchStep::Kind::enumerate:
        for (auto o : m_.type_objects[m.slot_types[s.index]]) {
          binding_[s.index] = o;
          match(m, mi, step + 1);
        }
        binding_[s.index] = kNone;
        return;
      case MatchStep::Kind::residual:
        if (holds(m.precondition, binding_)) match(m, mi, step + 1);
        return;
      case MatchStep::Kind::match: {
        const Atom& atom = literals[s.index].atom;
        match_atom(m, mi, step, atom, 0, m_.predicates[atom.predicate].offset);
        return;
      }
    }
  }

  void match_atom(const MethodSchema& m, std::uint32_t mi, std::size_t step, const Atom& atom, std::size_t k,
                  std::uint64_t index) {
    const PredicateInfo& p = m_.predicates[atom.predicate];
    for (; k < atom.args.size(); ++k) {
      const Arg& a = atom.args[k];
      const std::uint32_t type = p.param_types[k];
      if (!a.variable || binding_[a.value] != kNone) {
        const std::int32_t position = m_.position_in_type[type][value(a, binding_)];
        if (position < 0) return;
        index += static_cast<std::uint64_t>(position) * p.strides[k];
        continue;
      }
      if (free_suffix(atom, k)) {
        scan_block(m, mi, step, atom, k, index);
        return;
      }
      const auto& objects = m_.type_objects[type];
      const std::uint32_t slot_type = m.slot_types[a.value];
      for (std::size_t position = 0; position < objects.size(); ++position) {
        if (!m_.in_type(slot_type, objects[position])) continue;
        binding_[a.value] = objects[position];
        match_atom(m, mi, step, atom, k + 1, index + position * p.strides[k]);
      }
      binding_[a.value] = kNone;
      return;
    }
    if (test(index)) match(m, mi, step + 1);
  }

  // Whether the arguments of `atom` from `k` on are distinct unbound variables.
  bool free_suffix(const Atom& atom, std::size_t k) const {
    for (std::size_t j = k; j < atom.args.size(); ++j) {
      const Arg& a = atom.args[j];
      if (!a.variable || binding_[a.value] != kNone) return false;
      for (std::size_t i = k; i < j; ++i) {
        if (atom.args[i] == a) return false;
      }
    }
    return true;
  }

  // Matches `atom`, whose arguments from `k` on are distinct unbound variables: its candidate atoms are
  // one contiguous block of the state from `index`, scanned a word at a time for the ones that hold
  // (in the order of the object by object enumeration, so the options come in the same order). With
  // 600 blocks, (on ?x ?y) costs 5,600 word reads instead of 360,000 bit tests.
  void scan_block(const MethodSchema& m, std::uint32_t mi, std::size_t step, const Atom& atom, std::size_t k,
                  std::uint64_t index) {
    const PredicateInfo& p = m_.predicates[atom.predicate];
    const std::size_t n = atom.args.size();
    for (std::size_t j = k; j < n; ++j) {
      if (m_.type_objects[p.param_types[j]].empty()) return;
    }
    const std::uint64_t lo = index;
    const std::uint64_t hi = index + m_.type_objects[p.param_types[k]].size() * p.strides[k];
    for (std::uint64_t w = lo >> 6; w <= (hi - 1) >> 6; ++w) {
      std::uint64_t bits = state_[w];
      if (w == lo >> 6) bits &= ~std::uint64_t{0} << (lo & 63);
      if (w == (hi - 1) >> 6 && (hi & 63) != 0) bits &= ~(~std::uint64_t{0} << (hi & 63));
      while (bits != 0) {
        std::uint64_t offset = w * 64 + static_cast<std::uint64_t>(__builtin_ctzll(bits)) - lo;
        bits &= bits - 1;
        bool fits = true;
        for (std::size_t j = k; j < n && fits; ++j) {
          const std::uint64_t position = offset / p.strides[j];
          offset %= p.strides[j];
          const std::uint32_t object = m_.type_objects[p.param_types[j]][position];
          const std::uint32_t slot = atom.args[j].value;
          fits = m_.in_type(m.slot_types[slot], object);
          binding_[slot] = object;
        }
        if (fits) match(m, mi, step + 1);
      }
    }
    for (std::size_t j = k; j < n; ++j)
      binding_[atom.args[j].value] = kNone;
  }

  void emit(const MethodSchema& m, std::uint32_t mi) {
    if (limits_.pull_up && m.existentials) {
      std::vector<std::uint32_t> key(binding_.begin(), binding_.begin() + m.param_count);
      if (!seen_.insert(std::move(key)).second) return;
    }
    const auto begin = static_cast<std::uint32_t>(option_children_.size());
    for (const auto& s : m.subtasks) {
      const std::uint32_t g = m_.ground_subtask(s, binding_);
      if (g == kNone) {
        option_children_.resize(begin);
        return;
      }
      option_children_.push_back(g);
    }
    options_.push_back(Option{mi, begin, static_cast<std::uint32_t>(m.subtasks.size())});
  }

  // Search ------------------------------------------------------------------------------------------

  bool limits_reached(PlanStatus::Code& code) {
    if (*total_ >= limits_.node_limit) {
      code = PlanStatus::node_limit;
      return true;
    }
    if (nodes_ % kClockInterval == 0 && budget_.timed_out()) {
      code = PlanStatus::timeout;
      return true;
    }
    if (nodes_ % kMemoryInterval == 0) budget_.check_memory(0);
    return false;
  }

  void reset() {
    state_ = m_.initial_state;
    state_hash_ = 0;
    for (std::size_t w = 0; w < state_.size(); ++w) {
      for (std::uint64_t bits = state_[w]; bits != 0; bits &= bits - 1) {
        const std::uint64_t a = w * 64 + static_cast<std::uint64_t>(__builtin_ctzll(bits));
        state_hash_ ^= mix(a ^ 0x2545f4914f6cdd1dULL);
      }
    }
    state_log_.clear();
    network_.clear();
    network_hash_ = 0;
    frames_.clear();
    options_.clear();
    option_children_.clear();
    trail_.clear();
    context_.clear();
    context_start_ = 0;
    context_hash_ = 0;
    visited_.clear();
    failed_.clear();
    failed_in_context_.clear();
    recursion_prunes_ = 0;
    harmful_prunes_ = 0;
    roots_.clear();
  }

  // kRestartBase: the node budget of the first restart of a randomized search; later ones follow the
  // Luby sequence 1 1 2 1 1 2 4 1 ... times this.
  static constexpr std::uint64_t kRestartBase = 4096;

  static std::uint64_t luby(std::uint64_t i) {  // i >= 1
    std::uint64_t k = 1;
    while ((std::uint64_t{1} << k) - 1 < i)
      ++k;
    while (true) {
      if ((std::uint64_t{1} << k) - 1 == i) return std::uint64_t{1} << (k - 1);
      i -= (std::uint64_t{1} << (k - 1)) - 1;
      k = 1;
      while ((std::uint64_t{1} << k) - 1 < i)
        ++k;
    }
  }

  enum class Step : std::uint8_t { sliced, restart, ended };

  std::optional<PlanStatus::Code> finish(PlanStatus::Code code) {
    result_.status = code;
    if (code == PlanStatus::solved) result_.plan = extract();
    result_.statistics.nodes = nodes_;
    result_.statistics.duplicates = duplicates_;
    result_.statistics.ground_atoms = m_.atom_count;
    result_.statistics.ground_tasks = m_.ground_task.size();
    return code;
  }

  // Starts one depth-first search in which a compound task recurs at most `bound` times in one state;
  // false when the initial network has no ground instance.
  bool begin_round(std::uint32_t bound) {
    reset();
    bound_ = bound;
    std::vector<std::uint32_t> empty;
    std::vector<Entry> initial;
    for (const auto& s : m_.initial_network) {
      const std::uint32_t g = m_.ground_subtask(s, empty);
      if (g == kNone) return false;
      initial.push_back(Entry{g, static_cast<std::uint32_t>(initial.size())});
    }
    next_instance_ = static_cast<std::uint32_t>(initial.size());
    for (const auto& e : initial)
      roots_.push_back(e.instance);
    for (auto it = initial.rbegin(); it != initial.rend(); ++it)
      push_task(*it);
    return true;
  }

  // Runs the current round until node number `stop`, a restart, or its end (then `code` says how).
  Step advance(std::uint64_t stop, PlanStatus::Code& code) {
    while (true) {
      if (nodes_ >= stop) return Step::sliced;
      if (rng_ && nodes_ >= restart_end_) return Step::restart;
      // Expand the current node; on failure, fall through to backtracking.
      bool advanced = false;
      ++nodes_;
      ++*total_;
      if (limits_reached(code)) return Step::ended;
      if (network_.empty()) {
        if (goal_holds()) {
          code = PlanStatus::solved;
          return Step::ended;
        }
      } else if (!visited_.insert(node_key())) {
        ++duplicates_;
      } else {
        advanced = expand(bound_);
      }
      if (!advanced && !backtrack()) {
        code = PlanStatus::no_plan_exists;
        return Step::ended;
      }
    }
  }

  std::uint64_t failure_key(std::uint64_t state_hash, std::uint32_t ground) const {
    return mix(state_hash ^ mix(m_.ground_key[ground] + 0x4f1bbcdcbfa53e0bULL));
  }

  std::uint64_t node_key() const {
    return mix(state_hash_) ^ mix(network_hash_ + 0x632be59bd9b4e019ULL) ^
           mix(context_hash_ + 0x8cb92ba72f3d8dd7ULL);
  }

  bool goal_holds() {
    if (!m_.has_goal) return true;
    slot_types_ = &m_.goal_slot_types;
    binding_.assign(m_.goal_slots, kNone);
    return holds(m_.goal, binding_);
  }

  Frame frame_for(Entry task) {
    Frame f;
    f.task = task;
    f.network_size = static_cast<std::uint32_t>(network_.size());
    f.state_log_size = static_cast<std::uint32_t>(state_log_.size());
    f.trail_size = static_cast<std::uint32_t>(trail_.size());
    f.next_instance = next_instance_;
    f.context_size = static_cast<std::uint32_t>(context_.size());
    f.context_start = context_start_;
    f.state_hash = state_hash_;
    f.network_hash = network_hash_;
    f.context_hash = context_hash_;
    f.options_begin = f.options_end = f.next_option = static_cast<std::uint32_t>(options_.size());
    f.children_mark = static_cast<std::uint32_t>(option_children_.size());
    f.progress = progress_;
    f.duplicates = duplicates_;
    return f;
  }

  // Takes the first task of the network and applies or decomposes it; false when it cannot.
  bool expand(std::uint32_t bound) {
    const Entry top = pop_task();
    Frame f = frame_for(top);
    const std::uint32_t task = m_.ground_task[top.ground];
    if (m_.tasks[task].primitive) {
      if (!apply(top.ground)) {
        push_task(top);
        return false;
      }
      f.primitive = true;
      ++progress_;
      trail_.push_back(TrailEntry{top.instance, top.ground, kNone, 0, 0});
      context_start_ = static_cast<std::uint32_t>(context_.size());
      context_hash_ = 0;
      frames_.push_back(f);
      return true;
    }
    const std::uint64_t failure = failure_key(state_hash_, top.ground);
    if (limits_.learn_failures && !failed_.lacks(failure)) {
      push_task(top);
      ++failure_hits_;
      return false;
    }
    if (limits_.learn_failures && bound == 0 && !failed_in_context_.lacks(failure)) {
      // Learnt under prunes that depended on the tasks above it: a guess that this context fails too,
      // and a prune no later frame can resolve. Only the first round guesses, so that the later ones,
      // with their growing bound, search everything but what the bound excludes.
      push_task(top);
      ++recursion_prunes_;
      ++harmful_prunes_;
      note_reference(0);
      return false;
    }
    std::uint32_t repeats = 0;
    std::uint32_t first = kNone;
    for (std::size_t i = context_start_; i < context_.size(); ++i) {
      if (context_[i].ground != top.ground) continue;
      if (repeats++ == 0) first = context_[i].frame;
    }
    if (repeats > bound) {
      ++recursion_prunes_;
      ++frames_[first].pruned_references;
      note_reference(first);
      push_task(top);
      return false;
    }
    decompositions(top.ground);
    f.options_end = static_cast<std::uint32_t>(options_.size());
    if (rng_) std::shuffle(options_.begin() + f.options_begin, options_.begin() + f.options_end, *rng_);
    if (f.options_begin == f.options_end) {
      options_.resize(f.options_begin);
      option_children_.resize(f.children_mark);
      push_task(top);
      return false;
    }
    context_.push_back(ContextEntry{top.ground, static_cast<std::uint32_t>(frames_.size())});
    context_hash_ += m_.ground_key[top.ground];
    frames_.push_back(f);
    apply_option(frames_.back());
    return true;
  }

  void apply_option(Frame& f) {
    const Option& o = options_[f.next_option++];
    const auto first = next_instance_;
    trail_.push_back(TrailEntry{f.task.instance, f.task.ground, o.method, first, o.count});
    if (o.count == 0) ++progress_;
    next_instance_ += o.count;
    for (std::uint32_t i = o.count; i-- > 0;)
      push_task(Entry{option_children_[o.begin + i], first + i});
  }

  // Undoes down to the newest frame with an option left and takes it; false when there is none.
  bool backtrack() {
    while (!frames_.empty()) {
      Frame& f = frames_.back();
      while (state_log_.size() > f.state_log_size) {
        const std::uint64_t a = state_log_.back();
        state_[a >> 6] ^= std::uint64_t{1} << (a & 63);
        state_log_.pop_back();
      }
      state_hash_ = f.state_hash;
      network_.resize(f.network_size);
      network_hash_ = f.network_hash;
      trail_.resize(f.trail_size);
      next_instance_ = f.next_instance;
      if (!f.primitive && f.next_option < f.options_end) {
        apply_option(f);
        return true;
      }
      resolve(f, static_cast<std::uint32_t>(frames_.size() - 1));
      context_.resize(f.context_size);
      context_start_ = f.context_start;
      context_hash_ = f.context_hash;
      options_.resize(f.options_begin);
      option_children_.resize(f.children_mark);
      push_task(f.task);
      frames_.pop_back();
    }
    return false;
  }

  // Records that a prune below the newest frame repeated the task of frame `frame`.
  void note_reference(std::uint32_t frame) {
    if (!frames_.empty()) frames_.back().lowest_reference = std::min(frames_.back().lowest_reference, frame);
  }

  // Judges the subtree of the exhausted frame `f`, number `index`. It is clean when it made no progress
  // (no action, no empty decomposition), met no node seen before, and every recursion prune in it
  // repeated a task of `f` or below. Then no decomposition of the task reaches an action in this state,
  // whatever precedes or follows it: the failure is learnt, and the prunes that repeated the task lost
  // nothing. A failure without progress but not clean is learnt for this context only.
  void resolve(const Frame& f, std::uint32_t index) {
    const bool quiet = progress_ == f.progress && duplicates_ == f.duplicates;
    const bool clean = quiet && (f.lowest_reference == kNone || f.lowest_reference >= index);
    if (!clean) harmful_prunes_ += f.pruned_references;
    if (limits_.learn_failures && !f.primitive && quiet) {
      if (clean) {
        failed_.insert(failure_key(f.state_hash, f.task.ground));
      } else if (bound_ == 0) {
        failed_in_context_.insert(failure_key(f.state_hash, f.task.ground));
      }
    }
    if (index > 0 && f.lowest_reference != kNone && f.lowest_reference < index) {
      frames_[index - 1].lowest_reference = std::min(frames_[index - 1].lowest_reference, f.lowest_reference);
    }
  }

  // The plan of the trail. Ids are renumbered: actions 0, 1, ... in execution order, then the compound
  // tasks in the order they were decomposed.
  Plan extract() const {
    Plan plan;
    std::unordered_map<std::uint32_t, std::uint64_t> id;
    for (const auto& t : trail_) {
      if (t.method == kNone) id.emplace(t.instance, id.size());
    }
    for (const auto& t : trail_) {
      if (t.method != kNone && !m_.methods[t.method].synthetic) id.emplace(t.instance, id.size());
    }
    auto args_text = [&](std::uint32_t g) {
      std::vector<std::string> out;
      const std::uint32_t* args = m_.args_of(g);
      for (std::size_t i = 0; i < m_.tasks[m_.ground_task[g]].param_types.size(); ++i)
        out.push_back(m_.object_names[args[i]]);
      return out;
    };
    std::vector<std::uint32_t> roots(roots_);
    for (const auto& t : trail_) {
      if (t.method == kNone) {
        plan.actions.push_back(
            PlanAction{id.at(t.instance), m_.tasks[m_.ground_task[t.ground]].name, args_text(t.ground), {}});
        continue;
      }
      const MethodSchema& method = m_.methods[t.method];
      if (method.synthetic) {
        roots.clear();
        for (std::uint32_t i = 0; i < t.child_count; ++i)
          roots.push_back(t.first_child + i);
        continue;
      }
      std::vector<std::uint64_t> children;
      for (std::uint32_t i = 0; i < t.child_count; ++i)
        children.push_back(id.at(t.first_child + i));
      plan.decompositions.push_back(PlanDecomposition{
          id.at(t.instance), m_.tasks[method.task].name, args_text(t.ground), method.name, children, {}});
    }
    for (auto r : roots)
      plan.root.push_back(id.at(r));
    return plan;
  }

  Model& m_;
  PlannerOptions limits_;
  Budget& budget_;

  std::vector<std::uint64_t> state_;
  std::uint64_t state_hash_ = 0;
  std::vector<std::uint64_t> state_log_;
  std::vector<Entry> network_;
  std::uint64_t network_hash_ = 0;
  std::vector<Frame> frames_;
  std::vector<Option> options_;
  std::vector<std::uint32_t> option_children_;
  std::vector<TrailEntry> trail_;
  std::vector<std::uint32_t> roots_;
  std::uint32_t next_instance_ = 0;
  std::vector<ContextEntry> context_;  // compound tasks decomposed since the last action
  std::uint32_t context_start_ = 0;
  std::uint64_t context_hash_ = 0;
  HashSet visited_;
  HashSet failed_;             // (state, compound task) that fail whatever surrounds them
  HashSet failed_in_context_;  // the same, learnt under a recursion prune

  std::vector<std::uint32_t> binding_;
  std::vector<std::uint32_t> task_args_;
  const std::vector<std::uint32_t>* slot_types_ = nullptr;
  std::set<std::vector<std::uint32_t>> seen_;
  std::vector<std::uint64_t> add_, remove_;

  std::uint64_t nodes_ = 0;
  std::uint64_t own_total_ = 0;
  std::uint64_t* total_ = &own_total_;  // nodes of every search interleaved with this one
  std::uint64_t duplicates_ = 0;
  bool in_round_ = false;
  std::uint32_t next_bound_ = 0;
  std::optional<std::mt19937_64> rng_;
  std::uint64_t restart_end_ = 0;
  std::uint64_t restarts_ = 0;
  PlanResult result_;
  std::uint64_t recursion_prunes_ = 0;
  std::uint64_t harmful_prunes_ = 0;
  std::uint32_t bound_ =
      0;  // of the current round  // prunes not known to lose nothing: they forbid "no plan exists"
  std::uint64_t progress_ = 0;  // actions applied and empty decompositions
  std::uint64_t failure_hits_ = 0;
};

}  // namespace

namespace {

std::chrono::steady_clock::time_point start_of(const PlannerOptions& options) {
  return options.start == std::chrono::steady_clock::time_point{} ? std::chrono::steady_clock::now()
                                                                  : options.start;
}

std::chrono::steady_clock::time_point deadline_of(const PlannerOptions& options,
                                                  std::chrono::steady_clock::time_point start) {
  const double seconds = std::min(options.time_limit_seconds, 1e9);  // a year is "no limit"
  return start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(seconds));
}

// The systematic search alone for its first kSoloNodes nodes (every Transport and Depots problem is
// solved by then), then, in turn, 2 * kSliceNodes nodes of it and kSliceNodes of a randomized one that
// restarts (on the shared domains the randomized search finds its plans early or not at all, the
// systematic one sometimes after millions of nodes). Both
// count against one node limit, so the answer depends on the node limit, never on the clock, except
// when the time limit ends the search.
constexpr std::uint64_t kSoloNodes = 200'000;
constexpr std::uint64_t kSliceNodes = 20'000;

PlanResult search(detail::CompiledProblem& model, const PlannerOptions& options, Budget& budget) {
  if (!options.restarts) return Search(model, options, budget).run();
  std::uint64_t total = 0;
  Search systematic(model, options, budget);
  systematic.share_node_count(&total);
  std::optional<PlanStatus::Code> answer = systematic.step(kSoloNodes);
  if (answer) return systematic.take_result();
  Search randomized(model, options, budget);
  randomized.share_node_count(&total);
  randomized.randomize(0x9e3779b97f4a7c15ULL);
  bool randomized_running = true;
  while (true) {
    if (randomized_running) {
      if (auto end = randomized.step(kSliceNodes)) {
        // A plan, or a limit both share; "no plan exists" from it is a proof as good as the other's.
        PlanResult result = randomized.take_result();
        if (*end != PlanStatus::timeout && *end != PlanStatus::memory_limit) {
          result.statistics.nodes = total;
          return result;
        }
        randomized_running = false;
      }
    }
    if (systematic.step(2 * kSliceNodes)) {
      PlanResult result = systematic.take_result();
      result.statistics.nodes = total;
      return result;
    }
  }
}

}  // namespace

HtnPlanner::HtnPlanner(const Domain& domain, const Problem& problem)
    : model_(std::make_unique<detail::CompiledProblem>(domain, problem)) {}

HtnPlanner::HtnPlanner(const Domain& domain, const Problem& problem, const PlannerOptions& limits) {
  const auto start = std::chrono::steady_clock::now();
  detail::Budget budget(deadline_of(limits, start_of(limits)), limits.memory_limit_bytes);
  try {
    model_ = std::make_unique<detail::CompiledProblem>(domain, problem, &budget);
  } catch (const detail::Interrupted& stop) {
    compile_status_ = stop.code;
  } catch (const std::bad_alloc&) {
    compile_status_ = PlanStatus::memory_limit;
  }
  compile_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

HtnPlanner::~HtnPlanner() = default;

PlanResult HtnPlanner::solve(const PlannerOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  PlanResult result;
  if (compile_status_ != PlanStatus::solved) {
    result.status = compile_status_;
  } else if (model_->too_large) {
    result.status = PlanStatus::too_large;
  } else {
    detail::Budget budget(
        deadline_of(options,
                    options.start == std::chrono::steady_clock::time_point{} ? start : options.start),
        options.memory_limit_bytes);
    try {
      result = search(*model_, options, budget);
    } catch (const detail::Interrupted& stop) {
      result.status = stop.code;  // while extracting the plan
    } catch (const std::bad_alloc&) {
      result = PlanResult{};
      result.status = PlanStatus::memory_limit;
    }
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  result.statistics.seconds = elapsed.count();
  return result;
}

PlanResult HtnPlanner::solve(double seconds) {
  PlannerOptions options;
  options.time_limit_seconds = seconds;
  return solve(options);
}

PlanResult solve(const Domain& domain, const Problem& problem, const PlannerOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  PlannerOptions limits = options;
  if (limits.start == std::chrono::steady_clock::time_point{}) limits.start = start;  // compiling counts
  HtnPlanner planner(domain, problem, limits);
  PlanResult result = planner.solve(limits);
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  result.statistics.seconds = elapsed.count();
  return result;
}

}  // namespace interrap::planner
