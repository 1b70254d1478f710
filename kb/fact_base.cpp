#include "kb/fact_base.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <type_traits>
#include <utility>

namespace interrap::kb {

Journal::Journal(Journal&& other) noexcept
    : changes_(std::move(other.changes_)),
      changes_size_(std::exchange(other.changes_size_, 0)),
      changes_capacity_(std::exchange(other.changes_capacity_, 0)),
      arguments_(std::move(other.arguments_)),
      arguments_size_(std::exchange(other.arguments_size_, 0)),
      arguments_capacity_(std::exchange(other.arguments_capacity_, 0)),
      changed_predicates_(std::move(other.changed_predicates_)),
      changed_relations_(std::move(other.changed_relations_)),
      epoch_(other.epoch_),
      holds_compounds_(std::exchange(other.holds_compounds_, false)) {
  other.changed_predicates_.clear();
  other.changed_relations_.clear();
}

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    Journal moved(std::move(other));
    std::swap(changes_, moved.changes_);
    std::swap(changes_size_, moved.changes_size_);
    std::swap(changes_capacity_, moved.changes_capacity_);
    std::swap(arguments_, moved.arguments_);
    std::swap(arguments_size_, moved.arguments_size_);
    std::swap(arguments_capacity_, moved.arguments_capacity_);
    std::swap(changed_predicates_, moved.changed_predicates_);
    std::swap(changed_relations_, moved.changed_relations_);
    std::swap(epoch_, moved.epoch_);
    std::swap(holds_compounds_, moved.holds_compounds_);
  }
  return *this;
}

void Journal::clear() {
  changes_size_ = 0;
  // The terms of the last cycle are given up, so that a collection can free what only they held; a
  // journal of numbers and symbols skips the loop. From here on no slot holds a compound term.
  if (holds_compounds_) {
    for (std::size_t i = 0; i < arguments_size_; ++i)
      arguments_[i] = Term();
    holds_compounds_ = false;
  }
  arguments_size_ = 0;
  changed_predicates_.clear();
  changed_relations_.clear();
  ++epoch_;
}

void Journal::grow(std::size_t changes, std::size_t terms) {
  if (changes_size_ + changes > changes_capacity_) {
    const std::size_t capacity = std::max<std::size_t>(32, 2 * (changes_size_ + changes));
    auto grown = std::make_unique<Change[]>(capacity);
    std::copy(changes_.get(), changes_.get() + changes_size_, grown.get());
    changes_ = std::move(grown);
    changes_capacity_ = capacity;
  }
  if (arguments_size_ + terms > arguments_capacity_) {
    const std::size_t capacity = std::max<std::size_t>(64, 2 * (arguments_size_ + terms));
    auto grown = std::make_unique<Term[]>(capacity);
    std::move(arguments_.get(), arguments_.get() + arguments_size_, grown.get());
    arguments_ = std::move(grown);
    arguments_capacity_ = capacity;
  }
}

void Journal::note_first_change(PredicateKey predicate, std::uint32_t relation) {
  changed_predicates_.push_back(predicate);
  changed_relations_.push_back(relation);
}

