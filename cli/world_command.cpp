// interrap world [SCENARIO] --broker URL [run flags] [--step-deadline S] [--connect-timeout S]
//                [--broker-outage S] [--free-running [--step-period S] [--missed-steps N]]
//
// The world process of a fleet in processes (docs/distribution.md): the world, the order office and the
// statistics, each agent's WIF served over the broker to its agent process (interrap agent), in
// lockstep or on the wall clock (--free-running). Prints the summary of `interrap run`.

#include <signal.h>
#include <unistd.h>

#include <iostream>
#include <memory>
#include <string>

#include "cli/broker_flags.h"
#include "cli/checks.h"
#include "cli/commands.h"
#include "cli/run_command.h"
#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/remote/world_server.h"

namespace interrap::cli {
namespace {

struct WorldCommandOptions {
  RunCommandOptions run;
  double broker_outage = 60.0;  // seconds a broker outage may hold a step
  bool free_running = false;
  double step_period = 0.1;  // free-running: wall-clock seconds per world step
  std::uint32_t missed_steps = 3;
  std::optional<std::uint64_t> signal_parent_at;  // a broker fault, for tests: SIGUSR1 to the parent
};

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
    if (server_.free_running())
      std::cerr << "interrap world: free-running: missed steps " << c.missed_steps << ", dropped actions "
                << c.dropped_actions << ", crashed agents " << c.crashed << "\n";
    if (c.outages > 0)
      std::cerr << "interrap world: the broker connection was away " << c.outages << " time"
                << (c.outages == 1 ? "" : "s") << "; the steps waited for it\n";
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

int serve_world(const WorldCommandOptions& world) {
  const RunCommandOptions& options = world.run;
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
    server.outage.outage_limit = milliseconds(world.broker_outage);
    if (world.free_running) {
      server.step_period = milliseconds(world.step_period);
      server.missed_steps_limit = world.missed_steps;
    }
    if (world.signal_parent_at) {
      server.before_step = [at = *world.signal_parent_at](std::uint64_t step) {
        if (step == at) ::kill(::getppid(), SIGUSR1);
      };
    }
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
  auto world = std::make_shared<WorldCommandOptions>();
  RunCommandOptions* options = &world->run;
  CLI::App* world_app =
      app.add_subcommand("world", "Serve a scenario's world to agent processes over an MQTT broker");
  world_app->footer(
      "Runs the world, the order office and the statistics of `interrap run`; each forklift's agent runs\n"
      "in its own process (interrap agent) and reaches its robot through the broker. Lockstep: the world\n"
      "steps when every live agent has answered, agents are served in scenario order, so the summary\n"
      "and the trace are those of the run in one process. An agent that does not answer within\n"
      "--step-deadline counts as crashed; while the broker is away (a restart) the deadline waits, up to\n"
      "--broker-outage. With --free-running the world steps every --step-period seconds of wall time; an\n"
      "agent not done by a step's end misses it (a primitive it asks for afterwards fails), and one that\n"
      "misses --missed-steps in a row counts as crashed. Free-running runs depend on timing: not the\n"
      "run in one process, nor the same twice. The password of MQTT user `world` is read from\n"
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
  world_app
      ->add_option("--broker-outage", world->broker_outage,
                   "Seconds a broker outage may hold a step before the agents count as silent")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI::Option* free_running = world_app->add_flag(
      "--free-running", world->free_running, "Step on the wall clock; an agent that is late misses the step");
  world_app
      ->add_option("--step-period", world->step_period,
                   "With --free-running: wall-clock seconds per world step")
      ->needs(free_running)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  world_app
      ->add_option("--missed-steps", world->missed_steps,
                   "With --free-running: missed steps in a row after which an agent counts as crashed")
      ->needs(free_running)
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  world_app
      ->add_option("--signal-parent-at-step", world->signal_parent_at,
                   "For tests: send SIGUSR1 to the parent process at the start of this world step "
                   "(run --processes restarts the broker then)")
      ->check(whole_number_at_least(1));
  world_app->callback([world, &exit_code] { exit_code = serve_world(*world); });
}

}  // namespace interrap::cli
