#include "domains/remote/protocol.h"

#include <cmath>
#include <utility>

namespace interrap::domains::remote {
namespace {

using kb::Term;

// A list is a compound named `name` with the items as arguments; an empty one is the bare symbol.
Term list(std::string_view name, std::span<const Term> items) {
  return items.empty() ? Term::symbol(name) : Term::compound(kb::Symbol::intern(name), items);
}

// The items of a list named `name`, or nullopt when `t` is not one.
std::optional<std::span<const Term>> items(const Term& t, std::string_view name) {
  if (t.is_symbol() && t.as_symbol().name() == name) return std::span<const Term>();
  if (t.is_compound() && t.functor().name() == name) return t.arguments();
  return std::nullopt;
}

Term status_term(reactor::ActionStatus s) {
  return Term::symbol(reactor::to_string(s));
}

std::optional<reactor::ActionStatus> status_of(const Term& t) {
  if (!t.is_symbol()) return std::nullopt;
  const std::string_view s = t.as_symbol().name();
  if (s == "running") return reactor::ActionStatus::running;
  if (s == "success") return reactor::ActionStatus::success;
  if (s == "failure") return reactor::ActionStatus::failure;
  return std::nullopt;
}

Term natural(std::uint64_t n) {
  return Term::integer(static_cast<std::int64_t>(n));
}

std::optional<std::uint64_t> natural_of(const Term& t) {
  if (!t.is_integer() || t.as_integer() < 0) return std::nullopt;
  return static_cast<std::uint64_t>(t.as_integer());
}

std::optional<double> finite_of(const Term& t) {
  if (!t.is_number() || !std::isfinite(t.as_number())) return std::nullopt;
  return t.as_number();
}

Term percept_term(const PerceptChange& c) {
  switch (c.kind) {
    case PerceptChange::Kind::add:
      return Term::compound("add", {c.fact});
    case PerceptChange::Kind::del:
      return Term::compound("del", {c.fact});
    case PerceptChange::Kind::set:
      return Term::compound("set", {c.old, c.fact});
  }
  return {};
}

// Reads what `decode` needs; each check that fails sets the error and returns nullopt.
class Reader {
 public:
  explicit Reader(std::string& error) : error_(error) {}

  template <typename T>
  std::optional<T> fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
    return std::nullopt;
  }

  bool arity(const Term& t, std::uint32_t n) {
    if (t.arity() == n) return true;
    error_ = std::string(t.functor().name()) + ": expected " + std::to_string(n) + " arguments, found " +
             std::to_string(t.arity());
    return false;
  }

  std::optional<std::vector<PerceptChange>> percepts(const Term& t) {
    const auto list = items(t, "percepts");
    if (!list) return fail<std::vector<PerceptChange>>("step: expected percepts(...) as the 3rd argument");
    std::vector<PerceptChange> out;
    for (const Term& c : *list) {
      if (!c.is_compound()) return fail<std::vector<PerceptChange>>("percepts: expected add, del or set");
      const std::string_view kind = c.functor().name();
      const auto args = c.arguments();
      auto callable = [](const Term& f) { return f.is_callable(); };
      if ((kind == "add" || kind == "del") && args.size() == 1 && callable(args[0])) {
        out.push_back({kind == "add" ? PerceptChange::Kind::add : PerceptChange::Kind::del, args[0], {}});
      } else if (kind == "set" && args.size() == 2 && callable(args[0]) && callable(args[1]) &&
                 args[0].functor() == args[1].functor() && args[0].arity() == args[1].arity()) {
        out.push_back({PerceptChange::Kind::set, args[1], args[0]});
      } else {
        return fail<std::vector<PerceptChange>>(
            "percepts: expected add(Fact), del(Fact) or set(Old, New) of "
            "one predicate, found " +
            std::string(kind));
      }
    }
    return out;
  }

  std::optional<std::vector<std::pair<kb::Symbol, reactor::ActionStatus>>> statuses(const Term& t) {
    using Out = std::vector<std::pair<kb::Symbol, reactor::ActionStatus>>;
    const auto list = items(t, "statuses");
    if (!list) return fail<Out>("step: expected statuses(...) as the 4th argument");
    Out out;
    for (const Term& s : *list) {
      const bool shape =
          s.is_compound() && s.functor().name() == "status" && s.arity() == 2 && s.arguments()[0].is_symbol();
      const auto status = shape ? status_of(s.arguments()[1]) : std::nullopt;
      if (!status) return fail<Out>("statuses: expected status(Name, running|success|failure)");
      out.emplace_back(s.arguments()[0].as_symbol(), *status);
    }
    return out;
  }