namespace {
// Facts are short: copies in place, unrolled for the usual arities. A compound term is a counted
// reference (kb/term.h): when no term involved is one, which is what perception writes (numbers and
// symbols), a copy is of the bits, with one branch for the fact; otherwise by assignment, which counts
// the new terms and releases the old.

// Whether one of the first n (at most 3) terms is a compound term, without a branch per term.
__attribute__((always_inline)) inline bool any_compound(const Term* t, std::size_t n) {
  switch (n) {
    case 3:
      return t[0].is_compound() | t[1].is_compound() | t[2].is_compound();
    case 2:
      return t[0].is_compound() | t[1].is_compound();
    case 1:
      return t[0].is_compound();
    default:
      return false;
  }
}

// The bits of n (at most 3) terms none of which is a compound term, over n that are none either.
__attribute__((always_inline)) inline void copy_bits(const Term* from, Term* to, std::size_t n) {
  switch (n) {
    case 3:
      __builtin_memcpy(static_cast<void*>(to + 2), from + 2, sizeof(Term));
      [[fallthrough]];
    case 2:
      __builtin_memcpy(static_cast<void*>(to + 1), from + 1, sizeof(Term));
      [[fallthrough]];
    case 1:
      __builtin_memcpy(static_cast<void*>(to), from, sizeof(Term));
      [[fallthrough]];
    default:
      return;
  }
}

// Whether one of the terms is a compound term.
__attribute__((always_inline)) inline bool any_compound(std::span<const Term> terms) {
  if (terms.size() <= 3) return any_compound(terms.data(), terms.size());
  return std::any_of(terms.begin(), terms.end(), [](const Term& t) { return t.is_compound(); });
}

// Overwrites the terms at `to` (a row of a relation) with `from`. `plain`: neither holds a compound term.
__attribute__((always_inline)) inline void copy_terms(std::span<const Term> from, Term* to, bool plain) {
  const std::size_t n = from.size();
  if (plain && n <= 3) return copy_bits(from.data(), to, n);
  for (std::size_t i = 0; i < n; ++i)
    to[i] = from[i];
}

// Copies `from` into journal slots, which hold no compound term (Journal::clear); returns whether one
// of `from` is a compound term.
__attribute__((always_inline)) inline bool record_terms(std::span<const Term> from, Term* to) {
  const std::size_t n = from.size();
  if (n <= 3 && !any_compound(from.data(), n)) {
    copy_bits(from.data(), to, n);
    return false;
  }
  bool compound = false;
  for (std::size_t i = 0; i < n; ++i) {
    to[i] = from[i];
    compound |= from[i].is_compound();
  }
  return compound;
}
}  // namespace

namespace {
// Writes a change member by member where it goes. Assigning a Change{...} made GCC build it on the
// stack with narrow stores and copy it with a 16-byte load, which cannot take its value from them:
// a store-forwarding stall of a dozen cycles per change, a third of replace_fact.
__attribute__((always_inline)) inline void write_change(Change* c, ChangeKind kind, PredicateKey predicate,
                                                        std::uint32_t offset, std::uint32_t relation,
                                                        bool replaced) {
  c->kind = kind;
  c->predicate = predicate;
  c->arguments_offset = offset;
  c->relation = relation;
  c->replaced = replaced;
}
}  // namespace

void Journal::record(ChangeKind kind, PredicateKey predicate, std::uint32_t relation,
                     std::span<const Term> arguments, bool first_change) {
  reserve_more(1, arguments.size());
  write_change(changes_.get() + changes_size_++, kind, predicate, static_cast<std::uint32_t>(arguments_size_),
               relation, false);
  if (record_terms(arguments, arguments_.get() + arguments_size_)) holds_compounds_ = true;
  arguments_size_ += arguments.size();
  if (first_change) note_first_change(predicate, relation);
}

__attribute__((always_inline)) inline void Journal::record_replace(PredicateKey predicate,
                                                                   std::uint32_t relation,
                                                                   std::span<const Term> old_arguments,
                                                                   std::span<const Term> new_arguments,
                                                                   bool first_change, bool plain) {
  const std::size_t n = old_arguments.size();
  reserve_more(2, 2 * n);
  const auto offset = static_cast<std::uint32_t>(arguments_size_);
  Change* c = changes_.get() + changes_size_;
  write_change(c, ChangeKind::retracted, predicate, offset, relation, true);
  write_change(c + 1, ChangeKind::asserted, predicate, offset + static_cast<std::uint32_t>(n), relation,
               true);
  changes_size_ += 2;
  Term* at = arguments_.get() + arguments_size_;
  arguments_size_ += 2 * n;
  if (plain && n <= 3) {
    copy_bits(old_arguments.data(), at, n);
    copy_bits(new_arguments.data(), at + n, n);
  } else {
    const bool old_compound = record_terms(old_arguments, at);
    if (record_terms(new_arguments, at + n) || old_compound) holds_compounds_ = true;
  }
  if (first_change) note_first_change(predicate, relation);
}

std::span<const std::uint32_t> Relation::rows_with_first(const Term& first) const {
  const std::int64_t k = find_key(first);
  if (k < 0) return {};
  const KeySlot& slot = first_keys_[static_cast<std::size_t>(k)];
  if (slot.size <= 1) return {&slot.row, slot.size};
  return spills_[slot.row];
}

