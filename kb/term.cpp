#include "kb/term.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace interrap::kb {
namespace {

// The chunk pointers of StableArray and CountArray, null until their chunk is allocated, inline so that
// an element's address is one load away. kChunks: 8,192 of 4,096 elements give 33 million entries, far
// beyond what a run keeps (compound terms are collected; texts are names and strings). 65,536 made
// each directory 512 KiB written at the start of every process, three of them: with the page faults
// 5 ms of a 12 ms one-agent `interrap mapf` run on the VM; 64 KiB costs a tenth of that. (A calloc'd
// directory, whose pages come zero when first touched, cost a dependent load on every access:
// BM_Contains/present 12% slower.)
template <typename T>
class ChunkDirectory {
 public:
  static constexpr std::size_t kChunks = std::size_t{1} << 13;
  ChunkDirectory() = default;
  ChunkDirectory(const ChunkDirectory&) = delete;
  ChunkDirectory& operator=(const ChunkDirectory&) = delete;
  // Deletes the chunks allocated (those below used_).
  ~ChunkDirectory() {
    for (std::size_t c = 0; c < used_; ++c)
      delete[] chunks_[c].load(std::memory_order_relaxed);
  }
  T* load(std::size_t c) const { return chunks_[c].load(std::memory_order_acquire); }
  T* load_relaxed(std::size_t c) const { return chunks_[c].load(std::memory_order_relaxed); }
  // Caller holds the writer lock.
  void store(std::size_t c, T* chunk) {
    chunks_[c].store(chunk, std::memory_order_release);
    used_ = std::max(used_, c + 1);
  }

 private:
  std::array<std::atomic<T*>, kChunks> chunks_{};
  std::size_t used_ = 0;
};

// Append-only storage whose elements never move, so readers need no lock once they hold an index.
// kChunkBits: 4,096 elements a chunk keeps the first allocation small; kMaxChunks: ChunkDirectory's.
template <typename T>
class StableArray {
 public:
  static constexpr std::size_t kChunkBits = 12;
  static constexpr std::size_t kChunkSize = std::size_t{1} << kChunkBits;
  static constexpr std::size_t kMaxChunks = ChunkDirectory<T>::kChunks;

  // Caller holds the writer lock.
  std::uint32_t push(T value) {
    const std::size_t index = size_;
    const std::size_t chunk = index >> kChunkBits;
    if (chunk >= kMaxChunks) throw std::length_error("kb intern table full");
    T* storage = chunks_.load_relaxed(chunk);
    if (storage == nullptr) {
      storage = new T[kChunkSize];
      chunks_.store(chunk, storage);
    }
    storage[index & (kChunkSize - 1)] = std::move(value);
    ++size_;
    return static_cast<std::uint32_t>(index);
  }

  std::size_t size() const { return size_; }
  const T& operator[](std::size_t index) const {
    return chunks_.load(index >> kChunkBits)[index & (kChunkSize - 1)];
  }
  // Caller holds the writer lock, and no reader holds `index` (a collection freed it).
  T& slot(std::size_t index) { return chunks_.load_relaxed(index >> kChunkBits)[index & (kChunkSize - 1)]; }

 private:
  ChunkDirectory<T> chunks_;
  std::size_t size_ = 0;
};

// An open-addressing set of ids, each with 32 bits of its key's hash: 8 bytes a slot, at most half
// full. A node-based hash map cost 40 to 50 bytes an entry and a cache miss per probe; every interned
// text and compound term has one entry, for the life of the process. Caller holds the table's lock.
class IdIndex {
 public:
  static constexpr std::uint32_t kEmpty = 0xffffffffU;

