// interrap world [SCENARIO] --broker URL [run flags] [--step-deadline S] [--connect-timeout S]
//
// The world process of a fleet in processes (docs/distribution.md): the world, the order office and the
// statistics, each agent's WIF served over the broker to its agent process (interrap agent), in
// lockstep. Prints the same summary as `interrap run`.

#include <iostream>
#include <memory>
#include <string>

#include "cli/broker_flags.h"
#include "cli/commands.h"
#include "cli/run_command.h"
#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/remote/world_server.h"

namespace interrap::cli {
namespace {

// The agents in their own processes, reached through the broker.
class BrokerHosting final : public AgentHosting {
 public:
  BrokerHosting(const cooperation::MqttOptions& mqtt, domains::remote::WorldServerOptions server,
                std::chrono::milliseconds connect_timeout)
      : transport_(mqtt), server_(transport_, server), connect_timeout_(connect_timeout) {
    transport_.register_agent(domains::remote::kWorldName);
  }
  domains::AgentHostFactory hosts() override { return server_.hosts(); }
  bool start() override {
    const std::vector<std::string> missing = server_.start(connect_timeout_);
    if (!missing.empty()) {
      std::string names;
      for (const std::string& m : missing)
        names += (names.empty() ? "" : ", ") + m;
      std::cerr << "interrap world: warning: no answer from " << names << " within "
                << connect_timeout_.count() / 1000.0 << " s: they count as crashed\n";
    }
    return true;
  }
  void finish() override {
    server_.finish();
    const domains::remote::WorldServerCounters& c = server_.counters();
    if (c.malformed + c.unexpected > 0)
      std::cerr << "interrap world: warning: dropped " << c.malformed << " malformed and " << c.unexpected
                << " unexpected messages from agents; the last: " << server_.last_rejection() << "\n";
  }

 private:
  cooperation::MqttTransport transport_;
  domains::remote::WorldServer server_;
  std::chrono::milliseconds connect_timeout_;
};

std::chrono::milliseconds milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

int serve_world(const RunCommandOptions& options) {
  std::string error;
  const std::optional<cooperation::MqttOptions> mqtt =
      broker_options(options.broker, std::string(domains::remote::kWorldName), error);
  if (!mqtt) {
    std::cerr << "interrap world: error: " << error << "\n";
    return kExitUsage;
  }
  return run_simulation(options, [&](reactor::TraceSink* trace) -> std::unique_ptr<AgentHosting> {
    domains::remote::WorldServerOptions server;
    server.step_deadline = milliseconds(options.step_deadline);
    server.trace = trace;
    try {
      return std::make_unique<BrokerHosting>(*mqtt, server, milliseconds(options.connect_timeout));
    } catch (const cooperation::MqttError& e) {
      std::cerr << "interrap world: error: " << e.what() << "\n";
      return nullptr;
    }
  });
}

}  // namespace

void add_world_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<RunCommandOptions>();
  CLI::App* world_app =
      app.add_subcommand("world", "Serve a scenario's world to agent processes over an MQTT broker");
  world_app->footer(
      "Runs the world, the order office and the statistics of `interrap run`; each forklift's agent runs\n"
      "in its own process (interrap agent) and reaches its robot through the broker. Lockstep: the world\n"
      "steps when every live agent has answered, agents are served in scenario order, so the summary\n"
      "and the trace are those of the run in one process. An agent that does not answer within\n"
      "--step-deadline counts as crashed. The password of MQTT user `world` is read from\n"
      "INTERRAP_BROKER_PASSWORD. Exit codes as `interrap run`.\n\n"
      "Example:\n  INTERRAP_BROKER_PASSWORD=... interrap world domains/forks/scenarios/default.yaml "
      "--broker mqtt://127.0.0.1:1883");
  add_run_flags(*world_app, *options, true);
  world_app->add_option("--broker", options->broker, "The broker, mqtt://HOST:PORT")->required();
  world_app
      ->add_option("--step-deadline", options->step_deadline,
                   "Seconds an agent may take over one cycle before it counts as crashed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  world_app
      ->add_option("--connect-timeout", options->connect_timeout,
                   "Seconds to wait for every agent to come up")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  world_app->callback([options, &exit_code] { exit_code = serve_world(*options); });
}

}  // namespace interrap::cli
