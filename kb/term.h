#pragma once
// Terms of the knowledge base: interned symbols, integers, reals, strings, variables and compound terms.
//
// Symbols, strings and compound terms are interned in process-wide tables, so a Term is a 16-byte value
// whose equality and hash are those of its bits: two ground compound terms are equal exactly when their
// ids are. Interning is thread-safe; reading an interned term never locks.
//
// Ownership (docs/knowledge-base.md, "Who owns a term"): a Term holding a compound term is a counted
// reference to it, as cvc5's Node is: copying one adds one to the term's count (a relaxed atomic add),
// destroying one takes one off; no other kind is counted, and copying them costs one predicted branch.
// A compound term nobody holds is freed by the next collect_compounds (its id and storage reused); a
// Term that was copied around the count (memcpy, its bits() kept in an integer) and used after that is
// detected by the generation in its bits and aborts with a message, it never reads another term.

#include <compare>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace interrap::kb {

namespace detail {
// The counted references of compound terms (see Term); out of line, called for compound terms only.
void retain_compound(std::uint64_t bits) noexcept;
void release_compound(std::uint64_t bits) noexcept;
}  // namespace detail

/// An interned name: a predicate, functor or constant. Equal names give equal symbols.
class Symbol {
 public:
  constexpr Symbol() = default;
  /// The symbol of `name`, interning it on first use.
  static Symbol intern(std::string_view name);

  std::string_view name() const;
  constexpr std::uint32_t id() const { return id_; }
  /// False only for the default-constructed symbol, which names nothing.
  constexpr bool valid() const { return id_ != 0; }
  static constexpr Symbol from_id(std::uint32_t id) { return Symbol(id); }

  friend constexpr bool operator==(Symbol, Symbol) = default;

 private:
  constexpr explicit Symbol(std::uint32_t id) : id_(id) {}
  std::uint32_t id_ = 0;
};

/// A term. The default-constructed term is `none`, which the query engine uses for an unbound slot.
/// A compound term is a counted reference (see the file's comment): it stays alive while a Term holds
/// it, wherever that Term is. Copies may be made and dropped on any thread at once.
class Term {
 public:
  enum class Kind : std::uint8_t { none, symbol, integer, real, string, variable, compound };

  constexpr Term() = default;
  constexpr Term(const Term& other) noexcept : bits_(other.bits_), kind_(other.kind_) {
    if (kind_ == Kind::compound) detail::retain_compound(bits_);
  }
  /// The moved-from term is none.
  constexpr Term(Term&& other) noexcept : bits_(other.bits_), kind_(other.kind_) {
    other.bits_ = 0;
    other.kind_ = Kind::none;
  }
  constexpr Term& operator=(const Term& other) noexcept {
    if (other.kind_ == Kind::compound) detail::retain_compound(other.bits_);
    if (kind_ == Kind::compound) detail::release_compound(bits_);
    bits_ = other.bits_;
    kind_ = other.kind_;
    return *this;
  }
  constexpr Term& operator=(Term&& other) noexcept {
    if (this != &other) {
      if (kind_ == Kind::compound) detail::release_compound(bits_);
      bits_ = other.bits_;
      kind_ = other.kind_;
      other.bits_ = 0;
      other.kind_ = Kind::none;
    }
    return *this;
  }
  constexpr ~Term() {
    if (kind_ == Kind::compound) detail::release_compound(bits_);
  }

  static Term symbol(Symbol s) { return Term(Kind::symbol, s.id()); }
  static Term symbol(std::string_view name) { return symbol(Symbol::intern(name)); }
  static constexpr Term integer(std::int64_t value) {
    return Term(Kind::integer, static_cast<std::uint64_t>(value));
  }
  static Term real(double value);
  /// A string literal; its text is interned.
  static Term string(std::string_view text);
  /// A variable standing for slot `slot` of the bindings it is evaluated against.
  static constexpr Term variable(std::uint32_t slot) { return Term(Kind::variable, slot); }
  /// The compound term `functor(arguments...)`; with no arguments this is the symbol `functor`.
  static Term compound(Symbol functor, std::span<const Term> arguments);
  static Term compound(std::string_view functor, std::initializer_list<Term> arguments);
  /// The compound term `functor(arguments...)` if it was ever made, else none; interns nothing. A term
  /// that was never made is in no fact, so matching needs no more than this.
  static Term find_compound(Symbol functor, std::span<const Term> arguments);

