#include "kb/query.h"

#include <bit>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>

namespace interrap::kb {

FactSource::FactSource(std::initializer_list<const FactBase*> bases) {
  // The blackboard has three layers; more is a programming error that must not write past the array.
  if (bases.size() > bases_.size())
    throw std::invalid_argument("a FactSource reads at most three fact bases");
  for (const FactBase* b : bases)
    bases_[count_++] = b;
}

bool values_equal(const Term& a, const Term& b) {
  if (a.is_number() && b.is_number()) {
    if (a.is_integer() && b.is_integer()) return a.as_integer() == b.as_integer();
    return a.as_number() == b.as_number();
  }
  return a == b;
}

Term substitute(const Term& t, const Bindings& bindings) {
  if (t.is_variable()) {
    const Term& v = bindings[t.variable_slot()];
    return v.is_none() ? t : v;
  }
  if (!t.is_compound() || t.is_ground()) return t;
  auto args = t.arguments();
  std::vector<Term> out(args.begin(), args.end());
  for (auto& a : out)
    a = substitute(a, bindings);
  return Term::compound(t.functor(), out);
}

namespace {

bool unify_into(const Term& pattern, const Term& ground, Bindings& bindings) {
  if (pattern.is_variable()) {
    const std::uint32_t slot = pattern.variable_slot();
    if (bindings.bound(slot)) return bindings[slot] == ground;
    bindings.bind(slot, ground);
    return true;
  }
  if (pattern.is_compound() && !pattern.is_ground()) {
    if (!ground.is_compound() || ground.functor() != pattern.functor() || ground.arity() != pattern.arity()) {
      return false;
    }
    auto p = pattern.arguments(), g = ground.arguments();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!unify_into(p[i], g[i], bindings)) return false;
    }
    return true;
  }
  return pattern == ground;
}

// Small fixed buffer for resolved arguments; facts wider than this fall back to a heap vector.
// kInlineArity: 8 covers every predicate of the shipped domains.
constexpr std::size_t kInlineArity = 8;

enum class Resolution { ground, partial, absent };

// A compound argument with variables, resolved under `bindings` without interning anything (matching
// must not grow the term tables: a long run meets ever new partial terms). ground: `out` is the
// interned ground term; partial: some variable is unbound, `out` is `t` itself, which unify_into
// matches under the bindings; absent: the ground term was never made, so no fact holds it.
Resolution resolve_existing(const Term& t, const Bindings& bindings, Term& out) {
  const auto args = t.arguments();
  std::array<Term, kInlineArity> inline_values;
  std::vector<Term> heap;
  std::span<Term> values(inline_values.data(), args.size());
  if (args.size() > kInlineArity) {
    heap.resize(args.size());
    values = heap;
  }
  bool partial = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const Term& a = args[i];
    if (a.is_variable()) {
      values[i] = bindings[a.variable_slot()];
      partial = partial || values[i].is_none();
    } else if (a.is_compound() && !a.is_ground()) {
      const Resolution r = resolve_existing(a, bindings, values[i]);
      if (r == Resolution::absent) return r;
      partial = partial || r == Resolution::partial;
    } else {
      values[i] = a;
    }
  }
  if (partial) {
    out = t;
    return Resolution::partial;
  }
  out = Term::find_compound(t.functor(), values);
  return out.is_none() ? Resolution::absent : Resolution::ground;
}

struct ResolvedArguments {
  // Raw storage, constructed only as far as the atom's arity: value-initialising all eight terms
  // costs more than resolving a typical atom (this runs for every atom a query meets).
  alignas(Term) std::byte inline_storage[sizeof(Term) * kInlineArity];
  std::vector<Term> heap;
  std::span<Term> values;
  std::uint32_t unbound = 0;  // how many arguments still need unification
  bool absent = false;        // an argument is a ground term no fact can hold: the atom has no solution

