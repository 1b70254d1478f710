#include "planner/htn_model.h"

#include <unistd.h>

#include <algorithm>
#include <cassert>
#include <cstdio>
#include <functional>
#include <set>
#include <unordered_map>

#include "planner/hddl_checker.h"
#include "planner/htn_planner.h"

namespace interrap::planner::detail {
namespace {

// kPullUpRounds: the fixed point of necessary preconditions grows monotonically and converges in about
// as many rounds as the task hierarchy is deep; this bounds pathological domains.
constexpr int kPullUpRounds = 64;

}  // namespace

CompiledProblem::CompiledProblem(const Domain& domain, const Problem& problem, Budget* limits)
    : budget(limits) {
  const TypeHierarchy hierarchy(domain);
  const std::size_t type_count = hierarchy.names().size();
  std::unordered_map<std::string, std::uint32_t> object_index;
  std::vector<std::uint32_t> object_type;
  for (const auto& o : objects_of(domain, problem)) {
    object_index.emplace(o.name, static_cast<std::uint32_t>(object_names.size()));
    object_names.push_back(o.name);
    object_type.push_back(static_cast<std::uint32_t>(hierarchy.index(o.type)));
  }
  if (type_count * object_names.size() > kMaxGroundAtoms) {
    too_large = true;  // the table of which object has which type would not fit either
    return;
  }
  type_objects.assign(type_count, {});
  position_in_type.assign(type_count, std::vector<std::int32_t>(object_names.size(), -1));
  for (std::size_t t = 0; t < type_count; ++t) {
    poll();
    for (std::uint32_t o = 0; o < object_names.size(); ++o) {
      if (hierarchy.is_subtype(hierarchy.names()[object_type[o]], hierarchy.names()[t])) {
        position_in_type[t][o] = static_cast<std::int32_t>(type_objects[t].size());
        type_objects[t].push_back(o);
      }
    }
  }
  auto type_id = [&](const std::string& name) { return static_cast<std::uint32_t>(hierarchy.index(name)); };

  std::unordered_map<std::string, std::uint32_t> predicate_index;
  for (const auto& p : domain.predicates) {
    PredicateInfo info;
    info.name = p.name;
    for (const auto& param : p.parameters)
      info.param_types.push_back(type_id(param.type));
    info.strides.assign(info.param_types.size(), 1);
    std::uint64_t count = 1;
    for (std::size_t i = info.param_types.size(); i-- > 0;) {
      info.strides[i] = count;
      count *= std::max<std::uint64_t>(type_objects[info.param_types[i]].size(), 1);
      if (count > kMaxGroundAtoms) too_large = true;
    }
    info.offset = atom_count;
    atom_count += count;
    if (atom_count > kMaxGroundAtoms) too_large = true;
    predicate_index.emplace(p.name, static_cast<std::uint32_t>(predicates.size()));
    predicates.push_back(std::move(info));
  }
  if (too_large) return;

  // Tasks: actions first, then compound tasks.
  std::unordered_map<std::string, std::uint32_t> task_index;
  for (const auto& a : domain.actions) {
    TaskSchema t;
    t.name = a.name;
    for (const auto& p : a.parameters)
      t.param_types.push_back(type_id(p.type));
    t.primitive = true;
    t.action = static_cast<std::uint32_t>(actions.size());
    task_index.emplace(a.name, static_cast<std::uint32_t>(tasks.size()));
    tasks.push_back(std::move(t));
    actions.emplace_back();
  }
  for (const auto& ct : domain.tasks) {
    TaskSchema t;
    t.name = ct.name;
    for (const auto& p : ct.parameters)
      t.param_types.push_back(type_id(p.type));
    task_index.emplace(ct.name, static_cast<std::uint32_t>(tasks.size()));
    tasks.push_back(std::move(t));
  }

  // Formulas and effects over the slots of one schema.
  using ScopeEntry = std::pair<std::string, std::uint32_t>;
  struct Compiler {
    std::unordered_map<std::string, std::uint32_t>& objects;
    std::unordered_map<std::string, std::uint32_t>& predicate_index;
    std::function<std::uint32_t(const std::string&)> type_id;
    std::vector<ScopeEntry> scope;
    std::vector<std::uint32_t>* slot_types;

    Arg arg(const Term& t) const {
      if (t.is_variable()) {
        for (auto it = scope.rbegin(); it != scope.rend(); ++it) {
          if (it->first == t.name) return Arg{true, it->second};
        }
        assert(false && "the checker resolves every variable");
        return Arg{true, 0};
      }
      return Arg{false, objects.at(t.name)};
    }
    Atom atom(const std::string& predicate, const std::vector<Term>& terms) const {
      Atom a;
      a.predicate = predicate_index.at(predicate);
      for (const auto& t : terms)
        a.args.push_back(arg(t));
      return a;
    }
    std::vector<std::uint32_t> bind(const std::vector<TypedName>& variables) {
      std::vector<std::uint32_t> slots;
      for (const auto& v : variables) {
        const auto slot = static_cast<std::uint32_t>(slot_types->size());
        slot_types->push_back(type_id(v.type));
        scope.emplace_back(v.name, slot);
        slots.push_back(slot);
      }
      return slots;
    }
    Formula formula(const Condition& c) {
      Formula f;
      f.kind = c.kind;
      switch (c.kind) {
        case Condition::Kind::atom:
          f.atom = atom(c.predicate, c.arguments);
          break;
        case Condition::Kind::equality:
          f.left = arg(c.arguments[0]);
          f.right = arg(c.arguments[1]);
          break;
        case Condition::Kind::universal:
        case Condition::Kind::existential: {
          f.slots = bind(c.variables);
          f.children.push_back(formula(c.children[0]));
          scope.resize(scope.size() - c.variables.size());
          break;
        }
        default:
          for (const auto& child : c.children)
            f.children.push_back(formula(child));
      }
      return f;
    }
    EffectNode effect(const Effect& e) {
      EffectNode n;
      n.kind = e.kind;
      switch (e.kind) {
        case Effect::Kind::add:
        case Effect::Kind::remove:
          n.atom = atom(e.predicate, e.arguments);
          break;
        case Effect::Kind::universal:
          n.slots = bind(e.variables);
          n.children.push_back(effect(e.children[0]));
          scope.resize(scope.size() - e.variables.size());
          break;
        case Effect::Kind::conditional:
          n.condition.push_back(formula(e.condition[0]));
          n.children.push_back(effect(e.children[0]));
          break;
        case Effect::Kind::conjunction:
          for (const auto& child : e.children)
            n.children.push_back(effect(child));
          break;
      }
      return n;
    }
  };
  Compiler compiler{object_index, predicate_index, type_id, {}, nullptr};

  for (std::size_t i = 0; i < domain.actions.size(); ++i) {
    const Action& a = domain.actions[i];
    ActionSchema& s = actions[i];
    s.name = a.name;
    s.param_count = static_cast<std::uint32_t>(a.parameters.size());
    compiler.scope.clear();
    compiler.slot_types = &s.slot_types;
    compiler.bind(a.parameters);
    s.precondition = compiler.formula(a.precondition);
    s.effect = compiler.effect(a.effect);
    s.simple_precondition = top_literals(s.precondition, s.literals);
    s.simple_effect = simple(s.effect);
    mark_changed(s.effect);
  }

  for (const auto& m : domain.methods) {
    MethodSchema s;
    s.name = m.name;
    s.task = task_index.at(m.task.task);
    s.param_count = static_cast<std::uint32_t>(m.parameters.size());
    compiler.scope.clear();
    compiler.slot_types = &s.slot_types;
    compiler.bind(m.parameters);
    std::set<std::uint32_t> head_slots;
    for (const auto& t : m.task.arguments) {
      s.head.push_back(compiler.arg(t));
      if (!s.head.back().variable || !head_slots.insert(s.head.back().value).second) s.simple_head = false;
    }
    s.precondition = compiler.formula(conjoin(m.precondition, m.constraints));
    s.residual = !top_literals(s.precondition, s.own);
    for (const auto& st : m.subtasks) {
      Subtask sub;
      sub.task = task_index.at(st.task);
      for (const auto& t : st.arguments)
        sub.args.push_back(compiler.arg(t));
      s.subtasks.push_back(std::move(sub));
    }
    s.base_slots = static_cast<std::uint32_t>(s.slot_types.size());
    tasks[s.task].methods.push_back(static_cast<std::uint32_t>(methods.size()));
    methods.push_back(std::move(s));
  }

  // The initial task network; with :htn parameters or constraints it is the method of a synthetic task.
  {
    MethodSchema top;
    top.name = "__top";
    top.synthetic = true;
    compiler.scope.clear();
    compiler.slot_types = &top.slot_types;
    compiler.bind(problem.htn_parameters);
    top.param_count = static_cast<std::uint32_t>(problem.htn_parameters.size());
    for (const auto& st : problem.htn_subtasks) {
      Subtask sub;
      sub.task = task_index.at(st.task);
      for (const auto& t : st.arguments)
        sub.args.push_back(compiler.arg(t));
      top.subtasks.push_back(std::move(sub));
    }
    top.precondition = compiler.formula(problem.htn_constraints);
    top.residual = !top_literals(top.precondition, top.own);
    top.base_slots = static_cast<std::uint32_t>(top.slot_types.size());
    if (top.param_count > 0 || !is_empty(problem.htn_constraints)) {
      TaskSchema t;
      t.name = "__top";
      top_task = static_cast<std::uint32_t>(tasks.size());
      top.task = top_task;
      t.methods.push_back(static_cast<std::uint32_t>(methods.size()));
      tasks.push_back(std::move(t));
      methods.push_back(std::move(top));
      initial_network.push_back(Subtask{top_task, {}});
    } else {
      initial_network = top.subtasks;
    }
  }

  if (problem.goal) {
    has_goal = true;
    compiler.scope.clear();
    compiler.slot_types = &goal_slot_types;
    goal = compiler.formula(*problem.goal);
    goal_slots = static_cast<std::uint32_t>(goal_slot_types.size());
  }

  initial_state.assign((atom_count + 63) / 64, 0);
  for (const auto& atom : problem.init) {
    poll();
    std::vector<std::uint32_t> objects;
    for (const auto& t : atom.arguments)
      objects.push_back(object_index.at(t.name));
    const std::uint64_t index = atom_index(predicate_index.at(atom.predicate), objects.data());
    if (index != kNoAtom) initial_state[index >> 6] |= std::uint64_t{1} << (index & 63);
  }

  mark_recursive_methods();
  order_methods();
  pull_up();
  for (auto& m : methods) {
    if (budget != nullptr) budget->check_time();
    m.plan = plan_match(m, m.literals, m.filters);
    m.plain_plan = plan_match(m, m.own, {});
  }
  budget = nullptr;
}

std::uint64_t resident_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0;
  unsigned long long size = 0, resident = 0;  // NOLINT(google-runtime-int): the format of fscanf
  const int read = std::fscanf(f, "%llu %llu", &size, &resident);
  std::fclose(f);
  if (read != 2) return 0;
  return static_cast<std::uint64_t>(resident) * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

bool CompiledProblem::top_literals(const Formula& f, std::vector<Literal>& out) {
  switch (f.kind) {
    case Condition::Kind::atom:
      out.push_back(Literal{false, true, f.atom, {}, {}});
      return true;
    case Condition::Kind::equality:
      out.push_back(Literal{true, true, {}, f.left, f.right});
      return true;
    case Condition::Kind::negation: {
      const Formula& c = f.children[0];
      if (c.kind == Condition::Kind::atom) {
        out.push_back(Literal{false, false, c.atom, {}, {}});
        return true;
      }
      if (c.kind == Condition::Kind::equality) {
        out.push_back(Literal{true, false, {}, c.left, c.right});
        return true;
      }
      return false;
    }
    case Condition::Kind::conjunction: {
      bool all = true;
      for (const auto& child : f.children)
        all = top_literals(child, out) && all;
      return all;
    }
    default:
      return false;
  }
}

bool CompiledProblem::simple(const EffectNode& e) {
  if (e.kind == Effect::Kind::universal || e.kind == Effect::Kind::conditional) return false;
  for (const auto& c : e.children) {
    if (!simple(c)) return false;
  }
  return true;
}

void CompiledProblem::mark_changed(const EffectNode& e) {
  if (e.kind == Effect::Kind::add || e.kind == Effect::Kind::remove)
    predicates[e.atom.predicate].rigid = false;
  for (const auto& c : e.children)
    mark_changed(c);
}

void CompiledProblem::mark_recursive_methods() {
  const std::size_t n = tasks.size();
  std::vector<std::vector<bool>> reaches(n, std::vector<bool>(n, false));
  for (std::size_t t = 0; t < n; ++t) {
    std::vector<std::uint32_t> stack;
    for (auto m : tasks[t].methods) {
      for (const auto& s : methods[m].subtasks)
        stack.push_back(s.task);
    }
    while (!stack.empty()) {
      const std::uint32_t u = stack.back();
      stack.pop_back();
      if (reaches[t][u]) continue;
      reaches[t][u] = true;
      for (auto m : tasks[u].methods) {
        for (const auto& s : methods[m].subtasks)
          stack.push_back(s.task);
      }
    }
  }
  for (auto& m : methods) {
    for (const auto& s : m.subtasks) {
      if (s.task == m.task || reaches[s.task][m.task]) m.recursive = true;
    }
  }
}

void CompiledProblem::order_methods() {
  for (auto& t : tasks) {
    std::stable_sort(t.methods.begin(), t.methods.end(), [&](std::uint32_t a, std::uint32_t b) {
      return !methods[a].recursive && methods[b].recursive;
    });
  }
}

std::vector<bool> CompiledProblem::domain_of(const Arg& a,
                                             const std::vector<std::uint32_t>& slot_types) const {
  std::vector<bool> out(object_names.size(), false);
  if (!a.variable) {
    out[a.value] = true;
  } else {
    for (auto o : type_objects[slot_types[a.value]])
      out[o] = true;
  }
  return out;
}

void CompiledProblem::add_changes(const EffectNode& e, const ActionSchema& a, Changes& changes) const {
  if (e.kind == Effect::Kind::add || e.kind == Effect::Kind::remove) {
    auto& per_arg = changes[e.atom.predicate];
    // One entry more than the arguments, so that a changed predicate without arguments, such as
    // Monroe's (l2), is not mistaken for one nothing changes (an empty entry).
    if (per_arg.empty())
      per_arg.assign(e.atom.args.size() + 1, std::vector<bool>(object_names.size(), false));
    for (std::size_t i = 0; i < e.atom.args.size(); ++i) {
      const auto d = domain_of(e.atom.args[i], a.slot_types);
      for (std::size_t o = 0; o < d.size(); ++o) {
        if (d[o]) per_arg[i][o] = true;
      }
    }
  }
  for (const auto& c : e.children)
    add_changes(c, a, changes);
}

bool CompiledProblem::merge(Changes& into, const Changes& from) {
  bool changed = false;
  for (std::size_t p = 0; p < from.size(); ++p) {
    if (from[p].empty()) continue;
    if (into[p].empty()) {
      into[p] = from[p];
      changed = true;
      continue;
    }
    for (std::size_t i = 0; i < from[p].size(); ++i) {
      for (std::size_t o = 0; o < from[p][i].size(); ++o) {
        if (from[p][i][o] && !into[p][i][o]) {
          into[p][i][o] = true;
          changed = true;
        }
      }
    }
  }
  return changed;
}

std::vector<Changes> CompiledProblem::task_changes() const {
  std::vector<Changes> changes(tasks.size(), Changes(predicates.size()));
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    if (tasks[t].primitive)
      add_changes(actions[tasks[t].action].effect, actions[tasks[t].action], changes[t]);
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t t = 0; t < tasks.size(); ++t) {
      if (budget != nullptr) budget->check_time();
      for (auto m : tasks[t].methods) {
        for (const auto& s : methods[m].subtasks) {
          if (s.task != t) changed |= merge(changes[t], changes[s.task]);
        }
      }
    }
  }
  return changes;
}