  constexpr Kind kind() const { return kind_; }
  constexpr bool is_none() const { return kind_ == Kind::none; }
  constexpr bool is_symbol() const { return kind_ == Kind::symbol; }
  constexpr bool is_integer() const { return kind_ == Kind::integer; }
  constexpr bool is_real() const { return kind_ == Kind::real; }
  constexpr bool is_number() const { return kind_ == Kind::integer || kind_ == Kind::real; }
  constexpr bool is_string() const { return kind_ == Kind::string; }
  constexpr bool is_variable() const { return kind_ == Kind::variable; }
  constexpr bool is_compound() const { return kind_ == Kind::compound; }
  /// True for a symbol or a compound term: what can stand as an atom of a formula.
  constexpr bool is_callable() const { return kind_ == Kind::symbol || kind_ == Kind::compound; }
  /// True when the term contains no variable.
  bool is_ground() const {
    if (kind_ == Kind::compound) return compound_is_ground();
    return kind_ != Kind::variable && kind_ != Kind::none;
  }

  Symbol as_symbol() const { return Symbol::from_id(static_cast<std::uint32_t>(bits_)); }
  constexpr std::int64_t as_integer() const { return static_cast<std::int64_t>(bits_); }
  double as_real() const;
  /// The value of an integer or real as a double.
  double as_number() const { return is_integer() ? static_cast<double>(as_integer()) : as_real(); }
  std::string_view as_string() const;
  constexpr std::uint32_t variable_slot() const { return static_cast<std::uint32_t>(bits_); }

  /// The functor of a compound term, or the symbol itself for a symbol.
  Symbol functor() const;
  /// The arguments of a compound term; empty for every other kind. They live as long as a Term holds
  /// the compound term.
  std::span<const Term> arguments() const;
  std::uint32_t arity() const { return static_cast<std::uint32_t>(arguments().size()); }

  /// The value's bits: for a compound term its id in the low 32 and its slot's generation in the high
  /// 32, for a symbol or string its id. Kept in an integer they are no reference (see the file's comment).
  constexpr std::uint64_t bits() const { return bits_; }
  friend constexpr bool operator==(const Term& a, const Term& b) {
    return a.bits_ == b.bits_ && a.kind_ == b.kind_;
  }

 private:
  friend class CompoundAccess;
  // Takes over one reference the table counted for it (a compound term), adds none.
  constexpr Term(Kind kind, std::uint64_t bits) : bits_(bits), kind_(kind) {}
  bool compound_is_ground() const;
  std::uint64_t bits_ = 0;
  Kind kind_ = Kind::none;
};

/// A hash of a term, consistent with operator==.
struct TermHash {
  std::size_t operator()(const Term& t) const noexcept {
    std::uint64_t x = t.bits() ^ (static_cast<std::uint64_t>(t.kind()) << 59);
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    return static_cast<std::size_t>(x);
  }
};

/// How many texts (symbol names and strings) and compound terms are interned. Texts live as long as
/// the process; compound terms until collect_compounds finds no Term holds them.
struct InternedCounts {
  std::size_t texts = 0;
  std::size_t compounds = 0;  ///< alive: made and not collected
  /// What they take: characters, arguments, entries and index slots (not the unused rest of the
  /// blocks they are allocated in, which makes the heap grow in steps).
  std::size_t bytes = 0;
  std::uint64_t made = 0;  ///< compound terms made so far, collected ones included
};
InternedCounts interned_counts();
/// The live compound terms made after the first `from` (in the order made), to see what a run that
/// keeps growing the table makes: `interned_compounds(interned_counts().made)` later.
std::vector<Term> interned_compounds(std::size_t from);
/// The texts interned after the first `from` (InternedCounts::texts), in the order interned: what
/// names and strings a long run keeps making (texts live as long as the process).
std::vector<std::string_view> interned_texts(std::size_t from);

