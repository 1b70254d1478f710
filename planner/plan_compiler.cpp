#include "planner/plan_compiler.h"

#include <algorithm>
#include <cctype>
#include <unordered_map>
#include <unordered_set>

#include "kb/fact_base.h"
#include "kb/formula.h"
#include "kb/query.h"
#include "planner/hddl_checker.h"
#include "planner/plan_verifier.h"
#include "reactor/pattern_parser.h"

namespace interrap::planner {
namespace {

using kb::SourcePosition;
using reactor::Pattern;
using reactor::PatternCall;
using reactor::Program;
using reactor::Statement;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

std::string arguments_text(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " argument" : " arguments");
}

// --- The compiler ------------------------------------------------------------------------------------

// A literal of an action's effect: `atom` may hold the action's parameters as variables.
struct EffectLiteral {
  bool add = true;
  kb::Term atom;
  std::int32_t group = -1;  // -1: unconditional; otherwise an index into ActionSchema::conditions
};

// What every node of one action shares: the translation of its precondition and effect.
struct ActionSchema {
  bool ready = false;
  kb::VariableTable variables;
  std::vector<kb::Formula> precondition;  // top-level conjuncts
  std::vector<kb::Formula> conditions;    // of `when` effects
  std::vector<EffectLiteral> effects;
  const PrimitiveBinding* binding = nullptr;
  bool does_nothing = false;  // simulated, no precondition and no effect: compiled to nothing
};

struct TaskSchema {
  bool ready = false;
  kb::VariableTable variables;
};

struct Node {
  bool action = false;
  std::size_t index = 0;     // into plan.actions or plan.decompositions
  std::int32_t schema = -1;  // index of the action or the task in the domain
  bool reached = false;
  bool emits = true;  // false when it compiles to nothing
  std::uint64_t parent = 0;
  bool has_parent = false;
};

using Scope = std::vector<std::pair<std::string_view, kb::Term>>;

class Compiler {
 public:
  Compiler(const Domain& domain, const Problem& problem, const Plan& plan, const CompileOptions& options,
           kb::Diagnostics& diagnostics)
      : domain_(domain),
        problem_(problem),
        plan_(plan),
        options_(options),
        diagnostics_(diagnostics),
        types_(domain) {}

  std::optional<CompiledPlan> run(const BindingTable& table) {
    const std::size_t before = diagnostics_.error_count();
    if (!options_.name_prefix.empty() && !detail::is_kb_identifier(options_.name_prefix)) {
      diagnostics_.error(options_.pattern_file, {},
                         "the name prefix '" + options_.name_prefix +
                             "' does not start a pattern name: use a lower-case letter first, then letters, "
                             "digits and '_'");
      return std::nullopt;
    }
    BindingTable resolved = table;
    if (!resolve_bindings(domain_, resolved, binding_of_, diagnostics_)) return std::nullopt;
    map_names();
    index_nodes();
    if (diagnostics_.error_count() != before) return std::nullopt;
    walk_tree();
    if (diagnostics_.error_count() != before) return std::nullopt;
    CompiledPlan out;
    emit(out);
    if (diagnostics_.error_count() != before) return std::nullopt;
    collect_signatures(resolved, out);
    return out;
  }

 private:
  void plan_error(SourcePosition at, std::string message) {
    diagnostics_.error(options_.plan_file, at, std::move(message));
  }

  // Names ------------------------------------------------------------------------------------------

  // Objects and constants become kb symbols; two HDDL names that map to one symbol are an error.
  void map_names() {
    std::unordered_map<std::string, std::string> owner;  // kb name -> HDDL name
    auto add_object = [&](const TypedName& o, const std::string& file) {
      const std::string name = kb_name(o.name);
      auto [it, fresh] = owner.try_emplace(name, o.name);
      if (!fresh && it->second != o.name) {
        diagnostics_.error(file, o.position,
                           "objects '" + it->second + "' and '" + o.name + "' both become the kb symbol '" +
                               name + "'; rename one of them");
      }
      if (objects_.try_emplace(o.name, kb::Term::symbol(name)).second)
        object_types_.emplace_back(o.name, o.type);
    };
    for (const auto& c : domain_.constants)
      add_object(c, domain_.file);
    for (const auto& o : problem_.objects)
      add_object(o, problem_.file);
    std::unordered_map<std::string, std::string> predicate_owner;
    for (const auto& p : domain_.predicates) {
      const std::string name = kb_predicate(p.name);
      auto [it, fresh] =
          predicate_owner.try_emplace(name + "/" + std::to_string(p.parameters.size()), p.name);
      if (!fresh && it->second != p.name) {
        diagnostics_.error(domain_.file, p.position,
                           "predicates '" + it->second + "' and '" + p.name +
                               "' both become the kb predicate '" + name + "'; rename one of them");
      }
      predicates_.emplace(p.name, kb::Symbol::intern(name));
    }
  }

