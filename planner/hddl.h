#pragma once
// The abstract syntax of HDDL, the hierarchical planning language of the IPC 2020 HTN track (Höller,
// Behnke, Bercher, Biundo, Fiorino, Pellier, Alford: "HDDL: An Extension to PDDL for Expressing
// Hierarchical Planning Problems", AAAI 2020), restricted to its total-order subset.
//
// The parser (planner/hddl_parser.h) builds these nodes and the checker resolves their names; the
// planner and the plan verifier read them. Names are stored in lower case because HDDL, like PDDL, is
// case-insensitive. Every node keeps the position of its first token.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"

namespace interrap::planner {

using kb::SourcePosition;

/// The type every type is a subtype of.
inline constexpr std::string_view kObjectType = "object";

/// An argument: a variable (`?x`, stored with its '?') or the name of a constant or object.
struct Term {
  std::string name;
  SourcePosition position;

  bool is_variable() const { return !name.empty() && name.front() == '?'; }
};

/// A name with its declared type, as in `?x - location` or `truck_0 - vehicle`; untyped names are `object`.
struct TypedName {
  std::string name;
  std::string type{kObjectType};
  SourcePosition position;
  SourcePosition type_position;  ///< where the type was written; unknown for an implicit `object`
};

/// One entry of `:types`: `package - locatable` declares package with the supertype locatable.
struct TypeDeclaration {
  std::string name;
  std::vector<std::string> supertypes;  ///< more than one when the type is listed under several
  SourcePosition position;
};

/// `(at ?x - locatable ?y - place)` in `:predicates`.
struct Predicate {
  std::string name;
  std::vector<TypedName> parameters;
  SourcePosition position;
};

/// A logical condition: preconditions of actions and methods, and the goal of a problem.
struct Condition {
  enum class Kind : std::uint8_t {
    atom,         ///< (predicate term...)
    equality,     ///< (= term term)
    negation,     ///< (not condition), one child
    conjunction,  ///< (and condition...); `()` is the empty conjunction, true
    disjunction,  ///< (or condition...)
    implication,  ///< (imply condition condition), two children
    universal,    ///< (forall (variables) condition), one child
    existential,  ///< (exists (variables) condition), one child
  };

  Kind kind = Kind::conjunction;
  std::string predicate;             ///< atom
  std::vector<Term> arguments;       ///< atom; equality has two
  std::vector<Condition> children;   ///< negation, conjunction, disjunction, implication, quantifiers
  std::vector<TypedName> variables;  ///< quantifiers
  SourcePosition position;
};

/// True for `()` and `(and)`, the condition that always holds.
inline bool is_empty(const Condition& c) {
  return c.kind == Condition::Kind::conjunction && c.children.empty();
}

/// `(and a b)`, or one of them when the other is empty: a method's precondition with its constraints.
inline Condition conjoin(const Condition& a, const Condition& b) {
  if (is_empty(b)) return a;
  if (is_empty(a)) return b;
  Condition out;
  out.position = a.position;
  out.children = {a, b};
  return out;
}

/// The effect of an action. Deletes happen before adds, so an atom both deleted and added holds after.
struct Effect {
  enum class Kind : std::uint8_t {
    add,          ///< (predicate term...)
    remove,       ///< (not (predicate term...))
    conjunction,  ///< (and effect...); `()` is the empty effect
    universal,    ///< (forall (variables) effect), one child
    conditional,  ///< (when condition effect), one child and `condition`
  };

  Kind kind = Kind::conjunction;
  std::string predicate;             ///< add, remove
  std::vector<Term> arguments;       ///< add, remove
  std::vector<Effect> children;      ///< conjunction, universal, conditional
  std::vector<TypedName> variables;  ///< universal
  std::vector<Condition> condition;  ///< conditional: exactly one
  SourcePosition position;
};

/// A task as it is called: `(deliver ?p ?l)`, with the id a method or the :htn gives it (`task0`).
struct TaskCall {
  std::string id;  ///< empty when the subtask has no id
  std::string task;
  std::vector<Term> arguments;
  SourcePosition position;
  SourcePosition task_position;  ///< where the task name is
};

/// A compound (abstract) task declared by `:task`; primitive tasks are the actions.
struct Task {
  std::string name;
  std::vector<TypedName> parameters;
  SourcePosition position;
};

/// `:method`: decomposes `task` into `subtasks`, in this order, when `precondition` holds.
struct Method {
  std::string name;
  std::vector<TypedName> parameters;
  TaskCall task;
  Condition precondition;  ///< the empty conjunction when the method has none
  /// `:constraints`: conditions on the method's variables, mostly `(not (= ?a ?b))`. They hold when the
  /// method is chosen, exactly as its precondition does; the empty conjunction when absent.
  Condition constraints;
  std::vector<TaskCall> subtasks;  ///< in the total order of :ordered-subtasks or :ordering
  SourcePosition position;
};

/// `:action`: a primitive task.
struct Action {
  std::string name;
  std::vector<TypedName> parameters;
  Condition precondition;  ///< the empty conjunction when absent
  Effect effect;           ///< the empty conjunction when absent
  SourcePosition position;
};

/// A domain file.
struct Domain {
  std::string name;
  std::string file;  ///< as given to the parser; diagnostics name it
  SourcePosition position;
  std::vector<std::string> requirements;  ///< with their ':'
  std::vector<TypeDeclaration> types;
  std::vector<TypedName> constants;
  std::vector<Predicate> predicates;
  std::vector<Task> tasks;
  std::vector<Method> methods;
  std::vector<Action> actions;

  const Predicate* find_predicate(std::string_view name) const { return find(predicates, name); }
  const Task* find_task(std::string_view name) const { return find(tasks, name); }
  const Action* find_action(std::string_view name) const { return find(actions, name); }
  const Method* find_method(std::string_view name) const { return find(methods, name); }

 private:
  template <typename T>
  static const T* find(const std::vector<T>& items, std::string_view name) {
    for (const auto& item : items) {
      if (item.name == name) return &item;
    }
    return nullptr;
  }
};

/// A ground atom of `:init`.
struct GroundAtom {
  std::string predicate;
  std::vector<Term> arguments;
  SourcePosition position;
};

/// A problem file.
struct Problem {
  std::string name;
  std::string domain_name;
  std::string file;
  SourcePosition position;
  SourcePosition domain_position;
  std::vector<std::string> requirements;
  std::vector<TypedName> objects;
  bool has_htn = false;
  SourcePosition htn_position;
  std::vector<TypedName> htn_parameters;  ///< variables the initial task network may use
  std::vector<TaskCall> htn_subtasks;     ///< the initial task network, in its total order
  Condition htn_constraints;              ///< `:constraints` of the :htn; hold in the initial state
  std::vector<GroundAtom> init;
  std::optional<Condition> goal;
};

}  // namespace interrap::planner
