#pragma once
// Formulas over the knowledge base: atoms, not, and, or, comparisons of arithmetic expressions.
//
// Variables are numbered slots. A VariableTable names the slots of one scope (a standalone query, or
// every condition and body of one pattern of behaviour), so all formulas of a scope share bindings.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"
#include "kb/term.h"

namespace interrap::kb {

/// The names of the variable slots of one scope.
class VariableTable {
 public:
  /// The slot of `name`, adding it when new.
  std::uint32_t slot(std::string_view name);
  /// The slot of `name` if it exists.
  std::optional<std::uint32_t> find(std::string_view name) const;
  std::string_view name(std::uint32_t slot) const { return names_[slot]; }
  std::uint32_t size() const { return static_cast<std::uint32_t>(names_.size()); }

  /// Lower-case names declared here are variables too (a pattern's :args); without a declaration a
  /// name is a variable when it starts with an upper-case letter or '_'.
  void declare(std::string_view name) { slot(name); }
  bool is_variable_name(std::string_view name) const;

 private:
  std::vector<std::string> names_;
};

enum class ArithmeticOp : std::uint8_t { add, subtract, multiply, divide, negate, abs, min, max, sqrt, dist };
enum class CompareOp : std::uint8_t { equal, not_equal, less, less_equal, greater, greater_equal };

/// The source text of an operator ("+", "abs", "<=", ...).
std::string_view to_string(ArithmeticOp op);
std::string_view to_string(CompareOp op);

/// An arithmetic expression: a term (constant or variable), an operation, or a lookup.
///
/// A lookup `f(a1, ..., an)` in an expression (f not one of the built-in functions) stands for the
/// value V of the fact `f(a1, ..., an, V)`: `return_status(walk_ahead) = failure` reads the fact
/// `return_status(walk_ahead, failure)`. A lookup with several matching facts yields each in turn.
struct Expression {
  enum class Kind : std::uint8_t { term, operation, lookup };

  Kind kind = Kind::term;
  Term term;                            ///< term: the constant or variable
  ArithmeticOp op = ArithmeticOp::add;  ///< operation
  Symbol functor;                       ///< lookup: the predicate, whose arity is arguments + 1
  std::vector<Term> arguments;          ///< lookup arguments
  std::vector<Expression> operands;     ///< operation operands
  SourcePosition position;

  static Expression constant(Term t, SourcePosition p = {});
  static Expression operation(ArithmeticOp op, std::vector<Expression> operands, SourcePosition p = {});
  static Expression lookup(Symbol functor, std::vector<Term> arguments, SourcePosition p = {});

  friend bool operator==(const Expression&, const Expression&);
};

/// A formula.
struct Formula {
  enum class Kind : std::uint8_t { truth, falsity, atom, negation, conjunction, disjunction, comparison };

  Kind kind = Kind::truth;
  PredicateKey predicate;           ///< atom
  std::vector<Term> arguments;      ///< atom arguments: terms, possibly with variables
  std::vector<Formula> children;    ///< negation (one), conjunction and disjunction (two or more)
  CompareOp op = CompareOp::equal;  ///< comparison
  std::vector<Expression> sides;    ///< comparison: left and right
  SourcePosition position;

  static Formula truth(SourcePosition p = {});
  static Formula falsity(SourcePosition p = {});
  static Formula atom(Symbol predicate, std::vector<Term> arguments, SourcePosition p = {});
  /// The atom a symbol or compound term denotes.
  static Formula atom(const Term& callable, SourcePosition p = {});
  static Formula negation(Formula f, SourcePosition p = {});
  static Formula conjunction(std::vector<Formula> parts, SourcePosition p = {});
  static Formula disjunction(std::vector<Formula> parts, SourcePosition p = {});
  static Formula comparison(CompareOp op, Expression left, Expression right, SourcePosition p = {});

  /// The atom as a term (symbol or compound), for atoms only.
  Term atom_term() const;
  /// The top-level conjuncts: the children of a conjunction, or the formula itself.
  std::vector<const Formula*> conjuncts() const;
  /// Appends every predicate the formula reads (atoms and lookups), each once.
  void collect_predicates(std::vector<PredicateKey>& out) const;

  /// Structural equality, ignoring source positions.
  friend bool operator==(const Formula&, const Formula&);
};

/// Appends every predicate an expression looks up.
void collect_predicates(const Expression& e, std::vector<PredicateKey>& out);

/// Pins (kb::pin) every compound term of a formula or an expression: its atoms' arguments, its
/// comparisons' sides. For formulas that live as long as the process and that several threads
/// evaluate, whose terms those threads would otherwise copy and count at once.
void pin_terms(const Formula& f);
void pin_terms(const Expression& e);

}  // namespace interrap::kb