std::int64_t Relation::find_key(const Term& first) const {
  if (first_keys_.empty()) return -1;
  const std::size_t mask = first_keys_.size() - 1;
  for (std::size_t i = TermHash{}(first)&mask;; i = (i + 1) & mask) {
    const KeySlot& k = first_keys_[i];
    if (k.key.is_none()) return -1;
    if (k.key == first) return static_cast<std::int64_t>(i);
  }
}

void Relation::place_keys(std::size_t capacity) {
  // The rows learn their keys' new slots. The old table is freed, not kept as capacity: its stale
  // keys would hold their terms (kb/term.h).
  std::vector<KeySlot> keys = std::move(first_keys_);
  first_keys_.assign(capacity, KeySlot{});
  const std::size_t mask = capacity - 1;
  for (const KeySlot& k : keys) {
    if (k.key.is_none()) continue;
    std::size_t i = TermHash{}(k.key) & mask;
    while (!first_keys_[i].key.is_none())
      i = (i + 1) & mask;
    first_keys_[i] = k;
    relink_group(k, static_cast<std::uint32_t>(i));
  }
}

void Relation::relink_group(const KeySlot& k, std::uint32_t slot) {
  if (k.size == 1) {
    row_info_[k.row].key_slot = slot;
  } else if (k.size >= 2) {
    for (std::uint32_t id : spills_[k.row])
      row_info_[id].key_slot = slot;
  }
}

std::uint32_t Relation::key_slot_for(const Term& first) {
  if ((first_used_ + 1) * 2 > first_keys_.size())
    place_keys(std::max<std::size_t>(kMinKeySlots, first_keys_.size() * 2));
  const std::size_t mask = first_keys_.size() - 1;
  std::size_t i = TermHash{}(first)&mask;
  for (;; i = (i + 1) & mask) {
    const KeySlot& k = first_keys_[i];
    if (k.key.is_none()) break;
    if (k.key == first) return static_cast<std::uint32_t>(i);
  }
  first_keys_[i].key = first;  // its first row follows at once (add_to_group)
  ++first_used_;
  return static_cast<std::uint32_t>(i);
}

void Relation::vacate_key(std::size_t slot) {
  // Backward-shift deletion, as in vacate(): the chain closes over the hole, so lookups never pass
  // keys that went, and the table holds only the first arguments of present facts.
  const std::size_t mask = first_keys_.size() - 1;
  std::size_t hole = slot;
  for (std::size_t j = (hole + 1) & mask;; j = (j + 1) & mask) {
    const KeySlot k = first_keys_[j];
    if (k.key.is_none()) break;
    const std::size_t home = TermHash{}(k.key) & mask;
    if (((j - home) & mask) >= ((j - hole) & mask)) {
      first_keys_[hole] = k;
      relink_group(k, static_cast<std::uint32_t>(hole));
      hole = j;
    }
  }
  first_keys_[hole] = KeySlot{};
  --first_used_;
  // Shrunk when at most one slot in eight is used (grown at one in two), so that a relation that
  // once had many first arguments does not keep a table for them.
  if (first_keys_.size() > kMinKeySlots && first_used_ * 8 < first_keys_.size()) {
    std::size_t capacity = kMinKeySlots;
    while (capacity < (first_used_ + 1) * 4)
      capacity *= 2;
    place_keys(capacity);
  }
}

void Relation::add_to_group(std::uint32_t slot, std::uint32_t id) {
  KeySlot& k = first_keys_[slot];
  row_info_[id].key_slot = slot;
  row_info_[id].position = k.size;
  if (k.size == 0) {
    k.row = id;
  } else if (k.size == 1) {
    std::uint32_t spill;
    if (!free_spills_.empty()) {
      spill = free_spills_.back();
      free_spills_.pop_back();
    } else {
      spill = static_cast<std::uint32_t>(spills_.size());
      spills_.emplace_back();
    }
    spills_[spill].push_back(k.row);
    spills_[spill].push_back(id);
    k.row = spill;
  } else {
    spills_[k.row].push_back(id);
  }
  ++k.size;
}

