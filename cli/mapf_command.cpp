// interrap mapf MAP SCEN --agents N [--threads T] [--out RESULT] [--summary-json FILE] [--svg FILE]
//
// A fleet of INTERRAP agents on a movingai grid (domains/warehouse/fleet.h, docs/warehouse.md): the
// first N rows of the scenario are the agents; the result file is LaCAM3's format.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli/checks.h"
#include "cli/commands.h"
#include "warehouse/fleet.h"
#include "warehouse/lacam_result.h"
#include "warehouse/movingai.h"
#include "warehouse/replay_svg.h"
#include "warehouse/validator.h"

namespace interrap::cli {
namespace {

// Wall time counts from here, the process's static initialisation, as LaCAM3's figures do.
const std::chrono::steady_clock::time_point kProcessStart = std::chrono::steady_clock::now();

double ms_since_start() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - kProcessStart).count();
}

struct MapfOptions {
  std::string map;
  std::string scen;
  std::uint64_t agents = 0;
  unsigned threads = 1;
  std::string out;
  std::string summary_json;
  std::string svg;
  bool lifelong = false;
  std::uint64_t steps = 0;
  std::uint64_t seed = 0;
};

std::string fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

int run_mapf(const MapfOptions& options) {
  if (options.lifelong) {
    std::cerr << "interrap mapf: error: --lifelong is not built yet; only the one-shot mode runs "
                 "(docs/warehouse.md)\n";
    return kExitUsage;
  }
  kb::Diagnostics diagnostics;
  std::optional<warehouse::GridMap> map = warehouse::load_map(options.map, diagnostics);
  std::optional<warehouse::Scenario> scen = warehouse::load_scen(options.scen, diagnostics);
  std::optional<std::vector<warehouse::ScenarioAgent>> agents;
  if (map && scen) {
    const int n = options.agents > 1'000'000 ? -1 : static_cast<int>(options.agents);
    agents = warehouse::select_agents(*scen, *map, n, diagnostics);
  }
  if (!map || !scen || !agents) {
    std::cerr << diagnostics.format();
    return kExitUsage;
  }
  const std::vector<warehouse::Cell> starts = warehouse::starts_of(*agents);
  const std::vector<warehouse::Cell> goals = warehouse::goals_of(*agents);
  warehouse::FleetOptions fleet_options;
  fleet_options.threads = options.threads;
  const warehouse::FleetRun run = warehouse::run_one_shot(*map, starts, goals, fleet_options);
  const warehouse::Validation validation = warehouse::validate(*map, starts, goals, run.plan);
  const bool solved = run.solved && validation.valid();
  const double wall_ms = ms_since_start();

  if (!options.out.empty()) {
    warehouse::LacamResult result = warehouse::make_lacam_result(options.map, "interrap-fleet", starts, goals,
                                                                 run.plan, validation, wall_ms);
    result.solved = solved;
    std::ofstream out(options.out, std::ios::binary);
    out << warehouse::format_lacam_result(result);
    if (!out) {
      std::cerr << "interrap mapf: error: cannot write the result file '" << options.out << "'\n";
      return kExitUsage;
    }
  }
  const double result_ms = ms_since_start();
  if (!options.svg.empty()) {
    std::ofstream out(options.svg, std::ios::binary);
    out << warehouse::replay_svg(*map, goals, run.plan);
    if (!out) {
      std::cerr << "interrap mapf: error: cannot write the replay '" << options.svg << "'\n";
      return kExitUsage;
    }
  }
  const auto& s = run.statistics;
  const double ratio = validation.sum_of_costs_lb > 0
                           ? static_cast<double>(validation.sum_of_costs) / validation.sum_of_costs_lb
                           : 1.0;
  std::ostringstream table;
  table << "| figure | value |\n| --- | --- |\n"
        << "| agents | " << starts.size() << " on " << map->width << " x " << map->height << ", "
        << options.threads << (options.threads == 1 ? " thread" : " threads") << " |\n"
        << "| solved | "
        << (solved ? "yes" : "no: " + (run.failure.empty() ? "the validator found violations" : run.failure))
        << " |\n"
        << "| sum of costs | " << validation.sum_of_costs << " (lower bound " << validation.sum_of_costs_lb
        << ", " << fixed(ratio, 3) << "x) |\n"
        << "| makespan | " << validation.makespan << " (lower bound " << validation.makespan_lb << ") |\n"
        << "| conflicts (validator) | " << validation.violation_count << " |\n"
        << "| negotiation | " << s.rounds << " rounds, " << s.restarts << " restarts, " << s.replans
        << " routes planned (" << s.failed_plans << " failed), " << s.expansions << " states expanded |\n"
        << "| messages | " << s.announcements << " broadcasts, " << s.deliveries << " received |\n"
        << "| execution | " << s.bbc_cycles << " BBC cycles, " << s.moves << " moves, " << s.collisions
        << " collisions |\n"
        << "| time | negotiation " << fixed(s.negotiation_ms, 1) << " ms, execution "
        << fixed(s.execution_ms, 1) << " ms, process start to result " << fixed(result_ms, 1) << " ms |\n";
  std::cout << table.str();
  for (const std::string& v : validation.violations)
    std::cerr << "interrap mapf: violation: " << v << "\n";

  if (!options.summary_json.empty()) {
    nlohmann::json j;
    j["map"] = options.map;
    j["scen"] = options.scen;
    j["agents"] = starts.size();
    j["threads"] = options.threads;
    j["solved"] = solved;
    j["failure"] = run.failure;
    j["soc"] = validation.sum_of_costs;
    j["soc_lb"] = validation.sum_of_costs_lb;
    j["makespan"] = validation.makespan;
    j["makespan_lb"] = validation.makespan_lb;
    j["conflicts"] = validation.violation_count;
    j["rounds"] = s.rounds;
    j["restarts"] = s.restarts;
    j["replans"] = s.replans;
    j["failed_plans"] = s.failed_plans;
    j["expansions"] = s.expansions;
    j["broadcasts"] = s.announcements;
    j["deliveries"] = s.deliveries;
    j["bbc_cycles"] = s.bbc_cycles;
    j["moves"] = s.moves;
    j["collisions"] = s.collisions;
    j["negotiation_ms"] = s.negotiation_ms;
    j["execution_ms"] = s.execution_ms;
    j["wall_ms"] = result_ms;
    std::ofstream out(options.summary_json, std::ios::binary);
    out << j.dump(2) << "\n";
    if (!out) {
      std::cerr << "interrap mapf: error: cannot write the summary file '" << options.summary_json << "'\n";
      return kExitUsage;
    }
  }
  return solved ? kExitOk : kExitGoalNotReached;
}

}  // namespace