  kb::Symbol predicate(const std::string& name) {
    auto it = predicates_.find(name);
    if (it != predicates_.end()) return it->second;
    return predicates_.emplace(name, kb::Symbol::intern(kb_predicate(name))).first->second;
  }

  kb::Term term(const Term& t, const Scope& scope) {
    if (t.is_variable()) {
      for (auto it = scope.rbegin(); it != scope.rend(); ++it) {
        if (it->first == t.name) return it->second;
      }
      // The checker guarantees declared variables; a stray one would become a symbol of its name.
      return kb::Term::symbol(kb_name(t.name.substr(1)));
    }
    auto it = objects_.find(t.name);
    return it != objects_.end() ? it->second : kb::Term::symbol(kb_name(t.name));
  }

  kb::Term atom(const std::string& predicate_name, const std::vector<Term>& arguments, const Scope& scope) {
    std::vector<kb::Term> args;
    args.reserve(arguments.size());
    for (const auto& a : arguments)
      args.push_back(term(a, scope));
    return kb::Term::compound(predicate(predicate_name), args);
  }

  // Calls `visit` once per assignment of objects of fitting types to `variables`.
  template <typename Visit>
  void for_each_assignment(const std::vector<TypedName>& variables, std::size_t k, Scope& scope,
                           Visit&& visit) {
    if (k == variables.size()) {
      visit();
      return;
    }
    for (const auto& [name, type] : object_types_) {
      if (!types_.is_subtype(type, variables[k].type)) continue;
      scope.emplace_back(variables[k].name, objects_.at(name));
      for_each_assignment(variables, k + 1, scope, visit);
      scope.pop_back();
    }
  }

  static kb::Formula conjoin(std::vector<kb::Formula> parts) {
    if (parts.empty()) return kb::Formula::truth();
    return kb::Formula::conjunction(std::move(parts));
  }
  static kb::Formula disjoin(std::vector<kb::Formula> parts) {
    if (parts.empty()) return kb::Formula::falsity();
    return kb::Formula::disjunction(std::move(parts));
  }

  // HDDL condition -> kb formula; quantifiers are expanded over the objects of their types.
  kb::Formula formula(const Condition& c, Scope& scope) {
    using K = Condition::Kind;
    switch (c.kind) {
      case K::atom:
        return kb::Formula::atom(atom(c.predicate, c.arguments, scope));
      case K::equality:
        return kb::Formula::comparison(kb::CompareOp::equal,
                                       kb::Expression::constant(term(c.arguments[0], scope)),
                                       kb::Expression::constant(term(c.arguments[1], scope)));
      case K::negation: {
        kb::Formula inner = formula(c.children[0], scope);
        if (inner.kind == kb::Formula::Kind::truth) return kb::Formula::falsity();
        if (inner.kind == kb::Formula::Kind::falsity) return kb::Formula::truth();
        return kb::Formula::negation(std::move(inner));
      }
      case K::conjunction:
      case K::disjunction: {
        std::vector<kb::Formula> parts;
        for (const auto& child : c.children) {
          kb::Formula f = formula(child, scope);
          // true and x is x; false or x is x.
          if (f.kind == (c.kind == K::conjunction ? kb::Formula::Kind::truth : kb::Formula::Kind::falsity))
            continue;
          parts.push_back(std::move(f));
        }
        return c.kind == K::conjunction ? conjoin(std::move(parts)) : disjoin(std::move(parts));
      }
      case K::implication: {
        kb::Formula premise = formula(c.children[0], scope);
        kb::Formula conclusion = formula(c.children[1], scope);
        if (premise.kind == kb::Formula::Kind::truth) return conclusion;
        return disjoin({kb::Formula::negation(std::move(premise)), std::move(conclusion)});
      }
      case K::universal:
      case K::existential: {
        std::vector<kb::Formula> parts;
        for_each_assignment(c.variables, 0, scope, [&] { parts.push_back(formula(c.children[0], scope)); });
        return c.kind == K::universal ? conjoin(std::move(parts)) : disjoin(std::move(parts));
      }
    }
    return kb::Formula::truth();
  }

  void effects(const Effect& e, Scope& scope, std::int32_t group, ActionSchema& schema) {
    using K = Effect::Kind;
    switch (e.kind) {
      case K::add:
      case K::remove:
        schema.effects.push_back(
            EffectLiteral{e.kind == K::add, atom(e.predicate, e.arguments, scope), group});
        return;
      case K::conjunction:
        for (const auto& child : e.children)
          effects(child, scope, group, schema);
        return;
      case K::universal:
        for_each_assignment(e.variables, 0, scope, [&] { effects(e.children[0], scope, group, schema); });
        return;
      case K::conditional: {
        std::vector<kb::Formula> parts;
        if (group >= 0) parts.push_back(schema.conditions[static_cast<std::size_t>(group)]);
        parts.push_back(formula(e.condition[0], scope));
        schema.conditions.push_back(conjoin(std::move(parts)));
        effects(e.children[0], scope, static_cast<std::int32_t>(schema.conditions.size() - 1), schema);
        return;
      }
    }
  }

