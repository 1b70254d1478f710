// interrap agent --id F --broker URL [SCENARIO] [agent flags] [--world-timeout S]
//
// One forklift's agent in a process of its own (docs/distribution.md): its KB, BBC, PBC and CC, with
// the scenario's map it knows, against the world process (interrap world) through the broker.

#include <signal.h>
#include <unistd.h>

#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "cli/broker_flags.h"
#include "cli/checks.h"
#include "cli/commands.h"
#include "cli/run_command.h"
#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/remote/agent_process.h"
#include "domains/remote/protocol.h"

namespace interrap::cli {
namespace {

struct AgentCommandOptions {
  RunCommandOptions run;
  double world_timeout = 60.0;
  std::optional<std::uint64_t> kill_after;   // a process fault, for tests: SIGKILL after N cycles
  std::optional<std::uint64_t> stall_after;  // a process fault, for tests: never answer after N cycles
  std::string slow_primitive;                // a process fault, for tests: N:MS, one primitive late
};

// --slow-primitive N:MS: the first primitive after cycle N waits MS milliseconds before it is sent.
bool parse_slow_primitive(const std::string& spec, std::uint64_t& after, std::uint64_t& ms) {
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size() || spec.size() > 24) return false;
  const std::string n = spec.substr(0, colon), d = spec.substr(colon + 1);
  if (n.find_first_not_of("0123456789") != std::string::npos ||
      d.find_first_not_of("0123456789") != std::string::npos)
    return false;
  after = std::stoull(n);
  ms = std::stoull(d);
  return ms > 0 && ms <= 600000;
}

int run_agent(const AgentCommandOptions& options) {
  std::uint64_t slow_after = 0, slow_ms = 0;
  if (!options.slow_primitive.empty() && !parse_slow_primitive(options.slow_primitive, slow_after, slow_ms)) {
    std::cerr << "interrap agent: error: --slow-primitive: expected N:MS (MS 1..600000), found '"
              << options.slow_primitive << "'\n";
    return kExitUsage;
  }
  std::unique_ptr<RunSetup> setup = prepare_run(options.run, "agent");
  if (!setup) return kExitUsage;
  const auto& forklifts = setup->scenario.forklifts;
  std::size_t index = 0;
  while (index < forklifts.size() && forklifts[index].id != options.run.id)
    ++index;
  if (index == forklifts.size()) {
    std::string ids;
    for (const auto& f : forklifts)
      ids += (ids.empty() ? "" : ", ") + f.id;
    std::cerr << "interrap agent: error: --id: the scenario has no forklift '" << options.run.id
              << "' (it has " << ids << ")\n";
    return kExitUsage;
  }
  if (options.run.id == domains::remote::kWorldName) {
    std::cerr << "interrap agent: error: --id: 'world' is the world process's name\n";
    return kExitUsage;
  }
  std::string error;
  const std::optional<cooperation::MqttOptions> mqtt =
      broker_options(options.run.broker, options.run.id, error);
  if (!mqtt) {
    std::cerr << "interrap agent: error: " << error << "\n";
    return kExitUsage;
  }
  cooperation::MqttTransport transport(*mqtt);
  try {
    transport.register_agent(options.run.id);
  } catch (const std::exception& e) {
    std::cerr << "interrap agent: error: " << e.what() << "\n";
    return kExitUsage;
  }
  domains::remote::AgentProcessOptions process;
  process.world_timeout =
      std::chrono::milliseconds(static_cast<std::int64_t>(options.world_timeout * 1000.0));
  if (options.kill_after || options.stall_after) {
    const std::uint64_t kill = options.kill_after.value_or(0), stall = options.stall_after.value_or(0);
    process.after_cycle = [kill, stall](std::uint64_t cycles) {
      if (cycles == kill) ::kill(::getpid(), SIGKILL);
      while (cycles == stall)
        std::this_thread::sleep_for(std::chrono::seconds(1));
    };
  }
  if (slow_ms > 0) {
    process.before_execute = [after = slow_after, ms = slow_ms, done = false](std::uint64_t cycle) mutable {
      if (done || cycle <= after) return;
      done = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    };
  }
  domains::remote::AgentProcess agent(setup->scenario, setup->library, setup->run_options, index, transport,
                                      process);
  const domains::remote::AgentProcessEnd end = agent.run();
  if (agent.dropped() > 0)
    std::cerr << "interrap agent " << options.run.id << ": warning: dropped " << agent.dropped()
              << " messages; the last: " << agent.last_rejection() << "\n";
  if (end == domains::remote::AgentProcessEnd::world_silent) {
    std::cerr << "interrap agent " << options.run.id << ": error: the world was silent for "
              << options.world_timeout << " s after " << agent.cycles() << " cycles\n";
    return kExitGoalNotReached;
  }
  return kExitOk;
}

}  // namespace

void add_agent_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<AgentCommandOptions>();
  CLI::App* agent_app = app.add_subcommand("agent", "Run one forklift's agent against a world process");
  agent_app->footer(
      "The agent (KB, BBC and the layers --agents says) runs here; its robot is in the world process\n"
      "(interrap world), reached through the broker. Give it the scenario and the agent flags the world\n"
      "has. The password of MQTT user F is read from INTERRAP_BROKER_PASSWORD. Exit 0 when the world\n"
      "ended the run, 1 when the world went silent, 2 for input errors.");
  add_run_flags(*agent_app, options->run, false);
  agent_app->add_option("--id", options->run.id, "The forklift this process is the agent of")->required();
  agent_app->add_option("--broker", options->run.broker, "The broker, mqtt://HOST:PORT")->required();
  agent_app
      ->add_option("--world-timeout", options->world_timeout,
                   "Seconds without a word from the world after which the agent gives up")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  agent_app
      ->add_option("--kill-self-after", options->kill_after,
                   "A process fault, for tests: the process kills itself (SIGKILL) after this many cycles")
      ->check(whole_number_at_least(1));
  agent_app
      ->add_option("--stall-after", options->stall_after,
                   "A process fault, for tests: after this many cycles the agent never answers again")
      ->check(whole_number_at_least(1));
  agent_app->add_option(
      "--slow-primitive", options->slow_primitive,
      "A process fault, for tests: N:MS, the first primitive after cycle N is sent MS ms late");
  agent_app->callback([options, &exit_code] { exit_code = run_agent(*options); });
}

}  // namespace interrap::cli
