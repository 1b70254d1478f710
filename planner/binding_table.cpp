#include "planner/binding_table.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "kb/input_file.h"
#include "reactor/pattern_parser.h"

namespace interrap::planner {
namespace {

using kb::SourcePosition;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

std::string arguments_text(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " argument" : " arguments");
}

// --- The lines of a table ------------------------------------------------------------------------------

enum class BindingToken : std::uint8_t {
  end,
  name,      // an HDDL or kb name: letters, digits, '_' and '-', starting with a letter
  variable,  // ?name
  position,  // $k
  integer,
  real,
  string,  // "text"
  quoted,  // 'text'
  left_paren,
  right_paren,
  left_bracket,
  right_bracket,
  comma,
  arrow,
  error,
};

struct LineToken {
  BindingToken kind = BindingToken::end;
  std::string text;  // the source text; the unescaped contents of strings and quoted names
  SourcePosition position;
};

std::string describe(const LineToken& t) {
  switch (t.kind) {
    case BindingToken::end:
      return "end of line";
    case BindingToken::string:
      return "string \"" + t.text + "\"";
    case BindingToken::quoted:
      return "'" + t.text + "'";
    default:
      return "'" + t.text + "'";
  }
}

bool is_name_start(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) != 0;
}
bool is_name_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
}

// Splits one line (without its newline) into tokens; `;` starts a comment.
std::vector<LineToken> tokenize_line(std::string_view line, std::uint32_t number, const std::string& file,
                                     kb::Diagnostics& diagnostics) {
  std::vector<LineToken> out;
  std::size_t i = 0;
  auto at = [&](std::size_t k) { return SourcePosition{number, static_cast<std::uint32_t>(k + 1)}; };
  while (i < line.size()) {
    const char c = line[i];
    if (c == ';') break;
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    LineToken t;
    t.position = at(i);
    const std::size_t start = i;
    auto name_end = [&](std::size_t k) {
      // A '-' followed by '>' is the arrow, not part of the name: `drive->ex(go)`.
      while (k < line.size() && is_name_char(line[k]) &&
             !(line[k] == '-' && k + 1 < line.size() && line[k + 1] == '>'))
        ++k;
      return k;
    };
    if (is_name_start(c)) {
      i = name_end(i);
      t.kind = BindingToken::name;
    } else if (c == '?' || c == '$') {
      ++i;
      if (c == '?') {
        if (i < line.size() && is_name_start(line[i])) i = name_end(i);
      } else {
        while (i < line.size() && std::isdigit(static_cast<unsigned char>(line[i])))
          ++i;
      }
      t.kind = c == '?' ? BindingToken::variable : BindingToken::position;
      if (i == start + 1) {
        diagnostics.error(file, t.position,
                          c == '?' ? "expected a parameter name after '?'"
                                   : "expected a parameter position such as '$1' after '$'");
        t.kind = BindingToken::error;
      }
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               ((c == '-' || c == '+') && i + 1 < line.size() &&
                std::isdigit(static_cast<unsigned char>(line[i + 1])))) {
      ++i;
      bool real = false;
      while (i < line.size() &&
             (std::isalnum(static_cast<unsigned char>(line[i])) || line[i] == '.' ||
              ((line[i] == '-' || line[i] == '+') && (line[i - 1] == 'e' || line[i - 1] == 'E')))) {
        if (!std::isdigit(static_cast<unsigned char>(line[i]))) real = true;
        ++i;
      }
      t.kind = real ? BindingToken::real : BindingToken::integer;
    } else if (c == '"' || c == '\'') {
      ++i;
      std::string value;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '\\' && i + 1 < line.size()) {
          const char e = line[i + 1];
          value += e == 'n' ? '\n' : e == 't' ? '\t' : e;
          i += 2;
          continue;
        }
        if (line[i] == c) {
          closed = true;
          ++i;
          break;
        }
        value += line[i++];
      }
      if (!closed) {
        diagnostics.error(file, t.position,
                          std::string("unterminated ") + (c == '"' ? "string" : "quoted name") +
                              ": expected a closing " + c + " on the same line");
        t.kind = BindingToken::error;
      } else {
        t.kind = c == '"' ? BindingToken::string : BindingToken::quoted;
      }
      t.text = std::move(value);
      out.push_back(std::move(t));
      continue;
    } else if (c == '-' && i + 1 < line.size() && line[i + 1] == '>') {
      i += 2;
      t.kind = BindingToken::arrow;
    } else {
      ++i;
      switch (c) {
        case '(':
          t.kind = BindingToken::left_paren;
          break;
        case ')':
          t.kind = BindingToken::right_paren;
          break;
        case '[':
          t.kind = BindingToken::left_bracket;
          break;
        case ']':
          t.kind = BindingToken::right_bracket;
          break;
        case ',':
          t.kind = BindingToken::comma;
          break;
        default:
          diagnostics.error(file, t.position, "unexpected character '" + std::string(1, c) + "'");
          t.kind = BindingToken::error;
      }
    }
    t.text = std::string(line.substr(start, i - start));
    out.push_back(std::move(t));
  }
  LineToken end;
  end.position = at(line.size());
  out.push_back(std::move(end));
  return out;
}

