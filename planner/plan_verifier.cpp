#include "planner/plan_verifier.h"

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "planner/hddl_checker.h"

namespace interrap::planner {
namespace {

using Binding = std::map<std::string, std::string>;
using State = std::unordered_set<std::string>;

std::string atom_key(std::string_view predicate, const std::vector<std::string>& args) {
  std::string key(predicate);
  for (const auto& a : args)
    key += " " + a;
  return key;
}

std::string call_text(std::string_view name, const std::vector<std::string>& args) {
  return atom_key(name, args);
}

struct OutOfTime {};

class Verifier {
 public:
  Verifier(const Domain& domain, const Problem& problem, const Plan& plan, const std::string& file,
           kb::Diagnostics& diagnostics)
      : domain_(domain),
        problem_(problem),
        plan_(plan),
        types_(domain),
        file_(file),
        diagnostics_(diagnostics) {
    for (const auto& o : objects_of(domain, problem))
      object_type_.emplace(o.name, o.type);
    // Indexed once: a plan of 10^5 steps looks each of them up several times.
    for (const auto& a : domain.actions)
      actions_.emplace(a.name, &a);
    for (const auto& t : domain.tasks)
      tasks_.emplace(t.name, &t);
    for (const auto& m : domain.methods)
      methods_.emplace(m.name, &m);
  }

  bool run() {
    index_ids();
    for (std::size_t i = 0; i < plan_.actions.size(); ++i)
      check_action_line(i);
    check_root();
    walk_tree();
    if (errors_ == 0) simulate();
    return errors_ == 0;
  }

 private:
  struct Node {
    bool action = false;
    std::size_t index = 0;  // into plan.actions or plan.decompositions
  };

  template <typename T>
  static const T* lookup(const std::unordered_map<std::string_view, const T*>& index, std::string_view name) {
    auto it = index.find(name);
    return it == index.end() ? nullptr : it->second;
  }
  const Action* find_action(std::string_view name) const { return lookup(actions_, name); }
  const Task* find_task(std::string_view name) const { return lookup(tasks_, name); }
  const Method* find_method(std::string_view name) const { return lookup(methods_, name); }

  void error(kb::SourcePosition at, std::string message) {
    diagnostics_.error(file_, at, std::move(message));
    ++errors_;
  }

  std::string value(const Term& t, const Binding& b) const {
    if (!t.is_variable()) return t.name;
    auto it = b.find(t.name);
    return it == b.end() ? t.name : it->second;
  }

  std::vector<std::string> values(const std::vector<Term>& terms, const Binding& b) const {
    std::vector<std::string> out;
    for (const auto& t : terms)
      out.push_back(value(t, b));
    return out;
  }

  bool has_type(const std::string& object, const std::string& type) const {
    auto it = object_type_.find(object);
    return it != object_type_.end() && types_.is_subtype(it->second, type);
  }

  // Binds the variables of `pattern` to `args`; false on a mismatch with a constant or an earlier binding.
  static bool unify(const std::vector<Term>& pattern, const std::vector<std::string>& args, Binding& b) {
    if (pattern.size() != args.size()) return false;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
      if (!pattern[i].is_variable()) {
        if (pattern[i].name != args[i]) return false;
        continue;
      }
      auto [it, fresh] = b.emplace(pattern[i].name, args[i]);
      if (!fresh && it->second != args[i]) return false;
    }
    return true;
  }

  // Formulas ----------------------------------------------------------------------------------------

  bool holds(const Condition& c, Binding& b, const State& s) const {
    switch (c.kind) {
      case Condition::Kind::atom:
        return s.count(atom_key(c.predicate, values(c.arguments, b))) != 0;
      case Condition::Kind::equality:
        return value(c.arguments[0], b) == value(c.arguments[1], b);
      case Condition::Kind::negation:
        return !holds(c.children[0], b, s);
      case Condition::Kind::conjunction:
        for (const auto& child : c.children) {
          if (!holds(child, b, s)) return false;
        }
        return true;
      case Condition::Kind::disjunction:
        for (const auto& child : c.children) {
          if (holds(child, b, s)) return true;
        }
        return false;
      case Condition::Kind::implication:
        return !holds(c.children[0], b, s) || holds(c.children[1], b, s);
      case Condition::Kind::universal:
      case Condition::Kind::existential: {
        const bool universal = c.kind == Condition::Kind::universal;
        Binding inner = b;
        return quantify(
            c.variables, 0, inner, [&](Binding& x) { return holds(c.children[0], x, s); }, universal);
      }
    }
    return false;
  }

