#pragma once
// A set of ground facts with the indexes the query engine and the behaviour layer need: per predicate,
// a hash of whole facts (assert, retract, contains) and a hash on the first argument (lookup); plus a
// journal of the changes since the last cycle began.

#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "kb/term.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace interrap::kb {

enum class ChangeKind : std::uint8_t { asserted, retracted };

/// One assert or retract recorded by the journal.
struct Change {
  ChangeKind kind = ChangeKind::asserted;
  PredicateKey predicate;
  std::uint32_t arguments_offset = 0;  ///< into Journal::arguments storage
  /// The index of the predicate's relation in its FactBase::relations(): stable for the base's life,
  /// so that a reader can keep what it knows about a predicate in an array instead of a hash map.
  std::uint32_t relation = 0;
  /// One half of a replace_fact (its retract, then its assert): done in place, which a reader replaying
  /// the journal elsewhere must do too to keep the facts in the same order.
  bool replaced = false;
};

/// The changes of one cycle, in the order they happened, indexed by predicate. Its cost is proportional
/// to the number of changes: clearing and scanning never touch the facts themselves.
///
/// Storage is two append-only arenas, one of changes and one of their arguments, kept from cycle to
/// cycle: a change is written in place after one capacity check for the change and its terms, and a
/// steady cycle allocates nothing.
class Journal {
 public:
  Journal() = default;
  /// The moved-from journal is empty.
  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;

  std::span<const Change> changes() const { return {changes_.get(), changes_size_}; }
  /// The arguments of the fact a change asserted or retracted.
  std::span<const Term> arguments(const Change& change) const {
    return {arguments_.get() + change.arguments_offset, change.predicate.arity};
  }
  /// Every predicate changed this cycle, each once, in the order of its first change.
  std::span<const PredicateKey> changed_predicates() const { return changed_predicates_; }
  /// The relation index (as in Change::relation) of each of changed_predicates(), in the same order.
  std::span<const std::uint32_t> changed_relations() const { return changed_relations_; }
  /// The number of the current cycle's epoch; it grows by one at every clear().
  std::uint64_t epoch() const { return epoch_; }
  std::size_t size() const { return changes_size_; }
  bool empty() const { return changes_size_ == 0; }

  /// Starts a new cycle: forgets the recorded changes.
  void clear();

 private:
  friend class FactBase;
  void record(ChangeKind kind, PredicateKey predicate, std::uint32_t relation,
              std::span<const Term> arguments, bool first_change);
  // The retract and the assert of a replace_fact, recorded at once. `plain`: no argument is a compound
  // term.
  void record_replace(PredicateKey predicate, std::uint32_t relation, std::span<const Term> old_arguments,
                      std::span<const Term> new_arguments, bool first_change, bool plain);
  // Room for `changes` more changes and `terms` more argument terms: one check, and a growth out of
  // line when it fails.
  void reserve_more(std::size_t changes, std::size_t terms) {
    if (changes_size_ + changes > changes_capacity_ || arguments_size_ + terms > arguments_capacity_)
      grow(changes, terms);
  }
  void grow(std::size_t changes, std::size_t terms);
  void note_first_change(PredicateKey predicate, std::uint32_t relation);

  std::unique_ptr<Change[]> changes_;
  std::size_t changes_size_ = 0;
  std::size_t changes_capacity_ = 0;
  std::unique_ptr<Term[]> arguments_;
  std::size_t arguments_size_ = 0;
  std::size_t arguments_capacity_ = 0;
  std::vector<PredicateKey> changed_predicates_;
  std::vector<std::uint32_t> changed_relations_;
  std::uint64_t epoch_ = 1;
  bool holds_compounds_ = false;  // an argument recorded since the last clear() is a compound term
};

/// The facts of one predicate. Row ids are stable while a fact is present; a retracted row's id is
/// reused by a later assert. Aligned to a cache line, so that its hot members share as few as they can.
class alignas(64) Relation {
 public:
  explicit Relation(PredicateKey key) : key_(key) {}

  PredicateKey key() const { return key_; }
  std::uint32_t arity() const { return key_.arity; }
  std::size_t size() const { return live_.size(); }