// binding  ::= NAME '->' target
// target   ::= 'simulate' | 'ex' '(' call ')' [ 'poll' call ] | 'activate' '(' ( '[' call ']' | call ) ')'
//            | 'motion' '(' call ')'
// call     ::= NAME [ '(' argument { ',' argument } ')' ]
// argument ::= VARIABLE | POSITION | NAME | QUOTED | INTEGER | REAL | STRING
class BindingLineParser {
 public:
  BindingLineParser(std::vector<LineToken> tokens, const std::string& file, kb::Diagnostics& diagnostics)
      : tokens_(std::move(tokens)), file_(file), diagnostics_(diagnostics) {}

  std::optional<PrimitiveBinding> binding() {
    PrimitiveBinding b;
    const LineToken& task = peek();
    b.location = task.position;
    if (task.kind != BindingToken::name) return expected("the name of an HDDL action");
    b.action = lower(task.text);
    next();
    if (!accept(BindingToken::arrow)) return expected("'->' after the action '" + b.action + "'");
    const LineToken& target = peek();
    if (target.kind == BindingToken::name && target.text == "simulate") {
      next();
      b.kind = PrimitiveBinding::Kind::simulate;
    } else if (target.kind == BindingToken::name && target.text == "ex") {
      next();
      b.kind = PrimitiveBinding::Kind::primitive;
      if (!accept(BindingToken::left_paren)) return expected("'(' after 'ex'");
      auto c = call("a WIF primitive");
      if (!c) return std::nullopt;
      b.call = std::move(*c);
      if (!accept(BindingToken::right_paren))
        return expected("')' to close 'ex(' at " + at_text(target.position));
      if (peek().kind == BindingToken::name && peek().text == "poll") {
        next();
        auto p = call("the primitive to repeat while '" + b.call.name + "' runs");
        if (!p) return std::nullopt;
        b.poll = std::move(*p);
      }
    } else if (target.kind == BindingToken::name && target.text == "activate") {
      next();
      b.kind = PrimitiveBinding::Kind::pattern;
      if (!accept(BindingToken::left_paren)) return expected("'(' after 'activate'");
      const bool bracket = accept(BindingToken::left_bracket);
      auto c = call("a pattern name");
      if (!c) return std::nullopt;
      b.call = std::move(*c);
      if (bracket && !accept(BindingToken::right_bracket)) {
        return expected(peek().kind == BindingToken::comma ? "']': an action is bound to one pattern"
                                                           : "']' to close '['");
      }
      if (!accept(BindingToken::right_paren))
        return expected("')' to close 'activate(' at " + at_text(target.position));
    } else if (target.kind == BindingToken::name && target.text == "motion") {
      next();
      b.kind = PrimitiveBinding::Kind::motion;
      if (!accept(BindingToken::left_paren)) return expected("'(' after 'motion'");
      auto c = call("the landmark pattern (goto_landmark)");
      if (!c) return std::nullopt;
      b.call = std::move(*c);
      if (!accept(BindingToken::right_paren))
        return expected("')' to close 'motion(' at " + at_text(target.position));
    } else {
      return expected("'ex(primitive)', 'activate([pattern])', 'motion(landmark(...))' or 'simulate'");
    }
    if (peek().kind != BindingToken::end) return expected("the end of the line");
    return b;
  }

 private:
  const LineToken& peek() const { return tokens_[index_]; }
  void next() {
    if (index_ + 1 < tokens_.size()) ++index_;
  }
  bool accept(BindingToken kind) {
    if (peek().kind != kind) return false;
    next();
    return true;
  }

  std::nullopt_t expected(const std::string& what) {
    // A lexical error was reported already; a second message about the same token says nothing new.
    if (peek().kind != BindingToken::error)
      diagnostics_.error(file_, peek().position, "expected " + what + ", found " + describe(peek()));
    return std::nullopt;
  }

  static std::string lower(std::string_view text) {
    std::string out(text);
    for (char& c : out)
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
  }

