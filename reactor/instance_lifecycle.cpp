// The life of a pattern instance: created by a request or its activation condition, guarded by its
// success, failure, holding and exception conditions each cycle, ended with an outcome.

#include "reactor/behaviour_component_impl.h"

#include <algorithm>

namespace interrap::reactor {

void BehaviourComponent::Impl::set_status(kb::Symbol name, const kb::Term& value) {
  auto [it, inserted] = status_of.try_emplace(name.id(), value);
  const std::array<kb::Term, 2> fact{kb::Term::symbol(name), value};
  if (inserted) {
    world.assert_fact(return_status, fact);
    return;
  }
  if (it->second == value) return;
  // In place: the journal records the retract and the assert as two writes would.
  const std::array<kb::Term, 2> old{kb::Term::symbol(name), it->second};
  world.replace_fact(return_status, old, fact);
  it->second = value;
}

void BehaviourComponent::Impl::set_status(kb::Symbol name, ActionStatus s) {
  set_status(name, status_terms[static_cast<std::size_t>(s)]);
}

std::int32_t BehaviourComponent::Impl::allocate() {
  if (!free_slots.empty()) {
    const std::int32_t s = free_slots.back();
    free_slots.pop_back();
    return s;
  }
  pool.emplace_back();
  return static_cast<std::int32_t>(pool.size() - 1);
}

std::int32_t BehaviourComponent::Impl::create(std::int32_t pattern, const kb::Bindings& bindings,
                                              std::int32_t parent, bool handler,
                                              std::optional<std::uint64_t> request) {
  const std::int32_t slot = allocate();
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  const Pattern& p = pattern_at(pattern);
  inst.id = next_id++;
  inst.pattern = pattern;
  inst.bindings.resize(p.variables.size());
  inst.bindings.reset();
  for (std::uint32_t s = 0; s < p.variables.size() && s < bindings.size(); ++s)
    inst.bindings.set(s, bindings[s]);
  inst.call = kb::Term::compound(p.name, inst.bindings.values().subspan(0, p.arity));
  inst.parent = parent;
  inst.children.clear();
  inst.frames.clear();
  if (p.body_given) inst.frames.push_back(Frame{&p.body, 0, 0, nullptr, false});
  inst.block_depth = 0;
  inst.waiting = 0;
  inst.handler = handler;
  inst.body_done = false;
  inst.started = false;
  inst.guards_fresh = true;
  inst.monitor_ok = !p.monitor.has_value() || holds(*p.monitor, inst.bindings);
  // An exception fires when its condition becomes true while the pattern is active: what already
  // holds at activation (a status left by an earlier instance) does not count.
  inst.exception_state.assign(p.exceptions.size(), 0);
  for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
    inst.exception_state[e] = holds(p.exceptions[e].condition, inst.bindings) ? 1 : 0;
  }
  inst.activated_cycle = cycle();
  inst.last_run_cycle = cycle();
  inst.cycles_run = 0;
  inst.request = request;
  active.push_back(slot);
  instances_of[static_cast<std::size_t>(pattern)].push_back(slot);
  if (parent >= 0) pool[static_cast<std::size_t>(parent)].children.push_back(slot);
  set_status(p.name, ActionStatus::running);
  if (tracing) trace_activated.push_back(json_string(display(pool[static_cast<std::size_t>(slot)])));
  return slot;
}

void BehaviourComponent::Impl::remove_from(std::vector<std::int32_t>& v, std::int32_t slot) {
  auto it = std::find(v.begin(), v.end(), slot);
  if (it != v.end()) v.erase(it);
}