CompiledProblem::Change CompiledProblem::may_change(const Literal& literal,
                                                    const std::vector<std::uint32_t>& slot_types,
                                                    const Changes& changes,
                                                    std::vector<std::vector<bool>>* changeable) const {
  if (literal.equality) return Change::never;
  const auto& per_arg = changes[literal.atom.predicate];
  if (per_arg.empty()) return Change::never;
  for (std::size_t i = 0; i < literal.atom.args.size(); ++i) {
    const auto d = domain_of(literal.atom.args[i], slot_types);
    bool meets = false;
    for (std::size_t o = 0; o < d.size() && !meets; ++o)
      meets = d[o] && per_arg[i][o];
    if (!meets) return Change::never;
  }
  if (changeable != nullptr) *changeable = per_arg;
  return Change::maybe;
}

Literal CompiledProblem::rename(const Literal& l, const std::vector<Arg>& args,
                                std::map<std::uint32_t, std::uint32_t>& fresh, const Necessary& necessary,
                                MethodSchema& m, bool& has_fresh) const {
  Literal out = l;
  auto map_arg = [&](Arg& a) {
    if (!a.variable) return;
    if (a.value < args.size()) {
      a = args[a.value];
      return;
    }
    has_fresh = true;
    auto it = fresh.find(a.value);
    if (it == fresh.end()) {
      const auto slot = static_cast<std::uint32_t>(m.slot_types.size());
      m.slot_types.push_back(necessary.existential_types[a.value - args.size()]);
      it = fresh.emplace(a.value, slot).first;
    }
    a.value = it->second;
  };
  for (auto& a : out.atom.args)
    map_arg(a);
  map_arg(out.left);
  map_arg(out.right);
  return out;
}