  static void declare_parameters(const std::vector<TypedName>& parameters, kb::VariableTable& variables,
                                 Scope& scope) {
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      std::string name = kb_variable(parameters[i].name);
      // `?a-b` and `?a_b` both give A_b: the second gets its position as a suffix.
      if (variables.find(name)) name += "_" + std::to_string(i + 1);
      variables.declare(name);
      scope.emplace_back(parameters[i].name, kb::Term::variable(static_cast<std::uint32_t>(i)));
    }
  }

  ActionSchema& action_schema(std::size_t index) {
    ActionSchema& s = actions_[index];
    if (s.ready) return s;
    s.ready = true;
    const Action& a = domain_.actions[index];
    Scope scope;
    declare_parameters(a.parameters, s.variables, scope);
    kb::Formula pre = formula(a.precondition, scope);
    if (pre.kind == kb::Formula::Kind::conjunction) {
      s.precondition = std::move(pre.children);
    } else if (pre.kind != kb::Formula::Kind::truth) {
      s.precondition.push_back(std::move(pre));
    }
    effects(a.effect, scope, -1, s);
    s.binding = binding_of_[index];
    s.does_nothing = (s.binding == nullptr || s.binding->kind == PrimitiveBinding::Kind::simulate) &&
                     s.precondition.empty() && s.effects.empty();
    return s;
  }

  TaskSchema& task_schema(std::size_t index) {
    TaskSchema& s = tasks_[index];
    if (s.ready) return s;
    s.ready = true;
    Scope scope;
    declare_parameters(domain_.tasks[index].parameters, s.variables, scope);
    return s;
  }

  // The tree -----------------------------------------------------------------------------------------

  SourcePosition node_position(const Node& n) const {
    return n.action ? plan_.actions[n.index].position : plan_.decompositions[n.index].position;
  }

  std::string node_text(std::uint64_t id) const {
    const Node& n = nodes_.at(id);
    return (n.action ? "action " : "decomposition ") + std::to_string(id);
  }

  // `node` is "action 3" or "decomposition 5".
  void check_arguments(const std::vector<std::string>& arguments, const std::vector<TypedName>& parameters,
                       std::string_view what, const std::string& node, SourcePosition at) {
    if (arguments.size() != parameters.size()) {
      plan_error(at, std::string(what) + " takes " + arguments_text(parameters.size()) + ", found " +
                         std::to_string(arguments.size()) + " in " + node);
      return;
    }
    for (const auto& a : arguments) {
      if (!objects_.contains(a)) plan_error(at, "unknown object '" + a + "' in " + node);
    }
  }

  void index_nodes() {
    actions_.resize(domain_.actions.size());
    tasks_.resize(domain_.tasks.size());
    nodes_.reserve(plan_.actions.size() + plan_.decompositions.size());
    auto add = [&](std::uint64_t id, Node n) {
      auto [it, fresh] = nodes_.try_emplace(id, n);
      if (!fresh) {
        plan_error(node_position(n), "id " + std::to_string(id) + " is used twice (first at " +
                                         at_text(node_position(it->second)) + ")");
      }
    };
    for (std::size_t i = 0; i < plan_.actions.size(); ++i) {
      const PlanAction& a = plan_.actions[i];
      Node n{true, i};
      const auto it = std::find_if(domain_.actions.begin(), domain_.actions.end(),
                                   [&](const Action& x) { return x.name == a.name; });
      if (it == domain_.actions.end()) {
        plan_error(a.position, "unknown action '" + a.name + "' in action " + std::to_string(a.id) +
                                   (domain_.find_task(a.name) ? ": it is a compound task" : ""));
      } else {
        n.schema = static_cast<std::int32_t>(it - domain_.actions.begin());
        check_arguments(a.arguments, it->parameters, "action '" + a.name + "'",
                        "action " + std::to_string(a.id), a.position);
      }
      add(a.id, n);
    }
    for (std::size_t i = 0; i < plan_.decompositions.size(); ++i) {
      const PlanDecomposition& d = plan_.decompositions[i];
      Node n{false, i};
      const auto it = std::find_if(domain_.tasks.begin(), domain_.tasks.end(),
                                   [&](const Task& x) { return x.name == d.task; });
      if (it == domain_.tasks.end()) {
        plan_error(
            d.position,
            "unknown task '" + d.task + "' in decomposition " + std::to_string(d.id) +
                (domain_.find_action(d.task) ? ": it is a primitive task, which is not decomposed" : ""));
      } else {
        n.schema = static_cast<std::int32_t>(it - domain_.tasks.begin());
        check_arguments(d.arguments, it->parameters, "task '" + d.task + "'",
                        "decomposition " + std::to_string(d.id), d.position);
      }
      const Method* m = domain_.find_method(d.method);
      if (m == nullptr) {
        plan_error(d.position, "unknown method '" + d.method + "' in decomposition " + std::to_string(d.id));
      } else if (m->task.task != d.task) {
        plan_error(d.position, "method '" + d.method + "' decomposes '" + m->task.task + "', not '" + d.task +
                                   "' (decomposition " + std::to_string(d.id) + ")");
      } else if (m->subtasks.size() != d.subtasks.size()) {
        plan_error(d.position, "method '" + d.method + "' has " + std::to_string(m->subtasks.size()) +
                                   " subtask" + (m->subtasks.size() == 1 ? "" : "s") + ", decomposition " +
                                   std::to_string(d.id) + " lists " + std::to_string(d.subtasks.size()));
      }
      add(d.id, n);
    }
  }