  // The id among those with this hash for which `same(id)` holds, or kEmpty.
  template <typename Same>
  std::uint32_t find(std::size_t hash, Same same) const {
    if (slots_.empty()) return kEmpty;
    const std::uint32_t h = fold(hash);
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = h & mask;; i = (i + 1) & mask) {
      const Slot& slot = slots_[i];
      if (slot.id == kEmpty) return kEmpty;
      if (slot.hash == h && same(slot.id)) return slot.id;
    }
  }
  // Adds `id` (not yet present) under `hash`.
  void insert(std::size_t hash, std::uint32_t id) {
    if ((used_ + 1) * 2 > slots_.size()) grow();
    place(Slot{fold(hash), id});
    ++used_;
  }
  std::size_t bytes() const { return slots_.size() * sizeof(Slot); }
  // Empties the index, keeping its size (the ids freed are made again soon) or growing it for `n`.
  void reset(std::size_t n) {
    std::size_t size = std::max<std::size_t>(1024, slots_.size());
    while (size < n * 2)
      size *= 2;
    slots_.assign(size, Slot{});
    used_ = 0;
  }

 private:
  struct Slot {
    std::uint32_t hash = 0;
    std::uint32_t id = kEmpty;
  };
  static std::uint32_t fold(std::size_t hash) {
    const auto h = static_cast<std::uint64_t>(hash);
    return static_cast<std::uint32_t>(h ^ (h >> 32));
  }
  void place(Slot s) {
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = s.hash & mask;
    while (slots_[i].id != kEmpty)
      i = (i + 1) & mask;
    slots_[i] = s;
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(std::max<std::size_t>(1024, old.size() * 2), Slot{});
    for (const Slot& s : old) {
      if (s.id != kEmpty) place(s);
    }
  }

  std::vector<Slot> slots_;
  std::size_t used_ = 0;
};

// Storage that hands out pieces of large blocks and never moves them: the interned texts' characters
// and the compound terms' arguments. A piece never straddles two blocks.
template <typename T, std::size_t kBlock>
class BlockStore {
 public:
  static constexpr std::size_t kFirstBlock = kBlock < 1024 ? kBlock : 1024;
  T* allocate(std::size_t n) {
    if (blocks_.empty() || used_ + n > block_size_) {
      if (!blocks_.empty()) block_sizes_.push_back(block_size_);
      // The first blocks small, then doubling to kBlock: a process that makes a few terms does not
      // write a whole block at its start.
      block_size_ = std::max(std::min(kBlock, blocks_.empty() ? kFirstBlock : block_size_ * 2), n);
      blocks_.push_back(std::make_unique<T[]>(block_size_));
      used_ = 0;
    }
    T* p = blocks_.back().get() + used_;
    used_ += n;
    handed_out_ += n;
    return p;
  }
  std::size_t handed_out() const { return handed_out_; }

 private:
  std::vector<std::unique_ptr<T[]>> blocks_;
  std::size_t used_ = 0;
  std::size_t block_size_ = 0;
  std::vector<std::size_t> block_sizes_;  // of every block but the last
  std::size_t handed_out_ = 0;
};

// Interned texts: symbol names and string literals share the table; id 0 is the empty invalid entry.
class TextTable {
 public:
  TextTable() { texts_.push({}); }

  std::uint32_t intern(std::string_view text) {
    const std::size_t h = std::hash<std::string_view>{}(text);
    std::lock_guard lock(mutex_);
    const std::uint32_t found = index_.find(h, [&](std::uint32_t id) { return texts_[id] == text; });
    if (found != IdIndex::kEmpty) return found;
    char* stored = characters_.allocate(text.size());
    std::copy(text.begin(), text.end(), stored);
    const std::uint32_t id = texts_.push(std::string_view(stored, text.size()));
    index_.insert(h, id);
    return id;
  }
  std::string_view text(std::uint32_t id) const { return texts_[id]; }
  // The texts interned as the `from`th or later (0: the first), in the order interned.
  std::vector<std::string_view> since(std::size_t from) {
    std::lock_guard lock(mutex_);
    std::vector<std::string_view> out;
    for (std::size_t id = from + 1; id < texts_.size(); ++id)
      out.push_back(texts_[id]);
    return out;
  }
  std::size_t size() {
    std::lock_guard lock(mutex_);
    return texts_.size() - 1;
  }
  std::size_t bytes() {
    std::lock_guard lock(mutex_);
    return characters_.handed_out() + texts_.size() * sizeof(std::string_view) + index_.bytes();
  }