  std::optional<AgentReport> report(const Term& t) {
    if (!t.is_compound() || t.functor().name() != "report" || t.arity() != 4)
      return fail<AgentReport>("done: expected report(Reactors, Selected, counters(...), motion(...))");
    const auto args = t.arguments();
    AgentReport r;
    const auto reactors = natural_of(args[0]);
    if (!reactors || !args[1].is_string()) return fail<AgentReport>("report: expected a count and a string");
    r.reactor_successes = *reactors;
    r.selected = std::string(args[1].as_string());
    const auto counters = items(args[2], "counters");
    if (!counters) return fail<AgentReport>("report: expected counters(...)");
    for (const Term& c : *counters) {
      const bool shape =
          c.is_compound() && c.functor().name() == "c" && c.arity() == 2 && c.arguments()[0].is_string();
      const auto value = shape ? finite_of(c.arguments()[1]) : std::nullopt;
      if (!value) return fail<AgentReport>("counters: expected c(\"name\", Number)");
      r.counters.emplace_back(std::string(c.arguments()[0].as_string()), *value);
    }
    const auto motion = items(args[3], "motion");
    if (!motion) return fail<AgentReport>("report: expected motion(...)");
    for (const Term& m : *motion) {
      const auto seconds = finite_of(m);
      if (!seconds || *seconds < 0) return fail<AgentReport>("motion: expected seconds, a number >= 0");
      r.motion_query_seconds.push_back(*seconds);
    }
    return r;
  }

 private:
  std::string& error_;
};

}  // namespace

Term to_term(const ProtocolMessage& message) {
  struct Print {
    Term operator()(const Ready&) const { return Term::symbol("ready"); }
    Term operator()(const Start& s) const {
      return Term::compound("start", {Term::integer(s.tracing ? 1 : 0)});
    }
    Term operator()(const StepRequest& s) const {
      std::vector<Term> percepts, statuses;
      for (const PerceptChange& c : s.percepts)
        percepts.push_back(percept_term(c));
      for (const auto& [name, status] : s.statuses)
        statuses.push_back(Term::compound("status", {Term::symbol(name), status_term(status)}));
      return Term::compound("step", {natural(s.step), Term::real(s.now), list("percepts", percepts),
                                     list("statuses", statuses), list("inbox", s.inbox)});
    }
    Term operator()(const Execute& e) const {
      return Term::compound("execute", {natural(e.step), natural(e.k), e.primitive});
    }
    Term operator()(const Executed& e) const {
      return Term::compound("executed", {natural(e.step), natural(e.k), status_term(e.status)});
    }
    Term operator()(const Done& d) const {
      std::vector<Term> trace, counters, motion;
      for (const std::string& line : d.trace)
        trace.push_back(Term::string(line));
      for (const auto& [name, value] : d.report.counters)
        counters.push_back(Term::compound("c", {Term::string(name), Term::real(value)}));
      for (double seconds : d.report.motion_query_seconds)
        motion.push_back(Term::real(seconds));
      const Term report =
          Term::compound("report", {natural(d.report.reactor_successes), Term::string(d.report.selected),
                                    list("counters", counters), list("motion", motion)});
      return Term::compound("done", {natural(d.step), list("sent", d.sent), list("trace", trace), report});
    }
    Term operator()(const Finish&) const { return Term::symbol("finish"); }
  };
  return std::visit(Print{}, message);
}