  std::string node_task(const Node& n) const {
    return n.action ? plan_.actions[n.index].name : plan_.decompositions[n.index].task;
  }

  // Visits the tree from the root, depth first; every node must be reached exactly once.
  void walk_tree() {
    struct Visit {
      std::uint64_t id;
      std::int64_t parent;  // -1: the root
      std::size_t k;        // position among the parent's subtasks
    };
    std::vector<Visit> stack;
    auto owner = [&](std::int64_t parent) {
      return parent < 0 ? std::string("the root") : node_text(static_cast<std::uint64_t>(parent));
    };
    auto push_children = [&](const std::vector<std::uint64_t>& children, std::int64_t parent,
                             SourcePosition at) {
      for (std::size_t k = children.size(); k-- > 0;) {
        if (!nodes_.contains(children[k])) {
          plan_error(at, owner(parent) + " lists unknown id " + std::to_string(children[k]));
          continue;
        }
        stack.push_back(Visit{children[k], parent, k});
      }
    };
    push_children(plan_.root, -1, plan_.root_position);
    while (!stack.empty()) {
      const Visit v = stack.back();
      stack.pop_back();
      Node& n = nodes_.at(v.id);
      if (n.reached) {
        const std::string first = n.has_parent ? node_text(n.parent) : std::string("the root");
        const SourcePosition at = v.parent < 0
                                      ? plan_.root_position
                                      : node_position(nodes_.at(static_cast<std::uint64_t>(v.parent)));
        plan_error(at, node_text(v.id) + " appears twice in the tree (under " + first + " and under " +
                           owner(v.parent) + ")");
        continue;
      }
      n.reached = true;
      n.has_parent = v.parent >= 0;
      n.parent = v.parent < 0 ? 0 : static_cast<std::uint64_t>(v.parent);
      order_.push_back(v.id);
      if (v.parent >= 0) {
        // The method names the task each subtask must be.
        const PlanDecomposition& d = plan_.decompositions[nodes_.at(n.parent).index];
        const Method* m = domain_.find_method(d.method);
        if (m != nullptr && v.k < m->subtasks.size() && m->subtasks[v.k].task != node_task(n)) {
          plan_error(d.position, "subtask " + std::to_string(v.k + 1) + " of decomposition " +
                                     std::to_string(d.id) + " is '" + node_task(n) + "' (id " +
                                     std::to_string(v.id) + "), but method '" + d.method + "' expects '" +
                                     m->subtasks[v.k].task + "'");
        }
      }
      if (!n.action)
        push_children(plan_.decompositions[n.index].subtasks, static_cast<std::int64_t>(v.id),
                      node_position(n));
    }
    for (const auto& a : plan_.actions) {
      if (!nodes_.at(a.id).reached)
        plan_error(a.position,
                   "action " + std::to_string(a.id) + " (" + a.name + ") is not reached from the root");
    }
    for (const auto& d : plan_.decompositions) {
      if (!nodes_.at(d.id).reached) {
        plan_error(d.position, "decomposition " + std::to_string(d.id) + " (" + d.task +
                                   ") is not reached from the root");
      }
    }
  }

  // Emission -----------------------------------------------------------------------------------------

  std::string unique_name(std::string name) {
    while (!used_names_.insert(name).second)
      name += "_";
    return name;
  }

  kb::Symbol pattern_name(std::uint64_t id) {
    auto it = names_.find(id);
    if (it != names_.end()) return it->second;
    const Node& n = nodes_.at(id);
    const kb::Symbol name = kb::Symbol::intern(
        unique_name(options_.name_prefix + kb_name(node_task(n)) + "_" + std::to_string(id)));
    names_.emplace(id, name);
    return name;
  }

  std::vector<kb::Term> ground_arguments(const std::vector<std::string>& arguments) const {
    std::vector<kb::Term> out;
    out.reserve(arguments.size());
    for (const auto& a : arguments)
      out.push_back(objects_.at(a));
    return out;
  }

  PatternCall call_of(std::uint64_t id) {
    const Node& n = nodes_.at(id);
    PatternCall c;
    c.name = pattern_name(id);
    c.arguments = ground_arguments(n.action ? plan_.actions[n.index].arguments
                                            : plan_.decompositions[n.index].arguments);
    return c;
  }