void Relation::remove_from_group(std::uint32_t id) {
  KeySlot& k = first_keys_[row_info_[id].key_slot];
  if (k.size == 1) {
    vacate_key(row_info_[id].key_slot);
    return;
  }
  // The last row takes the place of the removed one, as it always did in this index.
  auto& rows = spills_[k.row];
  const std::uint32_t position = row_info_[id].position;
  rows[position] = rows.back();
  row_info_[rows[position]].position = position;
  rows.pop_back();
  --k.size;
  if (k.size == 1) {
    const std::uint32_t remaining = rows[0];
    rows.clear();  // keeps its capacity for the next key that needs a spill
    free_spills_.push_back(k.row);
    k.row = remaining;
  }
}

__attribute__((always_inline)) inline std::int64_t Relation::find_slot(std::span<const Term> arguments,
                                                                       std::size_t h) const {
  if (arguments.size() != arity()) return -1;
  const std::size_t mask = bucket_mask_;
  const std::uint16_t tag = tag_of(h);
  // The write path matches the whole bucket at once: a check of the home lane first (as find() does)
  // made replace_fact slower, by a branch that churn makes unpredictable.
  for (std::size_t b = first_bucket(h);; b = (b + 1) & mask) {
    const Bucket& bucket = buckets_[b];
    for (unsigned lanes = bucket.match(tag); lanes != 0; lanes &= lanes - 1) {
      const auto lane = static_cast<unsigned>(std::countr_zero(lanes)) / 2;
      if (std::equal(arguments.begin(), arguments.end(), row(bucket.ids[lane]).begin()))
        return static_cast<std::int64_t>(b * kBucketSlots + lane);
    }
    if (bucket.overflow == 0) return -1;
  }
}

// find_slot's probe, returning the row id it compared: a hit then has the id at hand, where reading it
// back from the slot's bucket made BM_Contains/present and BM_JoinTwoAtoms/at_cell 4 to 5% slower
// (docs/knowledge-base.md, "The write path"). Of `Arity` arguments (0: any number), so that hashing and
// comparing the usual one to three are unrolled, as in replace_fact.
template <std::size_t Arity>
__attribute__((always_inline)) inline std::int64_t Relation::find_in(std::span<const Term> arguments) const {
  if constexpr (Arity != 0) arguments = std::span<const Term>(arguments.data(), Arity);
  const std::size_t h = hash_terms(arguments);
  const std::size_t mask = bucket_mask_;
  const std::uint16_t tag = tag_of(h);
  {
    const Bucket& first = buckets_[first_bucket(h)];
    const unsigned home = home_lane(h);
    const std::uint32_t id = first.ids[home];
    if (first.tags[home] == tag && std::equal(arguments.begin(), arguments.end(), row(id).begin()))
      return std::int64_t{id};
  }
  for (std::size_t b = first_bucket(h);; b = (b + 1) & mask) {
    const Bucket& bucket = buckets_[b];
    for (unsigned lanes = bucket.match(tag); lanes != 0; lanes &= lanes - 1) {
      const std::uint32_t id = bucket.ids[static_cast<unsigned>(std::countr_zero(lanes)) / 2];
      if (std::equal(arguments.begin(), arguments.end(), row(id).begin())) return std::int64_t{id};
    }
    if (bucket.overflow == 0) return -1;
  }
}

std::int64_t Relation::find(std::span<const Term> arguments) const {
  if (arguments.size() != arity()) return -1;
  switch (arguments.size()) {
    case 1:
      return find_in<1>(arguments);
    case 2:
      return find_in<2>(arguments);
    case 3:
      return find_in<3>(arguments);
    default:
      return find_in<0>(arguments);
  }
}

void Relation::grow_table() {
  // Keep the load under one half; a relation of one to four facts has a table of one cache line.
  std::size_t buckets = 1;
  while (buckets * kBucketSlots < live_.size() * 4)
    buckets *= 2;
  buckets_.assign(buckets, Bucket{});
  bucket_mask_ = buckets - 1;
  for (std::uint32_t id : live_)
    link_into_table(id, hash_terms(row(id)));
}