void BehaviourComponent::Impl::end_instance(std::int32_t slot, Outcome outcome, std::string_view reason) {
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  if (inst.id == 0) return;
  const std::int32_t pattern = inst.pattern;
  const Pattern& p = pattern_at(pattern);
  // Descendants first: an ending pattern deactivates everything it started.
  const std::vector<std::int32_t> children = inst.children;
  for (std::int32_t c : children)
    end_instance(c, Outcome::aborted, "an ancestor ended");
  // Clean-up: the success slot's on success, the failure slot's on failure or abort.
  {
    Instance& me = pool[static_cast<std::size_t>(slot)];
    const GuardSlot* g = outcome == Outcome::success ? (p.success ? &*p.success : nullptr)
                                                     : (p.failure ? &*p.failure : nullptr);
    if (g != nullptr && g->has_cleanup) run_atomic(slot, g->cleanup, /*in_cleanup=*/true);
    (void)me;
  }
  Instance& me = pool[static_cast<std::size_t>(slot)];
  // An aborted pattern neither succeeded nor failed: its status says so, so that an exception
  // testing `return_status(p) = failure` does not mistake a deactivation for a failure.
  if (outcome == Outcome::aborted) {
    set_status(p.name, aborted_term);
  } else {
    set_status(p.name, outcome == Outcome::success ? ActionStatus::success : ActionStatus::failure);
  }
  if (tracing) {
    trace_ended.push_back("{\"instance\":" + json_string(display(me)) + ",\"outcome\":\"" +
                          std::string(to_string(outcome)) + "\",\"reason\":" + json_string(reason) + "}");
  }
  if (outcome == Outcome::success && p.type == PatternType::reactor) ++reactor_successes;
  if (me.request)
    request_outcomes.push_back(RequestOutcome{*me.request, me.call, outcome, std::string(reason)});
  const std::int32_t parent = me.parent;
  const bool handler = me.handler;
  const kb::Symbol name = p.name;
  me.id = 0;
  me.request.reset();
  remove_from(active, slot);
  remove_from(instances_of[static_cast<std::size_t>(pattern)], slot);
  if (parent >= 0) remove_from(pool[static_cast<std::size_t>(parent)].children, slot);
  free_slots.push_back(slot);
  if (p.activation_given) recheck.push_back(pattern);
  if (parent >= 0 && outcome != Outcome::aborted) child_ended(parent, outcome, handler, name);
}

void BehaviourComponent::Impl::child_ended(std::int32_t parent_slot, Outcome outcome, bool was_handler,
                                           kb::Symbol child) {
  Instance& parent = pool[static_cast<std::size_t>(parent_slot)];
  if (parent.id == 0) return;
  if (parent.waiting > 0) --parent.waiting;
  if (outcome == Outcome::success) return;
  if (was_handler) {
    end_instance(parent_slot, Outcome::failure,
                 "exception handler '" + std::string(child.name()) + "' failed");
    return;
  }
  if (handle_failure(parent_slot)) return;
  end_instance(parent_slot, Outcome::failure, "'" + std::string(child.name()) + "' failed");
}

bool BehaviourComponent::Impl::handle_failure(std::int32_t slot) {
  const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
  for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
    Instance& inst = pool[static_cast<std::size_t>(slot)];
    if (std::find(running_exceptions.begin(), running_exceptions.end(), std::pair{inst.id, e}) !=
        running_exceptions.end())
      continue;
    if (!solve(p.exceptions[e].condition, inst.bindings)) continue;
    inst.exception_state[e] = 1;
    fire_exception(slot, e);
    return true;
  }
  return false;
}

void BehaviourComponent::Impl::fire_exception(std::int32_t slot, std::size_t e) {
  const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
  if (tracing) {
    trace_guards.push_back("{\"instance\":" + json_string(display(pool[static_cast<std::size_t>(slot)])) +
                           ",\"guard\":\"exception\",\"index\":" + std::to_string(e) + "}");
  }
  running_exceptions.emplace_back(pool[static_cast<std::size_t>(slot)].id, e);
  run_atomic(slot, p.exceptions[e].action, /*in_cleanup=*/false);
  running_exceptions.pop_back();
}

void BehaviourComponent::Impl::queue_request(std::int32_t pattern, const kb::Term& call, std::int32_t parent,
                                             bool handler, std::optional<std::uint64_t> request) {
  std::uint64_t parent_id = 0;
  if (parent >= 0) {
    Instance& p = pool[static_cast<std::size_t>(parent)];
    parent_id = p.id;
    ++p.waiting;
  }
  pending.push_back(Request{pattern, call, parent, parent_id, handler, request});
}

