#pragma once
// Evaluation of formulas against fact bases by unification: every solution, as variable bindings.
//
// Semantics, chosen where the paper is silent (docs/knowledge-base.md):
//  - a conjunction binds left to right, so `at(A, X, Y) and store(S, X, Y)` is a join on X and Y;
//  - `not F` is negation as failure: it holds when F has no solution under the current bindings, and
//    binds nothing (variables first met inside F are local to it);
//  - `L = R` binds L (or R) when it is an unbound variable; otherwise both sides are evaluated and
//    compared, numbers by value (2 = 2.0) and other terms structurally;
//  - `<`, `<=`, `>`, `>=` compare numbers only; an expression that cannot be computed (an unbound
//    variable, a symbol in arithmetic, division by zero, sqrt of a negative) has no value, so the
//    comparison is false.

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <vector>

#include "kb/fact_base.h"
#include "kb/formula.h"
#include "kb/function_ref.h"

namespace interrap::kb {

/// Values of the variable slots of one scope, with a trail so that bindings can be undone.
class Bindings {
 public:
  explicit Bindings(std::uint32_t slots = 0) : values_(slots) {}

  std::uint32_t size() const { return static_cast<std::uint32_t>(values_.size()); }
  /// Makes room for `slots` slots; new slots are unbound.
  void resize(std::uint32_t slots) { values_.resize(slots); }
  const Term& operator[](std::uint32_t slot) const { return values_[slot]; }
  bool bound(std::uint32_t slot) const { return !values_[slot].is_none(); }
  void bind(std::uint32_t slot, const Term& value) {
    values_[slot] = value;
    trail_.push_back(slot);
  }
  /// Sets a slot without recording it on the trail: the value survives undo().
  void set(std::uint32_t slot, const Term& value) { values_[slot] = value; }
  std::size_t mark() const { return trail_.size(); }
  /// Unbinds every slot bound since `mark`.
  void undo(std::size_t mark) {
    while (trail_.size() > mark) {
      // A slot past the end was a lookup's scratch slot, already dropped by resize.
      if (trail_.back() < values_.size()) values_[trail_.back()] = Term();
      trail_.pop_back();
    }
  }
  /// Forgets the trail, keeping the values: what is bound now stays bound.
  void commit() { trail_.clear(); }
  /// Unbinds every slot.
  void reset() {
    std::fill(values_.begin(), values_.end(), Term());
    trail_.clear();
  }
  std::span<const Term> values() const { return values_; }

 private:
  std::vector<Term> values_;
  std::vector<std::uint32_t> trail_;
};

/// The fact bases a query reads, in order: one layer, or several layers of the blackboard.
class FactSource {
 public:
  FactSource(const FactBase& base) : bases_{&base}, count_(1) {}  // NOLINT: a view
  FactSource(std::initializer_list<const FactBase*> bases);
  std::span<const FactBase* const> bases() const { return {bases_.data(), count_}; }

 private:
  std::array<const FactBase*, 3> bases_{};
  std::size_t count_ = 0;
};

/// Called for each solution with the bindings of that solution; returns true to stop the search.
using SolutionVisitor = FunctionRef<bool(Bindings&)>;

/// Enumerates the solutions of `f`. Returns true when `visit` stopped the search, leaving the bindings
/// of that solution in place; otherwise every binding made is undone. The fact bases must not change
/// while the search runs.
bool solve(const Formula& f, const FactSource& facts, Bindings& bindings, SolutionVisitor visit);

/// True when `f` has a solution; the bindings are left as they were.
bool holds(const Formula& f, const FactSource& facts, Bindings& bindings);

/// Finds the first solution and keeps its bindings; false, with the bindings unchanged, when none.
bool solve_first(const Formula& f, const FactSource& facts, Bindings& bindings);

/// Every solution: the values of all `slots` slots per solution, in search order.
std::vector<std::vector<Term>> all_solutions(const Formula& f, const FactSource& facts, std::uint32_t slots);

/// The values of an expression, one call each (a lookup can have several); returns true when stopped.
bool evaluate(const Expression& e, const FactSource& facts, Bindings& bindings,
              FunctionRef<bool(const Term&)> visit);

/// The first value of an expression, if it has one.
std::optional<Term> evaluate_first(const Expression& e, const FactSource& facts, Bindings& bindings);

/// Unifies a term that may contain variables with a ground term, binding variables on the trail.
/// On failure the bindings made are undone.
bool unify(const Term& pattern, const Term& ground, Bindings& bindings);

/// Replaces every bound variable of `t` by its value. Unbound variables stay.
Term substitute(const Term& t, const Bindings& bindings);

/// True when two values are equal for `=`: numbers by value, everything else structurally.
bool values_equal(const Term& a, const Term& b);

}  // namespace interrap::kb