 private:
  std::mutex mutex_;
  IdIndex index_;
  BlockStore<char, 65536> characters_;
  StableArray<std::string_view> texts_;
};

struct CompoundEntry {
  Symbol functor;
  std::uint32_t arity = 0;  // 0: a free slot (a compound term has at least one argument)
  const Term* arguments = nullptr;
  bool ground = true;
  // The slot's generation, as in the bits of the Terms of its term: one more at every free.
  std::uint32_t generation = 0;
  std::uint64_t serial = 0;  // how many compound terms were made before this one
};

// The reference counts of the compound terms, one word per id: the slot's generation in the high 32
// bits, the count in the low 32. One atomic add checks that a Term's generation is its slot's.
// Chunks as StableArray's, allocated under the table's lock and never moved.
class CountArray {
 public:
  static constexpr std::size_t kChunkBits = StableArray<int>::kChunkBits;
  static constexpr std::size_t kChunkSize = std::size_t{1} << kChunkBits;

  // Caller holds the table's lock.
  void make_room(std::size_t id) {
    if (chunks_.load_relaxed(id >> kChunkBits) == nullptr)
      chunks_.store(id >> kChunkBits, new std::atomic<std::uint64_t>[kChunkSize]());
  }
  std::atomic<std::uint64_t>& operator[](std::size_t id) const {
    return chunks_.load(id >> kChunkBits)[id & (kChunkSize - 1)];
  }

 private:
  ChunkDirectory<std::atomic<std::uint64_t>> chunks_;
};

constexpr std::uint64_t kCountMask = 0xffffffffULL;
// The count's top bit marks a pinned term (kb::pin): never collected, its count never written again.
constexpr std::uint64_t kPinned = 0x80000000ULL;

// Hash-consed compound terms: equal functor and arguments give the same id. Each has a reference
// count (CountArray) that Terms keep (kb/term.h); collect() frees the ones whose count is zero, and
// their ids and argument storage are reused with the next generation.
class CompoundTable {
 public:
  // kArgumentBlock: arguments are stored contiguously in blocks this large.
  static constexpr std::size_t kArgumentBlock = 16384;
  // Arities up to this have their freed argument storage reused; larger ones are rare and keep it.
  static constexpr std::size_t kReusedArity = 16;

