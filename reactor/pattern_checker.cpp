#include "reactor/pattern_checker.h"

#include <algorithm>
#include <unordered_map>

#include "kb/printer.h"
#include "kb/spelling.h"
#include "reactor/pattern_parser.h"

namespace interrap::reactor {
namespace {

using Bound = std::vector<bool>;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

// kMaxSuggestedNameLength: names longer than this get no "did you mean". The distance table is
// quadratic in the names' lengths, and a pattern file may hold names of any length: two 7,000-letter
// names took 11 s under the fuzzer's sanitizers. Hand-written names stay far below 64.
constexpr std::size_t kMaxSuggestedNameLength = 64;
// kMaxSuggestions: only the first this many unknown names of a library get a "did you mean" search. Each
// search compares the name with every pattern, so a file of many calls of unknown patterns was quadratic
// (400 frames of 17 KB took 6 s under the fuzzer's sanitizers, 2,000 took 1.5 s in a release build);
// every error is still reported, and nobody reads a hundred of them for the suggestions.
constexpr std::size_t kMaxSuggestions = 100;

// "'X'", "'X' and 'Y'", "'X', 'Y' and 'Z'".
std::string quoted_list(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " and " : ", ";
    out += "'" + std::string(names[i]) + "'";
  }
  return out;
}

void collect_variables(const kb::Term& t, std::vector<std::uint32_t>& out) {
  if (t.is_variable()) {
    if (std::find(out.begin(), out.end(), t.variable_slot()) == out.end()) out.push_back(t.variable_slot());
    return;
  }
  for (const kb::Term& a : t.arguments())
    collect_variables(a, out);
}

void collect_variables(const kb::Expression& e, std::vector<std::uint32_t>& out) {
  if (e.kind == kb::Expression::Kind::term) collect_variables(e.term, out);
  for (const auto& a : e.arguments)
    collect_variables(a, out);
  for (const auto& o : e.operands)
    collect_variables(o, out);
}

void collect_variables(const kb::Formula& f, std::vector<std::uint32_t>& out) {
  for (const auto& a : f.arguments)
    collect_variables(a, out);
  for (const auto& c : f.children)
    collect_variables(c, out);
  for (const auto& s : f.sides)
    collect_variables(s, out);
}

// Variables an expression reads as values (not those a lookup binds by matching).
void value_variables(const kb::Expression& e, std::vector<std::uint32_t>& out) {
  if (e.kind == kb::Expression::Kind::term) collect_variables(e.term, out);
  for (const auto& o : e.operands)
    value_variables(o, out);
}

void bind_lookups(const kb::Expression& e, Bound& bound) {
  if (e.kind == kb::Expression::Kind::lookup) {
    std::vector<std::uint32_t> vars;
    for (const auto& a : e.arguments)
      collect_variables(a, vars);
    for (auto v : vars)
      bound[v] = true;
  }
  for (const auto& o : e.operands)
    bind_lookups(o, bound);
}

class Checker {
 public:
  Checker(std::deque<Pattern>& patterns, std::span<const PrimitiveSignature> primitives,
          kb::Diagnostics& diagnostics)
      : patterns_(patterns), primitives_(primitives), diagnostics_(diagnostics) {}

  bool run(std::size_t first) {
    const std::size_t before = diagnostics_.error_count();
    index_names(first);
    for (std::size_t i = first; i < patterns_.size(); ++i) {
      if (patterns_[i].name.valid()) check(patterns_[i]);  // a retired slot has no name
    }
    return diagnostics_.error_count() == before;
  }

 private:
  void error(const Pattern& p, SourcePosition at, std::string message) {
    diagnostics_.error(p.file, at, std::move(message));
  }
  void warning(const Pattern& p, SourcePosition at, std::string message) {
    diagnostics_.warning(p.file, at, std::move(message));
  }

  void index_names(std::size_t first) {
    for (std::size_t i = 0; i < patterns_.size(); ++i) {
      const Pattern& p = patterns_[i];
      if (!p.name.valid()) continue;  // a retired slot (PatternLibrary::retire)
      auto [it, inserted] = by_name_.try_emplace(p.name.id(), static_cast<std::int32_t>(i));
      if (!inserted && i >= first) {
        const Pattern& first = patterns_[static_cast<std::size_t>(it->second)];
        error(p, p.position,
              "pattern '" + std::string(p.name.name()) + "' is defined twice (first at " + first.file + ":" +
                  at_text(first.position) + ")");
      }
    }
  }

  enum class Names { patterns, primitives, both };

