// The interpreter of pattern bodies (execute_pob): one execution step at a time, the position kept
// in saved frames between steps; conditions are evaluated here too.

#include "reactor/behaviour_component_impl.h"

#include <algorithm>

#include "reactor/pattern_printer.h"

namespace interrap::reactor {

bool BehaviourComponent::Impl::holds(const Condition& c, kb::Bindings& b) {
  const kb::FactSource source(world);
  if (c.fresh_slots.empty()) return kb::holds(c.formula, source, b);
  // Fresh variables are existential here even if the body bound them: save, unbind, restore.
  std::array<kb::Term, 8> saved{};
  std::vector<kb::Term> saved_heap;
  kb::Term* store = saved.data();
  if (c.fresh_slots.size() > saved.size()) {
    saved_heap.resize(c.fresh_slots.size());
    store = saved_heap.data();
  }
  for (std::size_t k = 0; k < c.fresh_slots.size(); ++k) {
    store[k] = b[c.fresh_slots[k]];
    b.set(c.fresh_slots[k], kb::Term());
  }
  const bool r = kb::holds(c.formula, source, b);
  for (std::size_t k = 0; k < c.fresh_slots.size(); ++k)
    b.set(c.fresh_slots[k], store[k]);
  return r;
}

bool BehaviourComponent::Impl::solve(const Condition& c, kb::Bindings& b) {
  for (auto s : c.fresh_slots)
    b.set(s, kb::Term());
  const bool r = kb::solve_first(c.formula, kb::FactSource(world), b);
  b.commit();
  return r;
}

bool BehaviourComponent::Impl::execute_primitive(std::int32_t slot, const Statement& s, Frame& frame,
                                                 bool atomic, bool in_cleanup) {
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  const Pattern& p = pattern_of(inst);
  using K = Statement::Kind;
  auto ground = [&](const kb::Term& t, std::string_view what) -> std::optional<kb::Term> {
    kb::Term g = kb::substitute(t, inst.bindings);
    if (!g.is_ground()) {
      runtime_error(p.file, s.position,
                    std::string(what) + " of '" + std::string(p.name.name()) +
                        "' has an unbound variable: " + kb::to_string(g, &p.variables));
      return std::nullopt;
    }
    return g;
  };
  // A parent slot for activation requests: clean-ups run while their pattern ends, so what they
  // activate has no parent.
  const std::int32_t parent = in_cleanup ? -1 : slot;
  switch (s.kind) {
    case K::execute: {
      auto g = ground(s.term, "ex(...)");
      if (!g) {
        end_instance(slot, Outcome::failure, "runtime error");
        return false;
      }
      const ActionStatus status = wif.execute(g->functor(), g->arguments());
      if (tracing) {
        trace_wif.push_back("{\"primitive\":" + json_string(kb::to_string(*g)) + ",\"status\":\"" +
                            std::string(to_string(status)) + "\"}");
      }
      set_status(g->functor(), status);
      if (status == ActionStatus::failure && !in_cleanup) {
        // A failed primitive fails its pattern unless one of the pattern's exceptions handles it.
        if (!handle_failure(slot)) {
          end_instance(slot, Outcome::failure, "primitive '" + std::string(g->functor().name()) + "' failed");
          return false;
        }
      }
      break;
    }
    case K::call_planner: {
      auto g = ground(s.term, "call(pbc, ...)");
      if (!g) {
        end_instance(slot, Outcome::failure, "runtime error");
        return false;
      }
      planner_calls.push_back(PlannerCall{inst.id, *g, cycle()});
      if (tracing) trace_calls.push_back(json_string(kb::to_string(*g)));
      break;
    }
    case K::assert_fact:
    case K::retract_fact: {
      auto g = ground(s.term, s.kind == K::assert_fact ? "assert" : "retract");
      if (!g) {
        end_instance(slot, Outcome::failure, "runtime error");
        return false;
      }
      if (s.kind == K::assert_fact) {
        world.assert_fact(*g);
      } else {
        world.retract_fact(*g);
      }
      break;
    }
    case K::activate:
    case K::activate_parallel:
    case K::enable: {
      const bool sequential = s.kind == K::activate && !atomic;
      const std::size_t first = sequential ? frame.sub : 0;
      const std::size_t last = sequential ? first + 1 : s.calls.size();
      for (std::size_t c = first; c < last; ++c) {
        const PatternCall& call = s.calls[c];
        std::vector<kb::Term> args;
        for (const auto& a : call.arguments)
          args.push_back(kb::substitute(a, inst.bindings));
        kb::Term t = kb::Term::compound(call.name, args);
        if (!t.is_ground()) {
          runtime_error(p.file, call.position,
                        "activation of '" + std::string(call.name.name()) + "' has an unbound argument");
          end_instance(slot, Outcome::failure, "runtime error");
          return false;
        }
        queue_request(call.pattern_index, t, parent, s.kind == K::enable, std::nullopt);
      }
      if (sequential && last < s.calls.size()) {
        frame.sub = static_cast<std::uint32_t>(last);
        return true;  // the same statement continues with the next pattern after this one ends
      }
      frame.sub = 0;
      break;
    }
    default:
      break;
  }
  return true;
}

BehaviourComponent::Impl::StepEnd BehaviourComponent::Impl::run_frames(std::int32_t slot,
                                                                       std::vector<Frame>& frames,
                                                                       std::uint32_t& block_depth,
                                                                       bool atomic, bool in_cleanup) {
  std::uint32_t instructions = 0;
  bool block_ran_primitive = false;  // in the outermost user block being run
  const std::uint64_t id = pool[static_cast<std::size_t>(slot)].id;
  auto alive = [&] { return pool[static_cast<std::size_t>(slot)].id == id; };
  while (!frames.empty()) {
    if (++instructions > options.instruction_limit) {
      const Pattern& p = pattern_of(pool[static_cast<std::size_t>(slot)]);
      const Frame& f = frames.back();
      const SourcePosition at = f.index < f.program->statements.size()
                                    ? f.program->statements[f.index].position
                                : f.loop != nullptr ? f.loop->position
                                                    : f.program->position;
      runtime_error(p.file, at,
                    "pattern '" + std::string(p.name.name()) + "' ran more than " +
                        std::to_string(options.instruction_limit) +
                        " instructions in one step without ending it (stopped at line " +
                        std::to_string(at.line) + ")");
      return StepEnd::limit;
    }
    Frame& f = frames.back();
    if (f.index >= f.program->statements.size()) {
      if (f.loop != nullptr) {
        Instance& inst = pool[static_cast<std::size_t>(slot)];
        if (solve(*f.loop->condition, inst.bindings)) {
          f.index = 0;
          continue;
        }
      }
      const bool closes_step = f.block && !atomic && block_depth == 1 && block_ran_primitive;
      if (f.block) --block_depth;
      frames.pop_back();
      // Section 4.3: one execution step is the next primitive instruction or a block of the
      // programmer's, so the outermost block that ran a primitive ends the step.
      if (closes_step) return StepEnd::primitive;
      continue;
    }
    const Statement& s = f.program->statements[f.index];
    using K = Statement::Kind;
    switch (s.kind) {
      case K::block:
        ++f.index;
        if (block_depth == 0) block_ran_primitive = false;
        ++block_depth;
        frames.push_back(Frame{&s.bodies[0], 0, 0, nullptr, true});
        continue;
      case K::while_loop: {
        ++f.index;
        Instance& inst = pool[static_cast<std::size_t>(slot)];
        if (solve(*s.condition, inst.bindings)) frames.push_back(Frame{&s.bodies[0], 0, 0, &s, false});
        continue;
      }
      case K::if_then_else: {
        ++f.index;
        Instance& inst = pool[static_cast<std::size_t>(slot)];
        const Program& branch = solve(*s.condition, inst.bindings) ? s.bodies[0] : s.bodies[1];
        if (!branch.empty()) frames.push_back(Frame{&branch, 0, 0, nullptr, false});
        continue;
      }
      default:
        break;
    }
    // A primitive instruction. Sequential activation keeps the frame on this statement until the
    // last pattern of its list has been activated.
    const std::size_t depth = frames.size();
    if (!atomic) {
      last_statement = &s;
      last_sub = f.sub;
    }
    block_ran_primitive = true;
    const bool ok = execute_primitive(slot, s, f, atomic || block_depth > 0, in_cleanup);
    if (!ok || !alive()) return StepEnd::ended;
    Frame& after = frames[depth - 1];
    if (after.sub == 0) ++after.index;
    if (!atomic && block_depth == 0) return StepEnd::primitive;
  }
  return StepEnd::finished;
}

std::string BehaviourComponent::Impl::last_instruction_text() const {
  if (last_statement == nullptr) return {};
  const Pattern& p = pattern_at(last_pattern);
  if (last_statement->kind == Statement::Kind::activate && last_statement->calls.size() > 1) {
    Statement one = *last_statement;
    one.calls = {last_statement->calls[last_sub]};
    return statement_to_string(one, p.variables);
  }
  return statement_to_string(*last_statement, p.variables);
}

std::string BehaviourComponent::Impl::last_position_text() const {
  if (last_statement == nullptr) return {};
  const Pattern& p = pattern_at(last_pattern);
  return p.file + ":" + std::to_string(last_statement->position.line) + ":" +
         std::to_string(last_statement->position.column);
}

void BehaviourComponent::Impl::run_atomic(std::int32_t slot, const Program& program, bool in_cleanup) {
  std::vector<Frame> frames{Frame{&program, 0, 0, nullptr, true}};
  std::uint32_t depth = 1;
  const StepEnd end = run_frames(slot, frames, depth, /*atomic=*/true, in_cleanup);
  (void)end;
}

void BehaviourComponent::Impl::execute_pattern(std::int32_t slot) {
  Instance& inst = pool[static_cast<std::size_t>(slot)];
  inst.started = true;
  inst.last_run_cycle = cycle();
  ++inst.cycles_run;
  const std::uint64_t id = inst.id;
  std::vector<Frame> frames = std::move(inst.frames);
  std::uint32_t depth = inst.block_depth;
  const StepEnd end = run_frames(slot, frames, depth, /*atomic=*/false, /*in_cleanup=*/false);
  Instance& me = pool[static_cast<std::size_t>(slot)];
  if (me.id != id) return;  // ended during the step
  // A pattern whose last instruction just ran is finished now, not one wasted selection later;
  // a loop's condition is the next step's business, so unwinding stops at a loop.
  while (!frames.empty() && frames.back().index >= frames.back().program->statements.size() &&
         frames.back().loop == nullptr) {
    if (frames.back().block) --depth;
    frames.pop_back();
  }
  me.frames = std::move(frames);
  me.block_depth = depth;
  if (end == StepEnd::limit) {
    me.frames.clear();
    end_instance(slot, Outcome::failure, "instruction limit");
    return;
  }
  if (me.frames.empty() && me.waiting == 0) {
    end_instance(slot, Outcome::success, "body finished");
    return;
  }
  if (me.frames.empty()) me.body_done = true;  // ends when the patterns it activated end
}

}  // namespace interrap::reactor
