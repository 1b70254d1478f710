// The activation index: indexing the library's patterns by the predicates they read, forgetting
// them, and activation by condition (semi-naive over the facts new this cycle).

#include "reactor/behaviour_component_impl.h"

#include <algorithm>
#include <bit>

namespace interrap::reactor {

namespace {

// kMaxInstancesPerActivation: one activation condition may start at most this many instances of its
// pattern in one cycle (one per distinct argument binding); more is almost surely a condition that
// forgot to bind something, and is reported instead of flooding the agent.
constexpr std::size_t kMaxInstancesPerActivation = 1000;

}  // namespace

BehaviourComponent::Impl::Readers& BehaviourComponent::Impl::readers_for(std::uint64_t predicate) {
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

void BehaviourComponent::Impl::place_readers(std::uint64_t predicate, std::int32_t index) {
  const std::size_t mask = reader_slots.size() - 1;
  std::size_t i = kb::PredicateKeyHash{}(unpack(predicate)) & mask;
  while (reader_slots[i].second >= 0)
    i = (i + 1) & mask;
  reader_slots[i] = {predicate, index};
}

void BehaviourComponent::Impl::index_patterns() {
  const std::size_t first = indexed;
  const std::size_t n = library.size();
  if (library.version() != seen_library_version) {
    // Slots this component forgot that the library has filled again: indexed as new patterns.
    seen_library_version = library.version();
    std::erase_if(forgotten_slots, [&](std::int32_t p) {
      if (static_cast<std::size_t>(p) >= first || library.retired(static_cast<std::size_t>(p))) return false;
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

void BehaviourComponent::Impl::insert_sorted(std::vector<std::int32_t>& v, std::int32_t i) {
  if (v.empty() || v.back() < i) {
    v.push_back(i);
  } else {
    v.insert(std::lower_bound(v.begin(), v.end(), i), i);
  }
}

void BehaviourComponent::Impl::index_pattern(std::size_t i) {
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

std::size_t BehaviourComponent::Impl::forget(std::span<const kb::Symbol> names) {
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

void BehaviourComponent::Impl::build_plan(std::size_t pattern, const std::vector<kb::PredicateKey>& reads) {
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
    if (std::find(elsewhere.begin(), elsewhere.end(), k) != elsewhere.end()) plan.whole.push_back(k.packed());
  }
}

template <typename Visit>
void BehaviourComponent::Impl::activation_solutions(std::int32_t pattern, bool delta, kb::Bindings& b,
                                                    Visit&& visit) {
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
      if (ok && positions[n] < r.last_retraction && !world.contains(d.atom->predicate.name, fact)) ok = false;
      if (ok && d.rest_query.solve(b, visit)) return;
      b.undo(mark);
    }
  }
}

void BehaviourComponent::Impl::activate_by_condition(std::int32_t pattern, bool delta) {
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

void BehaviourComponent::Impl::mark_candidates() {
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
      last_readers =
          r >= 0 && (readers[static_cast<std::size_t>(r)].delta || readers[static_cast<std::size_t>(r)].keyed)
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
}

void BehaviourComponent::Impl::activate_candidates() {
  std::vector<std::int32_t>& candidates = candidate_patterns;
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

void BehaviourComponent::Impl::prefetch_plan(std::int32_t p) const {
  __builtin_prefetch(&plans[static_cast<std::size_t>(p)]);
  __builtin_prefetch(pattern_table[static_cast<std::size_t>(p)]);
  __builtin_prefetch(&instances_of[static_cast<std::size_t>(p)]);
}

void BehaviourComponent::Impl::prefetch_atoms(std::int32_t p) const {
  const ActivationPlan& plan = plans[static_cast<std::size_t>(p)];
  if (!plan.atoms.empty()) {
    __builtin_prefetch(plan.atoms.data());
    __builtin_prefetch(plan.atoms.front().atom);
  }
}

}  // namespace interrap::reactor