  std::optional<BindingCall> call(const std::string& what) {
    const LineToken& name = peek();
    BindingCall c;
    c.location = name.position;
    if (name.kind != BindingToken::name) return expected(what);
    if (!detail::is_kb_identifier(name.text) || reactor::is_reserved_word(name.text)) {
      diagnostics_.error(file_, name.position,
                         "'" + name.text +
                             "' cannot name a primitive or pattern: use a lower-case letter first, then "
                             "letters, digits and '_', and no reserved word");
      return std::nullopt;
    }
    c.name = name.text;
    next();
    if (!accept(BindingToken::left_paren)) return c;
    for (;;) {
      auto a = argument();
      if (!a) return std::nullopt;
      c.arguments.push_back(std::move(*a));
      if (accept(BindingToken::comma)) continue;
      if (accept(BindingToken::right_paren)) return c;
      return expected("',' or ')' to close the arguments of '" + c.name + "'");
    }
  }

  std::optional<BindingArgument> argument() {
    const LineToken& t = peek();
    BindingArgument a;
    a.location = t.position;
    switch (t.kind) {
      case BindingToken::variable:
        a.parameter = lower(t.text);
        break;
      case BindingToken::position: {
        std::uint32_t k = 0;
        auto [ptr, ec] = std::from_chars(t.text.data() + 1, t.text.data() + t.text.size(), k);
        if (ec != std::errc() || k == 0) {
          diagnostics_.error(file_, t.position,
                             "parameter positions count from '$1', found '" + t.text + "'");
          return std::nullopt;
        }
        a.position = static_cast<std::int32_t>(k - 1);
        break;
      }
      case BindingToken::name:
        if (!detail::is_kb_identifier(t.text)) {
          diagnostics_.error(file_, t.position,
                             "'" + t.text + "' is not a kb constant: write '?" + lower(t.text) +
                                 "' for a parameter, or quote the name ('" + t.text + "')");
          return std::nullopt;
        }
        a.constant = kb::Term::symbol(t.text);
        break;
      case BindingToken::quoted:
        a.constant = kb::Term::symbol(t.text);
        break;
      case BindingToken::string:
        a.constant = kb::Term::string(t.text);
        break;
      case BindingToken::integer: {
        std::int64_t v = 0;
        const char* begin = t.text.data() + (t.text.front() == '+' ? 1 : 0);
        auto [ptr, ec] = std::from_chars(begin, t.text.data() + t.text.size(), v);
        if (ec != std::errc() || ptr != t.text.data() + t.text.size()) {
          diagnostics_.error(file_, t.position, "'" + t.text + "' is not a 64-bit integer");
          return std::nullopt;
        }
        a.constant = kb::Term::integer(v);
        break;
      }
      case BindingToken::real: {
        double v = 0.0;
        const char* begin = t.text.data() + (t.text.front() == '+' ? 1 : 0);
        auto [ptr, ec] = std::from_chars(begin, t.text.data() + t.text.size(), v);
        if (ec != std::errc() || ptr != t.text.data() + t.text.size()) {
          diagnostics_.error(file_, t.position, "'" + t.text + "' is not a number");
          return std::nullopt;
        }
        a.constant = kb::Term::real(v);
        break;
      }
      default:
        return expected("an argument ('?param', '$k' or a constant)");
    }
    next();
    return a;
  }

  std::vector<LineToken> tokens_;
  std::size_t index_ = 0;
  const std::string& file_;
  kb::Diagnostics& diagnostics_;
};

// --- Resolution against the domain ---------------------------------------------------------------

std::string parameter_list(const Action& a) {
  if (a.parameters.empty()) return "it has none";
  std::string out = "its parameters are";
  for (std::size_t i = 0; i < a.parameters.size(); ++i)
    out += (i ? ", " : " ") + a.parameters[i].name;
  return out;
}