bool Relation::insert(std::span<const Term> arguments) {
  const std::size_t h = hash_terms(arguments);
  if (find_slot(arguments, h) >= 0) return false;
  if (!holds_compounds_ && any_compound(arguments)) holds_compounds_ = true;
  std::uint32_t id;
  if (!free_rows_.empty()) {
    id = free_rows_.back();
    free_rows_.pop_back();
    copy_terms(arguments, cells_.data() + std::size_t{id} * arity(), !holds_compounds_);
  } else {
    id = static_cast<std::uint32_t>(row_info_.size());
    cells_.insert(cells_.end(), arguments.begin(), arguments.end());
    row_info_.emplace_back();
  }
  row_info_[id].live_position = static_cast<std::uint32_t>(live_.size());
  live_.push_back(id);
  if (live_.size() * 2 > buckets_.size() * kBucketSlots) {
    grow_table();  // places every row of live_, this one too
  } else {
    link_into_table(id, h);
  }
  if (arity() > 0) add_to_group(key_slot_for(arguments[0]), id);
  return true;
}

__attribute__((always_inline)) inline int Relation::replace(std::span<const Term> old_arguments,
                                                            std::size_t old_hash,
                                                            std::span<const Term> new_arguments,
                                                            std::size_t new_hash, bool plain) {
  if (find_slot(new_arguments, new_hash) >= 0) return -1;
  const std::int64_t slot = find_slot(old_arguments, old_hash);
  if (slot < 0) return 0;
  const auto s = static_cast<std::size_t>(slot);
  const std::uint32_t id = buckets_[s / kBucketSlots].ids[s % kBucketSlots];
  vacate(s, old_hash);
  const bool same_first = arity() == 0 || old_arguments[0] == new_arguments[0];
  if (!same_first) remove_from_group(id);
  if (!plain && !holds_compounds_ && any_compound(new_arguments)) holds_compounds_ = true;
  copy_terms(new_arguments, cells_.data() + std::size_t{id} * arity(), plain);
  link_into_table(id, new_hash);  // the row count is the same: no growth
  if (!same_first) add_to_group(key_slot_for(new_arguments[0]), id);
  return 1;
}

void Relation::release_freed_row() {
  if (!holds_compounds_) return;  // nothing to give up
  const std::uint32_t id = free_rows_.back();
  for (std::size_t i = 0; i < arity(); ++i)
    cells_[std::size_t{id} * arity() + i] = Term();
}

__attribute__((always_inline)) inline void Relation::vacate(std::size_t slot, std::size_t hash) {
  const std::size_t mask = bucket_mask_;
  const std::size_t found = slot / kBucketSlots;
  buckets_[found].set(static_cast<unsigned>(slot % kBucketSlots), 0, kEmpty);
  // The buckets the fact's insert found full counted it; it no longer passes them.
  for (std::size_t b = first_bucket(hash); b != found; b = (b + 1) & mask)
    --buckets_[b].overflow;
}

__attribute__((always_inline)) inline void Relation::link_into_table(std::uint32_t id, std::size_t hash) {
  const std::size_t mask = bucket_mask_;
  const std::uint16_t tag = tag_of(hash);
  const unsigned home = home_lane(hash);
  for (std::size_t b = first_bucket(hash);; b = (b + 1) & mask) {
    Bucket& bucket = buckets_[b];
    if (const unsigned empty = bucket.match(0); empty != 0) {
      // The home lane when it is free, else the first free one: a select, not a branch, which under
      // churn (the home lane taken one time in five) mispredicted often enough to cost a replace 2 ns.
      const unsigned first_free = static_cast<unsigned>(std::countr_zero(empty)) / 2;
      bucket.set(((empty >> (2 * home)) & 1u) != 0 ? home : first_free, tag, id);
      return;
    }
    ++bucket.overflow;  // at most half the slots are used, so a bucket with room comes
  }
}

bool Relation::erase(std::span<const Term> arguments, std::size_t h) {
  const std::int64_t slot = find_slot(arguments, h);
  if (slot < 0) return false;
  const auto s = static_cast<std::size_t>(slot);
  const std::uint32_t id = buckets_[s / kBucketSlots].ids[s % kBucketSlots];
  vacate(s, h);
  if (arity() > 0) remove_from_group(id);
  const std::uint32_t position = row_info_[id].live_position;
  live_[position] = live_.back();
  row_info_[live_[position]].live_position = position;
  live_.pop_back();
  row_info_[id].live_position = kEmpty;
  free_rows_.push_back(id);  // its cells keep their terms until release_freed_row()
  return true;
}