  // The bits of the compound term, with one reference counted for the Term the caller makes of them.
  std::uint64_t intern(Symbol functor, std::span<const Term> arguments) {
    const std::size_t h = hash(functor, arguments);
    PinnedCache::Line& line = pinned_cache.lines[h & (PinnedCache::kLines - 1)];
    if (line.valid && line.hash == h && same(entries_[line.bits & kCountMask], functor, arguments))
      return line.bits;
    std::lock_guard lock(mutex_);
    if (const std::uint32_t id = find_locked(h, functor, arguments); id != kAbsent) {
      const std::uint64_t bits = adopt_locked(id);
      if (pinned(id)) line = PinnedCache::Line{h, bits, true};
      return bits;
    }
    Term* stored = nullptr;
    if (arguments.size() <= kReusedArity && !free_arguments_[arguments.size()].empty()) {
      stored = free_arguments_[arguments.size()].back();
      free_arguments_[arguments.size()].pop_back();
    } else {
      stored = arguments_.allocate(arguments.size());
    }
    bool ground = true;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
      stored[i] = arguments[i];  // a reference to each argument that is a compound term
      if (!arguments[i].is_ground()) ground = false;
    }
    CompoundEntry entry{functor, static_cast<std::uint32_t>(arguments.size()), stored, ground, 0, made_++};
    std::uint32_t id;
    if (!free_ids_.empty()) {
      id = free_ids_.back();
      free_ids_.pop_back();
      entry.generation = entries_[id].generation;
      entries_.slot(id) = entry;
    } else {
      id = entries_.push(entry);
      counts_.make_room(id);
    }
    counts_[id].store((std::uint64_t{entry.generation} << 32) | 1, std::memory_order_relaxed);
    index_.insert(h, id);
    return bits_of(id, entry.generation);
  }
  static constexpr std::uint32_t kAbsent = IdIndex::kEmpty;
  // The bits of the compound term with one reference counted, or kAbsent when it is not interned.
  std::uint64_t find(Symbol functor, std::span<const Term> arguments) {
    const std::size_t h = hash(functor, arguments);
    std::lock_guard lock(mutex_);
    const std::uint32_t id = find_locked(h, functor, arguments);
    return id == kAbsent ? kAbsent : adopt_locked(id);
  }
  // The entry of a live compound term's bits; aborts when the slot was freed since they were made.
  const CompoundEntry& entry(std::uint64_t bits) const {
    const CompoundEntry& e = entries_[bits & kCountMask];
    if (e.arity == 0 || e.generation != static_cast<std::uint32_t>(bits >> 32)) freed_term_used();
    return e;
  }
  // A pinned term's count is read, never written: threads that share it do not bounce its line.
  void retain(std::uint64_t bits) const {
    std::atomic<std::uint64_t>& count = counts_[bits & kCountMask];
    std::uint64_t old = count.load(std::memory_order_relaxed);
    if ((old & kPinned) == 0) old = count.fetch_add(1, std::memory_order_relaxed);
    if ((old >> 32) != (bits >> 32)) freed_term_used();
  }
  // Release order: what this thread did with the term happens before collect() frees it.
  void release(std::uint64_t bits) const {
    std::atomic<std::uint64_t>& count = counts_[bits & kCountMask];
    std::uint64_t old = count.load(std::memory_order_relaxed);
    if ((old & kPinned) == 0) old = count.fetch_sub(1, std::memory_order_release);
    if ((old >> 32) != (bits >> 32) || (old & kCountMask) == 0) freed_term_used();
  }
  // Pins a live term and, through it, its compound arguments: never collected, counts never written.
  void pin(std::uint64_t bits) {
    std::lock_guard lock(mutex_);
    pin_locked(static_cast<std::uint32_t>(bits & kCountMask));
  }
  bool is_pinned(std::uint64_t bits) const { return pinned(static_cast<std::uint32_t>(bits & kCountMask)); }
  // Compound terms alive (made and not collected).
  std::size_t size() {
    std::lock_guard lock(mutex_);
    return entries_.size() - free_ids_.size();
  }
  std::uint64_t made() {
    std::lock_guard lock(mutex_);
    return made_;
  }
  std::size_t bytes() {
    std::lock_guard lock(mutex_);
    return arguments_.handed_out() * sizeof(Term) +
           entries_.size() * (sizeof(CompoundEntry) + sizeof(std::uint64_t)) + index_.bytes();
  }
  // The bits of the live compound terms made as the `from`th or later, in the order made, each with a
  // reference counted.
  std::vector<std::uint64_t> made_since(std::uint64_t from) {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> found;
    for (std::size_t id = 0; id < entries_.size(); ++id) {
      const CompoundEntry& e = entries_[id];
      if (e.arity > 0 && e.serial >= from) found.emplace_back(e.serial, static_cast<std::uint32_t>(id));
    }
    std::sort(found.begin(), found.end());
    std::vector<std::uint64_t> out;
    for (const auto& f : found)
      out.push_back(adopt_locked(f.second));
    return out;
  }

  CollectionStats collect();
  // True when at least max(min_growth, half the live ones at the last collection) were made since.
  bool grown_since_last(std::size_t min_growth) {
    std::lock_guard lock(mutex_);
    return made_ - made_at_last_ >= std::max<std::uint64_t>(min_growth, last_live_ / 2);
  }

  [[noreturn]] static void freed_term_used();

 private:
  static std::size_t hash(Symbol functor, std::span<const Term> arguments) {
    return hash_terms(arguments) * 31 + functor.id();
  }
  static std::uint64_t bits_of(std::uint32_t id, std::uint32_t generation) {
    return (std::uint64_t{generation} << 32) | id;
  }
  // Counts one more reference to a live id (it may be at zero, not yet collected: the caller holds
  // the lock collect() takes, so it is not freed under it). Caller holds the lock.
  std::uint64_t adopt_locked(std::uint32_t id) {
    if (!pinned(id)) counts_[id].fetch_add(1, std::memory_order_relaxed);
    return bits_of(id, entries_[id].generation);
  }
  bool pinned(std::uint32_t id) const { return (counts_[id].load(std::memory_order_relaxed) & kPinned) != 0; }
  // Caller holds the lock.
  void pin_locked(std::uint32_t id) {
    if (pinned(id)) return;
    counts_[id].fetch_or(kPinned, std::memory_order_relaxed);
    const CompoundEntry& e = entries_[id];
    for (std::uint32_t i = 0; i < e.arity; ++i) {
      if (e.arguments[i].is_compound())
        pin_locked(static_cast<std::uint32_t>(e.arguments[i].bits() & kCountMask));
    }
  }
  static bool same(const CompoundEntry& e, Symbol functor, std::span<const Term> arguments) {
    return e.functor == functor && e.arity == arguments.size() &&
           std::equal(arguments.begin(), arguments.end(), e.arguments);
  }
  // Each thread's last pinned terms by hash, found again without the lock: a pinned term's entry never
  // changes, so reading it needs none. Constant-initialised, so a thread pays nothing to have it.
  struct PinnedCache {
    static constexpr std::size_t kLines = 64;
    struct Line {
      std::size_t hash;
      std::uint64_t bits;
      bool valid;
    };
    Line lines[kLines];
  };
  static thread_local PinnedCache pinned_cache;
  // Caller holds the lock.
  std::uint32_t find_locked(std::size_t h, Symbol functor, std::span<const Term> arguments) const {
    return index_.find(h, [&](std::uint32_t id) { return same(entries_[id], functor, arguments); });
  }
  std::uint32_t count(std::uint32_t id) const {
    return static_cast<std::uint32_t>(counts_[id].load(std::memory_order_acquire) & kCountMask);
  }

  std::mutex mutex_;
  IdIndex index_;
  BlockStore<Term, kArgumentBlock> arguments_;
  StableArray<CompoundEntry> entries_;
  CountArray counts_;
  std::uint64_t made_ = 0;
  std::vector<std::uint32_t> free_ids_;  // highest first: back() is the lowest
  std::array<std::vector<Term*>, kReusedArity + 1> free_arguments_;
  std::uint64_t made_at_last_ = 0;  // made_ at the last collection
  std::size_t last_live_ = 0;       // alive after it
};

