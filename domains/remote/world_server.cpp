#include "domains/remote/world_server.h"

#include <algorithm>
#include <utility>

#include "kb/printer.h"

namespace interrap::domains::remote {

using Clock = std::chrono::steady_clock;

// One agent in another process, as the simulation sees it. Its cycle is one exchange: the step
// request, the primitives its BBC executes (each executed here at once, in the world as it is in the
// agent's turn), and its done.
class WorldServer::RemoteAgentHost final : public AgentHost {
 public:
  RemoteAgentHost(WorldServer& server, AgentPort& port) : server_(server), port_(port) {}
  ~RemoteAgentHost() override { std::erase(server_.hosts_, this); }

  bool run_cycle(double now) override {
    if (!alive) return false;
    StepRequest request;
    request.step = ++step_;
    request.now = now;
    // What the WIF's perception wrote, as changes to the facts it wrote before: the shadow holds the
    // agent's perceived facts only.
    shadow_.begin_cycle();
    port_.robot->perceive(shadow_);
    request.percepts = percept_changes(shadow_.journal());
    request.statuses = port_.robot->poll_status();
    request.inbox = std::exchange(port_.inbox, {});
    server_.send(request, port_.id);
    const auto deadline = Clock::now() + server_.options_.step_deadline;
    for (;;) {
      auto arrived = server_.next(deadline);
      if (!arrived) {
        alive = false;
        ++server_.counters_.crashed;
        return false;
      }
      auto& [from, message] = *arrived;
      if (std::holds_alternative<Ready>(message)) continue;  // said until it heard start
      if (from != port_.id) {
        server_.reject(&WorldServerCounters::unexpected, "from " + from + " in the turn of " + port_.id);
        continue;
      }
      if (auto* e = std::get_if<Execute>(&message); e != nullptr && e->step == step_) {
        server_.send(Executed{e->step, e->k, execute(e->primitive)}, port_.id);
        continue;
      }
      if (auto* d = std::get_if<Done>(&message); d != nullptr && d->step == step_) {
        finish_cycle(std::move(*d));
        return true;
      }
      server_.reject(&WorldServerCounters::unexpected, "a message of " + from + " out of its turn");
    }
  }

  std::uint64_t reactor_successes() const override { return report_.reactor_successes; }
  std::string last_selected() const override { return report_.selected; }
  bool has_layers() const override { return !report_.counters.empty(); }
  std::vector<std::pair<std::string, double>> counters() const override { return report_.counters; }
  std::vector<double> motion_query_seconds() const override { return motion_; }
  kb::CooperationView cooperation_view() override { return mirror_.cooperation_view(); }

  const std::string& id() const { return port_.id; }
  bool ready = false;
  bool alive = true;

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
    if (done.mental) {
      // The agent's mental model as the dock's CC reads it (OrderOffice::agent_cooperation_view) while
      // that CC lives beside the world.
      kb::FactBase& mental = mirror_.planning_view().mental();
      mental.clear();
      for (const kb::Term& f : *done.mental)
        mental.assert_fact(f);
    }
  }

  WorldServer& server_;
  AgentPort& port_;
  kb::FactBase shadow_;
  kb::Blackboard mirror_;
  AgentReport report_;
  std::vector<double> motion_;
  std::uint64_t step_ = 0;
};

WorldServer::WorldServer(cooperation::MqttTransport& transport, WorldServerOptions options)
    : transport_(transport), mailbox_(transport, std::string(kWorldName)), options_(options) {}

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

std::optional<std::pair<std::string, ProtocolMessage>> WorldServer::next(Clock::time_point deadline) {
  for (;;) {
    const std::optional<cooperation::Delivery> arrived = mailbox_.next(deadline);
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

std::vector<std::string> WorldServer::start(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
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