  template <typename F>
  bool quantify(const std::vector<TypedName>& variables, std::size_t k, Binding& b, F&& body,
                bool universal) const {
    if (k == variables.size()) return body(b);
    for (const std::string* object : objects_of_type(variables[k].type)) {
      b[variables[k].name] = *object;
      if (quantify(variables, k + 1, b, body, universal) != universal) return !universal;
    }
    return universal;
  }

  // The objects of `type` and its subtypes, listed once per type.
  const std::vector<const std::string*>& objects_of_type(const std::string& type) const {
    auto it = objects_by_type_.find(type);
    if (it != objects_by_type_.end()) return it->second;
    std::vector<const std::string*> objects;
    for (const auto& [object, object_type] : object_type_) {
      if (types_.is_subtype(object_type, type)) objects.push_back(&object);
    }
    return objects_by_type_.emplace(type, std::move(objects)).first->second;
  }

  static void conjuncts(const Condition& c, std::vector<const Condition*>& out) {
    if (c.kind == Condition::Kind::conjunction) {
      for (const auto& child : c.children)
        conjuncts(child, out);
    } else {
      out.push_back(&c);
    }
  }

  static void mentioned(const Condition& c, std::set<std::string>& out) {
    for (const auto& t : c.arguments) {
      if (t.is_variable()) out.insert(t.name);
    }
    for (const auto& child : c.children)
      mentioned(child, out);
  }

  // Whether some binding of `free` makes the conjunction `c` hold. The free variables are bound one at
  // a time and each conjunct is checked as soon as the variables it mentions are bound, so a method
  // with free parameters costs a few candidates per parameter instead of every combination.
  bool satisfiable(const std::vector<TypedName>& free, Binding& b, const Condition& c, const State& s) const {
    if (free.empty()) return holds(c, b, s);
    std::vector<const Condition*> parts;
    conjuncts(c, parts);
    // at[k]: the conjuncts decided once free[0 .. k-1] are bound (k = 0: by the given binding).
    std::vector<std::vector<const Condition*>> at(free.size() + 1);
    for (const Condition* part : parts) {
      std::set<std::string> names;
      mentioned(*part, names);
      std::size_t last = 0;
      for (std::size_t k = 0; k < free.size(); ++k) {
        if (names.count(free[k].name)) last = k + 1;
      }
      at[last].push_back(part);
    }
    return bind_and_check(free, 0, b, at, s);
  }

  bool bind_and_check(const std::vector<TypedName>& free, std::size_t k, Binding& b,
                      const std::vector<std::vector<const Condition*>>& at, const State& s) const {
    for (const Condition* part : at[k]) {
      if (!holds(*part, b, s)) return false;
    }
    if (k == free.size()) return true;
    for (const std::string* object : objects_of_type(free[k].type)) {
      b[free[k].name] = *object;
      if (bind_and_check(free, k + 1, b, at, s)) return true;
    }
    b.erase(free[k].name);
    return false;
  }

  // The first top-level conjunct of `c` that is false, as text, for a message.
  std::string failing_part(const Condition& c, Binding& b, const State& s) const {
    if (c.kind == Condition::Kind::conjunction) {
      for (const auto& child : c.children) {
        if (!holds(child, b, s)) return failing_part(child, b, s);
      }
    }
    return describe(c, b);
  }

  std::string describe(const Condition& c, const Binding& b) const {
    switch (c.kind) {
      case Condition::Kind::atom:
        return "(" + call_text(c.predicate, values(c.arguments, b)) + ")";
      case Condition::Kind::equality:
        return "(= " + value(c.arguments[0], b) + " " + value(c.arguments[1], b) + ")";
      case Condition::Kind::negation:
        return "(not " + describe(c.children[0], b) + ")";
      case Condition::Kind::conjunction:
        return "(and ...)";
      case Condition::Kind::disjunction:
        return "(or ...)";
      case Condition::Kind::implication:
        return "(imply ...)";
      case Condition::Kind::universal:
        return "(forall ...)";
      case Condition::Kind::existential:
        return "(exists ...)";
    }
    return "";
  }

