#include "reactor/behaviour_component.h"

#include <algorithm>
#include <cassert>

#include "reactor/behaviour_component_impl.h"

namespace interrap::reactor {

std::string_view to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::success:
      return "success";
    case Outcome::failure:
      return "failure";
    case Outcome::aborted:
      return "aborted";
  }
  return "failure";
}

std::string BehaviourComponent::Impl::last_selected_text() const {
  return last_selected_id == 0 ? std::string()
                               : kb::to_string(last_selected_call) + "#" + std::to_string(last_selected_id);
}

void BehaviourComponent::Impl::deliver_messages(std::vector<Request>& requests) {
  for (const kb::Term& m : delivered_messages)
    world.retract_fact(msg, std::span<const kb::Term>(&m, 1));
  delivered_messages.clear();
  for (const Request& r : requests) {
    const kb::Term message = kb::Term::compound(activate, std::span<const kb::Term>(&r.call, 1));
    world.assert_fact(msg, std::span<const kb::Term>(&message, 1));
    delivered_messages.push_back(message);
  }
  // Messages from other agents arrive the same way: msg(Content) for one cycle, and so
  // do the messages of the agent's own PBC and CC.
  auto deliver = [&](const kb::Term& m) {
    world.assert_fact(msg, std::span<const kb::Term>(&m, 1));
    delivered_messages.push_back(m);
  };
  received = wif.receive();
  for (const kb::Term& m : received)
    deliver(m);
  for (const kb::Term& m : posted)
    deliver(m);
  posted.clear();
}

void BehaviourComponent::Impl::runtime_error(const std::string& file, SourcePosition at,
                                             std::string message) {
  if (tracing) trace_errors.push_back(json_string(message));
  runtime_errors.push_back(
      RuntimeError{cycle(), kb::Diagnostic{file, at, kb::Severity::error, std::move(message)}});
}

void BehaviourComponent::Impl::determine_active_patterns(const std::vector<Request>& requests) {
  mark_candidates();
  world.begin_cycle();

  // Guards of the patterns active since an earlier cycle, parents before children, so that a
  // parent's success or failure deactivates its descendants before they are checked.
  auto& order = guard_order;
  order.clear();
  for (std::int32_t s : active) {
    if (pool[static_cast<std::size_t>(s)].parent < 0) collect_depth_first(s, order);
  }
  for (const auto& [slot, id] : order) {
    if (pool[static_cast<std::size_t>(slot)].id == id) check_guards(slot);
  }

  // Activation requests from the previous cycle, then activation conditions (the two ways into ACT).
  for (const Request& r : requests)
    start_requested(r);
  activate_candidates();
}

void BehaviourComponent::Impl::select_and_execute() {
  auto& candidates = selection_candidates;
  auto& slots = selection_slots;
  candidates.clear();
  slots.clear();
  const bool dos = owner.selection_->needs_degree_of_satisfaction();
  for (std::int32_t s : active) {
    const Instance& i = pool[static_cast<std::size_t>(s)];
    const Pattern& p = pattern_of(i);
    if (i.waiting != 0 || !p.body_given || i.frames.empty() || !i.monitor_ok) continue;
    SelectionCandidate c;
    c.instance = i.id;
    c.pattern = i.pattern;
    c.maslow_class = p.maslow_class;
    c.cycles_waiting = cycle() - i.last_run_cycle;
    c.cycles_run = i.cycles_run;
    if (dos) c.dos = degree_of_satisfaction(s);
    candidates.push_back(c);
    slots.push_back(s);
  }
  last_selected_call = kb::Term();
  last_selected_id = 0;
  last_statement = nullptr;
  if (candidates.empty()) return;
  const std::size_t chosen = owner.selection_->select(candidates);
  const std::int32_t slot = slots[chosen];
  last_selected_call = pool[static_cast<std::size_t>(slot)].call;
  last_selected_id = pool[static_cast<std::size_t>(slot)].id;
  last_pattern = pool[static_cast<std::size_t>(slot)].pattern;
  execute_pattern(slot);
}

