#include "kb/formula.h"

#include <algorithm>
#include <cctype>

namespace interrap::kb {

std::uint32_t VariableTable::slot(std::string_view name) {
  if (auto s = find(name)) return *s;
  names_.emplace_back(name);
  return static_cast<std::uint32_t>(names_.size() - 1);
}

std::optional<std::uint32_t> VariableTable::find(std::string_view name) const {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<std::uint32_t>(i);
  }
  return std::nullopt;
}

bool VariableTable::is_variable_name(std::string_view name) const {
  if (name.empty()) return false;
  if (name[0] == '_' || std::isupper(static_cast<unsigned char>(name[0]))) return true;
  return find(name).has_value();
}

std::string_view to_string(ArithmeticOp op) {
  switch (op) {
    case ArithmeticOp::add:
      return "+";
    case ArithmeticOp::subtract:
      return "-";
    case ArithmeticOp::multiply:
      return "*";
    case ArithmeticOp::divide:
      return "/";
    case ArithmeticOp::negate:
      return "-";
    case ArithmeticOp::abs:
      return "abs";
    case ArithmeticOp::min:
      return "min";
    case ArithmeticOp::max:
      return "max";
    case ArithmeticOp::sqrt:
      return "sqrt";
    case ArithmeticOp::dist:
      return "dist";
  }
  return "?";
}

std::string_view to_string(CompareOp op) {
  switch (op) {
    case CompareOp::equal:
      return "=";
    case CompareOp::not_equal:
      return "!=";
    case CompareOp::less:
      return "<";
    case CompareOp::less_equal:
      return "<=";
    case CompareOp::greater:
      return ">";
    case CompareOp::greater_equal:
      return ">=";
  }
  return "?";
}

Expression Expression::constant(Term t, SourcePosition p) {
  Expression e;
  e.kind = Kind::term;
  e.term = t;
  e.position = p;
  return e;
}

Expression Expression::operation(ArithmeticOp op, std::vector<Expression> operands, SourcePosition p) {
  Expression e;
  e.kind = Kind::operation;
  e.op = op;
  e.operands = std::move(operands);
  e.position = p;
  return e;
}

Expression Expression::lookup(Symbol functor, std::vector<Term> arguments, SourcePosition p) {
  Expression e;
  e.kind = Kind::lookup;
  e.functor = functor;
  e.arguments = std::move(arguments);
  e.position = p;
  return e;
}

bool operator==(const Expression& a, const Expression& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case Expression::Kind::term:
      return a.term == b.term;
    case Expression::Kind::operation:
      return a.op == b.op && a.operands == b.operands;
    case Expression::Kind::lookup:
      return a.functor == b.functor && a.arguments == b.arguments;
  }
  return false;
}

Formula Formula::truth(SourcePosition p) {
  Formula f;
  f.kind = Kind::truth;
  f.position = p;
  return f;
}

Formula Formula::falsity(SourcePosition p) {
  Formula f;
  f.kind = Kind::falsity;
  f.position = p;
  return f;
}

Formula Formula::atom(Symbol predicate, std::vector<Term> arguments, SourcePosition p) {
  Formula f;
  f.kind = Kind::atom;
  f.predicate = PredicateKey{predicate, static_cast<std::uint32_t>(arguments.size())};
  f.arguments = std::move(arguments);
  f.position = p;
  return f;
}

Formula Formula::atom(const Term& callable, SourcePosition p) {
  auto args = callable.arguments();
  return atom(callable.functor(), std::vector<Term>(args.begin(), args.end()), p);
}

Formula Formula::negation(Formula inner, SourcePosition p) {
  Formula f;
  f.kind = Kind::negation;
  f.children.push_back(std::move(inner));
  f.position = p;
  return f;
}

namespace {
Formula junction(Formula::Kind kind, std::vector<Formula> parts, SourcePosition p) {
  Formula f;
  f.kind = kind;
  for (auto& part : parts) {
    // Flatten nested junctions of the same kind: (a and b) and c is a and b and c.
    if (part.kind == kind) {
      for (auto& c : part.children)
        f.children.push_back(std::move(c));
    } else {
      f.children.push_back(std::move(part));
    }
  }
  f.position = p;
  return f;
}
}  // namespace

Formula Formula::conjunction(std::vector<Formula> parts, SourcePosition p) {
  if (parts.size() == 1) return std::move(parts[0]);
  return junction(Kind::conjunction, std::move(parts), p);
}

Formula Formula::disjunction(std::vector<Formula> parts, SourcePosition p) {
  if (parts.size() == 1) return std::move(parts[0]);
  return junction(Kind::disjunction, std::move(parts), p);
}

Formula Formula::comparison(CompareOp op, Expression left, Expression right, SourcePosition p) {
  Formula f;
  f.kind = Kind::comparison;
  f.op = op;
  f.sides.push_back(std::move(left));
  f.sides.push_back(std::move(right));
  f.position = p;
  return f;
}

Term Formula::atom_term() const {
  return Term::compound(predicate.name, arguments);
}

std::vector<const Formula*> Formula::conjuncts() const {
  std::vector<const Formula*> out;
  if (kind == Kind::conjunction) {
    for (const auto& c : children)
      out.push_back(&c);
  } else if (kind != Kind::truth) {
    out.push_back(this);
  }
  return out;
}

namespace {
void add_unique(std::vector<PredicateKey>& out, PredicateKey k) {
  if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
}
}  // namespace

void collect_predicates(const Expression& e, std::vector<PredicateKey>& out) {
  if (e.kind == Expression::Kind::lookup) {
    add_unique(out, PredicateKey{e.functor, static_cast<std::uint32_t>(e.arguments.size() + 1)});
  }
  for (const auto& o : e.operands)
    collect_predicates(o, out);
}

void Formula::collect_predicates(std::vector<PredicateKey>& out) const {
  if (kind == Kind::atom) add_unique(out, predicate);
  for (const auto& c : children)
    c.collect_predicates(out);
  for (const auto& s : sides)
    kb::collect_predicates(s, out);
}

void pin_terms(const Expression& e) {
  pin(e.term);
  for (const Term& t : e.arguments)
    pin(t);
  for (const Expression& o : e.operands)
    pin_terms(o);
}

void pin_terms(const Formula& f) {
  for (const Term& t : f.arguments)
    pin(t);
  for (const Formula& c : f.children)
    pin_terms(c);
  for (const Expression& s : f.sides)
    pin_terms(s);
}

bool operator==(const Formula& a, const Formula& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case Formula::Kind::truth:
    case Formula::Kind::falsity:
      return true;
    case Formula::Kind::atom:
      return a.predicate == b.predicate && a.arguments == b.arguments;
    case Formula::Kind::negation:
    case Formula::Kind::conjunction:
    case Formula::Kind::disjunction:
      return a.children == b.children;
    case Formula::Kind::comparison:
      return a.op == b.op && a.sides == b.sides;
  }
  return false;
}

}  // namespace interrap::kb