  // ": did you mean 'x'?" for the closest name of the kind the place needs (ex(...) runs primitives,
  // activate patterns), as the parser suggests slots: at most two edits, fewer than one per two letters.
  std::string suggestion(std::string_view name, Names names) {
    if (name.size() > kMaxSuggestedNameLength || suggestions_ == kMaxSuggestions) return {};
    ++suggestions_;
    kb::NearestName nearest(name);
    if (names != Names::primitives) {
      for (const auto& p : patterns_)
        nearest.consider(p.name.name());
    }
    if (names != Names::patterns) {
      for (const auto& s : primitives_)
        nearest.consider(s.name);
    }
    return nearest.did_you_mean();
  }

  static std::string arguments_text(std::size_t n) {
    if (n == 0) return "no arguments";
    return std::to_string(n) + (n == 1 ? " argument" : " arguments");
  }

  const PrimitiveSignature* find_primitive(std::string_view name, std::int32_t* index) const {
    for (std::size_t i = 0; i < primitives_.size(); ++i) {
      if (primitives_[i].name == name) {
        *index = static_cast<std::int32_t>(i);
        return &primitives_[i];
      }
    }
    return nullptr;
  }

  void check(Pattern& p) {
    const std::size_t slots_before = p.variables.size();
    (void)slots_before;
    if (!p.class_given) p.maslow_class = default_class(p.type);
    if (!p.activation) {
      // The default activation condition: an activation message naming the pattern, which is what
      // activate([p(args)]) and the PBC send (section 4.3: activation messages from PBC and patterns).
      std::vector<kb::Term> args;
      for (std::uint32_t i = 0; i < p.arity; ++i)
        args.push_back(kb::Term::variable(i));
      kb::Term call = kb::Term::compound(p.name, args);
      kb::Term message = kb::Term::compound("msg", {kb::Term::compound("activate", {call})});
      p.activation = Condition{kb::Formula::atom(message, p.position), {}};
    } else if (p.type == PatternType::procedure && false) {
    }
    if (p.type == PatternType::reactor && !p.activation_given) {
      warning(p, p.position,
              "reactor '" + std::string(p.name.name()) +
                  "' has no :activation condition: it runs only when activated explicitly");
    }
    if (!p.body_given && (p.type == PatternType::procedure || p.type == PatternType::reactor)) {
      warning(p, p.position,
              std::string(to_string(p.type)) + " '" + std::string(p.name.name()) + "' has no :exec_body");
    }

    // The activation condition binds the arguments (and any other variable it names).
    Bound bound(p.variables.size() + 64, false);
    Bound after_activation = bound;
    analyse_condition(p, *p.activation, after_activation);
    std::vector<std::string_view> unbound_arguments;
    for (std::uint32_t i = 0; i < p.arity; ++i) {
      if (!after_activation[i] && p.activation_given) unbound_arguments.push_back(p.variables.name(i));
      after_activation[i] = true;
    }
    if (!unbound_arguments.empty()) {
      error(p, p.activation->position(),
            std::string(unbound_arguments.size() == 1 ? "argument " : "arguments ") +
                quoted_list(unbound_arguments) + (unbound_arguments.size() == 1 ? " is" : " are") +
                " not bound by the :activation condition of '" + std::string(p.name.name()) + "'");
    }

    for (auto* c : {p.monitor ? &*p.monitor : nullptr, p.holding ? &*p.holding : nullptr,
                    p.post ? &*p.post : nullptr}) {
      if (c == nullptr) continue;
      Bound b = after_activation;
      analyse_condition(p, *c, b);
    }
    for (GuardSlot* g : {p.failure ? &*p.failure : nullptr, p.success ? &*p.success : nullptr}) {
      if (g == nullptr) continue;
      Bound b = after_activation;
      analyse_condition(p, g->condition, b);
      if (g->has_cleanup) check_program(p, g->cleanup, after_activation, Context::cleanup);
    }
    for (auto& h : p.exceptions) {
      Bound b = after_activation;
      analyse_condition(p, h.condition, b);
      check_program(p, h.action, b, Context::exception);
    }
    if (p.dos) {
      Bound b = after_activation;
      if (p.dos->given) analyse_condition(p, *p.dos->given, b);
      std::vector<std::uint32_t> vars;
      value_variables(p.dos->value, vars);
      Bound lookups = b;
      bind_lookups(p.dos->value, lookups);
      for (auto v : vars) {
        if (!lookups[v]) {
          error(p, p.dos->value.position,
                "variable '" + std::string(p.variables.name(v)) +
                    "' of :dos is not bound: bind it in :activation or before '=>'");
        }
      }
      check_lookups(p, p.dos->value);
    }
    if (p.body_given) check_program(p, p.body, after_activation, Context::body);
  }

