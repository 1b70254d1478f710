#include "kb/term.h"

#include <dirent.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
#define INTERRAP_KB_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define INTERRAP_KB_ASAN 1
#endif
#endif

namespace interrap::kb {
namespace {

// Append-only storage whose elements never move, so readers need no lock once they hold an index.
// kChunkBits: 4,096 elements a chunk keeps the first allocation small; kMaxChunks: 2^16 chunks give
// 268 million entries, far beyond what a run interns, in a 512 KiB table of chunk pointers.
template <typename T>
class StableArray {
 public:
  static constexpr std::size_t kChunkBits = 12;
  static constexpr std::size_t kChunkSize = std::size_t{1} << kChunkBits;
  static constexpr std::size_t kMaxChunks = std::size_t{1} << 16;

  ~StableArray() {
    for (auto& c : chunks_)
      delete[] c.load(std::memory_order_relaxed);
  }

  // Caller holds the writer lock.
  std::uint32_t push(T value) {
    const std::size_t index = size_;
    const std::size_t chunk = index >> kChunkBits;
    if (chunk >= kMaxChunks) throw std::length_error("kb intern table full");
    T* storage = chunks_[chunk].load(std::memory_order_relaxed);
    if (storage == nullptr) {
      storage = new T[kChunkSize];
      chunks_[chunk].store(storage, std::memory_order_release);
    }
    storage[index & (kChunkSize - 1)] = std::move(value);
    ++size_;
    return static_cast<std::uint32_t>(index);
  }

  std::size_t size() const { return size_; }
  const T& operator[](std::size_t index) const {
    return chunks_[index >> kChunkBits].load(std::memory_order_acquire)[index & (kChunkSize - 1)];
  }
  // Caller holds the writer lock, and no reader holds `index` (a collection freed it).
  T& slot(std::size_t index) {
    return chunks_[index >> kChunkBits].load(std::memory_order_relaxed)[index & (kChunkSize - 1)];
  }

 private:
  std::array<std::atomic<T*>, kMaxChunks> chunks_{};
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
  T* allocate(std::size_t n) {
    if (blocks_.empty() || used_ + n > block_size_) {
      if (!blocks_.empty()) block_sizes_.push_back(block_size_);
      block_size_ = std::max(kBlock, n);
      blocks_.push_back(std::make_unique<T[]>(block_size_));
      used_ = 0;
    }
    T* p = blocks_.back().get() + used_;
    used_ += n;
    handed_out_ += n;
    return p;
  }
  std::size_t handed_out() const { return handed_out_; }
  // Adds the [begin, end) byte ranges of the blocks to `out`.
  void ranges(std::vector<std::pair<std::uintptr_t, std::uintptr_t>>& out) const {
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      const auto begin = reinterpret_cast<std::uintptr_t>(blocks_[i].get());
      const std::size_t n = i + 1 == blocks_.size() ? block_size_ : block_sizes_[i];
      out.emplace_back(begin, begin + n * sizeof(T));
    }
  }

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
  std::uint64_t serial = 0;  // how many compound terms were made before this one
};

// Hash-consed compound terms: equal functor and arguments give the same id. collect() frees the
// ones nothing refers to (collect_compounds in kb/term.h); their ids and argument storage are reused.
class CompoundTable {
 public:
  // kArgumentBlock: arguments are stored contiguously in blocks this large.
  static constexpr std::size_t kArgumentBlock = 16384;
  // Arities up to this have their freed argument storage reused; larger ones are rare and keep it.
  static constexpr std::size_t kReusedArity = 16;