void CompiledProblem::pull_into(MethodSchema& m, const std::vector<Necessary>& necessary,
                                const std::vector<Changes>& changes) {
  m.slot_types.resize(m.base_slots);
  m.literals = m.own;
  m.filters.clear();
  m.existentials = false;
  Changes before(predicates.size());
  for (const auto& s : m.subtasks) {
    std::map<std::uint32_t, std::uint32_t> fresh;
    const std::size_t slots_before = m.slot_types.size();
    std::vector<Literal> kept;
    for (const auto& l : necessary[s.task].literals) {
      bool has_fresh = false;
      Literal r = rename(l, s.args, fresh, necessary[s.task], m, has_fresh);
      std::vector<std::vector<bool>> changeable;
      const Change c = may_change(r, m.slot_types, before, &changeable);
      if (std::find(m.literals.begin(), m.literals.end(), r) != m.literals.end()) continue;
      if (c == Change::never) {
        if (has_fresh && (!r.positive || r.equality)) continue;  // nothing binds its fresh slots
        kept.push_back(r);
        if (has_fresh) m.existentials = true;
      } else if (!has_fresh) {
        m.filters.push_back(Filter{r, changeable});
      }
    }
    // Existential slots that no kept literal uses are dropped again.
    std::set<std::uint32_t> used;
    auto use = [&](const Arg& a) {
      if (a.variable && a.value >= slots_before) used.insert(a.value);
    };
    for (const auto& l : kept) {
      for (const auto& a : l.atom.args)
        use(a);
      use(l.left);
      use(l.right);
    }
    if (used.size() != m.slot_types.size() - slots_before) {
      std::map<std::uint32_t, std::uint32_t> renumber;
      std::vector<std::uint32_t> types(m.slot_types.begin(), m.slot_types.begin() + slots_before);
      for (auto u : used) {
        renumber[u] = static_cast<std::uint32_t>(types.size());
        types.push_back(m.slot_types[u]);
      }
      m.slot_types = types;
      auto move = [&](Arg& a) {
        if (a.variable && a.value >= slots_before) a.value = renumber.at(a.value);
      };
      for (auto& l : kept) {
        for (auto& a : l.atom.args)
          move(a);
        move(l.left);
        move(l.right);
      }
    }
    m.literals.insert(m.literals.end(), kept.begin(), kept.end());
    merge(before, changes[s.task]);
  }
}