void BehaviourComponent::Impl::start_requested(const Request& r) {
  if (r.parent >= 0) {
    const Instance& parent = pool[static_cast<std::size_t>(r.parent)];
    if (parent.id != r.parent_id) return;  // the requester ended meanwhile
  }
  const Pattern& p = pattern_at(r.pattern);
  auto args = r.call.arguments();
  if (r.parent >= 0) {
    // The pattern already runs on its own (a reactor its activation condition started): the
    // requester adopts that instance instead of starting a second one.
    for (std::int32_t s : instances_of[static_cast<std::size_t>(r.pattern)]) {
      Instance& i = pool[static_cast<std::size_t>(s)];
      if (i.parent >= 0 || i.request || !std::equal(args.begin(), args.end(), i.bindings.values().begin()))
        continue;
      i.parent = r.parent;
      i.handler = r.handler;
      pool[static_cast<std::size_t>(r.parent)].children.push_back(s);
      if (tracing)
        trace_guards.push_back("{\"instance\":" + json_string(display(i)) + ",\"guard\":\"adopted\"}");
      return;
    }
  }
  kb::Bindings b(p.variables.size());
  for (std::uint32_t i = 0; i < p.arity && i < args.size(); ++i)
    b.set(i, args[i]);
  if (kb::solve_first(p.activation->formula, kb::FactSource(world), b)) {
    create(r.pattern, b, r.parent, r.handler, r.request);
    return;
  }
  const std::string reason = "activation condition of '" + std::string(p.name.name()) + "' does not hold";
  if (tracing) {
    trace_ended.push_back("{\"instance\":" + json_string(kb::to_string(r.call)) +
                          ",\"outcome\":\"failure\",\"reason\":" + json_string(reason) + "}");
  }
  set_status(p.name, ActionStatus::failure);
  if (r.request) request_outcomes.push_back(RequestOutcome{*r.request, r.call, Outcome::failure, reason});
  if (r.parent >= 0) child_ended(r.parent, Outcome::failure, r.handler, p.name);
}

void BehaviourComponent::Impl::collect_depth_first(std::int32_t slot,
                                                   std::vector<std::pair<std::int32_t, std::uint64_t>>& out) {
  const Instance& i = pool[static_cast<std::size_t>(slot)];
  out.emplace_back(slot, i.id);
  for (std::int32_t c : i.children)
    collect_depth_first(c, out);
}

void BehaviourComponent::Impl::guard_fired(std::int32_t slot, std::string_view guard) {
  if (!tracing) return;
  trace_guards.push_back("{\"instance\":" + json_string(display(pool[static_cast<std::size_t>(slot)])) +
                         ",\"guard\":\"" + std::string(guard) + "\"}");
}

void BehaviourComponent::Impl::check_guards(std::int32_t slot) {
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  // Guards apply from the cycle after activation (k > j in the paper's delta).
  if (inst.activated_cycle == cycle()) return;
  if (!inst.guards_fresh && guard_dirty[static_cast<std::size_t>(inst.pattern)] != cycle()) return;
  inst.guards_fresh = false;
  const Pattern& p = pattern_of(inst);
  if (p.failure && holds(p.failure->condition, inst.bindings)) {
    guard_fired(slot, "failure");
    end_instance(slot, Outcome::failure, "failure condition holds");
    return;
  }
  if (p.success && holds(p.success->condition, inst.bindings)) {
    guard_fired(slot, "success");
    end_instance(slot, Outcome::success, "success condition holds");
    return;
  }
  if (p.holding && !holds(*p.holding, inst.bindings)) {
    guard_fired(slot, "holding");
    end_instance(slot, Outcome::failure, "holding condition no longer holds");
    return;
  }
  for (std::size_t e = 0; e < p.exceptions.size(); ++e) {
    Instance& me = pool[static_cast<std::size_t>(slot)];
    if (me.id == 0) return;
    const bool now = holds(p.exceptions[e].condition, me.bindings);
    const bool before = me.exception_state[e] != 0;
    me.exception_state[e] = now ? 1 : 0;
    // An exception fires when its condition becomes true, not in every cycle it stays true.
    if (now && !before) {
      solve(p.exceptions[e].condition, me.bindings);
      fire_exception(slot, e);
    }
  }
  Instance& me = pool[static_cast<std::size_t>(slot)];
  if (me.id != 0 && p.monitor) me.monitor_ok = holds(*p.monitor, me.bindings);
}

void BehaviourComponent::Impl::finish_waiting_bodies() {
  for (std::size_t k = 0; k < active.size(); ++k) {
    const std::int32_t s = active[k];
    Instance& i = pool[static_cast<std::size_t>(s)];
    if (i.body_done && i.waiting == 0) {
      end_instance(s, Outcome::success, "body finished");
      k = static_cast<std::size_t>(-1);  // the list changed: start over
    }
  }
}

}  // namespace interrap::reactor
