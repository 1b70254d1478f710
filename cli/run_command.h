#pragma once
// What `interrap run`, `interrap world` and `interrap agent` share: their flags, the run they set up
// from them, and the run with its outputs (summary, trace, pictures).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "domains/bounded_trace.h"
#include "domains/forks/forks_agent.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "reactor/pattern_library.h"

namespace interrap::cli {

struct RunCommandOptions {
  std::string scenario;
  std::string world = "grid";
  std::string agents = "cooperative";
  std::vector<std::string> faults;
  std::vector<std::string> patterns;
  std::string params;
  std::string selection;  // --selection static|dynamic; empty: the tuned file beside the scenario decides
  std::optional<std::uint64_t> steps;
  std::optional<std::uint64_t> seed;
  std::string trace;
  std::uint64_t max_trace_bytes = domains::kDefaultMaxTraceBytes;
  std::string summary_json;
  bool quiet = false;
  std::string svg;   // --svg: the dock at the end, with every robot's path
  std::string html;  // --html: the replay page
  std::optional<std::uint64_t> record_every;
  std::size_t collect_terms_after = domains::RunOptions{}.collect_terms_after;  // 0: never
  std::optional<unsigned> threads;  // --threads N: the synchronous step on N threads; none: sequential
  // The fleet in processes (docs/distribution.md).
  bool processes = false;                   // run --processes
  std::vector<std::string> process_faults;  // run --process-fault F:kill@N, F:stall@N
  std::string broker;                       // world, agent: --broker URL
  std::string id;                           // agent: --id F
  double step_deadline = 10.0;              // world: seconds an agent may take over a cycle
  double connect_timeout = 30.0;            // world: seconds to wait for every agent to come up
};

/// The flags of a run's agents and world (scenario, --world, --agents, --seed, ...). `outputs`: also the
/// flags of what a run writes (--trace, --summary-json, --svg, ...), which an agent process has not.
void add_run_flags(CLI::App& app, RunCommandOptions& options, bool outputs);

/// The flags that give `options` again, for a child process (`interrap world`, `interrap agent`).
std::vector<std::string> run_flags(const RunCommandOptions& options, bool outputs);

/// A run as its flags set it up: the scenario, the libraries, the RunOptions the agents and the world
/// are made with (without trace, observer or hosts).
struct RunSetup {
  domains::Scenario scenario;
  domains::WorldKind world = domains::WorldKind::grid;
  reactor::PatternLibrary library;
  std::optional<domains::ForksPlanLibrary> plans;
  domains::RunOptions run_options;
  std::string selection;  ///< RunSummary::selection
};

/// Reads and checks what the flags name; prints the diagnostics and returns null on an error (exit 2).
std::unique_ptr<RunSetup> prepare_run(const RunCommandOptions& options, const char* command);

/// Where a run's agents live when not in this process (`interrap world`): made once the trace exists.
class AgentHosting {
 public:
  virtual ~AgentHosting() = default;
  /// The hosts of the agents (RunOptions::hosts).
  virtual domains::AgentHostFactory hosts() = 0;
  /// Before the first step, once the simulation has made the hosts; false: the run cannot start.
  virtual bool start() = 0;
  /// After the last step.
  virtual void finish() = 0;
};
using AgentHostingFactory = std::function<std::unique_ptr<AgentHosting>(reactor::TraceSink* trace)>;

/// Runs the simulation with the outputs the flags ask for and prints the summary; returns the exit code.
/// With `hosting`, the agents run where it says.
int run_simulation(const RunCommandOptions& options, const AgentHostingFactory& hosting = {});

/// `interrap run --processes`: a broker, the world and one process per agent (cli/processes_command.cpp).
int run_in_processes(const RunCommandOptions& options);

}  // namespace interrap::cli