  // `activate([c1(...)]); activate([c2(...)]); ...` over the children that compile to something.
  Program activations(const std::vector<std::uint64_t>& children) {
    Program body;
    for (std::uint64_t id : children) {
      if (!nodes_.at(id).emits) continue;
      Statement s;
      s.kind = Statement::Kind::activate;
      s.calls.push_back(call_of(id));
      body.statements.push_back(std::move(s));
    }
    return body;
  }

  Pattern new_pattern(kb::Symbol name) const {
    Pattern p;
    p.name = name;
    p.file = options_.pattern_file;
    p.type = reactor::PatternType::procedure;
    return p;
  }

  static reactor::Condition condition(kb::Formula f) { return reactor::Condition{std::move(f), {}}; }

  // A ground atom as its functor and arguments, the parameters replaced by `values`, compared without
  // interning it (interning costs more than the whole comparison).
  static void ground_key(const kb::Term& atom, std::span<const kb::Term> values, std::vector<kb::Term>& out) {
    out.push_back(kb::Term::symbol(atom.functor()));
    for (const kb::Term& a : atom.arguments())
      out.push_back(a.is_variable() ? values[a.variable_slot()] : a);
  }

  static Statement fact_statement(bool add, const kb::Term& atom) {
    Statement s;
    s.kind = add ? Statement::Kind::assert_fact : Statement::Kind::retract_fact;
    s.term = atom;
    return s;
  }

  static kb::Term binding_term(const BindingCall& c) {
    std::vector<kb::Term> args;
    for (const auto& a : c.arguments)
      args.push_back(a.position >= 0 ? kb::Term::variable(static_cast<std::uint32_t>(a.position))
                                     : a.constant);
    return kb::Term::compound(kb::Symbol::intern(c.name), args);
  }

  // The effects of one action node as they occur in the plan: the unconditional ones and those of the
  // `when` effects whose condition held, repeated atoms once, and a delete left out where an add of the
  // same atom voids it (HDDL applies deletes before adds).
  struct NodeEffects {
    std::vector<std::size_t> deletes, adds;  // indices into ActionSchema::effects
    std::vector<kb::Term> keys;              // the ground keys of all effects, one after the other
    std::vector<std::size_t> starts;         // per effect, where its key starts; one more at the end

    std::span<const kb::Term> key(std::size_t i) const {
      return std::span<const kb::Term>(keys).subspan(starts[i], starts[i + 1] - starts[i]);
    }
    // True when `other` is the ground atom of one of the effects listed.
    bool touches(std::span<const kb::Term> other) const {
      for (const auto* list : {&adds, &deletes}) {
        for (std::size_t k : *list) {
          if (std::ranges::equal(key(k), other)) return true;
        }
      }
      return false;
    }
  };

  static NodeEffects node_effects(const ActionSchema& s, std::span<const kb::Term> values,
                                  const std::vector<bool>* fired) {
    NodeEffects out;
    out.starts.reserve(s.effects.size() + 1);
    for (const EffectLiteral& e : s.effects) {
      out.starts.push_back(out.keys.size());
      ground_key(e.atom, values, out.keys);
    }
    out.starts.push_back(out.keys.size());
    auto live = [&](std::size_t i) {
      const std::int32_t g = s.effects[i].group;
      return g < 0 || (fired != nullptr && (*fired)[static_cast<std::size_t>(g)]);
    };
    auto listed = [&](const std::vector<std::size_t>& list, std::size_t i) {
      return std::any_of(list.begin(), list.end(),
                         [&](std::size_t k) { return std::ranges::equal(out.key(k), out.key(i)); });
    };
    for (std::size_t i = 0; i < s.effects.size(); ++i) {
      if (live(i) && s.effects[i].add && !listed(out.adds, i)) out.adds.push_back(i);
    }
    for (std::size_t i = 0; i < s.effects.size(); ++i) {
      if (live(i) && !s.effects[i].add && !listed(out.adds, i) && !listed(out.deletes, i))
        out.deletes.push_back(i);
    }
    return out;
  }