  void collect(const Effect& e, Binding& b, const State& s, std::vector<std::string>& add,
               std::vector<std::string>& remove) const {
    switch (e.kind) {
      case Effect::Kind::add:
        add.push_back(atom_key(e.predicate, values(e.arguments, b)));
        return;
      case Effect::Kind::remove:
        remove.push_back(atom_key(e.predicate, values(e.arguments, b)));
        return;
      case Effect::Kind::conjunction:
        for (const auto& child : e.children)
          collect(child, b, s, add, remove);
        return;
      case Effect::Kind::conditional:
        if (holds(e.condition[0], b, s)) collect(e.children[0], b, s, add, remove);
        return;
      case Effect::Kind::universal: {
        Binding inner = b;
        quantify(
            e.variables, 0, inner,
            [&](Binding& x) {
              collect(e.children[0], x, s, add, remove);
              return true;
            },
            true);
        return;
      }
    }
  }

  // Structure ---------------------------------------------------------------------------------------

  void index_ids() {
    std::map<std::uint64_t, kb::SourcePosition> first;
    auto add = [&](std::uint64_t id, Node node, kb::SourcePosition at) {
      if (auto [it, fresh] = nodes_.emplace(id, node); !fresh) {
        error(at, "id " + std::to_string(id) + " is used twice" +
                      (first[id].known() ? " (first at line " + std::to_string(first[id].line) + ")" : ""));
        return;
      }
      first[id] = at;
    };
    for (std::size_t i = 0; i < plan_.actions.size(); ++i)
      add(plan_.actions[i].id, Node{true, i}, plan_.actions[i].position);
    for (std::size_t i = 0; i < plan_.decompositions.size(); ++i)
      add(plan_.decompositions[i].id, Node{false, i}, plan_.decompositions[i].position);
  }

  void check_action_line(std::size_t i) {
    const PlanAction& a = plan_.actions[i];
    auto text = [&] {
      return "action " + std::to_string(a.id) + " '" + call_text(a.name, a.arguments) + "'";
    };
    const Action* action = find_action(a.name);
    if (action == nullptr) {
      if (find_task(a.name) != nullptr) {
        error(a.position,
              text() + " names the compound task '" + a.name + "', which needs a decomposition line");
      } else {
        error(a.position, text() + ": unknown action '" + a.name + "'");
      }
      return;
    }
    if (action->parameters.size() != a.arguments.size()) {
      error(a.position, text() + ": '" + a.name + "' takes " + std::to_string(action->parameters.size()) +
                            " arguments, found " + std::to_string(a.arguments.size()));
      return;
    }
    for (std::size_t k = 0; k < a.arguments.size(); ++k) {
      if (!object_type_.count(a.arguments[k])) {
        error(a.position, text() + ": unknown object '" + a.arguments[k] + "'");
      } else if (!has_type(a.arguments[k], action->parameters[k].type)) {
        error(a.position, text() + ": argument " + std::to_string(k + 1) + " must be a '" +
                              action->parameters[k].type + "', found '" + a.arguments[k] + "' of type '" +
                              object_type_.at(a.arguments[k]) + "'");
      }
    }
  }

  // The task an id stands for, as (name, arguments).
  std::pair<std::string, std::vector<std::string>> task_of(const Node& n) const {
    if (n.action) return {plan_.actions[n.index].name, plan_.actions[n.index].arguments};
    return {plan_.decompositions[n.index].task, plan_.decompositions[n.index].arguments};
  }

  std::string id_text(std::uint64_t id) const {
    auto it = nodes_.find(id);
    if (it == nodes_.end()) return "task " + std::to_string(id);
    auto [name, args] = task_of(it->second);
    return (it->second.action ? "action " : "task ") + std::to_string(id) + " '" + call_text(name, args) +
           "'";
  }

