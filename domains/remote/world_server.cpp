#include "domains/remote/world_server.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "kb/printer.h"

namespace interrap::domains::remote {

using Clock = std::chrono::steady_clock;

// One agent in another process, as the simulation sees it. Its cycle is one exchange: the step
// request, the primitives its BBC executes (each executed here at once, in the world as it is in the
// agent's turn), and its done. In lockstep its run_cycle is that exchange; free-running, the first
// run_cycle of a step serves every agent's exchange at once (WorldServer::serve_free_step) and each
// run_cycle only says whether its agent still lives.
class WorldServer::RemoteAgentHost final : public AgentHost {
 public:
  RemoteAgentHost(WorldServer& server, AgentPort& port) : server_(server), port_(port) {}
  ~RemoteAgentHost() override { std::erase(server_.hosts_, this); }

  bool run_cycle(double now) override {
    if (!alive) return false;
    called_in_step = server_.steps_ + (server_.step_now_ != now ? 1 : 0);
    server_.begin_step(now);
    if (server_.free_running()) return alive;  // begin_step served the whole step
    send_request(server_.steps_, now);
    auto deadline = Clock::now() + server_.options_.step_deadline;
    for (;;) {
      auto arrived = server_.next(deadline);
      if (!arrived) {
        alive = false;
        ++server_.counters_.crashed;
        return false;
      }
      auto& [from, message] = *arrived;
      if (from != port_.id) {
        if (!std::holds_alternative<Ready>(message))  // said until it heard start
          server_.reject(&WorldServerCounters::unexpected, "from " + from + " in the turn of " + port_.id);
        continue;
      }
      if (take(message)) return true;
    }
  }

  // The step request for world step `step` at simulated time `now`: what the WIF would give the BBC.
  void send_request(std::uint64_t step, double now) {
    StepRequest request;
    request.step = step;
    request.now = now;
    // What the WIF's perception wrote, as changes to the facts it wrote before: the shadow holds the
    // agent's perceived facts only.
    shadow_.begin_cycle();
    port_.robot->perceive(shadow_);
    request.percepts = percept_changes(shadow_.journal());
    request.statuses = port_.robot->poll_status();
    request.inbox = std::exchange(port_.inbox, {});
    step_ = step;
    busy = true;
    late = false;
    server_.send(request, port_.id);
  }

  // A message of this agent: executes a primitive of its cycle, or ends the cycle (true).
  bool take(ProtocolMessage& message) {
    if (std::holds_alternative<Ready>(message)) return false;
    if (auto* e = std::get_if<Execute>(&message); e != nullptr && busy && e->step == step_) {
      reactor::ActionStatus status = reactor::ActionStatus::failure;
      if (late) {
        ++dropped_actions;
        ++server_.counters_.dropped_actions;
      } else {
        status = execute(e->primitive);
      }
      server_.send(Executed{e->step, e->k, status}, port_.id);
      return false;
    }
    if (auto* d = std::get_if<Done>(&message); d != nullptr && busy && d->step == step_) {
      finish_cycle(std::move(*d));
      busy = false;
      return true;
    }
    server_.reject(&WorldServerCounters::unexpected, "a message of " + port_.id + " out of its turn");
    return false;
  }

  std::uint64_t reactor_successes() const override { return report_.reactor_successes; }
  std::string last_selected() const override { return report_.selected; }
  bool has_layers() const override { return !report_.counters.empty() || server_.free_running(); }
  std::vector<std::pair<std::string, double>> counters() const override {
    std::vector<std::pair<std::string, double>> all = report_.counters;
    if (server_.free_running()) {
      all.emplace_back("missed_steps", static_cast<double>(missed_steps));
      all.emplace_back("dropped_actions", static_cast<double>(dropped_actions));
    }
    return all;
  }
  std::vector<double> motion_query_seconds() const override { return motion_; }

  const std::string& id() const { return port_.id; }
  bool ready = false;
  bool alive = true;
  // Free-running:
  bool busy = false;                 // its request for step_ went out and its done has not come
  bool late = false;                 // ... and that step has ended
  bool answered_in_step = false;     // its done for this step's request came before the step's end
  std::uint64_t called_in_step = 0;  // the last world step the simulation asked for its cycle
  std::uint64_t missed_in_row = 0;
  std::uint64_t missed_steps = 0;
  std::uint64_t dropped_actions = 0;

 private:
  // An untrusted primitive: its name and arity must be the robot's, else it fails.
  reactor::ActionStatus execute(const kb::Term& primitive) {
    const auto& table = port_.robot->primitives();
    const std::string_view name = primitive.functor().name();
    const bool known = std::any_of(table.begin(), table.end(), [&](const reactor::PrimitiveSignature& p) {
      return p.name == name && p.arity == primitive.arity();
    });
    if (!known) {
      server_.reject(&WorldServerCounters::malformed,
                     port_.id + " executed an unknown primitive " + kb::to_string(primitive));
      return reactor::ActionStatus::failure;
    }
    return port_.robot->execute(primitive.functor(), primitive.arguments());
  }

  void finish_cycle(Done done) {
    for (const kb::Term& m : done.sent)
      port_.post(m);
    if (server_.options_.trace != nullptr) {
      for (const std::string& line : done.trace)
        server_.options_.trace->write(line);
    }
    motion_.insert(motion_.end(), done.report.motion_query_seconds.begin(),
                   done.report.motion_query_seconds.end());
    report_ = std::move(done.report);
  }

