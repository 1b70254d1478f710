#include "planner/hddl_checker.h"

#include <algorithm>
#include <map>
#include <optional>
#include <set>

namespace interrap::planner {
namespace {

using kb::Diagnostics;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

std::string plural(std::size_t n, std::string_view word) {
  return std::to_string(n) + " " + std::string(word) + (n == 1 ? "" : "s");
}

// The variables visible at one place of a formula: parameters, then quantified variables.
class Scope {
 public:
  void push(const std::vector<TypedName>& names) {
    for (const auto& n : names)
      entries_.emplace_back(n.name, n.type);
  }
  void pop(std::size_t count) { entries_.resize(entries_.size() - count); }
  const std::string* find(std::string_view name) const {
    for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
      if (it->first == name) return &it->second;
    }
    return nullptr;
  }

 private:
  std::vector<std::pair<std::string, std::string>> entries_;
};

class Checker {
 public:
  Checker(const Domain& domain, Diagnostics& diagnostics, std::string file)
      : domain_(domain), types_(domain), diagnostics_(diagnostics), file_(std::move(file)) {
    for (const auto& c : domain.constants) {
      constants_.emplace(c.name, c.type);
    }
  }

  void domain() {
    type_hierarchy();
    declarations(domain_.constants, "constant");
    for (const auto& c : domain_.constants)
      type(c);
    std::map<std::string, SourcePosition> predicates;
    for (const auto& p : domain_.predicates) {
      if (auto [it, fresh] = predicates.emplace(p.name, p.position); !fresh) {
        error(p.position,
              "predicate '" + p.name + "' is declared twice (first at " + at_text(it->second) + ")");
      }
      parameters(p.parameters, "predicate '" + p.name + "'");
    }
    std::map<std::string, SourcePosition> tasks;
    for (const auto& t : domain_.tasks) {
      if (auto [it, fresh] = tasks.emplace(t.name, t.position); !fresh) {
        error(t.position, "task '" + t.name + "' is declared twice (first at " + at_text(it->second) + ")");
      }
      parameters(t.parameters, "task '" + t.name + "'");
    }
    std::map<std::string, SourcePosition> actions;
    for (const auto& a : domain_.actions) {
      if (auto [it, fresh] = actions.emplace(a.name, a.position); !fresh) {
        error(a.position, "action '" + a.name + "' is declared twice (first at " + at_text(it->second) + ")");
      } else if (auto t = tasks.find(a.name); t != tasks.end()) {
        error(a.position,
              "action '" + a.name + "' has the name of the compound task declared at " + at_text(t->second));
      }
      const std::string owner = "action '" + a.name + "'";
      parameters(a.parameters, owner);
      Scope scope;
      scope.push(a.parameters);
      condition(a.precondition, scope, owner);
      effect(a.effect, scope, owner);
    }
    std::map<std::string, SourcePosition> methods;
    for (const auto& m : domain_.methods) {
      if (auto [it, fresh] = methods.emplace(m.name, m.position); !fresh) {
        error(m.position, "method '" + m.name + "' is declared twice (first at " + at_text(it->second) + ")");
      }
      method(m);
    }
  }

  void problem(const Problem& problem) {
    if (!problem.domain_name.empty() && problem.domain_name != domain_.name) {
      error(problem.domain_position, "the problem is for domain '" + problem.domain_name +
                                         "', but the domain is '" + domain_.name + "'");
    }
    std::map<std::string, SourcePosition> objects;
    for (const auto& o : problem.objects) {
      type(o);
      if (auto [it, fresh] = objects.emplace(o.name, o.position); !fresh) {
        error(o.position, "object '" + o.name + "' is declared twice (first at " + at_text(it->second) + ")");
        continue;
      }
      if (auto c = constants_.find(o.name); c != constants_.end()) {
        if (c->second != o.type) {
          error(o.position, "object '" + o.name + "' of type '" + o.type +
                                "' is a constant of the domain with type '" + c->second + "'");
        }
        continue;
      }
      constants_.emplace(o.name, o.type);
    }
    object_word_ = "object";
    const std::string owner = "the :htn";
    parameters(problem.htn_parameters, owner);
    Scope scope;
    scope.push(problem.htn_parameters);
    for (const auto& s : problem.htn_subtasks)
      task_call(s, scope, owner);
    condition(problem.htn_constraints, scope, owner);
    for (const auto& atom : problem.init) {
      Scope empty;
      check_atom(atom.predicate, atom.arguments, atom.position, empty, "the :init");
    }
    if (problem.goal) {
      Scope empty;
      condition(*problem.goal, empty, "the :goal");
    }
  }