std::optional<Necessary> CompiledProblem::necessary_of(const MethodSchema& m, std::size_t arity) const {
  if (!m.simple_head) return std::nullopt;
  Necessary out;
  std::map<std::uint32_t, std::uint32_t> slot_map;
  for (std::size_t i = 0; i < m.head.size(); ++i)
    slot_map[m.head[i].value] = static_cast<std::uint32_t>(i);
  for (const auto& l : m.literals) {
    Literal r = l;
    bool own_slots = true;
    auto map_arg = [&](Arg& a) {
      if (!a.variable) return;
      if (a.value >= m.base_slots) own_slots = false;
      auto it = slot_map.find(a.value);
      if (it == slot_map.end()) {
        const auto slot = static_cast<std::uint32_t>(arity + out.existential_types.size());
        out.existential_types.push_back(m.slot_types[a.value]);
        it = slot_map.emplace(a.value, slot).first;
      }
      a.value = it->second;
    };
    for (auto& a : r.atom.args)
      map_arg(a);
    map_arg(r.left);
    map_arg(r.right);
    if (own_slots) out.literals.push_back(r);
  }
  return out;
}

void CompiledProblem::pull_up() {
  const std::vector<Changes> changes = task_changes();
  std::vector<Necessary> necessary(tasks.size());
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    if (!tasks[t].primitive) continue;
    const ActionSchema& a = actions[tasks[t].action];
    for (const auto& l : a.literals) {
      if (!l.equality) necessary[t].literals.push_back(l);
    }
  }
  for (int round = 0; round < kPullUpRounds; ++round) {
    for (auto& m : methods) {
      if (budget != nullptr) budget->check_time();
      pull_into(m, necessary, changes);
    }
    bool changed = false;
    for (std::size_t t = 0; t < tasks.size(); ++t) {
      if (tasks[t].primitive) continue;
      Necessary next;
      const auto& ms = tasks[t].methods;
      if (ms.size() == 1) {
        if (auto n = necessary_of(methods[ms[0]], tasks[t].param_types.size())) next = *n;
      } else if (ms.size() > 1) {
        bool first = true;
        for (auto mi : ms) {
          auto n = necessary_of(methods[mi], tasks[t].param_types.size());
          std::vector<Literal> over_params;
          if (n) {
            for (const auto& l : n->literals) {
              bool params_only = true;
              for (const auto& a : l.atom.args)
                params_only &= !a.variable || a.value < tasks[t].param_types.size();
              if (l.equality) params_only = false;
              if (params_only) over_params.push_back(l);
            }
          }
          if (first) {
            next.literals = over_params;
            first = false;
          } else {
            std::vector<Literal> both;
            for (const auto& l : next.literals) {
              if (std::find(over_params.begin(), over_params.end(), l) != over_params.end())
                both.push_back(l);
            }
            next.literals = both;
          }
        }
      }
      if (!(next == necessary[t])) {
        necessary[t] = std::move(next);
        changed = true;
      }
    }
    if (!changed) break;
  }
}