  WorldServer& server_;
  AgentPort& port_;
  kb::FactBase shadow_;
  AgentReport report_;
  std::vector<double> motion_;
  std::uint64_t step_ = 0;
};

WorldServer::WorldServer(cooperation::MqttTransport& transport, WorldServerOptions options)
    : transport_(transport),
      mailbox_(transport, std::string(kWorldName), options.outage),
      options_(std::move(options)) {}

WorldServer::~WorldServer() = default;

AgentHostFactory WorldServer::hosts() {
  return [this](AgentPort& port) {
    auto host = std::make_unique<RemoteAgentHost>(*this, port);
    hosts_.push_back(host.get());
    return host;
  };
}

WorldServer::RemoteAgentHost* WorldServer::host_of(std::string_view agent) {
  for (RemoteAgentHost* h : hosts_) {
    if (h->id() == agent) return h;
  }
  return nullptr;
}

void WorldServer::reject(std::uint64_t WorldServerCounters::*counter, std::string why) {
  ++(counters_.*counter);
  last_rejection_ = std::move(why);
}

void WorldServer::send(const ProtocolMessage& message, const std::string& agent) {
  transport_.send(envelope(message, std::string(kWorldName), agent), 0.0);
}

std::optional<std::pair<std::string, ProtocolMessage>> WorldServer::next(Clock::time_point& deadline) {
  for (;;) {
    const std::optional<cooperation::Delivery> arrived = mailbox_.next(deadline);
    counters_.outages = mailbox_.outages();
    if (!arrived) return std::nullopt;
    const cooperation::Delivery& d = *arrived;
    std::string error;
    std::optional<ProtocolMessage> message = from_term(d->content, error);
    if (!message) {
      reject(&WorldServerCounters::malformed, d->sender + ": " + error);
      continue;
    }
    if (std::holds_alternative<Start>(*message) || std::holds_alternative<StepRequest>(*message) ||
        std::holds_alternative<Executed>(*message) || std::holds_alternative<Finish>(*message)) {
      reject(&WorldServerCounters::malformed, d->sender + ": a message only the world sends");
      continue;
    }
    return std::pair<std::string, ProtocolMessage>{d->sender, std::move(*message)};
  }
}

void WorldServer::begin_step(double now) {
  if (step_now_ == now) return;
  step_now_ = now;
  ++steps_;
  if (options_.before_step) options_.before_step(steps_);
  if (!free_running()) return;
  // The step's wall-clock end: a period after the last one's, unless the world itself fell behind.
  const Clock::time_point at = Clock::now();
  step_end_ = steps_ == 1 ? at + *options_.step_period : step_end_ + *options_.step_period;
  if (step_end_ < at) step_end_ = at + *options_.step_period;
  serve_free_step();
}

void WorldServer::serve_free_step() {
  // Every live agent the simulation still runs (it ran in the last step; a crash fault ends that), and
  // that is done with its last request, gets this step's request at once.
  for (RemoteAgentHost* h : hosts_) {
    h->answered_in_step = false;
    if (!h->alive || h->called_in_step + 1 < steps_) continue;
    if (!h->busy) h->send_request(steps_, *step_now_);
  }
  auto busy = [this] {
    return std::any_of(hosts_.begin(), hosts_.end(),
                       [](const RemoteAgentHost* h) { return h->alive && h->busy; });
  };
  // The primitives in arrival order, until every agent is done or the step is over; a broker outage
  // holds the step's end (Mailbox), since nobody can act meanwhile.
  while (busy()) {
    auto arrived = next(step_end_);
    if (!arrived) break;
    RemoteAgentHost* host = host_of(arrived->first);
    if (host == nullptr || !host->alive) {
      reject(&WorldServerCounters::unexpected, "a message of " + arrived->first + ", which is not running");
      continue;
    }
    const bool was_late = host->late;
    if (host->take(arrived->second) && !was_late) host->answered_in_step = true;
  }
  // The wall clock: the step lasts its period even when everybody was quick.
  std::this_thread::sleep_until(step_end_);
  for (RemoteAgentHost* h : hosts_) {
    if (!h->alive || h->called_in_step + 1 < steps_) continue;
    if (h->answered_in_step) {
      h->missed_in_row = 0;
      continue;
    }
    // Not done by the step's end (or still busy with an earlier step's cycle): a missed step.
    if (h->busy) h->late = true;
    ++h->missed_steps;
    ++h->missed_in_row;
    ++counters_.missed_steps;
    if (h->missed_in_row >= options_.missed_steps_limit) {
      h->alive = false;
      ++counters_.crashed;
    }
  }
}

std::vector<std::string> WorldServer::start(std::chrono::milliseconds timeout) {
  auto deadline = Clock::now() + timeout;
  const bool tracing = options_.trace != nullptr;
  auto waiting = [this] {
    return std::any_of(hosts_.begin(), hosts_.end(), [](const RemoteAgentHost* h) { return !h->ready; });
  };
  while (waiting()) {
    auto arrived = next(deadline);
    if (!arrived) break;
    RemoteAgentHost* host = host_of(arrived->first);
    if (host == nullptr || !std::holds_alternative<Ready>(arrived->second)) {
      reject(&WorldServerCounters::unexpected, "a message of " + arrived->first + " before the start");
      continue;
    }
    if (host->ready) continue;  // it says ready until it hears start
    host->ready = true;
    send(Start{tracing}, host->id());
  }
  std::vector<std::string> missing;
  for (RemoteAgentHost* h : hosts_) {
    if (h->ready) continue;
    missing.push_back(h->id());
    h->alive = false;
  }
  return missing;
}

void WorldServer::finish() {
  for (RemoteAgentHost* h : hosts_) {
    if (h->ready) send(Finish{}, h->id());
  }
  transport_.flush(std::chrono::seconds(5));
}

}  // namespace interrap::domains::remote