  enum class Context { body, cleanup, exception };

  // Analyses which variables a formula binds, left to right, reporting comparisons that read unbound
  // variables; sets the condition's fresh slots.
  void analyse_condition(Pattern& p, Condition& c, Bound& bound) {
    if (bound.size() < p.variables.size()) bound.resize(p.variables.size(), false);
    std::vector<std::uint32_t> vars;
    collect_variables(c.formula, vars);
    c.fresh_slots.clear();
    for (auto v : vars) {
      if (!bound[v]) c.fresh_slots.push_back(v);
    }
    std::sort(c.fresh_slots.begin(), c.fresh_slots.end());
    analyse(p, c.formula, bound);
  }

  void analyse(Pattern& p, const kb::Formula& f, Bound& bound) {
    using K = kb::Formula::Kind;
    switch (f.kind) {
      case K::truth:
      case K::falsity:
        return;
      case K::atom: {
        std::vector<std::uint32_t> vars;
        for (const auto& a : f.arguments)
          collect_variables(a, vars);
        for (auto v : vars)
          bound[v] = true;
        return;
      }
      case K::conjunction:
        for (const auto& c : f.children)
          analyse(p, c, bound);
        return;
      case K::disjunction: {
        Bound all(bound.size(), true);
        for (const auto& c : f.children) {
          Bound b = bound;
          analyse(p, c, b);
          for (std::size_t i = 0; i < all.size(); ++i)
            all[i] = all[i] && b[i];
        }
        bound = all;
        return;
      }
      case K::negation: {
        Bound b = bound;
        analyse(p, f.children[0], b);
        return;
      }
      case K::comparison: {
        check_lookups(p, f.sides[0]);
        check_lookups(p, f.sides[1]);
        Bound b = bound;
        bind_lookups(f.sides[0], b);
        bind_lookups(f.sides[1], b);
        auto lone_unbound = [&](const kb::Expression& e) {
          return e.kind == kb::Expression::Kind::term && e.term.is_variable() && !b[e.term.variable_slot()];
        };
        int binds = -1;
        if (f.op == kb::CompareOp::equal) {
          if (lone_unbound(f.sides[0]))
            binds = 0;
          else if (lone_unbound(f.sides[1]))
            binds = 1;
        }
        for (int side = 0; side < 2; ++side) {
          if (side == binds) continue;
          std::vector<std::uint32_t> vars;
          value_variables(f.sides[static_cast<std::size_t>(side)], vars);
          for (auto v : vars) {
            if (!b[v]) {
              error(p, f.position,
                    "variable '" + std::string(p.variables.name(v)) + "' is compared with '" +
                        std::string(kb::to_string(f.op)) + "' before it is bound");
              b[v] = true;  // report once
            }
          }
        }
        if (binds >= 0) b[f.sides[static_cast<std::size_t>(binds)].term.variable_slot()] = true;
        bound = b;
        return;
      }
    }
  }

  // return_status(x) names a pattern or a primitive: a typo there would silently never hold.
  void check_lookups(const Pattern& p, const kb::Expression& e) {
    if (e.kind == kb::Expression::Kind::lookup && e.functor.name() == "return_status" &&
        e.arguments.size() == 1 && e.arguments[0].is_symbol()) {
      const std::string_view name = e.arguments[0].as_symbol().name();
      std::int32_t ignored;
      if (!by_name_.contains(e.arguments[0].as_symbol().id()) && find_primitive(name, &ignored) == nullptr) {
        warning(p, e.position,
                "return_status of '" + std::string(name) + "', which is neither a pattern nor a primitive" +
                    suggestion(name, Names::both));
      }
    }
    for (const auto& o : e.operands)
      check_lookups(p, o);
  }

  void require_bound(const Pattern& p, const kb::Term& t, const Bound& bound, SourcePosition at,
                     std::string_view where) {
    std::vector<std::uint32_t> vars;
    collect_variables(t, vars);
    std::vector<std::string_view> unbound;
    for (auto v : vars) {
      if (v >= bound.size() || !bound[v]) unbound.push_back(p.variables.name(v));
    }
    if (unbound.empty()) return;
    error(p, at,
          std::string(unbound.size() == 1 ? "variable " : "variables ") + quoted_list(unbound) +
              (unbound.size() == 1 ? " is" : " are") + " not bound when " + std::string(where) +
              " runs: bind " + (unbound.size() == 1 ? "it" : "them") +
              " in :activation or in an enclosing if/while condition");
  }

