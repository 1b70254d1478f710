// interrap mapf MAP SCEN --agents N [--threads T] [--out RESULT] [--summary-json FILE] [--svg FILE]
//              [--html FILE] [--lifelong --steps S [--seed K] | --random-instance K]
//
// A fleet of INTERRAP agents on a movingai grid (domains/warehouse/fleet.h, lifelong.h,
// docs/warehouse.md): the first N rows of the scenario are the agents; the result file is LaCAM3's
// format. With --lifelong the agents start there and serve tasks for S steps.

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
#include "warehouse/lifelong.h"
#include "warehouse/movingai.h"
#include "warehouse/replay_html.h"
#include "warehouse/replay_svg.h"
#include "warehouse/validator.h"
#include "warehouse/worker_pool.h"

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
  std::string html;
  bool lifelong = false;
  std::uint64_t steps = 0;
  std::uint64_t seed = 1;
  std::optional<std::uint64_t> random_instance;  ///< draw the agents from this seed, not the rows
};

std::string fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

// Writes `text` to `path`; false, with a message naming `what`, when it cannot.
bool write_file(const std::string& path, const std::string& text, const std::string& what) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) {
    std::cerr << "interrap mapf: error: cannot write the " << what << " '" << path << "'\n";
    return false;
  }
  return true;
}

// The title of a replay page: the map and scenario file names.
std::string replay_title(const MapfOptions& options, std::size_t agents) {
  auto base = [](const std::string& path) { return path.substr(path.find_last_of('/') + 1); };
  return base(options.map) + ", " + base(options.scen) + ", " + std::to_string(agents) + " agents" +
         (options.lifelong ? ", lifelong" : "");
}

int run_lifelong(const MapfOptions& options, const warehouse::GridMap& map,
                 const std::vector<warehouse::Cell>& starts) {
  warehouse::LifelongOptions lifelong;
  lifelong.threads = options.threads;
  lifelong.steps = options.steps;
  lifelong.seed = options.seed;
  lifelong.record_plan = !options.out.empty() || !options.svg.empty() || !options.html.empty();
  const warehouse::LifelongRun run = warehouse::run_lifelong(map, starts, lifelong);
  const auto& s = run.statistics;
  const double wall_ms = ms_since_start();
  if (!options.out.empty()) {
    // LaCAM3's format where it fits: the header, the starts and every step's cells; a lifelong run has
    // no goals, sum of costs or makespan (0), its figures follow as extra keys.
    warehouse::LacamResult result;
    result.agents = static_cast<int>(starts.size());
    result.map_file = options.map.substr(options.map.find_last_of('/') + 1);
    result.solver = "interrap-fleet-lifelong";
    result.solved = s.collisions == 0;
    result.comp_time_ms = wall_ms;
    result.starts = starts;
    result.solution = run.plan;
    result.extra = {{"steps", std::to_string(s.steps)},
                    {"seed", std::to_string(options.seed)},
                    {"tasks_finished", std::to_string(s.tasks_finished)},
                    {"throughput", fixed(s.throughput, 1)}};
    if (!write_file(options.out, warehouse::format_lacam_result(result), "result file")) return kExitUsage;
  }
  if (!options.svg.empty() && !write_file(options.svg, warehouse::replay_svg(map, {}, run.plan), "replay"))
    return kExitUsage;
  if (!options.html.empty() &&
      !write_file(options.html,
                  warehouse::replay_html(map, {}, run.plan, replay_title(options, starts.size())), "replay"))
    return kExitUsage;
  std::ostringstream table;
  table << "| figure | value |\n| --- | --- |\n"
        << "| agents | " << starts.size() << " on " << map.width << " x " << map.height << ", "
        << options.threads << (options.threads == 1 ? " thread" : " threads") << ", lifelong, seed "
        << options.seed << " |\n"
        << "| steps | " << s.steps << " |\n"
        << "| tasks | " << s.tasks_revealed << " revealed, " << s.tasks_awarded << " awarded, "
        << s.tasks_finished << " finished |\n"
        << "| throughput | " << fixed(s.throughput, 1) << " tasks per 1,000 steps |\n"
        << "| service | " << fixed(s.mean_service_steps, 1) << " steps from reveal to drop-off (mean) |\n"
        << "| collisions (world) | " << s.collisions << " |\n"
        << "| allocation | " << s.bids << " bids, " << s.sends << " sends, " << s.messages
        << " messages received |\n"
        << "| negotiation | " << s.pushes << " pushes, " << s.refusals << " refused, " << s.distance_fields
        << " distance fields |\n"
        << "| execution | " << s.bbc_cycles << " BBC cycles, " << s.moves << " moves |\n"
        << "| memory | resident " << s.rss_warm_kib << " KiB after the warm-up, " << s.rss_end_kib
        << " KiB at the end |\n"
        << "| time | allocation " << fixed(s.allocation_ms, 1) << " ms, negotiation "
        << fixed(s.negotiation_ms, 1) << " ms, execution " << fixed(s.execution_ms, 1)
        << " ms, process start to result " << fixed(ms_since_start(), 1) << " ms |\n";
  std::cout << table.str();
  if (!options.summary_json.empty()) {
    nlohmann::json j;
    j["map"] = options.map;
    j["scen"] = options.scen;
    j["mode"] = "lifelong";
    j["agents"] = starts.size();
    j["threads"] = options.threads;
    j["seed"] = options.seed;
    j["steps"] = s.steps;
    j["tasks_revealed"] = s.tasks_revealed;
    j["tasks_awarded"] = s.tasks_awarded;
    j["tasks_finished"] = s.tasks_finished;
    j["throughput_per_1000_steps"] = s.throughput;
    j["mean_service_steps"] = s.mean_service_steps;
    j["collisions"] = s.collisions;
    j["bids"] = s.bids;
    j["sends"] = s.sends;
    j["messages"] = s.messages;
    j["pushes"] = s.pushes;
    j["refusals"] = s.refusals;
    j["distance_fields"] = s.distance_fields;
    j["bbc_cycles"] = s.bbc_cycles;
    j["moves"] = s.moves;
    j["rss_warm_kib"] = s.rss_warm_kib;
    j["rss_end_kib"] = s.rss_end_kib;
    j["allocation_ms"] = s.allocation_ms;
    j["negotiation_ms"] = s.negotiation_ms;
    j["execution_ms"] = s.execution_ms;
    j["wall_ms"] = ms_since_start();
    if (!write_file(options.summary_json, j.dump(2) + "\n", "summary file")) return kExitUsage;
  }
  return s.collisions == 0 ? kExitOk : kExitGoalNotReached;
}