  ResolvedArguments(std::span<const Term> pattern, const Bindings& bindings) {
    Term* out;
    if (pattern.size() <= kInlineArity) {
      out = reinterpret_cast<Term*>(inline_storage);
    } else {
      heap.resize(pattern.size());
      out = heap.data();
    }
    for (std::size_t i = 0; i < pattern.size(); ++i) {
      const Term& p = pattern[i];
      if (p.is_variable()) {
        const Term& v = bindings[p.variable_slot()];
        const Term& value = v.is_none() ? p : v;
        new (out + i) Term(value);
        if (!value.is_ground()) ++unbound;
      } else if (p.is_compound() && !p.is_ground()) {
        new (out + i) Term();
        const Resolution r = resolve_existing(p, bindings, out[i]);
        if (r == Resolution::partial) ++unbound;
        absent = absent || r == Resolution::absent;
      } else {
        new (out + i) Term(p);
      }
    }
    values = std::span<Term>(out, pattern.size());
  }
  ResolvedArguments(const ResolvedArguments&) = delete;
  ResolvedArguments& operator=(const ResolvedArguments&) = delete;
  // The inline ones are destroyed by hand: a compound term is a counted reference (kb/term.h).
  ~ResolvedArguments() {
    if (heap.empty()) std::destroy(values.begin(), values.end());
  }
};

bool solve_atom(const Formula& f, const FactSource& facts, Bindings& bindings, SolutionVisitor visit) {
  ResolvedArguments args(f.arguments, bindings);
  if (args.absent) return false;
  if (args.unbound == 0) {
    for (const FactBase* base : facts.bases()) {
      const Relation* r = base->relation(f.predicate);
      if (r != nullptr && r->contains(args.values)) {
        if (visit(bindings)) return true;
      }
    }
    return false;
  }
  for (const FactBase* base : facts.bases()) {
    const Relation* r = base->relation(f.predicate);
    if (r == nullptr || r->size() == 0) continue;
    const bool first_bound = args.values[0].is_ground();
    std::span<const std::uint32_t> rows = first_bound ? r->rows_with_first(args.values[0]) : r->rows();
    // Which arguments are already known: rows are filtered on those before anything is bound.
    std::uint64_t known = 0;
    for (std::size_t i = first_bound ? 1 : 0; i < args.values.size() && i < 64; ++i) {
      if (args.values[i].is_ground()) known |= std::uint64_t{1} << i;
    }
    for (std::size_t k = 0; k < rows.size(); ++k) {
      auto row = r->row(rows[k]);
      bool ok = true;
      for (std::uint64_t m = known; m != 0 && ok; m &= m - 1) {
        const auto i = static_cast<std::size_t>(std::countr_zero(m));
        ok = args.values[i] == row[i];
      }
      if (!ok) continue;
      const std::size_t mark = bindings.mark();
      for (std::size_t i = first_bound ? 1 : 0; i < row.size() && ok; ++i) {
        if (i < 64 && (known >> i) & 1) continue;
        const Term& want = args.values[i];
        ok = want.is_ground() ? want == row[i] : unify_into(want, row[i], bindings);
      }
      if (ok && visit(bindings)) return true;
      bindings.undo(mark);
    }
  }
  return false;
}