 private:
  void error(SourcePosition at, std::string message) { diagnostics_.error(file_, at, std::move(message)); }

  // Every type named in :types is declared (a supertype counts); a cycle of supertypes is an error.
  void type_hierarchy() {
    std::map<std::string, std::vector<std::string>> supertypes;
    std::map<std::string, SourcePosition> first;
    for (const auto& t : domain_.types) {
      first.emplace(t.name, t.position);
      auto& s = supertypes[t.name];
      s.insert(s.end(), t.supertypes.begin(), t.supertypes.end());
      if (t.name == kObjectType && !t.supertypes.empty()) {
        error(t.position, "the type 'object' is the root of the hierarchy and cannot have a supertype");
      }
    }
    // Depth-first search with colours and an explicit stack (a hierarchy may be deep); the path on the
    // stack names the cycle.
    std::map<std::string, int> colour;  // 0 unvisited, 1 on the path, 2 done
    std::set<std::string> reported;
    struct Step {
      std::string type;
      std::size_t next = 0;  // the supertype to look at next
    };
    for (const auto& root : domain_.types) {
      if (colour[root.name] != 0) continue;
      std::vector<Step> path{{root.name}};
      colour[root.name] = 1;
      while (!path.empty()) {
        Step& step = path.back();
        const std::vector<std::string>& up = supertypes[step.type];
        if (step.next == up.size()) {
          colour[step.type] = 2;
          path.pop_back();
          continue;
        }
        const std::string s = up[step.next++];
        if (s == kObjectType) continue;
        if (colour[s] == 0) {
          colour[s] = 1;
          path.push_back({s});
          continue;
        }
        if (colour[s] != 1) continue;
        auto start = std::find_if(path.begin(), path.end(), [&](const Step& x) { return x.type == s; });
        std::string cycle;
        bool fresh = false;
        for (auto it = start; it != path.end(); ++it) {
          cycle += it->type + " - ";
          fresh |= reported.insert(it->type).second;
        }
        cycle += s;
        if (fresh)
          error(first.count(s) ? first[s] : first[path.back().type], "cycle in the type hierarchy: " + cycle);
      }
    }
  }

  void declarations(const std::vector<TypedName>& names, std::string_view what) {
    std::map<std::string, SourcePosition> seen;
    for (const auto& n : names) {
      if (auto [it, fresh] = seen.emplace(n.name, n.position); !fresh) {
        error(n.position, std::string(what) + " '" + n.name + "' is declared twice (first at " +
                              at_text(it->second) + ")");
      }
    }
  }

  bool type(const TypedName& n) {
    if (types_.contains(n.type)) return true;
    error(n.type_position.known() ? n.type_position : n.position, "unknown type '" + n.type + "'");
    return false;
  }

  void parameters(const std::vector<TypedName>& params, const std::string& owner) {
    std::map<std::string, SourcePosition> seen;
    for (const auto& p : params) {
      type(p);
      if (auto [it, fresh] = seen.emplace(p.name, p.position); !fresh) {
        error(p.position, "parameter '" + p.name + "' of " + owner + " is declared twice (first at " +
                              at_text(it->second) + ")");
      }
    }
  }

  // The type of a term, or nothing (reported) when the variable or constant is unknown.
  std::optional<std::string> term_type(const Term& t, const Scope& scope, const std::string& owner) {
    if (t.is_variable()) {
      if (const std::string* type = scope.find(t.name)) return *type;
      error(t.position, "undeclared variable '" + t.name + "' in " + owner);
      return std::nullopt;
    }
    if (auto c = constants_.find(t.name); c != constants_.end()) return c->second;
    error(t.position, "unknown " + object_word_ + " '" + t.name + "'");
    return std::nullopt;
  }