/// Pins a compound term for the life of the process: collect_compounds never frees it (nor the compound
/// terms in it), and copying or dropping a Term of it no longer writes its count. For the terms many
/// threads use every cycle, a vocabulary the agents share (docs/knowledge-base.md, "Terms threads
/// share"): unpinned, the count's cache line moves between the cores at every copy; pinned, it stays in
/// every core's cache, and making the term again (Term::compound) finds it without the table's lock.
/// Nothing for other kinds of term, which are not counted.
void pin(const Term& term);
/// Whether `term` is a pinned compound term.
bool is_pinned(const Term& term);

/// What collect_compounds did.
struct CollectionStats {
  bool ran = false;
  std::size_t live_before = 0;
  std::size_t freed = 0;
  double seconds = 0.0;
};
/// Frees the compound terms no Term holds any more (their count is zero, the terms they contain lose
/// one reference and are freed too when that was their last), for their ids and storage to be reused,
/// so that a process that runs for weeks and keeps making new terms (messages that name orders, plans,
/// joint plans) stays bounded. Precise: it reads the counts, never the process's memory. Texts (symbol
/// names, strings) are not collected. Thread-safe: it takes the table's lock and frees only what no
/// thread holds, so it may run while other threads use terms; a runner calls it between steps, where
/// its cost (proportional to the compound terms alive) does not fall inside a cycle.
CollectionStats collect_compounds();
/// collect_compounds when at least max(min_growth, half of those alive after the last collection)
/// compound terms were made since, so that collecting costs a constant share of making terms.
CollectionStats collect_compounds_if_grown(std::size_t min_growth = 2048);

/// Hash of a sequence of terms (a fact's arguments). Inline: every fact-base probe starts with it.
/// One multiply per term and one final mix, which brings the high bits (of reals, say) down to the
/// low bits that pick a table slot; mixing every term fully would lengthen the dependency chain.
inline std::size_t hash_terms(std::span<const Term> terms) noexcept {
  std::uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (const Term& t : terms)
    h = (h ^ t.bits() ^ (static_cast<std::uint64_t>(t.kind()) << 59)) * 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 31;
  h *= 0x94d049bb133111ebULL;
  h ^= h >> 29;
  return static_cast<std::size_t>(h);
}

/// A total order on terms that does not depend on interning order: by kind (numbers first, compared
/// by value), then symbols and strings by text, compound terms by arity, functor name and arguments.
/// Used wherever output must be deterministic.
std::strong_ordering compare(const Term& a, const Term& b);

/// The printable name of a kind ("symbol", "integer", ...), for diagnostics.
std::string_view to_string(Term::Kind kind);

/// A predicate: a name with an arity (`my_pos/2`).
struct PredicateKey {
  Symbol name;
  std::uint32_t arity = 0;

  constexpr std::uint64_t packed() const { return (static_cast<std::uint64_t>(name.id()) << 32) | arity; }
  friend constexpr bool operator==(const PredicateKey&, const PredicateKey&) = default;
};

struct PredicateKeyHash {
  std::size_t operator()(const PredicateKey& k) const noexcept {
    return TermHash{}(Term::integer(static_cast<std::int64_t>(k.packed())));
  }
};

/// `name/arity`.
std::string to_string(const PredicateKey& key);

}  // namespace interrap::kb

template <>
struct std::hash<interrap::kb::Term> : interrap::kb::TermHash {};
template <>
struct std::hash<interrap::kb::PredicateKey> : interrap::kb::PredicateKeyHash {};
