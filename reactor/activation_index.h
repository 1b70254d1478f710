#pragma once
// The activation index of the behaviour-based component (private to reactor/): which patterns read
// which predicate, and the plans that evaluate activation conditions incrementally. Used by
// reactor/behaviour_component_impl.h; the code that builds and reads it is reactor/activation_index.cpp.

#include <array>
#include <bit>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "kb/compiled_query.h"
#include "kb/formula.h"
#include "kb/term.h"

namespace interrap::reactor::detail {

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

}  // namespace interrap::reactor::detail