TextTable& texts() {
  static TextTable* table = new TextTable;  // never destroyed: terms may outlive static destructors
  return *table;
}

thread_local CompoundTable::PinnedCache CompoundTable::pinned_cache{};

CompoundTable& compounds() {
  static CompoundTable* table = new CompoundTable;
  return *table;
}

int kind_rank(Term::Kind k) {
  switch (k) {
    case Term::Kind::none:
      return 0;
    case Term::Kind::variable:
      return 1;
    case Term::Kind::integer:
    case Term::Kind::real:
      return 2;
    case Term::Kind::symbol:
      return 3;
    case Term::Kind::string:
      return 4;
    case Term::Kind::compound:
      return 5;
  }
  return 6;
}

void CompoundTable::freed_term_used() {
  std::fputs(
      "interrap: internal error: a compound term was used after kb::collect_compounds freed it: it was "
      "kept around its reference count (copied with memcpy, or as its bits() in an integer; kb/term.h)\n",
      stderr);
  std::abort();
}

CollectionStats CompoundTable::collect() {
  CollectionStats stats;
  const auto started = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  const std::size_t n = entries_.size();
  stats.live_before = n - free_ids_.size();
  // The terms no Term holds; freeing one drops a reference to each of its arguments, which may free
  // them in turn (a term is made after its arguments, so there are no cycles).
  std::vector<std::uint32_t> unheld;
  for (std::size_t id = 0; id < n; ++id) {
    if (entries_[id].arity > 0 && count(static_cast<std::uint32_t>(id)) == 0)
      unheld.push_back(static_cast<std::uint32_t>(id));
  }
  while (!unheld.empty()) {
    const std::uint32_t id = unheld.back();
    unheld.pop_back();
    CompoundEntry& e = entries_.slot(id);
    if (e.arity == 0 || count(id) != 0) continue;  // freed already, or held again
    Term* arguments = const_cast<Term*>(e.arguments);
    const std::uint32_t arity = e.arity;
    const std::uint32_t generation = e.generation + 1;
    if (arity <= kReusedArity) free_arguments_[arity].push_back(arguments);
    e = CompoundEntry{};
    e.generation = generation;
    counts_[id].store(std::uint64_t{generation} << 32, std::memory_order_relaxed);
    free_ids_.push_back(id);
    ++stats.freed;
    for (std::uint32_t i = 0; i < arity; ++i) {
      Term argument = std::move(arguments[i]);  // the slot is none again, ready for reuse
      if (!argument.is_compound()) continue;
      const auto child = static_cast<std::uint32_t>(argument.bits() & kCountMask);
      argument = Term();
      if (count(child) == 0) unheld.push_back(child);
    }
  }
  // Lowest ids are reused first.
  std::sort(free_ids_.begin(), free_ids_.end(), std::greater<>());
  if (stats.freed > 0) {
    index_.reset(n - free_ids_.size());
    for (std::size_t id = 0; id < n; ++id) {
      const CompoundEntry& e = entries_[id];
      if (e.arity > 0) index_.insert(hash(e.functor, {e.arguments, e.arity}), static_cast<std::uint32_t>(id));
    }
  }
  stats.ran = true;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  last_live_ = n - free_ids_.size();
  made_at_last_ = made_;
  return stats;
}

}  // namespace

