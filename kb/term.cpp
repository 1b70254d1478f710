#include "kb/term.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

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

 private:
  std::vector<std::unique_ptr<T[]>> blocks_;
  std::size_t used_ = 0;
  std::size_t block_size_ = 0;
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
  std::uint32_t arity = 0;
  const Term* arguments = nullptr;
  bool ground = true;
};

// Hash-consed compound terms: equal functor and arguments give the same id.
class CompoundTable {
 public:
  // kArgumentBlock: arguments are stored contiguously in blocks this large.
  static constexpr std::size_t kArgumentBlock = 16384;

  std::uint32_t intern(Symbol functor, std::span<const Term> arguments) {
    const std::size_t h = hash(functor, arguments);
    std::lock_guard lock(mutex_);
    if (const std::uint32_t id = find_locked(h, functor, arguments); id != kAbsent) return id;
    Term* stored = arguments_.allocate(arguments.size());
    bool ground = true;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
      stored[i] = arguments[i];
      if (!arguments[i].is_ground()) ground = false;
    }
    const std::uint32_t id =
        entries_.push(CompoundEntry{functor, static_cast<std::uint32_t>(arguments.size()), stored, ground});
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
  std::size_t size() {
    std::lock_guard lock(mutex_);
    return entries_.size();
  }
  std::size_t bytes() {
    std::lock_guard lock(mutex_);
    return arguments_.handed_out() * sizeof(Term) + entries_.size() * sizeof(CompoundEntry) + index_.bytes();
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

  std::mutex mutex_;
  IdIndex index_;
  BlockStore<Term, kArgumentBlock> arguments_;
  StableArray<CompoundEntry> entries_;
};

TextTable& texts() {
  static TextTable* table = new TextTable;  // never destroyed: terms may outlive static destructors
  return *table;
}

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

}  // namespace

InternedCounts interned_counts() {
  return InternedCounts{texts().size(), compounds().size(), texts().bytes() + compounds().bytes()};
}

std::vector<Term> interned_compounds(std::size_t from) {
  std::vector<Term> out;
  for (std::size_t id = from, n = compounds().size(); id < n; ++id)
    out.push_back(Term::compound_with_id(static_cast<std::uint32_t>(id)));
  return out;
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
  return compounds().entry(static_cast<std::uint32_t>(bits_)).ground;
}

double Term::as_real() const {
  return std::bit_cast<double>(bits_);
}

std::string_view Term::as_string() const {
  return texts().text(static_cast<std::uint32_t>(bits_));
}

Symbol Term::functor() const {
  if (kind_ == Kind::compound) return compounds().entry(static_cast<std::uint32_t>(bits_)).functor;
  if (kind_ == Kind::symbol) return as_symbol();
  return Symbol();
}

std::span<const Term> Term::arguments() const {
  if (kind_ != Kind::compound) return {};
  const CompoundEntry& e = compounds().entry(static_cast<std::uint32_t>(bits_));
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