std::optional<Term> apply(ArithmeticOp op, std::span<const Term> v) {
  auto all_numbers = [&] {
    for (const Term& t : v) {
      if (!t.is_number()) return false;
    }
    return true;
  };
  if (!all_numbers()) return std::nullopt;
  auto all_integers = [&] {
    for (const Term& t : v) {
      if (!t.is_integer()) return false;
    }
    return true;
  };
  auto real = [](double d) -> std::optional<Term> {
    if (!std::isfinite(d)) return std::nullopt;
    return Term::real(d);
  };
  const bool ints = all_integers();
  std::int64_t r = 0;
  switch (op) {
    case ArithmeticOp::add:
      if (ints && !__builtin_add_overflow(v[0].as_integer(), v[1].as_integer(), &r)) return Term::integer(r);
      return real(v[0].as_number() + v[1].as_number());
    case ArithmeticOp::subtract:
      if (ints && !__builtin_sub_overflow(v[0].as_integer(), v[1].as_integer(), &r)) return Term::integer(r);
      return real(v[0].as_number() - v[1].as_number());
    case ArithmeticOp::multiply:
      if (ints && !__builtin_mul_overflow(v[0].as_integer(), v[1].as_integer(), &r)) return Term::integer(r);
      return real(v[0].as_number() * v[1].as_number());
    case ArithmeticOp::divide:
      if (v[1].as_number() == 0.0) return std::nullopt;
      return real(v[0].as_number() / v[1].as_number());
    case ArithmeticOp::negate:
      if (ints && v[0].as_integer() != std::numeric_limits<std::int64_t>::min())
        return Term::integer(-v[0].as_integer());
      return real(-v[0].as_number());
    case ArithmeticOp::abs:
      if (ints && v[0].as_integer() != std::numeric_limits<std::int64_t>::min()) {
        return Term::integer(v[0].as_integer() < 0 ? -v[0].as_integer() : v[0].as_integer());
      }
      return real(std::fabs(v[0].as_number()));
    case ArithmeticOp::min:
      if (ints) return Term::integer(std::min(v[0].as_integer(), v[1].as_integer()));
      return real(std::min(v[0].as_number(), v[1].as_number()));
    case ArithmeticOp::max:
      if (ints) return Term::integer(std::max(v[0].as_integer(), v[1].as_integer()));
      return real(std::max(v[0].as_number(), v[1].as_number()));
    case ArithmeticOp::sqrt:
      if (v[0].as_number() < 0) return std::nullopt;
      return real(std::sqrt(v[0].as_number()));
    case ArithmeticOp::dist:
      return real(std::hypot(v[2].as_number() - v[0].as_number(), v[3].as_number() - v[1].as_number()));
  }
  return std::nullopt;
}

// Evaluates operands i.. of an operation, collecting values, then applies the operator.
bool evaluate_operands(const Expression& e, std::size_t i, std::array<Term, 4>& values,
                       const FactSource& facts, Bindings& bindings, FunctionRef<bool(const Term&)> visit) {
  if (i == e.operands.size()) {
    auto result = apply(e.op, std::span<const Term>(values.data(), e.operands.size()));
    return result && visit(*result);
  }
  return evaluate(e.operands[i], facts, bindings, [&](const Term& v) {
    if (v.is_none()) return false;  // an unbound variable has no value
    values[i] = v;
    return evaluate_operands(e, i + 1, values, facts, bindings, visit);
  });
}

bool solve_comparison(const Formula& f, const FactSource& facts, Bindings& bindings, SolutionVisitor visit) {
  const Expression& left = f.sides[0];
  const Expression& right = f.sides[1];
  return evaluate(left, facts, bindings, [&](const Term& l) {
    return evaluate(right, facts, bindings, [&](const Term& r) {
      if (f.op == CompareOp::equal) {
        if (l.is_none() && r.is_none()) return false;
        if (l.is_none() || r.is_none()) {
          const Expression& var = l.is_none() ? left : right;
          const std::size_t mark = bindings.mark();
          bindings.bind(var.term.variable_slot(), l.is_none() ? r : l);
          if (visit(bindings)) return true;
          bindings.undo(mark);
          return false;
        }
        return values_equal(l, r) && visit(bindings);
      }
      if (l.is_none() || r.is_none()) return false;
      if (f.op == CompareOp::not_equal) return !values_equal(l, r) && visit(bindings);
      if (!l.is_number() || !r.is_number()) return false;
      bool ok = false;
      if (l.is_integer() && r.is_integer()) {
        const auto a = l.as_integer(), b = r.as_integer();
        ok = f.op == CompareOp::less         ? a < b
             : f.op == CompareOp::less_equal ? a <= b
             : f.op == CompareOp::greater    ? a > b
                                             : a >= b;
      } else {
        const double a = l.as_number(), b = r.as_number();
        ok = f.op == CompareOp::less         ? a < b
             : f.op == CompareOp::less_equal ? a <= b
             : f.op == CompareOp::greater    ? a > b
                                             : a >= b;
      }
      return ok && visit(bindings);
    });
  });
}