InternedCounts interned_counts() {
  return InternedCounts{texts().size(), compounds().size(), texts().bytes() + compounds().bytes(),
                        compounds().made()};
}

// Makes Terms of bits the table counted a reference for.
class CompoundAccess {
 public:
  static Term adopt(std::uint64_t bits) { return Term(Term::Kind::compound, bits); }
};

std::vector<std::string_view> interned_texts(std::size_t from) {
  return texts().since(from);
}

std::vector<Term> interned_compounds(std::size_t from) {
  std::vector<Term> out;
  for (std::uint64_t bits : compounds().made_since(from))
    out.push_back(CompoundAccess::adopt(bits));
  return out;
}

namespace detail {
void retain_compound(std::uint64_t bits) noexcept {
  compounds().retain(bits);
}
void release_compound(std::uint64_t bits) noexcept {
  compounds().release(bits);
}
}  // namespace detail

void pin(const Term& term) {
  if (term.is_compound()) compounds().pin(term.bits());
}

bool is_pinned(const Term& term) {
  return term.is_compound() && compounds().is_pinned(term.bits());
}

CollectionStats collect_compounds() {
  return compounds().collect();
}

CollectionStats collect_compounds_if_grown(std::size_t min_growth) {
  CompoundTable& t = compounds();
  if (!t.grown_since_last(min_growth)) return {};
  return t.collect();
}

Symbol Symbol::intern(std::string_view name) {
  return Symbol(texts().intern(name));
}