  std::uint32_t intern(Symbol functor, std::span<const Term> arguments) {
    const std::size_t h = hash(functor, arguments);
    std::lock_guard lock(mutex_);
    if (const std::uint32_t id = find_locked(h, functor, arguments); id != kAbsent) return id;
    Term* stored = nullptr;
    if (arguments.size() <= kReusedArity && !free_arguments_[arguments.size()].empty()) {
      stored = free_arguments_[arguments.size()].back();
      free_arguments_[arguments.size()].pop_back();
    } else {
      stored = arguments_.allocate(arguments.size());
    }
    bool ground = true;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
      stored[i] = arguments[i];
      if (!arguments[i].is_ground()) ground = false;
    }
    const CompoundEntry entry{functor, static_cast<std::uint32_t>(arguments.size()), stored, ground, made_++};
    std::uint32_t id;
    if (!free_ids_.empty()) {
      id = free_ids_.back();
      free_ids_.pop_back();
      entries_.slot(id) = entry;
    } else {
      id = entries_.push(entry);
    }
    index_.insert(h, id);
    return id;
  }
  static constexpr std::uint32_t kAbsent = IdIndex::kEmpty;
  // The id of the compound, or kAbsent when it was never interned.
  std::uint32_t find(Symbol functor, std::span<const Term> arguments) {
    const std::size_t h = hash(functor, arguments);
    std::lock_guard lock(mutex_);
    return find_locked(h, functor, arguments);
  }
  const CompoundEntry& entry(std::uint32_t id) const { return entries_[id]; }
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
    return arguments_.handed_out() * sizeof(Term) + entries_.size() * sizeof(CompoundEntry) + index_.bytes();
  }
  // The live compound terms made as the `from`th or later, in the order made.
  std::vector<std::uint32_t> made_since(std::uint64_t from) {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> found;
    for (std::size_t id = 0; id < entries_.size(); ++id) {
      const CompoundEntry& e = entries_[id];
      if (e.arity > 0 && e.serial >= from) found.emplace_back(e.serial, static_cast<std::uint32_t>(id));
    }
    std::sort(found.begin(), found.end());
    std::vector<std::uint32_t> out;
    for (const auto& f : found)
      out.push_back(f.second);
    return out;
  }

  CollectionStats collect();
  // True when at least max(min_growth, half the live ones at the last collection) were made since.
  bool grown_since_last(std::size_t min_growth) {
    std::lock_guard lock(mutex_);
    return made_ - made_at_last_ >= std::max<std::uint64_t>(min_growth, last_live_ / 2);
  }

 private:
  static std::size_t hash(Symbol functor, std::span<const Term> arguments) {
    return hash_terms(arguments) * 31 + functor.id();
  }
  // Caller holds the lock.
  std::uint32_t find_locked(std::size_t h, Symbol functor, std::span<const Term> arguments) const {
    return index_.find(h, [&](std::uint32_t id) {
      const CompoundEntry& e = entries_[id];
      return e.functor == functor && e.arity == arguments.size() &&
             std::equal(arguments.begin(), arguments.end(), e.arguments);
    });
  }
  void scan(std::uintptr_t begin, std::uintptr_t end, std::vector<std::uint8_t>& marked,
            std::vector<std::uint32_t>& stack) const;

  std::mutex mutex_;
  IdIndex index_;
  BlockStore<Term, kArgumentBlock> arguments_;
  StableArray<CompoundEntry> entries_;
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

CompoundTable& compounds() {
  static CompoundTable* table = new CompoundTable;
  return *table;
}

// Threads of this process, from /proc/self/task; 0 when it cannot be read.
std::size_t thread_count() {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return 0;
  std::size_t n = 0;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] != '.') ++n;
  }
  closedir(dir);
  return n;
}

struct Region {
  std::uintptr_t begin = 0, end = 0;
};

// The private, readable and writable mappings of the process: heap, stacks, anonymous memory, the
// data and bss of the program and its libraries. Every Term the process holds is in one of them.
std::vector<Region> writable_regions() {
  std::vector<Region> out;
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    unsigned long begin = 0, end = 0;
    char perms[5] = {};
    if (std::sscanf(line.c_str(), "%lx-%lx %4s", &begin, &end, perms) != 3) continue;
    if (perms[0] != 'r' || perms[1] != 'w' || perms[3] != 'p') continue;
    if (line.find("[vvar]") != std::string::npos || line.find("[vsyscall]") != std::string::npos) continue;
    // A device's memory is not the process's data, and reading it may have effects.
    if (const auto path = line.find(" /dev/"); path != std::string::npos && line.find(" /dev/zero") != path)
      continue;
    out.push_back(Region{begin, end});
  }
  return out;
}