std::vector<MatchStep> CompiledProblem::plan_match(const MethodSchema& m,
                                                   const std::vector<Literal>& literals,
                                                   const std::vector<Filter>& filters) const {
  std::vector<MatchStep> plan;
  std::vector<bool> bound(m.slot_types.size(), false);
  for (const auto& a : m.head) {
    if (a.variable) bound[a.value] = true;
  }
  std::vector<bool> literal_done(literals.size(), false);
  std::vector<bool> filter_done(filters.size(), false);
  auto all_bound = [&](const Literal& l) {
    auto ok = [&](const Arg& a) { return !a.variable || bound[a.value]; };
    if (l.equality) return ok(l.left) && ok(l.right);
    return std::all_of(l.atom.args.begin(), l.atom.args.end(), ok);
  };
  auto place_checks = [&] {
    for (std::size_t i = 0; i < literals.size(); ++i) {
      if (!literal_done[i] && all_bound(literals[i])) {
        literal_done[i] = true;
        plan.push_back({MatchStep::Kind::check, static_cast<std::uint32_t>(i)});
      }
    }
    for (std::size_t i = 0; i < filters.size(); ++i) {
      if (!filter_done[i] && all_bound(filters[i].literal)) {
        filter_done[i] = true;
        plan.push_back({MatchStep::Kind::filter, static_cast<std::uint32_t>(i)});
      }
    }
  };
  place_checks();
  while (true) {
    int best = -1;
    long best_score = 0;
    for (std::size_t i = 0; i < literals.size(); ++i) {
      const Literal& l = literals[i];
      if (literal_done[i] || l.equality || !l.positive) continue;
      long bound_args = 0;
      for (const auto& a : l.atom.args)
        bound_args += !a.variable || bound[a.value];
      const long score = bound_args * 4 + (predicates[l.atom.predicate].rigid ? 2 : 0) + 1;
      if (best < 0 || score > best_score) {
        best = static_cast<int>(i);
        best_score = score;
      }
    }
    if (best < 0) break;
    literal_done[best] = true;
    plan.push_back({MatchStep::Kind::match, static_cast<std::uint32_t>(best)});
    for (const auto& a : literals[best].atom.args) {
      if (a.variable) bound[a.value] = true;
    }
    place_checks();
  }
  // Parameters nothing bound, and existential slots of negative literals, range over their types.
  for (std::uint32_t s = 0; s < m.slot_types.size(); ++s) {
    if (bound[s] || (s >= m.param_count && s < m.base_slots)) continue;
    bool needed = s < m.param_count;
    for (std::size_t i = 0; i < literals.size() && !needed; ++i) {
      if (literal_done[i]) continue;
      for (const auto& a : literals[i].atom.args)
        needed |= a.variable && a.value == s;
    }
    if (!needed) continue;
    bound[s] = true;
    plan.push_back({MatchStep::Kind::enumerate, s});
    place_checks();
  }
  if (m.residual) plan.push_back({MatchStep::Kind::residual, 0});
  return plan;
}

