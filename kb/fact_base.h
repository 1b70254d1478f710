#pragma once
// A set of ground facts with the indexes the query engine and the behaviour layer need: per predicate,
// a hash of whole facts (assert, retract, contains) and a hash on the first argument (lookup); plus a
// journal of the changes since the last cycle began.

#include <cstdint>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "kb/term.h"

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
class Journal {
 public:
  std::span<const Change> changes() const { return changes_; }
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
  std::size_t size() const { return changes_.size(); }
  bool empty() const { return changes_.empty(); }

  /// Starts a new cycle: forgets the recorded changes.
  void clear();

 private:
  friend class FactBase;
  void record(ChangeKind kind, PredicateKey predicate, std::uint32_t relation,
              std::span<const Term> arguments, bool first_change);
  // Room for `n` more argument terms; returns where they go. The storage is raw, not a vector: a
  // fact's few terms are copied in place without a capacity check per term.
  Term* append_arguments(std::size_t n);
  // The retract and the assert of a replace_fact, recorded at once. `plain`: no argument is a compound
  // term.
  void record_replace(PredicateKey predicate, std::uint32_t relation, std::span<const Term> old_arguments,
                      std::span<const Term> new_arguments, bool first_change, bool plain);

  std::vector<Change> changes_;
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
  bool erase(std::span<const Term> arguments);
  // Gives up the terms of the row erase() freed last (the caller no longer reads them as arguments):
  // a retracted fact holds no term (kb/term.h).
  void release_freed_row();
  // 1 replaced, 0 old fact absent, -1 new fact already present (nothing changed).
  // `plain`: the relation holds no compound term and neither does `new_arguments`.
  int replace(std::span<const Term> old_arguments, std::span<const Term> new_arguments, bool plain);
  // The table slot holding the fact with these arguments and hash, or -1.
  std::int64_t find_slot(std::span<const Term> arguments, std::size_t hash) const;
  void vacate(std::size_t slot);
  void link_into_table(std::uint32_t id, std::size_t hash);
  void grow_table();
  std::size_t probe_start(std::size_t hash) const { return hash & (table_.size() - 1); }
  // The part of a hash a table slot keeps: its low bits give the slot's home position (tables stay
  // far below 2^32 slots), and the whole of it lets a probe compare arguments only on a likely match,
  // never reading a row's memory for the slots it passes.
  static std::uint32_t tag_of(std::size_t hash) { return static_cast<std::uint32_t>(hash); }

  static constexpr std::uint32_t kEmpty = 0xffffffffu;

  // A slot of the open-addressing table over whole facts (linear probing): a row id (or kEmpty) and
  // the tag of its hash, side by side so that a probe touches one cache line. Removal shifts the rest
  // of the probe chain back instead of leaving a tombstone, so churn (perception replacing values
  // every cycle) never lengthens the chains.
  struct Slot {
    std::uint32_t id = kEmpty;
    std::uint32_t tag = 0;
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
  std::vector<Slot> table_;  // keyed by whole facts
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