  /// The ids of every present fact, in no particular order.
  std::span<const std::uint32_t> rows() const { return live_; }
  /// The ids of the present facts whose first argument is `first` (empty for arity 0). The span is
  /// valid until the relation changes.
  std::span<const std::uint32_t> rows_with_first(const Term& first) const;
  std::span<const Term> row(std::uint32_t id) const {
    return {cells_.data() + std::size_t{id} * arity(), arity()};
  }
  /// The row id of the fact with these arguments, or -1.
  std::int64_t find(std::span<const Term> arguments) const;
  bool contains(std::span<const Term> arguments) const { return find(arguments) >= 0; }

  /// The slots of the first-argument index: a power of two, at least twice the distinct first
  /// arguments present, and at most eight times (or four slots), whatever came and went before.
  std::size_t first_argument_slots() const { return first_keys_.size(); }

  /// The journal epoch of the last change to this relation.
  std::uint64_t changed_epoch() const { return changed_epoch_; }

 private:
  friend class FactBase;
  bool insert(std::span<const Term> arguments);
  // `hash` is hash_terms(arguments).
  bool erase(std::span<const Term> arguments, std::size_t hash);
  // Gives up the terms of the row erase() freed last (the caller no longer reads them as arguments):
  // a retracted fact holds no term (kb/term.h).
  void release_freed_row();
  // 1 replaced, 0 old fact absent, -1 new fact already present (nothing changed). `new_hash` and
  // `old_hash` are hash_terms of the two. `plain`: the relation holds no compound term and neither does
  // `new_arguments`.
  int replace(std::span<const Term> old_arguments, std::size_t old_hash, std::span<const Term> new_arguments,
              std::size_t new_hash, bool plain);
  // Asks for the bucket a probe with this hash reads first (FactBase::replace_fact overlaps the probes
  // of the old and the new fact).
  void prefetch_bucket(std::size_t hash) const { __builtin_prefetch(&buckets_[first_bucket(hash)]); }
  // The bucket a probe with this hash reads first.
  std::size_t first_bucket(std::size_t hash) const { return hash & bucket_mask_; }
  // find() for facts of `Arity` arguments (0: any number).
  template <std::size_t Arity>
  std::int64_t find_in(std::span<const Term> arguments) const;
  // The slot (bucket * kBucketSlots + lane) holding the fact with these arguments and hash, or -1.
  std::int64_t find_slot(std::span<const Term> arguments, std::size_t hash) const;
  // Empties a slot found for `hash`, and takes back the overflow counts of the buckets before it.
  void vacate(std::size_t slot, std::size_t hash);
  void link_into_table(std::uint32_t id, std::size_t hash);
  void grow_table();
  // The tag a slot keeps of a hash: its high 16 bits, never 0 (0 marks an empty slot). The bucket is
  // picked by low bits (first_bucket), so the two are independent.
  static std::uint16_t tag_of(std::size_t hash) {
    return static_cast<std::uint16_t>((static_cast<std::uint64_t>(hash) >> 48) | 1u);
  }
  // The lane of its first bucket a fact takes when it is free, from bits neither the tag nor the bucket
  // uses. A probe reads that lane's tag and row id first, with plain loads whose addresses the hash
  // alone gives: a hit at home starts reading its row while the tag is compared (a predicted branch),
  // where the vector match made the row's address wait for the compare, the movemask and the lane's
  // index (docs/knowledge-base.md, "The write path", has the figures against the linear table of
  // 3454620). The vector match is the fallback, for the facts that found their home lane taken.
  static unsigned home_lane(std::size_t hash) {
    return static_cast<unsigned>(static_cast<std::uint64_t>(hash) >> 40) & (kBucketSlots - 1);
  }

  static constexpr std::uint32_t kEmpty = 0xffffffffu;

