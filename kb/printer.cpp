#include "kb/printer.h"

#include <cctype>
#include <charconv>

namespace interrap::kb {
namespace {

bool is_plain_name(std::string_view name, const VariableTable* variables) {
  if (name.empty()) return false;
  if (!std::islower(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  if (name == "and" || name == "or" || name == "not" || name == "true" || name == "false") return false;
  return variables == nullptr || !variables->find(name).has_value();
}

std::string escape(std::string_view text, char quote) {
  std::string out(1, quote);
  for (char c : text) {
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\\':
        out += "\\\\";
        break;
      default:
        if (c == quote) out += '\\';
        out += c;
    }
  }
  out += quote;
  return out;
}

// The functions the parser reads as arithmetic (kBuiltins in parser.cpp): a lookup of a predicate
// with one of these names is written quoted, else it would read back as the function.
bool is_builtin_function(std::string_view name) {
  return name == "abs" || name == "min" || name == "max" || name == "sqrt" || name == "dist";
}

std::string format_real(double d) {
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, d);
  std::string s(buffer, end);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

int precedence(const Expression& e) {
  if (e.kind != Expression::Kind::operation) return 8;
  switch (e.op) {
    case ArithmeticOp::add:
    case ArithmeticOp::subtract:
      return 5;
    case ArithmeticOp::multiply:
    case ArithmeticOp::divide:
      return 6;
    case ArithmeticOp::negate:
      return 7;
    default:
      return 8;  // function call syntax
  }
}

int precedence(const Formula& f) {
  switch (f.kind) {
    case Formula::Kind::disjunction:
      return 1;
    case Formula::Kind::conjunction:
      return 2;
    case Formula::Kind::negation:
      return 3;
    case Formula::Kind::comparison:
      return 4;
    default:
      return 8;
  }
}

void print(std::string& out, const Expression& e, const VariableTable* v);

void print_operand(std::string& out, const Expression& e, int min_precedence, const VariableTable* v) {
  if (precedence(e) < min_precedence) {
    out += '(';
    print(out, e, v);
    out += ')';
  } else {
    print(out, e, v);
  }
}

void print(std::string& out, const Expression& e, const VariableTable* v) {
  switch (e.kind) {
    case Expression::Kind::term:
      out += to_string(e.term, v);
      return;
    case Expression::Kind::lookup:
      out += is_builtin_function(e.functor.name()) ? escape(e.functor.name(), '\'')
                                                   : quote_symbol(e.functor.name(), v);
      out += '(';
      for (std::size_t i = 0; i < e.arguments.size(); ++i) {
        if (i) out += ", ";
        out += to_string(e.arguments[i], v);
      }
      out += ')';
      return;
    case Expression::Kind::operation:
      break;
  }
  const int p = precedence(e);
  switch (e.op) {
    case ArithmeticOp::add:
    case ArithmeticOp::subtract:
    case ArithmeticOp::multiply:
    case ArithmeticOp::divide:
      print_operand(out, e.operands[0], p, v);
      out += ' ';
      out += to_string(e.op);
      out += ' ';
      print_operand(out, e.operands[1], p + 1, v);
      return;
    case ArithmeticOp::negate: {
      out += '-';
      const Expression& x = e.operands[0];
      // -(3): a bare -3 would read back as the literal, not as negation.
      const bool literal = x.kind == Expression::Kind::term && x.term.is_number();
      if (literal || precedence(x) < p) {
        out += '(';
        print(out, x, v);
        out += ')';
      } else {
        print(out, x, v);
      }
      return;
    }
    default:
      out += to_string(e.op);
      out += '(';
      for (std::size_t i = 0; i < e.operands.size(); ++i) {
        if (i) out += ", ";
        print(out, e.operands[i], v);
      }
      out += ')';
  }
}

void print(std::string& out, const Formula& f, const VariableTable* v) {
  const int p = precedence(f);
  auto child = [&](const Formula& c, int min_precedence) {
    if (precedence(c) < min_precedence) {
      out += '(';
      print(out, c, v);
      out += ')';
    } else {
      print(out, c, v);
    }
  };
  switch (f.kind) {
    case Formula::Kind::truth:
      out += "true";
      return;
    case Formula::Kind::falsity:
      out += "false";
      return;
    case Formula::Kind::atom:
      out += to_string(f.atom_term(), v);
      return;
    case Formula::Kind::negation:
      out += "not ";
      child(f.children[0], p);
      return;
    case Formula::Kind::conjunction:
    case Formula::Kind::disjunction:
      for (std::size_t i = 0; i < f.children.size(); ++i) {
        if (i) out += f.kind == Formula::Kind::conjunction ? " and " : " or ";
        child(f.children[i], p + 1);
      }
      return;
    case Formula::Kind::comparison:
      print_operand(out, f.sides[0], 5, v);
      out += ' ';
      out += to_string(f.op);
      out += ' ';
      print_operand(out, f.sides[1], 5, v);
      return;
  }
}

}  // namespace

std::string quote_string(std::string_view text) {
  return escape(text, '"');
}

std::string quote_symbol(std::string_view name, const VariableTable* variables) {
  if (is_plain_name(name, variables)) return std::string(name);
  return escape(name, '\'');
}

std::string to_string(const Term& t, const VariableTable* v) {
  switch (t.kind()) {
    case Term::Kind::none:
      return "_";
    case Term::Kind::symbol:
      return quote_symbol(t.as_symbol().name(), v);
    case Term::Kind::integer:
      return std::to_string(t.as_integer());
    case Term::Kind::real:
      return format_real(t.as_real());
    case Term::Kind::string:
      return quote_string(t.as_string());
    case Term::Kind::variable:
      if (v != nullptr && t.variable_slot() < v->size()) return std::string(v->name(t.variable_slot()));
      return "_G" + std::to_string(t.variable_slot());
    case Term::Kind::compound: {
      std::string out = quote_symbol(t.functor().name(), v);
      out += '(';
      auto args = t.arguments();
      for (std::size_t i = 0; i < args.size(); ++i) {
        if (i) out += ", ";
        out += to_string(args[i], v);
      }
      out += ')';
      return out;
    }
  }
  return "?";
}

std::string to_string(const Expression& e, const VariableTable* v) {
  std::string out;
  print(out, e, v);
  return out;
}

std::string to_string(const Formula& f, const VariableTable* v) {
  std::string out;
  print(out, f, v);
  return out;
}

std::string format_facts(const FactBase& facts) {
  std::string out;
  for (const Term& t : facts.facts()) {
    out += to_string(t);
    out += ".\n";
  }
  return out;
}

}  // namespace interrap::kb