  // Replays the plan from :init to learn which `when` effects fire; only needed when some action of the
  // plan has one. The compiled pattern asserts what fires in the plan, as the planner predicted it.
  void replay_conditional_effects() {
    bool needed = false;
    for (std::uint64_t id : order_) {
      const Node& n = nodes_.at(id);
      if (n.action && !action_schema(static_cast<std::size_t>(n.schema)).conditions.empty()) needed = true;
    }
    if (!needed) return;
    kb::FactBase state;
    for (const GroundAtom& a : problem_.init) {
      std::vector<kb::Term> args;
      for (const auto& t : a.arguments)
        args.push_back(term(t, {}));
      state.assert_fact(predicate(a.predicate), args);
    }
    for (std::uint64_t id : order_) {
      const Node& n = nodes_.at(id);
      if (!n.action) continue;
      const ActionSchema& s = action_schema(static_cast<std::size_t>(n.schema));
      const std::vector<kb::Term> values = ground_arguments(plan_.actions[n.index].arguments);
      std::vector<bool> fired(s.conditions.size(), false);
      kb::Bindings bindings(s.variables.size());
      for (std::uint32_t i = 0; i < values.size(); ++i)
        bindings.set(i, values[i]);
      for (std::size_t g = 0; g < s.conditions.size(); ++g)
        fired[g] = kb::holds(s.conditions[g], kb::FactSource(state), bindings);
      const NodeEffects e = node_effects(s, values, &fired);
      for (std::size_t i : e.deletes)
        state.retract_fact(e.key(i)[0].as_symbol(), e.key(i).subspan(1));
      for (std::size_t i : e.adds)
        state.assert_fact(e.key(i)[0].as_symbol(), e.key(i).subspan(1));
      if (!s.conditions.empty()) fired_.emplace(id, std::move(fired));
    }
  }

  Pattern action_pattern(std::uint64_t id) {
    const Node& n = nodes_.at(id);
    const PlanAction& a = plan_.actions[n.index];
    const ActionSchema& s = action_schema(static_cast<std::size_t>(n.schema));
    Pattern p = new_pattern(pattern_name(id));
    p.variables = s.variables;
    p.arity = s.variables.size();
    const std::vector<kb::Term> values = ground_arguments(a.arguments);

    // :activation: the request and the whole precondition, so the action starts only where it applies.
    if (!s.precondition.empty()) {
      std::vector<kb::Term> args;
      for (std::uint32_t i = 0; i < p.arity; ++i)
        args.push_back(kb::Term::variable(i));
      // msg(activate(name(args))), the atom built from its parts so that the outer term is not interned.
      const kb::Term call = kb::Term::compound(p.name, args);
      const kb::Term request = kb::Term::compound(activate_, std::span<const kb::Term>(&call, 1));
      std::vector<kb::Formula> parts{kb::Formula::atom(msg_, {request})};
      parts.insert(parts.end(), s.precondition.begin(), s.precondition.end());
      p.activation = condition(conjoin(std::move(parts)));
      p.activation_given = true;
    }

    const auto fired = fired_.find(id);
    const NodeEffects e = node_effects(s, values, fired == fired_.end() ? nullptr : &fired->second);

    // :holding: the literals of the precondition the action leaves alone.
    std::vector<kb::Formula> stable;
    std::vector<const kb::Formula*> literals;
    std::vector<kb::Term> key;
    for (const kb::Formula& f : s.precondition) {
      const kb::Formula* atom = f.kind == kb::Formula::Kind::negation ? &f.children[0] : &f;
      if (atom->kind != kb::Formula::Kind::atom) continue;
      literals.push_back(&f);
      key.clear();
      key.push_back(kb::Term::symbol(atom->predicate.name));
      for (const kb::Term& a : atom->arguments)
        key.push_back(a.is_variable() ? values[a.variable_slot()] : a);
      if (!e.touches(key)) stable.push_back(f);
    }
    if (!stable.empty()) p.holding = condition(conjoin(std::move(stable)));

    // :success and :post: the effects, in the order the domain writes them.
    std::vector<kb::Formula> outcome;
    for (std::size_t i = 0; i < s.effects.size(); ++i) {
      const bool add = std::find(e.adds.begin(), e.adds.end(), i) != e.adds.end();
      if (!add && std::find(e.deletes.begin(), e.deletes.end(), i) == e.deletes.end()) continue;
      kb::Formula f = kb::Formula::atom(s.effects[i].atom);
      outcome.push_back(add ? std::move(f) : kb::Formula::negation(std::move(f)));
    }
    if (!outcome.empty()) {
      kb::Formula f = conjoin(std::move(outcome));
      p.post = condition(f);
      p.success = reactor::GuardSlot{condition(std::move(f)), {}, false};
    }

    // :exec_body: the binding.
    const PrimitiveBinding* b = s.binding;
    if (b != nullptr && b->kind == PrimitiveBinding::Kind::primitive) {
      Statement ex;
      ex.kind = Statement::Kind::execute;
      ex.term = binding_term(b->call);
      p.body.statements.push_back(std::move(ex));
      if (b->poll) {
        // ex does not wait: while the primitive runs, the poll primitive is repeated, one per step, and
        // a failure ends the pattern through :failure before the loop could end in success.
        const kb::Symbol primitive = kb::Symbol::intern(b->call.name);
        auto status_is = [&](std::string_view status) {
          return kb::Formula::comparison(
              kb::CompareOp::equal,
              kb::Expression::lookup(kb::Symbol::intern("return_status"), {kb::Term::symbol(primitive)}),
              kb::Expression::constant(kb::Term::symbol(status)));
        };
        Statement loop;
        loop.kind = Statement::Kind::while_loop;
        loop.condition = condition(status_is("running"));
        Statement poll;
        poll.kind = Statement::Kind::execute;
        poll.term = binding_term(*b->poll);
        loop.bodies.push_back(Program{{std::move(poll)}, {}});
        p.body.statements.push_back(std::move(loop));
        p.failure = reactor::GuardSlot{condition(status_is("failure")), {}, false};
      }
    } else if (b != nullptr && b->kind == PrimitiveBinding::Kind::motion) {
      // A motion subplan: the landmarks, planned now, visited in order by one sequential activation.
      std::vector<kb::Term> input;
      for (const auto& arg : b->call.arguments)
        input.push_back(arg.position >= 0 ? values[static_cast<std::size_t>(arg.position)] : arg.constant);
      std::string error;
      std::optional<std::vector<std::vector<kb::Term>>> landmarks;
      if (options_.motion) {
        landmarks = options_.motion(input, error);
      } else {
        error = "no motion planner was given to plan it (interrap compile needs --scenario)";
      }
      if (!landmarks) {
        diagnostics_.error(options_.plan_file, a.position,
                           "the motion subplan of '" + a.name + "' (node " + std::to_string(id) +
                               ") cannot be planned: " + error);
      } else if (!landmarks->empty()) {
        const std::string signature = b->call.name + "/" + std::to_string(landmarks->front().size());
        if (std::find(landmark_patterns_.begin(), landmark_patterns_.end(), signature) ==
            landmark_patterns_.end())
          landmark_patterns_.push_back(signature);
        Statement activate;
        activate.kind = Statement::Kind::activate;
        for (auto& l : *landmarks) {
          PatternCall c;
          c.name = kb::Symbol::intern(b->call.name);
          c.arguments = std::move(l);
          activate.calls.push_back(std::move(c));
        }
        p.body.statements.push_back(std::move(activate));
      }
    } else if (b != nullptr && b->kind == PrimitiveBinding::Kind::pattern) {
      Statement activate;
      activate.kind = Statement::Kind::activate;
      PatternCall c;
      const kb::Term t = binding_term(b->call);
      c.name = t.functor();
      auto args = t.arguments();
      c.arguments.assign(args.begin(), args.end());
      activate.calls.push_back(std::move(c));
      p.body.statements.push_back(std::move(activate));
    } else {
      // The simulation binding: every retract, then every assert.
      for (std::size_t i : e.deletes)
        p.body.statements.push_back(fact_statement(false, s.effects[i].atom));
      for (std::size_t i : e.adds)
        p.body.statements.push_back(fact_statement(true, s.effects[i].atom));
      if (p.body.empty()) {
        // An action without effects re-asserts the precondition literals its activation checked: that
        // changes nothing but gives the pattern a step that ends.
        for (const kb::Formula* f : literals) {
          const bool positive = f->kind == kb::Formula::Kind::atom;
          p.body.statements.push_back(fact_statement(positive, (positive ? *f : f->children[0]).atom_term()));
        }
      }
      if (p.body.statements.size() > 1) {
        Statement block;
        block.kind = Statement::Kind::block;
        block.bodies.push_back(std::move(p.body));
        p.body = Program{};
        p.body.statements.push_back(std::move(block));
      }
    }
    p.body_given = !p.body.empty();
    if (!p.body_given && !p.success)
      p.success = reactor::GuardSlot{condition(kb::Formula::truth()), {}, false};
    return p;
  }