std::uint64_t CompiledProblem::atom_index(std::uint32_t predicate, const std::uint32_t* objects) const {
  const PredicateInfo& p = predicates[predicate];
  std::uint64_t index = p.offset;
  for (std::size_t i = 0; i < p.param_types.size(); ++i) {
    const std::int32_t position = position_in_type[p.param_types[i]][objects[i]];
    if (position < 0) return kNoAtom;
    index += static_cast<std::uint64_t>(position) * p.strides[i];
  }
  return index;
}

std::uint64_t CompiledProblem::atom_index(const Atom& atom, const std::vector<std::uint32_t>& binding) const {
  std::uint32_t objects[16];
  std::vector<std::uint32_t> many;
  std::uint32_t* out = objects;
  if (atom.args.size() > 16) {
    many.resize(atom.args.size());
    out = many.data();
  }
  for (std::size_t i = 0; i < atom.args.size(); ++i)
    out[i] = atom.args[i].variable ? binding[atom.args[i].value] : atom.args[i].value;
  return atom_index(atom.predicate, out);
}

std::uint64_t CompiledProblem::ground_hash(std::uint32_t task, const std::uint32_t* args,
                                           std::size_t n) const {
  std::uint64_t h = mix(task);
  for (std::size_t i = 0; i < n; ++i)
    h = mix(h ^ args[i]);
  return h;
}

