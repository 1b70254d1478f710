#include "cooperation/wait_probe.h"

#include <algorithm>
#include <array>
#include <utility>

namespace interrap::cooperation {
namespace {

const kb::Symbol& probe_symbol() {
  static const kb::Symbol s = kb::Symbol::intern("probe");
  return s;
}
const kb::Symbol& waiting_symbol() {
  static const kb::Symbol s = kb::Symbol::intern("waiting_for");
  return s;
}

bool is_probe(const kb::Term& t) {
  if (!t.is_compound() || t.functor() != probe_symbol() || (t.arity() != 3 && t.arity() != 4) ||
      !t.arguments()[0].is_symbol() || !t.arguments()[1].is_integer() || !t.arguments()[2].is_compound() ||
      t.arguments()[2].functor().name() != "path")
    return false;
  // The notes, when there are any, are one per agent of the path.
  return t.arity() == 3 || (t.arguments()[3].is_compound() && t.arguments()[3].functor().name() == "notes" &&
                            t.arguments()[3].arity() == t.arguments()[2].arity());
}

const kb::Term& no_note() {
  static const kb::Term t = kb::Term::symbol("none");
  return t;
}

bool is_waiting(const kb::Term& t) {
  return t.is_compound() && t.functor() == waiting_symbol() && t.arity() == 2 &&
         t.arguments()[0].is_symbol() && (t.arguments()[1].is_symbol());
}

}  // namespace

bool is_wait_probe_message(const Message& message) {
  return message.performative == Performative::inform &&
         (is_probe(message.content) || is_waiting(message.content));
}

WaitForProbes::WaitForProbes(std::string name, Transport& transport, ProbePolicy policy)
    : name_(std::move(name)), transport_(transport), policy_(policy) {
  transport_.register_agent(name_);
}

void WaitForProbes::wait_for(std::optional<std::string> other, double now) {
  if (other == waits_for_) return;
  // The agent it waited for hears that it does not any more (waiting_for(Me, nobody)), the new one that
  // it does.
  const auto tell = [&](const std::string& to, const std::string& whom) {
    Message m;
    m.performative = Performative::inform;
    m.sender = name_;
    m.receivers = {to};
    m.conversation_id = "waits:" + name_;
    m.content = kb::Term::compound(waiting_symbol(),
                                   std::array<kb::Term, 2>{kb::Term::symbol(name_), kb::Term::symbol(whom)});
    transport_.send(std::move(m), now);
  };
  if (waits_for_) tell(*waits_for_, "nobody");
  waits_for_ = std::move(other);
  waiting_since_ = now;
  next_probe_ = now + policy_.probe_after;
  if (waits_for_) tell(*waits_for_, *waits_for_);
}

void WaitForProbes::send_probe(const std::string& initiator, std::int64_t sequence,
                               const std::vector<kb::Term>& path, const std::vector<kb::Term>& notes,
                               double now) {
  Message m;
  m.performative = Performative::inform;
  m.sender = name_;
  m.receivers = {*waits_for_};
  m.conversation_id = "probe:" + initiator + "#" + std::to_string(sequence);
  const bool noted =
      std::any_of(notes.begin(), notes.end(), [](const kb::Term& n) { return n != no_note(); });
  std::vector<kb::Term> args{kb::Term::symbol(initiator), kb::Term::integer(sequence),
                             kb::Term::compound(kb::Symbol::intern("path"), path)};
  if (noted) args.push_back(kb::Term::compound(kb::Symbol::intern("notes"), notes));
  m.content = kb::Term::compound(probe_symbol(), args);
  transport_.send(std::move(m), now);
}

void WaitForProbes::handle(const Message& message, double now) {
  if (!is_wait_probe_message(message)) return;
  const kb::Term& c = message.content;
  if (is_waiting(c)) {
    const std::string waiter(c.arguments()[0].as_symbol().name());
    std::erase_if(waited_by_, [&](const auto& w) { return w.first == waiter; });
    if (c.arguments()[1].as_symbol().name() == name_) waited_by_.emplace_back(waiter, now);
    return;
  }
  const std::string initiator(c.arguments()[0].as_symbol().name());
  const auto path_args = c.arguments()[2].arguments();
  std::vector<kb::Term> path(path_args.begin(), path_args.end());
  std::vector<kb::Term> notes;
  if (c.arity() == 4) {
    const auto n = c.arguments()[3].arguments();
    notes.assign(n.begin(), n.end());
  } else {
    notes.assign(path.size(), no_note());
  }
  if (initiator == name_) {
    // Back at its initiator: a cycle, if the agent still waits along the path's first edge.
    if (waits_for_ && path.size() >= 2 && path[1].is_symbol() && path[1].as_symbol().name() == *waits_for_) {
      WaitCycle w;
      for (const kb::Term& a : path)
        w.cycle.emplace_back(a.as_symbol().name());
      w.notes = std::move(notes);
      w.found_at = now;
      cycles_.push_back(std::move(w));
      ++counters_.cycles_found;
    } else {
      ++counters_.probes_dropped;
    }
    return;
  }
  const kb::Term me = kb::Term::symbol(name_);
  const bool looped = std::find(path.begin(), path.end(), me) != path.end();
  if (!waits_for_ || looped || initiator > name_) {
    ++counters_.probes_dropped;
    return;
  }
  path.push_back(me);
  notes.push_back(note_.value_or(no_note()));
  ++counters_.probes_forwarded;
  send_probe(initiator, c.arguments()[1].as_integer(), path, notes, now);
}

void WaitForProbes::step(double now) {
  if (!waits_for_ || now < next_probe_) return;
  next_probe_ = now + policy_.probe_interval;
  ++counters_.probes_sent;
  send_probe(name_, ++sequence_, {kb::Term::symbol(name_)}, {note_.value_or(no_note())}, now);
}

void WaitForProbes::update(double now, std::vector<Delivery>* others) {
  inbox_.clear();
  transport_.receive_into(name_, now, inbox_);
  for (Delivery& d : inbox_) {
    if (is_wait_probe_message(*d)) {
      handle(*d, now);
    } else if (others != nullptr) {
      others->push_back(std::move(d));
    }
  }
  step(now);
}

std::vector<WaitCycle> WaitForProbes::take_cycles() {
  return std::exchange(cycles_, {});
}

std::vector<std::string> WaitForProbes::waited_by() const {
  std::vector<std::string> out;
  for (const auto& w : waited_by_)
    out.push_back(w.first);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace interrap::cooperation