bool solve_conjunction(const Formula& f, std::size_t i, const FactSource& facts, Bindings& bindings,
                       SolutionVisitor visit) {
  if (i == f.children.size()) return visit(bindings);
  return solve(f.children[i], facts, bindings,
               [&](Bindings& b) { return solve_conjunction(f, i + 1, facts, b, visit); });
}

}  // namespace

bool unify(const Term& pattern, const Term& ground, Bindings& bindings) {
  const std::size_t mark = bindings.mark();
  if (unify_into(pattern, ground, bindings)) return true;
  bindings.undo(mark);
  return false;
}

bool evaluate(const Expression& e, const FactSource& facts, Bindings& bindings,
              FunctionRef<bool(const Term&)> visit) {
  switch (e.kind) {
    case Expression::Kind::term: {
      // A copy, not a reference: visit may grow the bindings (a nested lookup) and move them.
      const Term value =
          e.term.is_variable() ? bindings[e.term.variable_slot()] : substitute(e.term, bindings);
      return visit(value);
    }
    case Expression::Kind::operation: {
      std::array<Term, 4> values{};
      return evaluate_operands(e, 0, values, facts, bindings, visit);
    }
    case Expression::Kind::lookup: {
      // f(a1..an) reads the facts f(a1..an, V); V is collected through a scratch binding slot.
      std::vector<Term> pattern(e.arguments.begin(), e.arguments.end());
      const std::uint32_t scratch = bindings.size();
      bindings.resize(scratch + 1);
      pattern.push_back(Term::variable(scratch));
      Formula atom = Formula::atom(e.functor, std::move(pattern));
      const bool stopped = solve(atom, facts, bindings, [&](Bindings& b) {
        const Term value = b[scratch];
        return visit(value);
      });
      if (!stopped) bindings.resize(scratch);
      return stopped;
    }
  }
  return false;
}

std::optional<Term> evaluate_first(const Expression& e, const FactSource& facts, Bindings& bindings) {
  std::optional<Term> out;
  const std::size_t mark = bindings.mark();
  const std::uint32_t size = bindings.size();
  evaluate(e, facts, bindings, [&](const Term& v) {
    if (v.is_none()) return false;
    out = v;
    return true;
  });
  bindings.undo(mark);
  bindings.resize(size);
  return out;
}

bool solve(const Formula& f, const FactSource& facts, Bindings& bindings, SolutionVisitor visit) {
  switch (f.kind) {
    case Formula::Kind::truth:
      return visit(bindings);
    case Formula::Kind::falsity:
      return false;
    case Formula::Kind::atom:
      return solve_atom(f, facts, bindings, visit);
    case Formula::Kind::negation: {
      const std::size_t mark = bindings.mark();
      const bool found = solve(f.children[0], facts, bindings, [](Bindings&) { return true; });
      bindings.undo(mark);
      return !found && visit(bindings);
    }
    case Formula::Kind::conjunction:
      return solve_conjunction(f, 0, facts, bindings, visit);
    case Formula::Kind::disjunction:
      for (const auto& c : f.children) {
        if (solve(c, facts, bindings, visit)) return true;
      }
      return false;
    case Formula::Kind::comparison:
      return solve_comparison(f, facts, bindings, visit);
  }
  return false;
}

bool holds(const Formula& f, const FactSource& facts, Bindings& bindings) {
  const std::size_t mark = bindings.mark();
  const std::uint32_t size = bindings.size();
  const bool found = solve(f, facts, bindings, [](Bindings&) { return true; });
  bindings.undo(mark);
  bindings.resize(size);
  return found;
}

bool solve_first(const Formula& f, const FactSource& facts, Bindings& bindings) {
  const std::uint32_t size = bindings.size();
  const bool found = solve(f, facts, bindings, [](Bindings&) { return true; });
  bindings.resize(size);  // drop the scratch slots of lookups
  return found;
}

std::vector<std::vector<Term>> all_solutions(const Formula& f, const FactSource& facts, std::uint32_t slots) {
  Bindings b(slots);
  std::vector<std::vector<Term>> out;
  solve(f, facts, b, [&](Bindings& s) {
    out.emplace_back(s.values().begin(), s.values().begin() + slots);
    return false;
  });
  return out;
}

}  // namespace interrap::kb