  void check_root() {
    const auto& htn = problem_.htn_subtasks;
    if (plan_.root.size() != htn.size()) {
      error(plan_.root_position, "the root line lists " + std::to_string(plan_.root.size()) + " task" +
                                     (plan_.root.size() == 1 ? "" : "s") + ", but the problem's :htn has " +
                                     std::to_string(htn.size()));
      return;
    }
    Binding b;
    for (std::size_t i = 0; i < htn.size(); ++i) {
      auto it = nodes_.find(plan_.root[i]);
      if (it == nodes_.end()) {
        error(plan_.root_position, "the root line lists task " + std::to_string(plan_.root[i]) +
                                       ", which the plan does not define");
        continue;
      }
      auto [name, args] = task_of(it->second);
      if (name != htn[i].task || !unify(htn[i].arguments, args, b)) {
        const std::string wanted = call_text(htn[i].task, values(htn[i].arguments, b));
        error(plan_.root_position, "root task " + std::to_string(i + 1) + " is " + id_text(plan_.root[i]) +
                                       ", but the problem's :htn has '" + wanted + "' there");
      }
    }
    root_binding_ = b;
    for (const auto& p : problem_.htn_parameters) {
      if (auto it = b.find(p.name); it != b.end() && !has_type(it->second, p.type)) {
        error(plan_.root_position,
              "the root tasks bind " + p.name + " to '" + it->second + "', which is not a '" + p.type + "'");
      }
    }
  }

  // Walks the decomposition tree from the root: the leaves in order, each decomposition checked.
  void walk_tree() {
    std::unordered_set<std::uint64_t> seen;
    seen.reserve(nodes_.size());
    for (auto id : plan_.root) {
      if (nodes_.count(id)) visit(id, seen, plan_.root_position);
    }
    for (const auto& a : plan_.actions) {
      if (!seen.count(a.id) && nodes_.at(a.id).action) {
        error(a.position, "action " + std::to_string(a.id) + " is not reachable from the root tasks");
      }
    }
    for (const auto& d : plan_.decompositions) {
      if (!seen.count(d.id) && !nodes_.at(d.id).action) {
        error(d.position, "task " + std::to_string(d.id) + " is not reachable from the root tasks");
      }
    }
    if (errors_ != 0) return;
    for (std::size_t i = 0; i < leaves_.size() && i < plan_.actions.size(); ++i) {
      if (leaves_[i] != plan_.actions[i].id) {
        error(plan_.actions[i].position, "action " + std::to_string(plan_.actions[i].id) +
                                             " is executed as step " + std::to_string(i + 1) +
                                             ", but the decompositions put action " +
                                             std::to_string(leaves_[i]) + " there");
        return;
      }
    }
  }

  // Visits the tree below `root` in preorder, with an explicit stack: a plan may nest deeply.
  void visit(std::uint64_t root, std::unordered_set<std::uint64_t>& seen, kb::SourcePosition referrer) {
    std::vector<std::pair<std::uint64_t, kb::SourcePosition>> stack{{root, referrer}};
    while (!stack.empty()) {
      tick();
      const auto [id, from] = stack.back();
      stack.pop_back();
      if (!seen.insert(id).second) {
        error(from, id_text(id) + " is a subtask twice (or of itself)");
        continue;
      }
      const Node& n = nodes_.at(id);
      if (n.action) {
        leaves_.push_back(id);
        continue;
      }
      const PlanDecomposition& d = plan_.decompositions[n.index];
      Binding b;
      const bool ok = check_decomposition(d, b);
      checks_.push_back(Check{n.index, leaves_.size(), ok ? std::move(b) : Binding{}});
      for (auto child = d.subtasks.rbegin(); child != d.subtasks.rend(); ++child) {
        if (!nodes_.count(*child)) {
          error(d.position, "task " + std::to_string(d.id) + " lists subtask " + std::to_string(*child) +
                                ", which the plan does not define");
          continue;
        }
        stack.emplace_back(*child, d.position);
      }
    }
  }