std::uint32_t CompiledProblem::intern(std::uint32_t task, const std::uint32_t* args) {
  const std::size_t n = tasks[task].param_types.size();
  const std::uint64_t h = ground_hash(task, args, n);
  std::size_t mask = ground_table.size() - 1;
  for (std::size_t i = h & mask;; i = (i + 1) & mask) {
    const std::uint32_t g = ground_table[i];
    if (g == kNone) break;
    if (ground_task[g] == task && std::equal(args, args + n, ground_args.begin() + ground_offset[g]))
      return g;
  }
  const auto g = static_cast<std::uint32_t>(ground_task.size());
  ground_task.push_back(task);
  ground_offset.push_back(static_cast<std::uint32_t>(ground_args.size()));
  ground_args.insert(ground_args.end(), args, args + n);
  ground_key.push_back(mix(h ^ 0x5bd1e9955bd1e995ULL));
  ground_action_index.push_back(-1);
  if (2 * ground_task.size() > ground_table.size()) {
    ground_table.assign(ground_table.size() * 2, kNone);
    mask = ground_table.size() - 1;
    for (std::uint32_t k = 0; k < ground_task.size(); ++k) {
      std::size_t i = ground_hash(ground_task[k], ground_args.data() + ground_offset[k],
                                  tasks[ground_task[k]].param_types.size()) &
                      mask;
      while (ground_table[i] != kNone)
        i = (i + 1) & mask;
      ground_table[i] = k;
    }
  } else {
    std::size_t i = h & mask;
    while (ground_table[i] != kNone)
      i = (i + 1) & mask;
    ground_table[i] = g;
  }
  return g;
}

std::uint32_t CompiledProblem::ground_subtask(const Subtask& s, const std::vector<std::uint32_t>& binding) {
  std::uint32_t args[16];
  std::vector<std::uint32_t> many;
  std::uint32_t* out = args;
  if (s.args.size() > 16) {
    many.resize(s.args.size());
    out = many.data();
  }
  const auto& types = tasks[s.task].param_types;
  for (std::size_t i = 0; i < s.args.size(); ++i) {
    out[i] = s.args[i].variable ? binding[s.args[i].value] : s.args[i].value;
    if (!in_type(types[i], out[i])) return kNone;
  }
  return intern(s.task, out);
}

}  // namespace interrap::planner::detail