  // The table over whole facts: buckets of eight slots, each a row id and a 16-bit tag of its fact's
  // hash (0: empty), one cache line a bucket. A probe reads the bucket of the hash's low bits,
  // compares its eight tags at once (four to a 64-bit word) and reads a row only for a matching tag.
  // An insert into a full bucket goes on to the next and counts itself in `overflow` of every bucket
  // it passed, so a lookup stops at the first bucket that neither matches nor ever overflowed, and a
  // removal only clears its tag and takes those counts back: no tombstones, no shifting, and in the
  // usual case no probe loop, so perception replacing values every cycle mispredicts no branch (the
  // chunks of folly's F14 tables; kept at most half full, so a bucket is rarely full).
  static constexpr std::size_t kBucketSlots = 8;
  struct alignas(64) Bucket {
    std::uint16_t tags[kBucketSlots] = {};
    std::uint32_t ids[kBucketSlots] = {};
    std::uint32_t overflow = 0;  // inserts that found this bucket full and went on
    // The lanes holding `tag` (0: the empty lanes), as a mask with bit 2 * lane set for each: one
    // compare of the eight tags at once (SSE2 on x86-64, where a movemask gives the short latency a
    // lookup that hits waits for; elsewhere GCC's and Clang's vector extension and a multiply).
    unsigned match(std::uint16_t tag) const {
#if defined(__SSE2__)
      // The tag is broadcast from a 32-bit general register (movd, pshufd): _mm_set1_epi16 let GCC
      // keep the 16-bit tag on the stack and reload it 32 bits wide, a store the load cannot take its
      // value from, which stalled every probe of replace_fact by a dozen cycles.
      const __m128i pattern = _mm_shuffle_epi32(_mm_cvtsi32_si128(static_cast<int>(tag * 0x10001u)), 0);
      const __m128i lanes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(tags));
      const __m128i equal = _mm_cmpeq_epi16(lanes, pattern);
      return static_cast<unsigned>(_mm_movemask_epi8(equal)) & 0x5555u;
#else
      using Lanes = std::uint16_t __attribute__((vector_size(16)));
      Lanes lanes;
      std::memcpy(&lanes, tags, sizeof lanes);
      const auto equal = lanes == tag;  // 0xffff in each lane that matches
      std::uint64_t halves[2];
      std::memcpy(halves, &equal, sizeof halves);
      unsigned mask = 0;
      for (unsigned h = 0; h < 2; ++h) {
        // One bit of each lane (bits 0, 16, 32, 48) to bits 0, 2, 4 and 6: the multiply moves them
        // to bits 48, 50, 52 and 54 and nothing else to bits 48-55.
        const std::uint64_t bits = halves[h] & 0x0001000100010001ULL;
        mask |= static_cast<unsigned>(((bits * 0x0001000400100040ULL) >> 48) & 0x55) << (8 * h);
      }
      return mask;
#endif
    }
    void set(unsigned lane, std::uint16_t tag, std::uint32_t id) {
      tags[lane] = tag;
      ids[lane] = id;
    }
  };

  // Per row: where it is in live_ (kEmpty when free), its first argument's key slot and its position
  // among that key's rows. One record, so that removing a row reads one cache line for all three.
  struct RowInfo {
    std::uint32_t live_position = kEmpty;
    std::uint32_t key_slot = 0;
    std::uint32_t position = 0;
  };

  // The first-argument index: an open-addressing map from a first argument to its rows. Most first
  // arguments of perceived facts have one row (my_pos(r1, ...), neighbour(north, ...)), so a key slot
  // holds one row itself and spills into a vector only from two rows on: the index then costs one
  // cache line per change and allocates nothing per first argument. A key leaves with its last row
  // (backward-shift deletion), so the table maps only present first arguments: it stays small for a
  // relation whose first argument drifts (a perceived position, another robot's id) and holds no
  // stale term. Rows keep the order they were added in, whatever their storage.
  struct KeySlot {
    Term key;                // Kind::none marks a free slot
    std::uint32_t size = 0;  // rows with this first argument
    std::uint32_t row = 0;   // the row when size == 1; an index into spills_ when size >= 2
  };
  static constexpr std::size_t kMinKeySlots = 4;
  std::int64_t find_key(const Term& first) const;
  // The slot of a first argument, made (with no rows yet) when absent; the caller adds a row at once.
  std::uint32_t key_slot_for(const Term& first);
  void place_keys(std::size_t capacity);
  void relink_group(const KeySlot& k, std::uint32_t slot);
  void vacate_key(std::size_t slot);
  void add_to_group(std::uint32_t slot, std::uint32_t id);
  void remove_from_group(std::uint32_t id);

  // What every change reads comes first, in as few cache lines as it fits: an agent's world model is
  // one of many (a thousand robots), so its relations are rarely in the cache when it changes. A
  // replace that keeps the first argument reads the first line only (key, index, epoch, the fact table
  // and where the cells start); one that changes it reads the first-argument index on the second.
  PredicateKey key_;
  std::uint32_t index_ = 0;  // in FactBase::relations_
  // A compound term was ever stored in a row (it stays set): until then its rows hold numbers and
  // symbols only, whose copies need no counting (kb/term.h).
  bool holds_compounds_ = false;
  std::uint64_t changed_epoch_ = 0;
  // Keyed by whole facts: a power of two of them, one from the start, so that a probe needs no check
  // for an empty table; bucket_mask_ is their number less one.
  std::vector<Bucket> buckets_ = std::vector<Bucket>(1);
  std::size_t bucket_mask_ = 0;
  std::vector<Term> cells_;  // row id * arity -> arguments
  std::vector<KeySlot> first_keys_;
  std::vector<RowInfo> row_info_;
  std::vector<std::uint32_t> live_;
  std::vector<std::uint32_t> free_rows_;
  std::vector<std::vector<std::uint32_t>> spills_;
  std::vector<std::uint32_t> free_spills_;
  std::size_t first_used_ = 0;  // keys in first_keys_
};