  void check_call(Pattern& p, PatternCall& c, const Bound& bound, std::string_view instruction) {
    auto it = by_name_.find(c.name.id());
    if (it == by_name_.end()) {
      std::int32_t prim;
      if (find_primitive(c.name.name(), &prim) != nullptr) {
        error(p, c.position,
              "'" + std::string(c.name.name()) + "' is a primitive, not a pattern: use ex(" +
                  std::string(c.name.name()) + ") to execute it");
      } else {
        error(p, c.position,
              "unknown pattern '" + std::string(c.name.name()) + "' in " + std::string(instruction) +
                  suggestion(c.name.name(), Names::patterns));
      }
      return;
    }
    c.pattern_index = it->second;
    const Pattern& target = patterns_[static_cast<std::size_t>(it->second)];
    if (target.arity != c.arguments.size()) {
      error(p, c.position,
            "pattern '" + std::string(c.name.name()) + "' takes " + arguments_text(target.arity) +
                ", found " + std::to_string(c.arguments.size()));
    }
    for (const auto& a : c.arguments)
      require_bound(p, a, bound, c.position, instruction);
  }

  void check_program(Pattern& p, Program& prog, const Bound& bound_in, Context context) {
    Bound bound = bound_in;
    if (bound.size() < p.variables.size()) bound.resize(p.variables.size(), false);
    for (auto& s : prog.statements)
      check_statement(p, s, bound, context);
  }

  void check_statement(Pattern& p, Statement& s, Bound& bound, Context context) {
    using K = Statement::Kind;
    switch (s.kind) {
      case K::block:
        check_program(p, s.bodies[0], bound, context);
        return;
      case K::while_loop: {
        Bound inner = bound;
        analyse_condition(p, *s.condition, inner);
        check_program(p, s.bodies[0], inner, context);
        return;
      }
      case K::if_then_else: {
        Bound inner = bound;
        analyse_condition(p, *s.condition, inner);
        check_program(p, s.bodies[0], inner, context);
        check_program(p, s.bodies[1], bound, context);
        return;
      }
      case K::execute: {
        const std::string_view name = s.term.functor().name();
        const PrimitiveSignature* sig = find_primitive(name, &s.primitive_index);
        if (sig == nullptr) {
          if (by_name_.contains(s.term.functor().id())) {
            error(p, s.position,
                  "'" + std::string(name) + "' is a pattern, not a primitive: use activate([" +
                      std::string(name) + "]) to run it");
          } else {
            error(p, s.position,
                  "unknown primitive '" + std::string(name) + "' in ex(...)" +
                      suggestion(name, Names::primitives));
          }
          return;
        }
        if (sig->arity != s.term.arity()) {
          error(p, s.position,
                "primitive '" + std::string(name) + "' takes " + arguments_text(sig->arity) + ", found " +
                    std::to_string(s.term.arity()));
        }
        require_bound(p, s.term, bound, s.position, "ex(" + std::string(name) + ")");
        return;
      }
      case K::call_planner:
        if (p.type != PatternType::control) {
          warning(p, s.position,
                  "call(pbc, ...) in " + std::string(to_string(p.type)) + " '" + std::string(p.name.name()) +
                      "': section 4.2 gives calls to the PBC to control modifiers");
        }
        require_bound(p, s.term, bound, s.position, "call(pbc, ...)");
        return;
      case K::activate:
      case K::activate_parallel:
        for (auto& c : s.calls)
          check_call(p, c, bound, s.kind == K::activate ? "activate" : "activate_parallel");
        return;
      case K::assert_fact:
      case K::retract_fact:
        require_bound(p, s.term, bound, s.position, s.kind == K::assert_fact ? "assert" : "retract");
        return;
      case K::enable:
        if (context != Context::exception) {
          const PatternCall& c = s.calls[0];
          const std::string call = kb::to_string(
              c.arguments.empty() ? kb::Term::symbol(c.name) : kb::Term::compound(c.name, c.arguments),
              &p.variables);
          error(p, s.position,
                "enable(" + call + ") belongs in the action of an exception: use activate([" + call +
                    "]) here");
        }
        for (auto& c : s.calls)
          check_call(p, c, bound, "enable");
        return;
    }
  }

  std::deque<Pattern>& patterns_;
  std::span<const PrimitiveSignature> primitives_;
  kb::Diagnostics& diagnostics_;
  std::unordered_map<std::uint32_t, std::int32_t> by_name_;
  std::size_t suggestions_ = 0;  ///< "did you mean" searches made, at most kMaxSuggestions
};

}  // namespace

bool check_patterns(std::deque<Pattern>& patterns, std::span<const PrimitiveSignature> primitives,
                    kb::Diagnostics& diagnostics, std::size_t first) {
  return Checker(patterns, primitives, diagnostics).run(first);
}

}  // namespace interrap::reactor