int run_mapf(const MapfOptions& options) {
  if (options.lifelong && options.steps == 0) {
    std::cerr << "interrap mapf: error: --lifelong needs --steps S, the time steps to run\n";
    return kExitUsage;
  }
  // The workers start while the files are read: a thread made just before the first phase may wait
  // a scheduler tick for a core (bench/mapf/README.md).
  warehouse::WorkerPool pool(options.lifelong ? 1 : options.threads);
  kb::Diagnostics diagnostics;
  std::optional<warehouse::GridMap> map = warehouse::load_map(options.map, diagnostics);
  std::optional<warehouse::Scenario> scen = warehouse::load_scen(options.scen, diagnostics);
  std::optional<std::vector<warehouse::ScenarioAgent>> agents;
  if (map && scen && options.lifelong && options.agents > scen->agents.size()) {
    // More agents than rows: a lifelong fleet starts on free cells drawn from the seed.
    std::vector<warehouse::Cell> starts;
    std::vector<warehouse::Cell> goals;
    const int n = options.agents > 1'000'000 ? 1'000'000 : static_cast<int>(options.agents);
    warehouse::random_instance(*map, n, options.seed, starts, goals);
    if (starts.size() < options.agents) {
      std::cerr << options.map << ":1:1: error: expected room for " << options.agents
                << " agents, the largest region of the map has " << starts.size() << " free cells\n";
      return kExitUsage;
    }
    return run_lifelong(options, *map, starts);
  }
  std::vector<warehouse::Cell> starts;
  std::vector<warehouse::Cell> goals;
  if (map && scen && options.random_instance) {
    // A fleet of the scenario's family but not its rows: starts and goals drawn from the seed. The
    // rows are still checked against the map (as many as asked for, or all), so that a wrong file
    // is not passed over in silence.
    if (!scen->agents.empty()) {
      const std::size_t rows = std::min<std::size_t>(scen->agents.size(), options.agents);
      if (!warehouse::select_agents(*scen, *map, static_cast<int>(rows), diagnostics)) {
        std::cerr << diagnostics.format();
        return kExitUsage;
      }
    }
    const int n = options.agents > 1'000'000 ? 1'000'000 : static_cast<int>(options.agents);
    warehouse::random_instance(*map, n, *options.random_instance, starts, goals);
    if (starts.size() < options.agents) {
      std::cerr << options.map << ":1:1: error: expected room for " << options.agents
                << " agents, the largest region of the map has " << starts.size() << " free cells\n";
      return kExitUsage;
    }
  } else {
    if (map && scen) {
      const int n = options.agents > 1'000'000 ? -1 : static_cast<int>(options.agents);
      agents = warehouse::select_agents(*scen, *map, n, diagnostics);
    }
    if (!map || !scen || !agents) {
      std::cerr << diagnostics.format();
      return kExitUsage;
    }
    if (options.lifelong) return run_lifelong(options, *map, warehouse::starts_of(*agents));
    starts = warehouse::starts_of(*agents);
    goals = warehouse::goals_of(*agents);
  }
  warehouse::FleetOptions fleet_options;
  fleet_options.threads = options.threads;
  fleet_options.pool = &pool;
  const warehouse::FleetRun run = warehouse::run_one_shot(*map, starts, goals, fleet_options);
  const warehouse::Validation validation = warehouse::validate(*map, starts, goals, run.plan, pool);
  const bool solved = run.solved && validation.valid();
  const double wall_ms = ms_since_start();

  if (!options.out.empty()) {
    warehouse::LacamResult result = warehouse::make_lacam_result(options.map, "interrap-fleet", starts, goals,
                                                                 run.plan, validation, wall_ms);
    result.solved = solved;
    if (!write_file(options.out, warehouse::format_lacam_result(result), "result file")) return kExitUsage;
  }
  const double result_ms = ms_since_start();
  if (!options.svg.empty() &&
      !write_file(options.svg, warehouse::replay_svg(*map, goals, run.plan), "replay"))
    return kExitUsage;
  if (!options.html.empty() &&
      !write_file(options.html,
                  warehouse::replay_html(*map, goals, run.plan, replay_title(options, starts.size())),
                  "replay"))
    return kExitUsage;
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
        << "| fallback (configuration search) | "
        << (s.fallback
                ? std::to_string(s.configurations) + " configurations, " +
                      std::to_string(s.steps_negotiated) + " step negotiations, " + std::to_string(s.pushes) +
                      " pushes, " + std::to_string(s.refusals) + " refused, " + std::to_string(s.swaps) +
                      " swaps; guide paths: " + std::to_string(s.guide_passes) + " passes, " +
                      std::to_string(s.guide_meetings) + " meetings left"
                : std::string("not needed"))
        << " |\n"
        << "| messages | " << s.announcements << " broadcasts, " << s.deliveries << " received |\n"
        << "| execution | " << s.bbc_cycles << " BBC cycles, " << s.moves << " moves, " << s.collisions
        << " collisions |\n"
        << "| time | negotiation " << fixed(s.negotiation_ms, 1) << " ms (guide paths "
        << fixed(s.guide_ms, 1) << " ms, configuration search " << fixed(s.search_ms, 1) << " ms), execution "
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
    j["fallback"] = s.fallback;
    j["configurations"] = s.configurations;
    j["step_negotiations"] = s.steps_negotiated;
    j["pushes"] = s.pushes;
    j["refusals"] = s.refusals;
    j["swaps"] = s.swaps;
    j["guide_passes"] = s.guide_passes;
    j["guide_meetings"] = s.guide_meetings;
    j["broadcasts"] = s.announcements;
    j["deliveries"] = s.deliveries;
    j["bbc_cycles"] = s.bbc_cycles;
    j["moves"] = s.moves;
    j["collisions"] = s.collisions;
    j["negotiation_ms"] = s.negotiation_ms;
    j["guide_ms"] = s.guide_ms;
    j["search_ms"] = s.search_ms;
    j["execution_ms"] = s.execution_ms;
    j["wall_ms"] = result_ms;
    if (!write_file(options.summary_json, j.dump(2) + "\n", "summary file")) return kExitUsage;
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
      "With --lifelong the agents serve tasks for --steps steps; the figure is tasks finished per 1,000 "
      "steps.\n"
      "Exit 0 when every agent reached its goal with no conflict (lifelong: no collision); 1 when not; 2 "
      "when\n"
      "a file cannot be read or has errors (printed as file:line:col: error: message) or an option is "
      "wrong.\n\n"
      "Examples:\n  interrap mapf warehouse-10-20-10-2-1.map warehouse-10-20-10-2-1-even-1.scen --agents 400 "
      "--threads 2 --out result.txt\n"
      "  interrap mapf warehouse-10-20-10-2-1.map warehouse-10-20-10-2-1-even-1.scen --agents 400 --lifelong "
      "--steps 10000 --seed 1\n"
      "  interrap mapf warehouse-10-20-10-2-1.map warehouse-10-20-10-2-1-even-1.scen --agents 1000 "
      "--random-instance 1");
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
  mapf->add_option("--html", options->html,
                   "Write an HTML replay page (self-contained): play/pause, step slider, speed");
  CLI::Option* lifelong = mapf->add_flag(
      "--lifelong", options->lifelong,
      "Lifelong mode: tasks (pick-up, drop-off) arrive over time and are allocated by contract net; "
      "needs --steps");
  // Without --lifelong they would mean nothing: an error, not a silent ignore.
  mapf->add_option("--steps", options->steps, "Lifelong mode: time steps to run")
      ->check(whole_number_at_least(1))
      ->needs(lifelong);
  mapf->add_option("--seed", options->seed,
                   "Lifelong mode: seed of the tasks (and of the starts beyond the "
                   "scenario's rows)")
      ->capture_default_str()
      ->needs(lifelong);
  mapf->add_option("--random-instance", options->random_instance,
                   "One-shot: draw the N agents' starts and goals from this seed over the map's largest "
                   "region instead of the scenario's rows (fleets larger than the file; the scenario is "
                   "still read and checked)")
      ->check(whole_number_at_least(0))
      ->excludes(lifelong);
  mapf->callback([options, &exit_code] { exit_code = run_mapf(*options); });
}

}  // namespace interrap::cli