Relation* FactBase::find_relation(std::uint64_t packed) const {
  if (relation_slots_.empty()) return nullptr;
  const std::size_t mask = relation_slots_.size() - 1;
  for (std::size_t i = TermHash{}(Term::integer(static_cast<std::int64_t>(packed))) & mask;;
       i = (i + 1) & mask) {
    const RelationSlot& s = relation_slots_[i];
    if (s.relation == nullptr) return nullptr;
    if (s.packed == packed) return s.relation;
  }
}

Relation& FactBase::find_or_create_relation(PredicateKey key) {
  if (Relation* r = find_relation(key.packed())) {
    last_written_ = r->index_;
    return *r;
  }
  last_written_ = relations_.size();
  relations_.push_back(std::make_unique<Relation>(key));
  relations_.back()->index_ = static_cast<std::uint32_t>(last_written_);
  if ((relations_.size() + 1) * 2 > relation_slots_.size()) {
    const std::size_t capacity = std::max<std::size_t>(16, relation_slots_.size() * 2);
    relation_slots_.assign(capacity, RelationSlot{});
    for (auto& r : relations_) {
      std::size_t i =
          TermHash{}(Term::integer(static_cast<std::int64_t>(r->key().packed()))) & (capacity - 1);
      while (relation_slots_[i].relation != nullptr)
        i = (i + 1) & (capacity - 1);
      relation_slots_[i] = RelationSlot{r->key().packed(), r.get()};
    }
    return *relations_.back();
  }
  const std::size_t mask = relation_slots_.size() - 1;
  std::size_t i = TermHash{}(Term::integer(static_cast<std::int64_t>(key.packed()))) & mask;
  while (relation_slots_[i].relation != nullptr)
    i = (i + 1) & mask;
  relation_slots_[i] = RelationSlot{key.packed(), relations_.back().get()};
  return *relations_.back();
}

void FactBase::prefetch() const {
  // After begin_cycle() the journal is written from its start: a few lines of changes and arguments.
  const auto* changes = reinterpret_cast<const char*>(journal_.changes_.get());
  for (std::size_t at = 0; at < 256 && at < journal_.changes_capacity_ * sizeof(Change); at += 64)
    __builtin_prefetch(changes + at, 1);
  const auto* arguments = reinterpret_cast<const char*>(journal_.arguments_.get());
  for (std::size_t at = 0; at < 512 && at < journal_.arguments_capacity_ * sizeof(Term); at += 64)
    __builtin_prefetch(arguments + at, 1);
  for (const auto& r : relations_)
    __builtin_prefetch(r.get(), 1);
}

const Relation* FactBase::relation(PredicateKey key) const {
  return find_relation(key.packed());
}

void FactBase::record_change(ChangeKind kind, Relation& r, std::span<const Term> arguments) {
  journal_.record(kind, r.key(), r.index_, arguments, r.changed_epoch_ != journal_.epoch());
  r.changed_epoch_ = journal_.epoch();
}

bool FactBase::assert_fact(Symbol predicate, std::span<const Term> arguments) {
  assert(std::all_of(arguments.begin(), arguments.end(), [](const Term& t) { return t.is_ground(); }));
  const PredicateKey key{predicate, static_cast<std::uint32_t>(arguments.size())};
  Relation& r = relation_for(key);
  if (!r.insert(arguments)) return false;
  ++size_;
  record_change(ChangeKind::asserted, r, arguments);
  return true;
}

bool FactBase::assert_fact(const Term& atom) {
  assert(atom.is_callable());
  return assert_fact(atom.functor(), atom.arguments());
}

bool FactBase::retract_fact(Symbol predicate, std::span<const Term> arguments) {
  const PredicateKey key{predicate, static_cast<std::uint32_t>(arguments.size())};
  Relation* found = recent_relation(key);
  if (found == nullptr) found = find_relation(key.packed());
  if (found == nullptr) return false;
  last_written_ = found->index_;
  Relation& r = *found;
  if (!r.erase(arguments, hash_terms(arguments))) return false;
  --size_;
  record_change(ChangeKind::retracted, r, arguments);
  r.release_freed_row();
  return true;
}

