// interrap run --processes: the fleet in processes on this machine (docs/distribution.md). Starts a
// mosquitto broker on a free loopback port from the shipped configuration with a generated password
// per process, one `interrap agent` process per forklift and the `interrap world` process, which
// prints the summary; waits for the world, then for the agents, and stops the broker. With
// --process-fault broker:restart@N it stops the broker at the start of world step N and starts it again
// on the same port kBrokerDowntime later, in the middle of the run.

#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cli/broker_flags.h"
#include "cli/commands.h"
#include "cli/run_command.h"
#include "cooperation/mqtt/broker_process.h"
#include "domains/embedded.h"
#include "domains/remote/protocol.h"

namespace interrap::cli {
namespace {

namespace fs = std::filesystem;

// How long --process-fault broker:restart@N keeps the broker away: longer than the 1 s step deadline
// the test gives, so that a deadline that counted the outage would crash every agent.
constexpr std::chrono::seconds kBrokerDowntime{3};

// The world asks for the broker fault with SIGUSR1 (interrap world --signal-parent-at-step).
volatile std::sig_atomic_t broker_fault_due = 0;
extern "C" void on_broker_fault(int) {
  broker_fault_due = 1;
}

// A password of 32 hex digits (128 bits) from the system's random source.
std::string generate_password(std::random_device& random) {
  static const char digits[] = "0123456789abcdef";
  std::string p;
  for (int i = 0; i < 32; ++i)
    p += digits[random() % 16];
  return p;
}

// Starts this executable with `args`, the password in its environment; -1 when fork failed.
pid_t spawn(const std::string& self, const std::vector<std::string>& args, const std::string& password) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(self.c_str()));
  for (const std::string& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    setenv(kBrokerPasswordVariable, password.c_str(), 1);
    signal(SIGINT, SIG_DFL);
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// An agent process fault of --process-fault F:kill@N or F:stall@N, as the agent flag it becomes.
struct ProcessFault {
  std::string agent;
  std::string flag;
  std::string cycles;
};

// broker:restart@N is the world's fault (its agent is "broker", its flag --signal-parent-at-step).
std::optional<ProcessFault> parse_process_fault(const std::string& spec, const domains::Scenario& scenario,
                                                std::string& error) {
  const std::size_t colon = spec.find(':'), at = spec.find('@');
  error =
      "--process-fault: expected F:kill@N, F:stall@N (N cycles) or broker:restart@N (N a world step), "
      "N at least 1, found '" +
      spec + "'";
  if (colon == std::string::npos || at == std::string::npos || at < colon) return std::nullopt;
  ProcessFault f;
  f.agent = spec.substr(0, colon);
  const std::string kind = spec.substr(colon + 1, at - colon - 1);
  f.cycles = spec.substr(at + 1);
  if (f.cycles.empty() || f.cycles.size() > 12 ||
      f.cycles.find_first_not_of("0123456789") != std::string::npos || std::stoull(f.cycles) == 0)
    return std::nullopt;
  if (f.agent == "broker") {
    if (kind != "restart") return std::nullopt;
    f.flag = "--signal-parent-at-step";
    return f;
  }
  if (kind != "kill" && kind != "stall") return std::nullopt;
  f.flag = kind == "kill" ? "--kill-self-after" : "--stall-after";
  bool known = false;
  for (const auto& forklift : scenario.forklifts)
    known = known || forklift.id == f.agent;
  if (!known) {
    error = "--process-fault: the scenario has no forklift '" + f.agent + "'";
    return std::nullopt;
  }
  return f;
}

// Waits for `pid` at most `timeout`; its exit status, or nullopt when it still runs.
std::optional<int> wait_for(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) return -1;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

int run_in_processes(const RunCommandOptions& options) {
  // Every input is checked here first, so that a bad flag is one diagnostic, not one per process.
  std::unique_ptr<RunSetup> setup = prepare_run(options, "run");
  if (!setup) return kExitUsage;
  std::vector<ProcessFault> faults;
  for (const std::string& spec : options.process_faults) {
    std::string error;
    std::optional<ProcessFault> f = parse_process_fault(spec, setup->scenario, error);
    if (!f) {
      std::cerr << "interrap run: error: " << error << "\n";
      return kExitUsage;
    }
    faults.push_back(*f);
  }
  std::vector<std::string> agents;
  for (const auto& f : setup->scenario.forklifts) {
    if (f.id == domains::remote::kWorldName || !cooperation::MqttTransport::valid_agent_name(f.id)) {
      std::cerr << "interrap run: error: --processes: forklift '" << f.id
                << "' cannot be an MQTT user (1 to 64 of [A-Za-z0-9_-], not 'world')\n";
      return kExitUsage;
    }
    agents.push_back(f.id);
  }
  char self_path[4096];
  const ssize_t n = readlink("/proc/self/exe", self_path, sizeof self_path - 1);
  if (n <= 0) {
    std::cerr << "interrap run: error: --processes: cannot find this executable (/proc/self/exe)\n";
    return kExitUsage;
  }
  const std::string self(self_path, static_cast<std::size_t>(n));
  // The broker's configuration, passwords and database in a fresh directory of $TMPDIR (else /tmp), only
  // this user's (mkdtemp makes it 0700), removed at the end.
  const char* tmpdir = std::getenv("TMPDIR");
  std::string dir_template =
      (tmpdir != nullptr && *tmpdir != '\0' ? std::string(tmpdir) : std::string("/tmp")) +
      "/interrap-processes-XXXXXX";
  const std::string wanted = dir_template;  // mkdtemp changes the Xs even when it fails
  if (mkdtemp(dir_template.data()) == nullptr) {
    std::cerr << "interrap run: error: --processes: cannot make a directory '" << wanted
              << "': " << std::strerror(errno) << "\n";
    return kExitUsage;
  }
  const fs::path dir(dir_template);
  int exit_code = kExitUsage;
  {
    std::random_device random;
    cooperation::BrokerProcessOptions broker_options;
    for (const char* file : {"mosquitto.conf", "acl"}) {
      std::ofstream(dir / file) << domains::embedded_file(std::string("cooperation/mqtt/broker/") + file);
    }
    broker_options.config_template = dir / "mosquitto.conf";
    broker_options.acl = dir / "acl";
    broker_options.work_dir = dir / "broker";
    broker_options.users.emplace_back(std::string(domains::remote::kWorldName), generate_password(random));
    for (const std::string& a : agents)
      broker_options.users.emplace_back(a, generate_password(random));
    std::optional<cooperation::BrokerProcess> broker;
    try {
      broker.emplace(broker_options);
      broker->start();
    } catch (const cooperation::BrokerError& e) {
      std::cerr << "interrap run: error: --processes: cannot start the broker: " << e.what() << "\n";
      std::error_code ignored;
      fs::remove_all(dir, ignored);
      return kExitUsage;
    }
    const std::string url = "mqtt://127.0.0.1:" + std::to_string(broker->port());
    // Ctrl-C reaches every process of the group: the world ends its run and prints the summary.
    auto previous = std::signal(SIGINT, SIG_IGN);
    std::vector<pid_t> children;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      std::vector<std::string> args{"agent", "--id", agents[i], "--broker", url};
      for (const std::string& a : run_flags(options, false))
        args.push_back(a);
      for (const ProcessFault& f : faults) {
        if (f.agent != agents[i]) continue;
        args.push_back(f.flag);
        args.push_back(f.cycles);
      }
      children.push_back(spawn(self, args, broker_options.users[i + 1].second));
    }
    std::vector<std::string> args{"world", "--broker", url, "--step-deadline",
                                  std::to_string(options.step_deadline)};
    for (const std::string& a : run_flags(options, true))
      args.push_back(a);
    for (const ProcessFault& f : faults) {
      if (f.agent != "broker") continue;
      args.insert(args.end(), {f.flag, f.cycles});
    }
    // Not SA_RESTART: the signal interrupts the wait for the world below.
    struct sigaction fault_action {};
    fault_action.sa_handler = on_broker_fault;
    sigemptyset(&fault_action.sa_mask);
    struct sigaction previous_fault {};
    broker_fault_due = 0;
    sigaction(SIGUSR1, &fault_action, &previous_fault);
    const pid_t world = spawn(self, args, broker_options.users[0].second);
    int status = 0;
    while (world > 0 && waitpid(world, &status, 0) < 0 && errno == EINTR) {
      if (broker_fault_due == 0) continue;
      broker_fault_due = 0;
      // A clean stop: the broker saves the sessions and the queued QoS-1 copies, and loads them again.
      broker->stop();
      std::this_thread::sleep_for(kBrokerDowntime);
      try {
        broker->start();
      } catch (const cooperation::BrokerError& e) {
        std::cerr << "interrap run: error: --processes: cannot start the broker again: " << e.what() << "\n";
      }
    }
    sigaction(SIGUSR1, &previous_fault, nullptr);
    if (world > 0 && WIFEXITED(status)) {
      exit_code = WEXITSTATUS(status);
    } else {
      std::cerr << "interrap run: error: --processes: the world process "
                << (world > 0 ? "was killed by signal " + std::to_string(WTERMSIG(status)) : "did not start")
                << "\n";
    }
    // The world told the agents to finish; one that does not end soon (a stalled one) is ended.
    for (pid_t child : children) {
      if (child <= 0) continue;
      if (!wait_for(child, std::chrono::seconds(3))) {
        kill(child, SIGKILL);
        wait_for(child, std::chrono::seconds(10));
      }
    }
    std::signal(SIGINT, previous);
    broker->stop();
  }
  std::error_code ignored;
  fs::remove_all(dir, ignored);
  return exit_code;
}

}  // namespace interrap::cli