  void check_atom(const std::string& name, const std::vector<Term>& arguments, SourcePosition position,
                  const Scope& scope, const std::string& owner) {
    const Predicate* predicate = domain_.find_predicate(name);
    if (predicate == nullptr) {
      error(position, "unknown predicate '" + name + "'");
      for (const auto& a : arguments)
        term_type(a, scope, owner);
      return;
    }
    if (predicate->parameters.size() != arguments.size()) {
      error(position, "predicate '" + name + "' takes " + plural(predicate->parameters.size(), "argument") +
                          ", found " + std::to_string(arguments.size()));
    }
    for (std::size_t i = 0; i < arguments.size(); ++i) {
      auto type = term_type(arguments[i], scope, owner);
      if (!type || i >= predicate->parameters.size()) continue;
      const std::string& wanted = predicate->parameters[i].type;
      if (types_.contains(*type) && types_.contains(wanted) && !types_.is_subtype(*type, wanted)) {
        error(arguments[i].position, "argument " + std::to_string(i + 1) + " of predicate '" + name +
                                         "' must be a '" + wanted + "', found '" + arguments[i].name +
                                         "' of type '" + *type + "'");
      }
    }
  }

  void condition(const Condition& c, Scope& scope, const std::string& owner) {
    switch (c.kind) {
      case Condition::Kind::atom:
        check_atom(c.predicate, c.arguments, c.position, scope, owner);
        return;
      case Condition::Kind::equality:
        for (const auto& a : c.arguments)
          term_type(a, scope, owner);
        return;
      case Condition::Kind::universal:
      case Condition::Kind::existential:
        parameters(c.variables, owner);
        scope.push(c.variables);
        for (const auto& child : c.children)
          condition(child, scope, owner);
        scope.pop(c.variables.size());
        return;
      default:
        for (const auto& child : c.children)
          condition(child, scope, owner);
        return;
    }
  }

  void effect(const Effect& e, Scope& scope, const std::string& owner) {
    switch (e.kind) {
      case Effect::Kind::add:
      case Effect::Kind::remove:
        check_atom(e.predicate, e.arguments, e.position, scope, owner);
        return;
      case Effect::Kind::universal:
        parameters(e.variables, owner);
        scope.push(e.variables);
        for (const auto& child : e.children)
          effect(child, scope, owner);
        scope.pop(e.variables.size());
        return;
      case Effect::Kind::conditional:
        for (const auto& c : e.condition)
          condition(c, scope, owner);
        for (const auto& child : e.children)
          effect(child, scope, owner);
        return;
      case Effect::Kind::conjunction:
        for (const auto& child : e.children)
          effect(child, scope, owner);
        return;
    }
  }

  // The parameters of a task or an action, or nothing (reported) for an unknown name.
  const std::vector<TypedName>* task_parameters(const TaskCall& call) {
    if (const Task* t = domain_.find_task(call.task)) return &t->parameters;
    if (const Action* a = domain_.find_action(call.task)) return &a->parameters;
    error(call.task_position.known() ? call.task_position : call.position,
          "unknown task '" + call.task + "'");
    return nullptr;
  }

  void task_call(const TaskCall& call, const Scope& scope, const std::string& owner) {
    const std::vector<TypedName>* params = task_parameters(call);
    if (params != nullptr && params->size() != call.arguments.size()) {
      error(call.position, "task '" + call.task + "' takes " + plural(params->size(), "argument") +
                               ", found " + std::to_string(call.arguments.size()));
    }
    for (std::size_t i = 0; i < call.arguments.size(); ++i) {
      auto type = term_type(call.arguments[i], scope, owner);
      if (!type || params == nullptr || i >= params->size()) continue;
      const std::string& wanted = (*params)[i].type;
      if (types_.contains(*type) && types_.contains(wanted) && !types_.intersects(*type, wanted)) {
        error(call.arguments[i].position,
              "argument " + std::to_string(i + 1) + " of task '" + call.task + "' must be a '" + wanted +
                  "', found '" + call.arguments[i].name + "' of type '" + *type + "', which cannot be one");
      }
    }
  }