bool FactBase::replace_fact(Symbol predicate, std::span<const Term> old_arguments,
                            std::span<const Term> new_arguments) {
  assert(old_arguments.size() == new_arguments.size());
  // The usual arities get a copy of the write path of their own, where every loop over the arguments
  // (hashing, comparing, copying) has a known length and is unrolled.
  switch (new_arguments.size()) {
    case 1:
      return replace_in<1>(predicate, old_arguments, new_arguments);
    case 2:
      return replace_in<2>(predicate, old_arguments, new_arguments);
    case 3:
      return replace_in<3>(predicate, old_arguments, new_arguments);
    default:
      return replace_in<0>(predicate, old_arguments, new_arguments);
  }
}

template <std::size_t Arity>
__attribute__((always_inline)) inline bool FactBase::replace_in(Symbol predicate,
                                                                std::span<const Term> old_arguments,
                                                                std::span<const Term> new_arguments) {
  if constexpr (Arity != 0) {
    old_arguments = std::span<const Term>(old_arguments.data(), Arity);
    new_arguments = std::span<const Term>(new_arguments.data(), Arity);
  }
  const PredicateKey key{predicate, static_cast<std::uint32_t>(new_arguments.size())};
  Relation& r = relation_for(key);
  const std::size_t new_hash = hash_terms(new_arguments);
  if (std::equal(old_arguments.begin(), old_arguments.end(), new_arguments.begin())) {
    // Replacing a fact by itself changes nothing, one probe; an absent one is asserted.
    if (r.find_slot(new_arguments, new_hash) >= 0) return false;
    return assert_fact(predicate, new_arguments);
  }
  const std::size_t old_hash = hash_terms(old_arguments);
  // The two probes are independent: when the relation went cold their misses overlap.
  r.prefetch_bucket(new_hash);
  r.prefetch_bucket(old_hash);
  // Plain: the relation never held a compound term (so neither do the old arguments, when present), and
  // the new ones are none.
  const bool plain = !r.holds_compounds_ && !any_compound(new_arguments);
  const int replaced = r.replace(old_arguments, old_hash, new_arguments, new_hash, plain);
  if (replaced < 0) {
    // The new fact was there already: the old value goes and the new one stays.
    if (r.erase(old_arguments, old_hash)) {
      --size_;
      record_change(ChangeKind::retracted, r, old_arguments);
      r.release_freed_row();
    }
    return false;
  }
  if (replaced == 0) {
    // The old fact was absent: an assert (and the new fact is known to be absent too).
    r.insert(new_arguments);
    ++size_;
    record_change(ChangeKind::asserted, r, new_arguments);
    return true;
  }
  journal_.record_replace(key, r.index_, old_arguments, new_arguments, r.changed_epoch_ != journal_.epoch(),
                          plain);
  r.changed_epoch_ = journal_.epoch();
  return true;
}

bool FactBase::retract_fact(const Term& atom) {
  if (!atom.is_callable()) return false;
  return retract_fact(atom.functor(), atom.arguments());
}

std::size_t FactBase::retract_all(PredicateKey predicate) {
  const Relation* r = relation(predicate);
  if (r == nullptr) return 0;
  std::vector<Term> args;
  std::size_t n = 0;
  while (!r->rows().empty()) {
    auto row = r->row(r->rows().back());
    args.assign(row.begin(), row.end());
    retract_fact(predicate.name, args);
    ++n;
  }
  return n;
}

void FactBase::clear() {
  for (auto& r : relations_)
    retract_all(r->key());
}

bool FactBase::contains(Symbol predicate, std::span<const Term> arguments) const {
  const Relation* r = relation(PredicateKey{predicate, static_cast<std::uint32_t>(arguments.size())});
  return r != nullptr && r->contains(arguments);
}

bool FactBase::contains(const Term& atom) const {
  return atom.is_callable() && contains(atom.functor(), atom.arguments());
}

std::vector<Term> FactBase::facts() const {
  std::vector<Term> out;
  out.reserve(size_);
  for (const auto& r : relations_) {
    for (std::uint32_t id : r->rows())
      out.push_back(Term::compound(r->key().name, r->row(id)));
  }
  std::sort(out.begin(), out.end(), [](const Term& a, const Term& b) { return compare(a, b) < 0; });
  return out;
}

}  // namespace interrap::kb