void add_mapf_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<MapfOptions>();
  CLI::App* mapf = app.add_subcommand(
      "mapf", "Run a fleet of INTERRAP agents on a movingai map and scenario (multi-agent path finding)");
  mapf->footer(
      "Prints a summary table; --out writes LaCAM3's result file (mapf-visualizer replays it).\n"
      "Exit 0 when every agent reached its goal with no conflict; 1 when not; 2 when a file cannot be\n"
      "read or has errors (printed as file:line:col: error: message) or an option is wrong.\n\n"
      "Example:\n  interrap mapf warehouse-10-20-10-2-1.map warehouse-10-20-10-2-1-even-1.scen --agents 400 "
      "--threads 2 --out result.txt");
  mapf->add_option("map", options->map, "The movingai map (.map)")->required();
  mapf->add_option("scen", options->scen, "The movingai scenario (.scen); its first N rows are the agents")
      ->required();
  mapf->add_option("--agents", options->agents, "How many agents: the first N rows of the scenario")
      ->required()
      ->check(whole_number_at_least(1));
  mapf->add_option("--threads", options->threads, "Worker threads (results are the same for any number)")
      ->check(CLI::Range(1u, 256u))
      ->capture_default_str();
  mapf->add_option("--out", options->out, "Write the result in LaCAM3's format");
  mapf->add_option("--summary-json", options->summary_json, "Write the summary as JSON");
  mapf->add_option("--svg", options->svg, "Write an SVG replay (plays in a browser), 0.1 s a time step");
  CLI::Option* lifelong = mapf->add_flag("--lifelong", options->lifelong,
                                         "Lifelong mode: tasks arrive over time (not built yet)");
  // Without --lifelong they would mean nothing: an error, not a silent ignore.
  mapf->add_option("--steps", options->steps, "Lifelong mode: time steps to run")
      ->check(whole_number_at_least(1))
      ->needs(lifelong);
  mapf->add_option("--seed", options->seed, "Lifelong mode: seed of the tasks")->needs(lifelong);
  mapf->callback([options, &exit_code] { exit_code = run_mapf(*options); });
}

}  // namespace interrap::cli