double BehaviourComponent::Impl::degree_of_satisfaction(std::int32_t slot) {
  for (const Pattern* q = &pattern_of(pool[static_cast<std::size_t>(slot)]); !q->dos && !q->post;
       q = &pattern_of(pool[static_cast<std::size_t>(slot)])) {
    slot = pool[static_cast<std::size_t>(slot)].parent;
    if (slot < 0) return 0.0;
  }
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  const Pattern& p = pattern_of(inst);
  const std::vector<std::uint32_t>* fresh = nullptr;
  if (p.dos) {
    fresh = p.dos->given ? &p.dos->given->fresh_slots : &p.dos->fresh_slots;
  } else if (p.post) {
    fresh = &p.post->fresh_slots;
  }
  if (fresh == nullptr || fresh->empty()) return unbound_degree_of_satisfaction(inst, p);
  saved_for_dos.clear();
  for (auto s : *fresh) {
    saved_for_dos.push_back(inst.bindings[s]);
    inst.bindings.set(s, kb::Term());
  }
  const double value = unbound_degree_of_satisfaction(inst, p);
  for (std::size_t k = 0; k < fresh->size(); ++k)
    inst.bindings.set((*fresh)[k], saved_for_dos[k]);
  return value;
}

double BehaviourComponent::Impl::unbound_degree_of_satisfaction(Instance& inst, const Pattern& p) {
  if (p.dos) {
    const std::size_t mark = inst.bindings.mark();
    double value = 0.0;
    bool given = true;
    if (p.dos->given) given = kb::solve_first(p.dos->given->formula, kb::FactSource(world), inst.bindings);
    if (given) {
      if (auto v = kb::evaluate_first(p.dos->value, kb::FactSource(world), inst.bindings);
          v && v->is_number()) {
        value = v->as_number();
      }
    }
    inst.bindings.undo(mark);
    return std::clamp(value, 0.0, 1.0);
  }
  if (p.post) {
    // The fraction of the post condition's conjuncts that hold (section 4.3).
    const auto parts = p.post->formula.conjuncts();
    if (parts.empty()) return 1.0;
    std::size_t satisfied = 0;
    for (const kb::Formula* f : parts) {
      if (kb::holds(*f, kb::FactSource(world), inst.bindings)) ++satisfied;
    }
    return static_cast<double>(satisfied) / static_cast<double>(parts.size());
  }
  return 0.0;
}

void BehaviourComponent::Impl::run_cycle() {
  tracing = options.trace != nullptr;
  if (tracing) {
    trace_activated.clear();
    trace_ended.clear();
    trace_guards.clear();
    trace_wif.clear();
    trace_calls.clear();
    trace_errors.clear();
  }
  index_patterns();
  // update_state: perception, messages and the activation requests of the last cycle.
  wif.perceive(world);
  for (const auto& [name, status] : wif.poll_status())
    set_status(name, status);
  std::vector<Request> requests;
  requests.swap(pending);
  deliver_messages(requests);
  // det_active_pob
  determine_active_patterns(requests);
  // select_pattern and execute_pob
  select_and_execute();
  finish_waiting_bodies();
  if (tracing) write_trace();
}

void BehaviourComponent::Impl::write_trace() {
  auto list = [](const std::vector<std::string>& items) {
    std::string out = "[";
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i) out += ',';
      out += items[i];
    }
    return out + "]";
  };
  std::vector<std::string> names;
  for (std::int32_t s : active)
    names.push_back(json_string(display(pool[static_cast<std::size_t>(s)])));
  std::string line =
      "{\"cycle\":" + std::to_string(cycle()) + ",\"agent\":" + json_string(options.agent) +
      ",\"active\":" + list(names) + ",\"activated\":" + list(trace_activated) +
      ",\"ended\":" + list(trace_ended) + ",\"guards\":" + list(trace_guards) +
      ",\"selected\":" + (last_selected_id == 0 ? std::string("null") : json_string(last_selected_text())) +
      ",\"instruction\":" +
      (last_statement == nullptr ? std::string("null") : json_string(last_instruction_text())) +
      ",\"at\":" + (last_statement == nullptr ? std::string("null") : json_string(last_position_text())) +
      ",\"wif\":" + list(trace_wif) + ",\"planner_calls\":" + list(trace_calls) +
      ",\"errors\":" + list(trace_errors) + "}";
  options.trace->write(line);
}

