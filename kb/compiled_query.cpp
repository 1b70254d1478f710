#include "kb/compiled_query.h"

#include <array>
#include <bit>
#include <memory>
#include <new>

namespace interrap::kb {
namespace {

// kMaxCompiledArity: atoms up to this arity resolve their arguments into a stack buffer; wider ones
// (none in the shipped domains) are left to kb::solve.
constexpr std::size_t kMaxCompiledArity = 8;

bool simple(const Term& t) {
  return t.is_variable() || t.is_ground();
}

// The value of a compiled operand now: a constant, a variable's value, or none when it is unbound.
const Term& value_of(const Term& term, bool variable, const Bindings& bindings) {
  return variable ? bindings[term.variable_slot()] : term;
}

}  // namespace

CompiledQuery::CompiledQuery(const Formula& formula, const FactBase& facts) : facts_(&facts) {
  for (const Formula* part : formula.conjuncts()) {
    Step step;
    step.formula = part;
    if (part->kind == Formula::Kind::atom && part->arguments.size() <= kMaxCompiledArity) {
      bool ok = true;
      for (const Term& a : part->arguments) {
        ok = ok && simple(a);
        step.operands.push_back(Operand{a, a.is_variable()});
      }
      if (ok) step.kind = Step::Kind::atom;
    } else if (part->kind == Formula::Kind::comparison && part->sides.size() == 2) {
      bool ok = true;
      for (const Expression& side : part->sides) {
        ok = ok && side.kind == Expression::Kind::term && simple(side.term);
        step.operands.push_back(Operand{side.term, side.term.is_variable()});
      }
      if (ok) step.kind = Step::Kind::comparison;
    }
    if (step.kind == Step::Kind::other) step.operands.clear();
    steps_.push_back(std::move(step));
  }
}

bool CompiledQuery::solve(Bindings& bindings, SolutionVisitor visit) const {
  return solve_from(0, bindings, visit);
}

bool CompiledQuery::solve_from(std::size_t i, Bindings& bindings, SolutionVisitor visit) const {
  if (i == steps_.size()) return visit(bindings);
  const Step& step = steps_[i];
  switch (step.kind) {
    case Step::Kind::atom:
      return solve_atom(step, i + 1, bindings, visit);
    case Step::Kind::comparison:
      return solve_comparison(step, i + 1, bindings, visit);
    case Step::Kind::other:
      break;
  }
  return kb::solve(*step.formula, FactSource(*facts_), bindings,
                   [&](Bindings& b) { return solve_from(i + 1, b, visit); });
}

// The atom as kb::solve evaluates it against one fact base: resolve the arguments, probe for a ground
// fact, else scan the rows of the first argument (or all rows), filter on the known arguments and
// unify the others in argument order.
bool CompiledQuery::solve_atom(const Step& step, std::size_t next, Bindings& bindings,
                               SolutionVisitor visit) const {
  if (step.relation == nullptr) {
    step.relation = facts_->relation(step.formula->predicate);
    if (step.relation == nullptr) return false;
  }
  const Relation& r = *step.relation;
  const std::size_t arity = step.operands.size();
  // Left uninitialised and constructed only as far as the arity: zeroing all of it costs as much as
  // the rest of a typical atom.
  struct Buffer {
    Buffer() {}
    ~Buffer() { std::destroy_n(terms, constructed); }  // a compound term is a counted reference
    union {
      Term terms[kMaxCompiledArity];
    };
    std::size_t constructed = 0;
  } values;
  std::uint32_t unbound = 0;
  for (std::size_t k = 0; k < arity; ++k) {
    const Operand& o = step.operands[k];
    const Term& v = value_of(o.term, o.variable, bindings);
    const Term& value = v.is_none() ? o.term : v;
    new (&values.terms[k]) Term(value);
    values.constructed = k + 1;
    if (!value.is_ground()) ++unbound;
  }
  const std::span<const Term> args(values.terms, arity);
  if (unbound == 0) return r.contains(args) && solve_from(next, bindings, visit);
  if (r.size() == 0) return false;
  const bool first_bound = args[0].is_ground();
  const std::span<const std::uint32_t> rows = first_bound ? r.rows_with_first(args[0]) : r.rows();
  const std::size_t from = first_bound ? 1 : 0;
  std::uint64_t known = 0;
  for (std::size_t k = from; k < arity; ++k) {
    if (args[k].is_ground()) known |= std::uint64_t{1} << k;
  }
  for (std::size_t n = 0; n < rows.size(); ++n) {
    const auto row = r.row(rows[n]);
    bool ok = true;
    for (std::uint64_t m = known; m != 0 && ok; m &= m - 1)
      ok = args[static_cast<std::size_t>(std::countr_zero(m))] ==
           row[static_cast<std::size_t>(std::countr_zero(m))];
    if (!ok) continue;
    const std::size_t mark = bindings.mark();
    for (std::size_t k = from; k < arity && ok; ++k) {
      if ((known >> k) & 1) continue;
      const Term& want = args[k];
      if (want.is_variable()) {
        // A variable met twice in the atom is bound by its first occurrence in this row.
        const std::uint32_t slot = want.variable_slot();
        if (bindings.bound(slot)) {
          ok = bindings[slot] == row[k];
        } else {
          bindings.bind(slot, row[k]);
        }
      } else {
        ok = unify(want, row[k], bindings);  // a variable bound to a term with variables
      }
    }
    if (ok && solve_from(next, bindings, visit)) return true;
    bindings.undo(mark);
  }
  return false;
}

// A comparison of two simple terms, as kb::solve's: `=` binds an unbound side, the others need both
// values and compare numbers by value.
bool CompiledQuery::solve_comparison(const Step& step, std::size_t next, Bindings& bindings,
                                     SolutionVisitor visit) const {
  const Operand& left = step.operands[0];
  const Operand& right = step.operands[1];
  const Term l = value_of(left.term, left.variable, bindings);
  const Term r = value_of(right.term, right.variable, bindings);
  const CompareOp op = step.formula->op;
  if (op == CompareOp::equal) {
    if (l.is_none() && r.is_none()) return false;
    if (l.is_none() || r.is_none()) {
      const Operand& var = l.is_none() ? left : right;
      const std::size_t mark = bindings.mark();
      bindings.bind(var.term.variable_slot(), l.is_none() ? r : l);
      if (solve_from(next, bindings, visit)) return true;
      bindings.undo(mark);
      return false;
    }
    return values_equal(l, r) && solve_from(next, bindings, visit);
  }
  if (l.is_none() || r.is_none()) return false;
  if (op == CompareOp::not_equal) return !values_equal(l, r) && solve_from(next, bindings, visit);
  if (!l.is_number() || !r.is_number()) return false;
  bool ok = false;
  if (l.is_integer() && r.is_integer()) {
    const auto a = l.as_integer(), b = r.as_integer();
    ok = op == CompareOp::less         ? a < b
         : op == CompareOp::less_equal ? a <= b
         : op == CompareOp::greater    ? a > b
                                       : a >= b;
  } else {
    const double a = l.as_number(), b = r.as_number();
    ok = op == CompareOp::less         ? a < b
         : op == CompareOp::less_equal ? a <= b
         : op == CompareOp::greater    ? a > b
                                       : a >= b;
  }
  return ok && solve_from(next, bindings, visit);
}

}  // namespace interrap::kb