  void method(const Method& m) {
    const std::string owner = "method '" + m.name + "'";
    parameters(m.parameters, owner);
    Scope scope;
    scope.push(m.parameters);
    if (!m.task.task.empty()) {
      if (domain_.find_task(m.task.task) == nullptr && domain_.find_action(m.task.task) != nullptr) {
        error(m.task.task_position, owner + " decomposes '" + m.task.task +
                                        "', an action; methods decompose compound tasks (:task)");
      } else {
        task_call(m.task, scope, owner);
      }
    }
    condition(m.precondition, scope, owner);
    condition(m.constraints, scope, owner);
    for (const auto& s : m.subtasks)
      task_call(s, scope, owner);
  }

  const Domain& domain_;
  TypeHierarchy types_;
  Diagnostics& diagnostics_;
  std::string file_;
  std::map<std::string, std::string> constants_;  // name -> type; objects too when checking a problem
  std::string object_word_ = "constant";
};

}  // namespace

TypeHierarchy::TypeHierarchy(const Domain& domain) {
  names_.emplace_back(kObjectType);
  index_.emplace(std::string(kObjectType), 0);
  auto add = [&](const std::string& name) {
    if (index_.emplace(name, names_.size()).second) names_.push_back(name);
  };
  for (const auto& t : domain.types) {
    add(t.name);
    for (const auto& s : t.supertypes)
      add(s);
  }
  std::vector<std::vector<std::size_t>> parents(names_.size());
  for (const auto& t : domain.types) {
    for (const auto& s : t.supertypes)
      parents[index_.at(t.name)].push_back(index_.at(s));
  }
  below_.assign(names_.size(), std::vector<bool>(names_.size(), false));
  for (std::size_t a = 0; a < names_.size(); ++a) {
    // A walk up from a; the marks make it stop on a cycle.
    std::vector<std::size_t> stack{a};
    below_[a][a] = true;
    below_[a][0] = true;
    while (!stack.empty()) {
      const std::size_t t = stack.back();
      stack.pop_back();
      for (std::size_t p : parents[t]) {
        if (!below_[a][p]) {
          below_[a][p] = true;
          stack.push_back(p);
        }
      }
    }
  }
}

bool TypeHierarchy::contains(std::string_view type) const {
  return index_.find(std::string(type)) != index_.end();
}

std::size_t TypeHierarchy::index(std::string_view type) const {
  auto it = index_.find(std::string(type));
  return it == index_.end() ? names_.size() : it->second;
}

bool TypeHierarchy::is_subtype(std::string_view sub, std::string_view super) const {
  const std::size_t a = index(sub);
  const std::size_t b = index(super);
  if (a == names_.size() || b == names_.size()) return false;
  return below_[a][b];
}

bool TypeHierarchy::intersects(std::string_view a, std::string_view b) const {
  const std::size_t x = index(a);
  const std::size_t y = index(b);
  if (x == names_.size() || y == names_.size()) return false;
  for (std::size_t t = 0; t < names_.size(); ++t) {
    if (below_[t][x] && below_[t][y]) return true;
  }
  return false;
}

std::vector<TypedName> objects_of(const Domain& domain, const Problem& problem) {
  std::vector<TypedName> out = domain.constants;
  std::set<std::string> seen;
  for (const auto& c : out)
    seen.insert(c.name);
  for (const auto& o : problem.objects) {
    if (seen.insert(o.name).second) out.push_back(o);
  }
  return out;
}

void check_domain(const Domain& domain, kb::Diagnostics& diagnostics) {
  Checker(domain, diagnostics, domain.file).domain();
}

void check_problem(const Domain& domain, const Problem& problem, kb::Diagnostics& diagnostics) {
  Checker(domain, diagnostics, problem.file).problem(problem);
}

}  // namespace interrap::planner