std::optional<ProtocolMessage> from_term(const Term& t, std::string& error) {
  error.clear();
  Reader read(error);
  if (!t.is_callable())
    return read.fail<ProtocolMessage>("expected a protocol term, found a " +
                                      std::string(t.is_string() ? "string" : "number"));
  const std::string_view name = t.functor().name();
  const auto args = t.arguments();
  if (name == "ready" && t.is_symbol()) return Ready{};
  if (name == "finish" && t.is_symbol()) return Finish{};
  if (!t.is_compound()) return read.fail<ProtocolMessage>("unknown protocol term " + std::string(name));
  if (name == "start") {
    if (!read.arity(t, 1)) return std::nullopt;
    const auto flag = natural_of(args[0]);
    if (!flag || *flag > 1) return read.fail<ProtocolMessage>("start: expected 0 or 1");
    return Start{*flag == 1};
  }
  if (name == "step") {
    if (!read.arity(t, 5)) return std::nullopt;
    StepRequest s;
    const auto step = natural_of(args[0]);
    const auto now = finite_of(args[1]);
    if (!step || !now) return read.fail<ProtocolMessage>("step: expected a step number and a finite time");
    s.step = *step;
    s.now = *now;
    auto percepts = read.percepts(args[2]);
    if (!percepts) return std::nullopt;
    s.percepts = std::move(*percepts);
    auto statuses = read.statuses(args[3]);
    if (!statuses) return std::nullopt;
    s.statuses = std::move(*statuses);
    const auto inbox = items(args[4], "inbox");
    if (!inbox) return read.fail<ProtocolMessage>("step: expected inbox(...) as the 5th argument");
    s.inbox.assign(inbox->begin(), inbox->end());
    return s;
  }
  if (name == "execute") {
    if (!read.arity(t, 3)) return std::nullopt;
    const auto step = natural_of(args[0]);
    const auto k = natural_of(args[1]);
    if (!step || !k || !args[2].is_callable())
      return read.fail<ProtocolMessage>("execute: expected a step, a number and a primitive");
    return Execute{*step, *k, args[2]};
  }
  if (name == "executed") {
    if (!read.arity(t, 3)) return std::nullopt;
    const auto step = natural_of(args[0]);
    const auto k = natural_of(args[1]);
    const auto status = status_of(args[2]);
    if (!step || !k || !status)
      return read.fail<ProtocolMessage>("executed: expected a step, a number and running|success|failure");
    return Executed{*step, *k, *status};
  }
  if (name == "done") {
    if (!read.arity(t, 4)) return std::nullopt;
    Done d;
    const auto step = natural_of(args[0]);
    if (!step) return read.fail<ProtocolMessage>("done: expected a step number");
    d.step = *step;
    const auto sent = items(args[1], "sent");
    if (!sent) return read.fail<ProtocolMessage>("done: expected sent(...) as the 2nd argument");
    d.sent.assign(sent->begin(), sent->end());
    const auto trace = items(args[2], "trace");
    if (!trace) return read.fail<ProtocolMessage>("done: expected trace(...) as the 3rd argument");
    for (const Term& line : *trace) {
      if (!line.is_string()) return read.fail<ProtocolMessage>("trace: expected strings");
      d.trace.emplace_back(line.as_string());
    }
    auto report = read.report(args[3]);
    if (!report) return std::nullopt;
    d.report = std::move(*report);
    return d;
  }
  return read.fail<ProtocolMessage>("unknown protocol term " + std::string(name) + "/" +
                                    std::to_string(t.arity()));
}

cooperation::Message envelope(const ProtocolMessage& message, std::string sender, std::string receiver) {
  cooperation::Message m;
  m.performative = cooperation::Performative::inform;
  m.sender = std::move(sender);
  m.receivers.push_back(std::move(receiver));
  m.content = to_term(message);
  return m;
}

std::vector<PerceptChange> percept_changes(const kb::Journal& journal) {
  std::vector<PerceptChange> out;
  const auto changes = journal.changes();
  auto atom = [&](const kb::Change& c) {
    const auto args = journal.arguments(c);
    return args.empty() ? Term::symbol(c.predicate.name) : Term::compound(c.predicate.name, args);
  };
  for (std::size_t i = 0; i < changes.size(); ++i) {
    const kb::Change& c = changes[i];
    if (c.replaced && c.kind == kb::ChangeKind::retracted && i + 1 < changes.size()) {
      out.push_back({PerceptChange::Kind::set, atom(changes[i + 1]), atom(c)});
      ++i;
      continue;
    }
    out.push_back({c.kind == kb::ChangeKind::asserted ? PerceptChange::Kind::add : PerceptChange::Kind::del,
                   atom(c),
                   {}});
  }
  return out;
}

void apply_changes(std::span<const PerceptChange> changes, kb::FactBase& world) {
  for (const PerceptChange& c : changes) {
    switch (c.kind) {
      case PerceptChange::Kind::add:
        world.assert_fact(c.fact);
        break;
      case PerceptChange::Kind::del:
        world.retract_fact(c.fact);
        break;
      case PerceptChange::Kind::set:
        world.replace_fact(c.fact.functor(), c.old.arguments(), c.fact.arguments());
        break;
    }
  }
}

}  // namespace interrap::domains::remote