  Pattern decomposition_pattern(std::uint64_t id) {
    const Node& n = nodes_.at(id);
    const PlanDecomposition& d = plan_.decompositions[n.index];
    const TaskSchema& s = task_schema(static_cast<std::size_t>(n.schema));
    Pattern p = new_pattern(pattern_name(id));
    p.variables = s.variables;
    p.arity = s.variables.size();
    p.body = activations(d.subtasks);
    p.body_given = true;
    return p;
  }

  void emit(CompiledPlan& out) {
    // Which nodes compile to something: reverse pre-order sees children before their parent.
    for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
      Node& n = nodes_.at(*it);
      if (n.action) {
        n.emits = !action_schema(static_cast<std::size_t>(n.schema)).does_nothing;
      } else {
        const auto& children = plan_.decompositions[n.index].subtasks;
        n.emits = std::any_of(children.begin(), children.end(),
                              [&](std::uint64_t c) { return nodes_.at(c).emits; });
      }
    }
    replay_conditional_effects();
    // Node names first, so that the root, named last, yields to them.
    for (std::uint64_t id : order_) {
      if (nodes_.at(id).emits) pattern_name(id);
    }
    Pattern root = new_pattern(kb::Symbol::intern(unique_name("plan_" + kb_name(problem_.name))));
    root.body = activations(plan_.root);
    root.body_given = !root.body.empty();
    if (problem_.goal) {
      Scope scope;
      kb::Formula goal = formula(*problem_.goal, scope);
      if (goal.kind != kb::Formula::Kind::truth) root.post = condition(std::move(goal));
    }
    if (!root.body_given) root.success = reactor::GuardSlot{condition(kb::Formula::truth()), {}, false};
    out.root = root.name;
    out.patterns.reserve(order_.size() + 1);
    out.patterns.push_back(std::move(root));
    for (std::uint64_t id : order_) {
      const Node& n = nodes_.at(id);
      if (!n.emits) continue;
      if (n.action) {
        out.patterns.push_back(action_pattern(id));
        ++out.actions;
      } else {
        out.patterns.push_back(decomposition_pattern(id));
        ++out.decompositions;
      }
    }
  }

  void collect_signatures(const BindingTable& table, CompiledPlan& out) const {
    auto add_primitive = [&](const BindingCall& c, const std::string& action) {
      for (const auto& s : out.primitives) {
        if (s.name == c.name) return;
      }
      out.primitives.push_back(reactor::PrimitiveSignature{
          c.name, static_cast<std::uint32_t>(c.arguments.size()), "bound to HDDL action " + action});
    };
    for (const auto& b : table.bindings) {
      if (b.kind == PrimitiveBinding::Kind::primitive) {
        add_primitive(b.call, b.action);
        if (b.poll) add_primitive(*b.poll, b.action);
      } else if (b.kind == PrimitiveBinding::Kind::pattern) {
        const std::string signature = b.call.name + "/" + std::to_string(b.call.arguments.size());
        if (std::find(out.external_patterns.begin(), out.external_patterns.end(), signature) ==
            out.external_patterns.end())
          out.external_patterns.push_back(signature);
      }
    }
    for (const auto& signature : landmark_patterns_) {
      if (std::find(out.external_patterns.begin(), out.external_patterns.end(), signature) ==
          out.external_patterns.end())
        out.external_patterns.push_back(signature);
    }
  }

  std::vector<std::string> landmark_patterns_;  // `goto_landmark/2` of the motion subplans emitted

  const Domain& domain_;
  const Problem& problem_;
  const Plan& plan_;
  const CompileOptions& options_;
  kb::Diagnostics& diagnostics_;
  TypeHierarchy types_;
  std::vector<const PrimitiveBinding*> binding_of_;
  std::unordered_map<std::string, kb::Term> objects_;
  std::vector<std::pair<std::string, std::string>> object_types_;  // (name, type), constants first
  std::unordered_map<std::string, kb::Symbol> predicates_;
  std::vector<ActionSchema> actions_;
  std::vector<TaskSchema> tasks_;
  std::unordered_map<std::uint64_t, Node> nodes_;
  std::vector<std::uint64_t> order_;  // pre-order of the tree
  std::unordered_map<std::uint64_t, kb::Symbol> names_;
  std::unordered_map<std::uint64_t, std::vector<bool>> fired_;
  const kb::Symbol msg_ = kb::Symbol::intern("msg");
  const kb::Symbol activate_ = kb::Symbol::intern("activate");  // per action node with `when` effects
  std::unordered_set<std::string> used_names_;
};

}  // namespace