/// A set of ground facts (atoms) with a change journal.
class FactBase {
 public:
  FactBase() = default;
  FactBase(const FactBase&) = delete;
  FactBase& operator=(const FactBase&) = delete;
  FactBase(FactBase&&) = default;
  FactBase& operator=(FactBase&&) = default;

  /// Adds `predicate(arguments...)`; false when it was already present. Arguments must be ground.
  bool assert_fact(Symbol predicate, std::span<const Term> arguments);
  /// Adds an atom given as a symbol or compound term.
  bool assert_fact(const Term& atom);
  /// Removes the fact; false when it was absent.
  bool retract_fact(Symbol predicate, std::span<const Term> arguments);
  bool retract_fact(const Term& atom);
  /// Replaces the fact `predicate(old_arguments)` by `predicate(new_arguments)` in place, the way
  /// perception updates a value; the journal records a retract and an assert as usual. When the old
  /// fact is absent this is an assert; returns false when the new fact was already present.
  bool replace_fact(Symbol predicate, std::span<const Term> old_arguments,
                    std::span<const Term> new_arguments);
  /// Removes every fact of a predicate; returns how many.
  std::size_t retract_all(PredicateKey predicate);
  /// Removes every fact.
  void clear();

  bool contains(Symbol predicate, std::span<const Term> arguments) const;
  bool contains(const Term& atom) const;

  /// The relation of a predicate, or null when no fact of it was ever asserted.
  const Relation* relation(PredicateKey key) const;
  /// Every relation ever created, in creation order (some may be empty now).
  std::span<const std::unique_ptr<Relation>> relations() const { return relations_; }
  /// The number of facts.
  std::size_t size() const { return size_; }

  /// Every fact as an atom term, sorted by kb::compare: a deterministic listing. It interns every fact
  /// as a compound term (kb/term.h), so code that runs every cycle reads `relation(key)` instead.
  std::vector<Term> facts() const;

  /// A hint, no change: asks the processor for the memory a round of writes touches first (the start
  /// of the journal, the first line of every relation), so that the misses of a base that went cold
  /// (one agent's model among a thousand) overlap with what the caller does before it writes, such as
  /// computing a perception.
  void prefetch() const;

  const Journal& journal() const { return journal_; }
  /// Starts a new cycle of the journal.
  void begin_cycle() { journal_.clear(); }

 private:
  // The relation of a predicate, created when new; the last one written is checked first, inline:
  // perception writes one predicate's facts in a row.
  Relation* recent_relation(PredicateKey key) {
    if (last_written_ < relations_.size() && relations_[last_written_]->key() == key)
      return relations_[last_written_].get();
    return nullptr;
  }
  Relation& relation_for(PredicateKey key) {
    if (Relation* r = recent_relation(key)) return *r;
    return find_or_create_relation(key);
  }
  Relation& find_or_create_relation(PredicateKey key);
  Relation* find_relation(std::uint64_t packed) const;
  void record_change(ChangeKind kind, Relation& r, std::span<const Term> arguments);
  // replace_fact for facts of `Arity` arguments (0: any number).
  template <std::size_t Arity>
  bool replace_in(Symbol predicate, std::span<const Term> old_arguments, std::span<const Term> new_arguments);

  std::vector<std::unique_ptr<Relation>> relations_;
  // Open addressing from PredicateKey::packed() to relation; keys are never removed. Key and relation
  // share a slot, so a lookup reads one cache line.
  struct RelationSlot {
    std::uint64_t packed = 0;
    Relation* relation = nullptr;
  };
  std::vector<RelationSlot> relation_slots_;
  // The index in relations_ of the relation the last write went to: perception writes one
  // predicate's facts in a row. An index, not a pointer, so that a moved-from base cannot reach the
  // relations it gave away.
  std::size_t last_written_ = 0;
  std::size_t size_ = 0;
  Journal journal_;
};

}  // namespace interrap::kb