  // The method of `d` fits its task and subtasks; `b` receives the method's parameters.
  bool check_decomposition(const PlanDecomposition& d, Binding& b) {
    auto text = [&] { return id_text(d.id); };  // made only for a message
    if (find_action(d.task) != nullptr) {
      error(d.position, text() + " is primitive and cannot be decomposed");
      return false;
    }
    const Task* task = find_task(d.task);
    if (task == nullptr) {
      error(d.position, text() + ": unknown task '" + d.task + "'");
      return false;
    }
    if (task->parameters.size() != d.arguments.size()) {
      error(d.position, text() + ": '" + d.task + "' takes " + std::to_string(task->parameters.size()) +
                            " arguments, found " + std::to_string(d.arguments.size()));
      return false;
    }
    for (std::size_t k = 0; k < d.arguments.size(); ++k) {
      if (!object_type_.count(d.arguments[k])) {
        error(d.position, text() + ": unknown object '" + d.arguments[k] + "'");
        return false;
      }
      if (!has_type(d.arguments[k], task->parameters[k].type)) {
        error(d.position, text() + ": argument " + std::to_string(k + 1) + " must be a '" +
                              task->parameters[k].type + "', found '" + d.arguments[k] + "' of type '" +
                              object_type_.at(d.arguments[k]) + "'");
        return false;
      }
    }
    const Method* method = find_method(d.method);
    if (method == nullptr) {
      error(d.position, text() + ": unknown method '" + d.method + "'");
      return false;
    }
    if (method->task.task != d.task) {
      error(d.position, text() + " cannot be decomposed by method '" + d.method + "', which decomposes '" +
                            method->task.task + "'");
      return false;
    }
    if (!unify(method->task.arguments, d.arguments, b)) {
      error(d.position, text() + " does not match the task '" +
                            call_text(method->task.task, values(method->task.arguments, {})) +
                            "' of method '" + d.method + "'");
      return false;
    }
    if (method->subtasks.size() != d.subtasks.size()) {
      error(d.position, text() + ": method '" + d.method + "' has " +
                            std::to_string(method->subtasks.size()) + " subtasks, the line lists " +
                            std::to_string(d.subtasks.size()));
      return false;
    }
    for (std::size_t i = 0; i < d.subtasks.size(); ++i) {
      auto it = nodes_.find(d.subtasks[i]);
      if (it == nodes_.end()) return false;
      auto [name, args] = task_of(it->second);
      const TaskCall& wanted = method->subtasks[i];
      if (name != wanted.task || !unify(wanted.arguments, args, b)) {
        error(d.position, text() + ": subtask " + std::to_string(i + 1) + " of method '" + d.method +
                              "' is '" + call_text(wanted.task, values(wanted.arguments, b)) +
                              "', but the line lists " + id_text(d.subtasks[i]));
        return false;
      }
    }
    for (const auto& p : method->parameters) {
      if (auto it = b.find(p.name); it != b.end() && !has_type(it->second, p.type)) {
        error(d.position, text() + ": method '" + d.method + "' binds " + p.name + " to '" + it->second +
                              "', which is not a '" + p.type + "'");
        return false;
      }
    }
    return true;
  }

  // Simulation --------------------------------------------------------------------------------------

  void simulate() {
    State state;
    for (const auto& atom : problem_.init) {
      std::vector<std::string> args;
      for (const auto& t : atom.arguments)
        args.push_back(t.name);
      state.insert(atom_key(atom.predicate, args));
    }
    check_htn_constraints(state);
    std::size_t next_check = 0;
    for (std::size_t step = 0; step <= plan_.actions.size(); ++step) {
      tick();
      while (next_check < checks_.size() && checks_[next_check].step == step) {
        check_method_precondition(checks_[next_check], state);
        ++next_check;
      }
      if (step == plan_.actions.size()) break;
      const PlanAction& a = plan_.actions[step];
      const Action& action = *find_action(a.name);
      Binding b;
      for (std::size_t k = 0; k < action.parameters.size(); ++k)
        b[action.parameters[k].name] = a.arguments[k];
      if (!holds(action.precondition, b, state)) {
        error(a.position, "action " + std::to_string(a.id) + " '" + call_text(a.name, a.arguments) +
                              "' (step " + std::to_string(step + 1) + ") is not applicable: " +
                              failing_part(action.precondition, b, state) + " does not hold");
        return;
      }
      std::vector<std::string> add, remove;
      collect(action.effect, b, state, add, remove);
      for (const auto& r : remove)
        state.erase(r);
      for (const auto& x : add)
        state.insert(x);
    }
    if (problem_.goal) {
      Binding b;
      if (!holds(*problem_.goal, b, state)) {
        error(plan_.root_position, "the goal does not hold after the last action: " +
                                       failing_part(*problem_.goal, b, state) + " is false");
      }
    }
  }