// Resolves `table` into one binding per action index of the domain (null: simulation).
bool resolve_table(const Domain& domain, BindingTable& table, std::vector<const PrimitiveBinding*>* by_action,
                   kb::Diagnostics& diagnostics) {
  const std::size_t before = diagnostics.error_count();
  if (by_action) by_action->assign(domain.actions.size(), nullptr);
  struct Use {
    std::size_t arity;
    SourcePosition at;
  };
  std::unordered_map<std::string, Use> primitive_arity, pattern_arity;
  auto same_arity = [&](std::unordered_map<std::string, Use>& uses, const BindingCall& c,
                        std::string_view kind) {
    auto [it, fresh] = uses.try_emplace(c.name, Use{c.arguments.size(), c.location});
    if (!fresh && it->second.arity != c.arguments.size()) {
      diagnostics.error(table.file, c.location,
                        std::string(kind) + " '" + c.name + "' has " + arguments_text(c.arguments.size()) +
                            " here but " + arguments_text(it->second.arity) + " at " +
                            at_text(it->second.at));
    }
  };
  for (PrimitiveBinding& b : table.bindings) {
    const auto it = std::find_if(domain.actions.begin(), domain.actions.end(),
                                 [&](const Action& a) { return a.name == b.action; });
    if (it == domain.actions.end()) {
      if (domain.find_task(b.action) != nullptr) {
        diagnostics.error(table.file, b.location,
                          "'" + b.action + "' is a compound task of domain '" + domain.name +
                              "': only primitive tasks (actions) are bound");
      } else {
        diagnostics.error(
            table.file, b.location,
            "unknown action '" + b.action + "': domain '" + domain.name + "' declares no such action");
      }
      continue;
    }
    const Action& action = *it;
    auto resolve_call = [&](BindingCall& c) {
      for (BindingArgument& a : c.arguments) {
        if (!a.parameter.empty()) {
          const auto p = std::find_if(action.parameters.begin(), action.parameters.end(),
                                      [&](const TypedName& n) { return n.name == a.parameter; });
          if (p == action.parameters.end()) {
            diagnostics.error(table.file, a.location,
                              "'" + a.parameter + "' is not a parameter of '" + action.name + "' (" +
                                  parameter_list(action) + ")");
            continue;
          }
          a.position = static_cast<std::int32_t>(p - action.parameters.begin());
        } else if (a.position >= static_cast<std::int32_t>(action.parameters.size())) {
          diagnostics.error(table.file, a.location,
                            "'$" + std::to_string(a.position + 1) + "' is out of range: '" + action.name +
                                "' has " + std::to_string(action.parameters.size()) + " parameter" +
                                (action.parameters.size() == 1 ? "" : "s"));
        }
      }
    };
    if (b.kind == PrimitiveBinding::Kind::motion) {
      resolve_call(b.call);  // its arguments are the motion planner's input, not the pattern's
    } else if (b.kind != PrimitiveBinding::Kind::simulate) {
      resolve_call(b.call);
      same_arity(b.kind == PrimitiveBinding::Kind::primitive ? primitive_arity : pattern_arity, b.call,
                 b.kind == PrimitiveBinding::Kind::primitive ? "primitive" : "pattern");
    }
    if (b.poll) {
      resolve_call(*b.poll);
      same_arity(primitive_arity, *b.poll, "primitive");
    }
    if (by_action) (*by_action)[static_cast<std::size_t>(it - domain.actions.begin())] = &b;
  }
  return diagnostics.error_count() == before;
}

}  // namespace

namespace detail {
bool is_kb_identifier(std::string_view name) {
  if (name.empty() || !std::islower(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; });
}
}  // namespace detail

const PrimitiveBinding* BindingTable::find(std::string_view action) const {
  for (const auto& b : bindings) {
    if (b.action == action) return &b;
  }
  return nullptr;
}

std::optional<BindingTable> parse_binding_table(std::string_view text, const std::string& file,
                                                kb::Diagnostics& diagnostics) {
  BindingTable table;
  table.file = file;
  const std::size_t before = diagnostics.error_count();
  std::unordered_map<std::string, SourcePosition> first;
  std::uint32_t number = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++number;
    auto tokens = tokenize_line(line, number, file, diagnostics);
    if (tokens.front().kind != BindingToken::end) {
      BindingLineParser parser(std::move(tokens), file, diagnostics);
      if (auto b = parser.binding()) {
        auto [it, fresh] = first.try_emplace(b->action, b->location);
        if (!fresh) {
          diagnostics.error(file, b->location,
                            "'" + b->action + "' is bound twice (first at " + at_text(it->second) + ")");
        } else {
          table.bindings.push_back(std::move(*b));
        }
      }
    }
    start = end + 1;
  }
  if (diagnostics.error_count() != before) return std::nullopt;
  return table;
}

std::optional<BindingTable> load_binding_table(const std::string& path, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  if (!text) return std::nullopt;
  return parse_binding_table(*text, path, diagnostics);
}

bool resolve_bindings(const Domain& domain, BindingTable& table, kb::Diagnostics& diagnostics) {
  return resolve_table(domain, table, nullptr, diagnostics);
}

bool resolve_bindings(const Domain& domain, BindingTable& table,
                      std::vector<const PrimitiveBinding*>& by_action, kb::Diagnostics& diagnostics) {
  return resolve_table(domain, table, &by_action, diagnostics);
}

}  // namespace interrap::planner