std::string_view Symbol::name() const {
  return texts().text(id_);
}

Term Term::real(double value) {
  if (value == 0.0) value = 0.0;  // one zero: -0.0 and 0.0 are the same term
  return Term(Kind::real, std::bit_cast<std::uint64_t>(value));
}

Term Term::string(std::string_view text) {
  return Term(Kind::string, texts().intern(text));
}

Term Term::compound(Symbol functor, std::span<const Term> arguments) {
  if (arguments.empty()) return symbol(functor);
  return Term(Kind::compound, compounds().intern(functor, arguments));
}

Term Term::find_compound(Symbol functor, std::span<const Term> arguments) {
  if (arguments.empty()) return symbol(functor);
  const std::uint64_t bits = compounds().find(functor, arguments);
  return bits == CompoundTable::kAbsent ? Term() : Term(Kind::compound, bits);
}

Term Term::compound(std::string_view functor, std::initializer_list<Term> arguments) {
  return compound(Symbol::intern(functor), std::span<const Term>(arguments.begin(), arguments.size()));
}

bool Term::compound_is_ground() const {
  return compounds().entry(bits_).ground;
}

double Term::as_real() const {
  return std::bit_cast<double>(bits_);
}

std::string_view Term::as_string() const {
  return texts().text(static_cast<std::uint32_t>(bits_));
}

Symbol Term::functor() const {
  if (kind_ == Kind::compound) {
    return compounds().entry(bits_).functor;
  }
  if (kind_ == Kind::symbol) return as_symbol();
  return Symbol();
}

std::span<const Term> Term::arguments() const {
  if (kind_ != Kind::compound) return {};
  const CompoundEntry& e = compounds().entry(bits_);
  return {e.arguments, e.arity};
}

std::strong_ordering compare(const Term& a, const Term& b) {
  if (a == b) return std::strong_ordering::equal;
  const int ra = kind_rank(a.kind()), rb = kind_rank(b.kind());
  if (ra != rb) return ra <=> rb;
  switch (a.kind()) {
    case Term::Kind::none:
      return std::strong_ordering::equal;
    case Term::Kind::variable:
      return a.variable_slot() <=> b.variable_slot();
    case Term::Kind::integer:
    case Term::Kind::real: {
      if (a.is_integer() && b.is_integer()) return a.as_integer() <=> b.as_integer();
      const double x = a.as_number(), y = b.as_number();
      if (x < y) return std::strong_ordering::less;
      if (x > y) return std::strong_ordering::greater;
      // Equal values of different kinds: integers first so the order stays total.
      return a.is_integer() ? std::strong_ordering::less : std::strong_ordering::greater;
    }
    case Term::Kind::symbol:
      return a.as_symbol().name() <=> b.as_symbol().name();
    case Term::Kind::string:
      return a.as_string() <=> b.as_string();
    case Term::Kind::compound: {
      if (auto c = a.arity() <=> b.arity(); c != 0) return c;
      if (auto c = a.functor().name() <=> b.functor().name(); c != 0) return c;
      auto x = a.arguments(), y = b.arguments();
      for (std::size_t i = 0; i < x.size(); ++i) {
        if (auto c = compare(x[i], y[i]); c != 0) return c;
      }
      return std::strong_ordering::equal;
    }
  }
  return std::strong_ordering::equal;
}

std::string_view to_string(Term::Kind kind) {
  switch (kind) {
    case Term::Kind::none:
      return "nothing";
    case Term::Kind::symbol:
      return "symbol";
    case Term::Kind::integer:
      return "integer";
    case Term::Kind::real:
      return "real";
    case Term::Kind::string:
      return "string";
    case Term::Kind::variable:
      return "variable";
    case Term::Kind::compound:
      return "compound term";
  }
  return "term";
}

std::string to_string(const PredicateKey& key) {
  return std::string(key.name.name()) + "/" + std::to_string(key.arity);
}

}  // namespace interrap::kb