std::optional<CompiledPlan> compile_plan(const Domain& domain, const Problem& problem, const Plan& plan,
                                         const BindingTable& bindings, kb::Diagnostics& diagnostics,
                                         const CompileOptions& options) {
  if (options.verify && !verify_plan(domain, problem, plan, options.plan_file, diagnostics))
    return std::nullopt;
  return Compiler(domain, problem, plan, options, diagnostics).run(bindings);
}

std::optional<CompiledPlan> compile_plan(const Domain& domain, const Problem& problem,
                                         const PlanResult& result, const BindingTable& bindings,
                                         kb::Diagnostics& diagnostics, const CompileOptions& options) {
  if (!result) {
    diagnostics.error(options.plan_file, {},
                      "no plan to compile: the search for problem '" + problem.name + "' ended with '" +
                          std::string(result.status.name()) + "'");
    return std::nullopt;
  }
  return compile_plan(domain, problem, result.plan, bindings, diagnostics, options);
}

std::string kb_name(std::string_view hddl_name) {
  std::string out(hddl_name);
  for (char& c : out) {
    if (c == '-') c = '_';
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

std::string kb_predicate(std::string_view hddl_predicate) {
  std::string out = kb_name(hddl_predicate);
  // A condition that starts with a word of the execution language does not parse (`:success do(x)`),
  // and msg/return_status are the BBC's own facts.
  if (reactor::is_reserved_word(out) || out == "true" || out == "false" || out == "msg" ||
      out == "return_status")
    out += '_';
  return out;
}

std::string kb_variable(std::string_view hddl_variable) {
  if (!hddl_variable.empty() && hddl_variable.front() == '?') hddl_variable.remove_prefix(1);
  std::string out = kb_name(hddl_variable);
  if (out.empty() || !std::isalpha(static_cast<unsigned char>(out.front()))) return "V" + out;
  out.front() = static_cast<char>(std::toupper(static_cast<unsigned char>(out.front())));
  return out;
}

}  // namespace interrap::planner