[[noreturn]] void freed_term_used() {
  std::fputs(
      "interrap: internal error: a compound term freed by kb::collect_compounds was used; something "
      "held it where the collector does not look (kb/term.h)\n",
      stderr);
  std::abort();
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

void CompoundTable::scan(std::uintptr_t begin, std::uintptr_t end, std::vector<std::uint8_t>& marked,
                         std::vector<std::uint32_t>& stack) const {
  const std::size_t n = marked.size();
  constexpr auto kCompound = static_cast<std::uint8_t>(Term::Kind::compound);
  // A Term is 16 bytes, 8-aligned: the id in the first 8, the kind in the ninth.
  for (std::uintptr_t p = (begin + 7) & ~std::uintptr_t{7}; p + 16 <= end; p += 8) {
    std::uint64_t bits;
    std::memcpy(&bits, reinterpret_cast<const void*>(p), sizeof bits);
    if (bits >= n || marked[bits]) continue;
    std::uint8_t kind;
    std::memcpy(&kind, reinterpret_cast<const void*>(p + 8), 1);
    if (kind != kCompound || entries_[bits].arity == 0) continue;
    marked[bits] = 1;
    stack.push_back(static_cast<std::uint32_t>(bits));
    while (!stack.empty()) {
      const CompoundEntry& e = entries_[stack.back()];
      stack.pop_back();
      for (std::uint32_t i = 0; i < e.arity; ++i) {
        const Term& a = e.arguments[i];
        if (a.kind() != Term::Kind::compound || marked[a.bits()]) continue;
        marked[a.bits()] = 1;
        stack.push_back(static_cast<std::uint32_t>(a.bits()));
      }
    }
  }
}

CollectionStats CompoundTable::collect() {
  CollectionStats stats;
#ifdef INTERRAP_KB_ASAN
  stats.skipped = "not under AddressSanitizer, whose shadow memory is too large to scan";
  return stats;
#else
  if (thread_count() != 1) {
    stats.skipped = "the process has more than one thread";
    std::lock_guard lock(mutex_);
    made_at_last_ = made_;  // asked again after as many more are made, not at once
    return stats;
  }
  // Callee-saved registers to the stack, which is scanned: a Term the caller keeps in a register is
  // seen too.
  __builtin_unwind_init();
  const auto started = std::chrono::steady_clock::now();
  std::lock_guard lock(mutex_);
  const std::size_t n = entries_.size();
  stats.live_before = n - free_ids_.size();
  // Everything the scan needs is allocated before it: an allocation could unmap a region in the list.
  std::vector<std::uint8_t> marked(n, 0);
  std::vector<std::uint32_t> stack;
  stack.reserve(n);
  std::vector<std::pair<std::uintptr_t, std::uintptr_t>> excluded;  // the arguments: reached by marking
  arguments_.ranges(excluded);
  std::sort(excluded.begin(), excluded.end());
  const std::vector<Region> regions = writable_regions();
  for (const Region& r : regions) {
    std::uintptr_t from = r.begin;
    for (const auto& [b, e] : excluded) {
      if (e <= from || b >= r.end) continue;
      if (b > from) scan(from, b, marked, stack);
      from = std::max(from, e);
    }
    if (from < r.end) scan(from, r.end, marked, stack);
    stats.scanned_bytes += r.end - r.begin;
  }
  for (std::size_t id = 0; id < n; ++id) {
    CompoundEntry& e = entries_.slot(id);
    if (e.arity == 0 || marked[id]) continue;
    if (e.arity <= kReusedArity) free_arguments_[e.arity].push_back(const_cast<Term*>(e.arguments));
    e = CompoundEntry{};
    free_ids_.push_back(static_cast<std::uint32_t>(id));
    ++stats.freed;
  }
  // Lowest ids are reused first.
  std::sort(free_ids_.begin(), free_ids_.end(), std::greater<>());
  index_.reset(n - free_ids_.size());
  for (std::size_t id = 0; id < n; ++id) {
    const CompoundEntry& e = entries_[id];
    if (e.arity > 0) index_.insert(hash(e.functor, {e.arguments, e.arity}), static_cast<std::uint32_t>(id));
  }
  stats.ran = true;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  last_live_ = n - free_ids_.size();
  made_at_last_ = made_;
  return stats;
#endif
}

}  // namespace

InternedCounts interned_counts() {
  return InternedCounts{texts().size(), compounds().size(), texts().bytes() + compounds().bytes(),
                        compounds().made()};
}

std::vector<Term> interned_compounds(std::size_t from) {
  std::vector<Term> out;
  for (std::uint32_t id : compounds().made_since(from))
    out.push_back(Term::compound_with_id(id));
  return out;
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
  const std::uint32_t id = compounds().find(functor, arguments);
  return id == CompoundTable::kAbsent ? Term() : Term(Kind::compound, id);
}

Term Term::compound(std::string_view functor, std::initializer_list<Term> arguments) {
  return compound(Symbol::intern(functor), std::span<const Term>(arguments.begin(), arguments.size()));
}

bool Term::compound_is_ground() const {
  const CompoundEntry& e = compounds().entry(static_cast<std::uint32_t>(bits_));
  if (e.arity == 0) freed_term_used();
  return e.ground;
}

double Term::as_real() const {
  return std::bit_cast<double>(bits_);
}

std::string_view Term::as_string() const {
  return texts().text(static_cast<std::uint32_t>(bits_));
}

Symbol Term::functor() const {
  if (kind_ == Kind::compound) {
    const CompoundEntry& e = compounds().entry(static_cast<std::uint32_t>(bits_));
    if (e.arity == 0) freed_term_used();
    return e.functor;
  }
  if (kind_ == Kind::symbol) return as_symbol();
  return Symbol();
}

std::span<const Term> Term::arguments() const {
  if (kind_ != Kind::compound) return {};
  const CompoundEntry& e = compounds().entry(static_cast<std::uint32_t>(bits_));
  if (e.arity == 0) freed_term_used();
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