  struct Check {
    std::size_t decomposition;
    std::size_t step;  // the number of actions before its first one
    Binding binding;
  };

  void check_method_precondition(const Check& c, const State& state) {
    const PlanDecomposition& d = plan_.decompositions[c.decomposition];
    const Method& method = *find_method(d.method);
    std::vector<TypedName> free;
    for (const auto& p : method.parameters) {
      if (!c.binding.count(p.name)) free.push_back(p);
    }
    Condition both;  // a copy only when there are constraints: this runs once per decomposition
    if (!is_empty(method.constraints)) both = conjoin(method.precondition, method.constraints);
    const Condition& condition = is_empty(method.constraints) ? method.precondition : both;
    Binding b = c.binding;
    const bool ok = satisfiable(free, b, condition, state);
    if (!ok) {
      Binding shown = c.binding;
      Binding own = c.binding;
      const bool precondition_holds = satisfiable(free, own, method.precondition, state);
      const bool blame_constraints = precondition_holds && !is_empty(method.constraints);
      const Condition& failed = blame_constraints ? method.constraints : condition;
      error(d.position, id_text(d.id) + ": the " + (blame_constraints ? "constraints" : "precondition") +
                            " of method '" + d.method + "' " + (blame_constraints ? "do" : "does") +
                            " not hold: " + failing_part(failed, shown, state) + " is false");
    }
  }

  // The :constraints of the :htn, under the binding of the root tasks, in the initial state.
  void check_htn_constraints(const State& state) {
    if (is_empty(problem_.htn_constraints)) return;
    std::vector<TypedName> free;
    for (const auto& p : problem_.htn_parameters) {
      if (!root_binding_.count(p.name)) free.push_back(p);
    }
    Binding b = root_binding_;
    const bool ok = quantify(
        free, 0, b, [&](Binding& x) { return holds(problem_.htn_constraints, x, state); }, false);
    if (!ok) {
      Binding shown = root_binding_;
      error(plan_.root_position, "the :constraints of the :htn do not hold for the root tasks: " +
                                     failing_part(problem_.htn_constraints, shown, state) + " is false");
    }
  }

  const Domain& domain_;
  const Problem& problem_;
  const Plan& plan_;
  TypeHierarchy types_;
  const std::string& file_;
  kb::Diagnostics& diagnostics_;
  std::map<std::string, std::string> object_type_;
  mutable std::map<std::string, std::vector<const std::string*>> objects_by_type_;
  std::unordered_map<std::uint64_t, Node> nodes_;
  std::vector<std::uint64_t> leaves_;
  std::vector<Check> checks_;
  std::unordered_map<std::string_view, const Action*> actions_;
  std::unordered_map<std::string_view, const Task*> tasks_;
  std::unordered_map<std::string_view, const Method*> methods_;
  Binding root_binding_;  // the :htn's parameters as the root tasks bind them
  std::size_t errors_ = 0;
  std::optional<std::chrono::steady_clock::time_point> deadline_;
  std::uint64_t ticks_ = 0;

 public:
  void set_deadline(std::chrono::steady_clock::time_point deadline) { deadline_ = deadline; }

 private:
  // One step of the tree walk or of the simulation; the clock is read every 1024.
  void tick() {
    if (deadline_ && (++ticks_ & 1023U) == 0 && std::chrono::steady_clock::now() >= *deadline_)
      throw OutOfTime{};
  }
};

}  // namespace

bool verify_plan(const Domain& domain, const Problem& problem, const Plan& plan, const std::string& plan_file,
                 kb::Diagnostics& diagnostics) {
  return Verifier(domain, problem, plan, plan_file, diagnostics).run();
}

std::optional<bool> verify_plan_until(const Domain& domain, const Problem& problem, const Plan& plan,
                                      const std::string& plan_file, kb::Diagnostics& diagnostics,
                                      std::chrono::steady_clock::time_point deadline) {
  kb::Diagnostics found;
  Verifier verifier(domain, problem, plan, plan_file, found);
  verifier.set_deadline(deadline);
  try {
    const bool valid = verifier.run();
    for (const auto& d : found.all())
      diagnostics.add(d);
    return valid;
  } catch (const OutOfTime&) {
    return std::nullopt;
  }
}

}  // namespace interrap::planner