BehaviourComponent::BehaviourComponent(const PatternLibrary& library, kb::BehaviourView view,
                                       WorldInterface& wif, std::unique_ptr<SelectionStrategy> selection,
                                       BehaviourOptions options)
    : selection_(selection ? std::move(selection) : std::make_unique<StaticPrioritySelection>()) {
  assert(library.checked());
  impl_ = std::make_unique<Impl>(*this, library, view, wif, std::move(options));
}

BehaviourComponent::~BehaviourComponent() = default;

void BehaviourComponent::run_cycle() {
  ++cycle_;
  impl_->run_cycle();
}

bool BehaviourComponent::request_activation(const kb::Term& call, std::uint64_t request) {
  if (!call.is_callable() || !call.is_ground()) return false;
  const std::int32_t p = impl_->library.find(call.functor());
  if (p < 0 || impl_->library.pattern(static_cast<std::size_t>(p)).arity != call.arity()) return false;
  impl_->index_patterns();
  impl_->queue_request(p, call, -1, false, request);
  return true;
}

std::size_t BehaviourComponent::forget_patterns(std::span<const kb::Symbol> names) {
  return impl_->forget(names);
}

bool BehaviourComponent::abort_request(std::uint64_t request, std::string_view reason) {
  Impl& m = *impl_;
  // Still waiting for its cycle: dropped, and reported as aborted.
  for (auto it = m.pending.begin(); it != m.pending.end(); ++it) {
    if (it->request == request) {
      m.request_outcomes.push_back(RequestOutcome{request, it->call, Outcome::aborted, std::string(reason)});
      m.pending.erase(it);
      return true;
    }
  }
  for (std::int32_t slot : m.active) {
    if (m.pool[static_cast<std::size_t>(slot)].request == request) {
      m.end_instance(slot, Outcome::aborted, reason);
      return true;
    }
  }
  return false;
}

std::uint64_t BehaviourComponent::reactor_successes() const {
  return impl_->reactor_successes;
}

void BehaviourComponent::post_message(const kb::Term& message) {
  impl_->posted.push_back(message);
}

std::span<const kb::Term> BehaviourComponent::received_messages() const {
  return impl_->received;
}

void BehaviourComponent::send_message(const kb::Term& message) {
  impl_->wif.send(message);
}

std::vector<PlannerCall> BehaviourComponent::take_planner_calls() {
  return std::exchange(impl_->planner_calls, {});
}

std::vector<RequestOutcome> BehaviourComponent::take_request_outcomes() {
  return std::exchange(impl_->request_outcomes, {});
}

std::vector<RuntimeError> BehaviourComponent::take_runtime_errors() {
  return std::exchange(impl_->runtime_errors, {});
}

std::string BehaviourComponent::last_selected() const {
  return impl_->last_selected_text();
}
std::string BehaviourComponent::last_instruction() const {
  return impl_->last_instruction_text();
}
std::string BehaviourComponent::last_position() const {
  return impl_->last_position_text();
}

std::size_t BehaviourComponent::active_count() const {
  return impl_->active.size();
}

std::vector<ActiveInstance> BehaviourComponent::active() const {
  std::vector<ActiveInstance> out;
  for (std::int32_t s : impl_->active) {
    const detail::Instance& i = impl_->pool[static_cast<std::size_t>(s)];
    ActiveInstance a;
    a.id = i.id;
    a.name = kb::to_string(i.call);
    a.pattern = i.pattern;
    a.parent = i.parent >= 0 ? impl_->pool[static_cast<std::size_t>(i.parent)].id : 0;
    a.suspended = i.waiting != 0;
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace interrap::reactor
