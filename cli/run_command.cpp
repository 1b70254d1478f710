// interrap run [SCENARIO] [--world grid|khepera] [--agents reactive|local] [--steps N] [--seed S]
//              [--trace FILE] [--max-trace-bytes N] [--summary-json FILE] [--svg FILE] [--html FILE]
//              [--record-every K] [--collect-terms-after N] [--threads N]

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cli/checks.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/render.h"
#include "cli/run_command.h"
#include "domains/bounded_trace.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "reactor/pattern_library.h"

namespace interrap::cli {
namespace {

std::atomic<bool> stop_requested{false};

extern "C" void on_interrupt(int) {
  stop_requested.store(true);
}

// The summary as a table of two aligned columns (it reads as markdown too), then the failed orders.
// The tuned selection parameters shipped beside a scenario for a world: SCENARIO-STEM.WORLD.params.yaml
// in the scenario's folder (interrap tune -o wrote it); empty when there is none or no scenario file.
std::string tuned_params_beside(const std::string& scenario, domains::WorldKind world) {
  if (scenario.empty()) return {};
  std::filesystem::path p(scenario);
  p.replace_filename(p.stem().string() + "." + std::string(domains::to_string(world)) + ".params.yaml");
  std::error_code error;
  return std::filesystem::is_regular_file(p, error) ? p.string() : std::string();
}

void print_summary(const domains::RunSummary& s, std::ostream& out) {
  char text[256];
  std::vector<std::pair<std::string, std::string>> rows;
  rows.reserve(10);  // also keeps GCC 12 from a false -Warray-bounds on the first emplace_back
  rows.emplace_back("scenario", s.scenario + " (" + std::string(to_string(s.world)) + " world)" +
                                    (s.interrupted ? ", interrupted" : ""));
  std::string orders = std::to_string(s.orders_total) + " total, " + std::to_string(s.orders_done) +
                       " done, " + std::to_string(s.orders_failed) + " failed";
  if (s.orders_impossible > 0 || s.orders_lost_to_faults > 0) {
    std::string of;
    if (s.orders_impossible > 0) of = std::to_string(s.orders_impossible) + " of them no fleet could do";
    if (s.orders_lost_to_faults > 0)
      of += (of.empty() ? "" : ", ") + std::to_string(s.orders_lost_to_faults) +
            (of.empty() ? " of them" : "") + " no fleet could have done after the faults";
    orders += " (" + of + ")";
  }
  rows.emplace_back("orders", orders);
  if (!s.selection.empty()) rows.emplace_back("selection", s.selection);
  double order_seconds = 0.0;
  std::size_t done = 0;
  for (const auto& o : s.orders) {
    if (o.state != domains::OrderState::done) continue;
    order_seconds += o.finished - o.released;
    ++done;
  }
  if (done > 0) {
    std::snprintf(text, sizeof text, "%.1f s (finished - released, over %zu done order%s)",
                  order_seconds / static_cast<double>(done), done, done == 1 ? "" : "s");
    rows.emplace_back("mean order time", text);
  } else {
    rows.emplace_back("mean order time", "- (no order done)");
  }
  rows.emplace_back("collisions",
                    std::to_string(s.collisions) +
                        (s.world == domains::WorldKind::grid ? " (blocked moves)" : " (contacts)"));
  {
    // Who caused the contacts, the largest shares first (ties in scenario order).
    std::vector<std::size_t> order(s.robot_collisions.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return s.robot_collisions[a].caused > s.robot_collisions[b].caused;
    });
    std::string shares;
    for (std::size_t i : order) {
      if (s.robot_collisions[i].caused == 0) continue;
      std::snprintf(text, sizeof text, "%s%s %.0f%%", shares.empty() ? "" : ", ",
                    s.robot_collisions[i].id.c_str(), 100.0 * s.collision_share(i));
      shares += text;
    }
    if (!shares.empty()) rows.emplace_back("collision share", shares);
  }
  if (!s.motion_query_seconds.empty()) {
    double replans = 0;
    for (const auto& [name, value] : s.counters) {
      if (name == "motion_replans") replans = value;
    }
    std::snprintf(text, sizeof text, "%zu queries, median %.3f ms, 95th percentile %.3f ms, %.0f replans",
                  s.motion_query_seconds.size(), s.motion_query_quantile(0.5) * 1e3,
                  s.motion_query_quantile(0.95) * 1e3, replans);
    rows.emplace_back("motion (OMPL)", text);
  }
  std::snprintf(text, sizeof text, "%.1f s (%llu steps)", s.sim_seconds,
                static_cast<unsigned long long>(s.steps));
  rows.emplace_back("sim time", text);
  std::snprintf(text, sizeof text, "%.3f s", s.wall_seconds);
  rows.emplace_back("wall time", text);
  if (s.term_collections > 0 || s.term_collections_skipped > 0) {
    std::snprintf(text, sizeof text, "%llu collections freed %llu compound terms in %.1f ms",
                  static_cast<unsigned long long>(s.term_collections),
                  static_cast<unsigned long long>(s.terms_freed), s.term_collection_seconds * 1e3);
    std::string collector = text;
    if (s.term_collections_skipped > 0)
      collector += ", " + std::to_string(s.term_collections_skipped) + " skipped";
    rows.emplace_back("term collector", collector);
  }
  std::snprintf(text, sizeof text, "%llu (%.0f per second)", static_cast<unsigned long long>(s.bbc_cycles),
                s.cycles_per_second());
  rows.emplace_back("BBC cycles", text);
  rows.emplace_back("messages", std::to_string(s.messages) + " delivered, " +
                                    std::to_string(s.undeliverable_messages) + " undeliverable");
  // The layers' counters (their --summary-json names in docs/cli.md), a row per group so that the
  // table stays readable: the execution paths, the deadlocks and joint plans, the contract net, the
  // planner; any other counter by its own name in a last row.
  struct Shown {
    std::string_view counter, label;
  };
  static const std::pair<const char*, std::vector<Shown>> kCounterRows[] = {
      {"paths",
       {{"paths.reactive", "reactive"},
        {"paths.local_planning", "local planning"},
        {"paths.cooperative_planning", "cooperative planning"}}},
      {"deadlocks",
       {{"deadlocks", "found"},
        {"deadlocks_observed", "observed"},
        {"deadlocks_unresolved", "unresolved"},
        {"deadlocks_given_up", "given up"},
        {"probes", "probes"},
        {"forklifts_presumed_crashed_by_forklifts", "forklifts presumed crashed"}}},
      {"joint plans",
       {{"joint_plans", "made"},
        {"joint_plans_carried_out", "carried out"},
        {"joint_plans_refused", "refused"},
        {"joint_plans_failed", "failed"}}},
      {"contract net",
       {{"awards", "awards"},
        {"cc_bids", "bids"},
        {"cc_refusals", "refusals"},
        {"cc_messages", "messages"},
        {"cc_dropped", "dropped"},
        {"cc_anomalies", "anomalies"},
        {"cc_malformed", "malformed"},
        {"forklifts_presumed_crashed", "presumed crashed"}}},
      {"planning",
       {{"plans", "plans"},
        {"replans", "replans"},
        {"goals_failed", "goals failed"},
        {"planning_seconds", "seconds"}}},
      {"motion",
       {{"motion_queries", "queries"}, {"motion_replans", "replans"}, {"motion_fallbacks", "field routes"}}},
  };
  auto counter_text = [&text](std::string_view label, const std::string& name, double value) {
    std::snprintf(text, sizeof text, name == "planning_seconds" ? "%.*s %.3f" : "%.*s %.0f",
                  static_cast<int>(label.size()), label.data(), value);
    return std::string(text);
  };
  std::vector<bool> shown(s.counters.size(), false);
  for (const auto& [row, names] : kCounterRows) {
    std::string value;
    for (const Shown& wanted : names) {
      for (std::size_t i = 0; i < s.counters.size(); ++i) {
        if (shown[i] || s.counters[i].first != wanted.counter) continue;
        shown[i] = true;
        value += (value.empty() ? "" : ", ") +
                 counter_text(wanted.label, s.counters[i].first, s.counters[i].second);
      }
    }
    if (!value.empty()) rows.emplace_back(row, value);
  }
  std::string others;
  for (std::size_t i = 0; i < s.counters.size(); ++i) {
    if (!shown[i])
      others += (others.empty() ? "" : ", ") +
                counter_text(s.counters[i].first, s.counters[i].first, s.counters[i].second);
  }
  if (!others.empty()) rows.emplace_back("counters", others);
  auto print_table = [&out](const std::string& left, const std::string& right,
                            const std::vector<std::pair<std::string, std::string>>& table) {
    std::size_t a = left.size(), b = right.size();
    for (const auto& [key, value] : table) {
      a = std::max(a, key.size());
      b = std::max(b, value.size());
    }
    auto row = [&](const std::string& key, const std::string& value) {
      out << "| " << key << std::string(a - key.size(), ' ') << " | " << value
          << std::string(b - value.size(), ' ') << " |\n";
    };
    row(left, right);
    out << "|" << std::string(a + 2, '-') << "|" << std::string(b + 2, '-') << "|\n";
    for (const auto& [key, value] : table)
      row(key, value);
  };
  print_table("figure", "value", rows);
  std::vector<std::pair<std::string, std::string>> failed;
  for (const auto& o : s.orders)
    if (o.state == domains::OrderState::failed) failed.emplace_back(o.id, o.reason);
  if (!failed.empty()) {
    out << "\n";
    print_table("failed order", "reason", failed);
  }
}

// Opens an output file of a flag before the run, so a bad path is reported before minutes of simulation.
bool open_output(std::ofstream& file, const std::string& path, const char* flag) {
  file.open(path, std::ios::binary);
  if (!file) {
    std::cerr << "interrap: error: " << flag << ": cannot write '" << path << "'\n";
    return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<RunSetup> prepare_run(const RunCommandOptions& options, const char* command) {
  kb::Diagnostics diagnostics;
  std::optional<domains::Scenario> scenario;
  if (options.scenario.empty()) {
    scenario = domains::parse_scenario(domains::default_scenario_text(),
                                       "domains/forks/scenarios/default.yaml", diagnostics);
  } else {
    scenario = domains::load_scenario(options.scenario, diagnostics);
  }
  if (!scenario) {
    std::cerr << diagnostics.format();
    return nullptr;
  }
  std::vector<domains::Fault> faults;
  for (const std::string& spec : options.faults) {
    std::string error;
    std::optional<domains::Fault> f = domains::parse_fault_option(spec, *scenario, error);
    if (!f) {
      std::cerr << "interrap " << command << ": error: " << error << "\n";
      return nullptr;
    }
    faults.push_back(std::move(*f));
  }
  const domains::WorldKind world =
      options.world == "khepera" ? domains::WorldKind::khepera : domains::WorldKind::grid;
  const bool planned = options.agents != "reactive";
  auto setup = std::make_unique<RunSetup>();
  setup->world = world;
  reactor::PatternLibrary& library = setup->library;
  if (!domains::load_forklift_library(world, library, diagnostics, planned, options.patterns)) {
    std::cerr << diagnostics.format();
    return nullptr;
  }
  std::optional<domains::ForksPlanLibrary>& plans = setup->plans;
  if (planned) {
    plans = domains::ForksPlanLibrary::load(diagnostics);
    if (!plans) {
      std::cerr << diagnostics.format();
      return nullptr;
    }
  }
  if (options.seed) scenario->seed = *options.seed;
  domains::RunOptions& run_options = setup->run_options;
  run_options.world = world;
  run_options.collect_terms_after = options.collect_terms_after;
  run_options.agent_threads = options.threads.value_or(0);
  run_options.steps = options.steps;
  run_options.faults = std::move(faults);
  // The tuned priorities: --params FILE, else the file shipped beside the scenario for this world
  // (tuned_params_beside). Dynamic selection is the default where such a file exists and was tuned
  // for the run's agent type (its `agents:` list; a file without one is for every type).
  if (options.selection == "static" && !options.params.empty()) {
    std::cerr << "error: --params sets dynamic priorities; it cannot go with --selection static\n";
    return nullptr;
  }
  std::string params = options.params;
  if (params.empty() && options.selection != "static") params = tuned_params_beside(options.scenario, world);
  auto prototype = std::make_shared<reactor::DynamicPrioritySelection>();
  std::vector<std::string> tuned_for;
  if (!params.empty() && !read_selection_params(params, *prototype, diagnostics, &tuned_for)) {
    std::cerr << diagnostics.format();
    return nullptr;
  }
  const bool for_these_agents =
      tuned_for.empty() || std::find(tuned_for.begin(), tuned_for.end(), options.agents) != tuned_for.end();
  const bool dynamic = options.selection == "dynamic" || (options.selection.empty() && !params.empty() &&
                                                          (!options.params.empty() || for_these_agents));
  // Why a file that was found is not used, or is used for agents it was not tuned for.
  std::string tuned_for_text;
  for (const std::string& a : tuned_for)
    tuned_for_text += (tuned_for_text.empty() ? "" : ", ") + a;
  std::string static_note;
  if (!dynamic && !params.empty()) static_note = " (" + params + " is for " + tuned_for_text + " agents)";
  if (dynamic && !params.empty() && !for_these_agents && std::string_view(command) != "agent")
    std::cerr << "warning: " << params << " was tuned for " << tuned_for_text << " agents, not "
              << options.agents << "\n";
  if (!dynamic) params.clear();
  if (dynamic) {
    // Every agent selects with dynamic priorities: tuned ones when there is a file, else the defaults.
    run_options.selection = [prototype]() -> std::unique_ptr<reactor::SelectionStrategy> {
      auto s = std::make_unique<reactor::DynamicPrioritySelection>();
      for (const auto& p : prototype->parameters())
        s->set_parameter(p.name, p.value);
      return s;
    };
  }
  // Cooperative agents have a CC over their PBC, which the dock's contract net talks to.
  const bool cooperative = options.agents == "cooperative";
  if (plans)
    run_options.layers =
        cooperative ? domains::forks_cooperative_layers(*plans) : domains::forks_planning_layers(*plans);
  if (cooperative) run_options.allocation = domains::contract_net_allocation();
  setup->selection =
      dynamic ? "dynamic" + (params.empty() ? std::string(" (default parameters)") : " (" + params + ")")
              : "static" + static_note;
  setup->scenario = std::move(*scenario);
  return setup;
}

int run_simulation(const RunCommandOptions& options, const AgentHostingFactory& hosting) {
  // Ctrl-C asks the run to stop from the first moment: one that comes while the scenario, patterns and
  // plans load stops the run before its first step, with its summary, rather than killing the process
  // (under a sanitizer the loading alone can take seconds). The previous handler is back on every path.
  stop_requested.store(false);
  struct InterruptHandler {
    void (*previous)(int) = std::signal(SIGINT, on_interrupt);
    ~InterruptHandler() { std::signal(SIGINT, previous); }
  } interrupt_handler;
  std::unique_ptr<RunSetup> setup = prepare_run(options, hosting ? "world" : "run");
  if (!setup) return kExitUsage;
  const domains::Scenario* scenario = &setup->scenario;
  const domains::WorldKind world = setup->world;
  std::ofstream trace_file;
  std::unique_ptr<domains::BoundedTraceSink> trace;
  if (!options.trace.empty()) {
    trace_file.open(options.trace, std::ios::binary);
    if (!trace_file) {
      std::cerr << "interrap: error: cannot write the trace file '" << options.trace << "'\n";
      return kExitUsage;
    }
    trace = std::make_unique<domains::BoundedTraceSink>(trace_file, options.max_trace_bytes);
  }
  std::ofstream svg_file, html_file;
  if (!options.svg.empty() && !open_output(svg_file, options.svg, "--svg")) return kExitUsage;
  if (!options.html.empty() && !open_output(html_file, options.html, "--html")) return kExitUsage;
  // The progress bar, the picture and the replay watch the run through the observer. The bar is drawn
  // only on a terminal: a redirected stderr gets no carriage returns.
  const bool show_progress = !options.quiet && isatty(STDERR_FILENO) == 1;
  const bool recording = svg_file.is_open() || html_file.is_open();
  const std::uint64_t record_every = options.record_every.value_or(default_record_every(world));
  ProgressBar progress(std::cerr, scenario->time_limit, options.steps);
  SnapshotRecorder recorder(record_every);
  const auto started = std::chrono::steady_clock::now();
  domains::RunOptions& run_options = setup->run_options;
  if (show_progress || recording) {
    run_options.observer = [&](const domains::StepSnapshot& snapshot) {
      if (recording) recorder.record(snapshot);
      if (show_progress)
        progress.update(snapshot,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    };
  }
  run_options.trace = trace.get();
  run_options.stop = &stop_requested;
  std::unique_ptr<AgentHosting> hosted;
  if (hosting) {
    hosted = hosting(trace.get());
    if (!hosted) return kExitUsage;
    run_options.hosts = hosted->hosts();
  }
  domains::Simulation simulation(*scenario, setup->library, run_options);
  if (hosted && !hosted->start()) return kExitUsage;
  domains::RunSummary summary = simulation.run();
  if (hosted) hosted->finish();
  summary.selection = setup->selection;
  progress.finish();
  if (recording) {
    const std::vector<domains::StepSnapshot> snapshots = recorder.take();
    if (svg_file.is_open()) {
      svg_file << render_svg(*scenario, snapshots);
      svg_file.close();
      if (!svg_file) {
        std::cerr << "interrap: error: --svg: cannot write '" << options.svg << "'\n";
        return kExitUsage;
      }
    }
    if (html_file.is_open()) {
      html_file << render_html(*scenario, world, snapshots, record_every);
      html_file.close();
      if (!html_file) {
        std::cerr << "interrap: error: --html: cannot write '" << options.html << "'\n";
        return kExitUsage;
      }
    }
  }
  if (!options.quiet) print_summary(summary, std::cout);
  if (trace && trace->truncated()) {
    std::cerr << "interrap: warning: the trace '" << options.trace << "' reached --max-trace-bytes ("
              << options.max_trace_bytes << " bytes) after " << trace->records() << " records; "
              << trace->dropped() << " later records were not written, and its last line says so\n";
  }
  if (!options.summary_json.empty()) {
    std::ofstream out(options.summary_json, std::ios::binary);
    if (!out) {
      std::cerr << "interrap: error: cannot write the summary file '" << options.summary_json << "'\n";
      return kExitUsage;
    }
    out << summary.to_json() << "\n";
  }
  return summary.orders_done == summary.orders_total ? kExitOk : kExitGoalNotReached;
}

void add_run_flags(CLI::App& app, RunCommandOptions& options_, bool outputs) {
  CLI::App* run_app = &app;
  RunCommandOptions* options = &options_;
  run_app->add_option("scenario", options->scenario, "Scenario file (YAML)");
  run_app->add_option("--world", options->world, "The world the agents act in")
      ->check(CLI::IsMember({"grid", "khepera"}))
      ->capture_default_str();
  run_app
      ->add_option("--agents", options->agents,
                   "The agents' layers: reactive (BBC only), local (BBC and PBC: orders are planned) or "
                   "cooperative (BBC, PBC and CC: orders are allocated by contract net)")
      ->check(CLI::IsMember(kAgentTypes))
      ->capture_default_str();
  run_app->add_option("--fault", options->faults,
                      "Inject a fault (repeatable), as in a scenario's faults: section: crash:f2@120, "
                      "wheel:f1:left@60, sensor-dead:f3:2@0, sensor-noise:f3:0:300@10, drop:0.1, "
                      "drop:0.5@20..60, delay:2.5, truck:t2@300 (docs/scenario.md)");
  run_app->add_option(
      "--patterns", options->patterns,
      "Add the patterns of this file to the forklifts' library (repeatable); they are checked "
      "with it");
  run_app->add_option("--params", options->params,
                      "Select patterns with dynamic priorities set from this file (interrap tune -o)");
  run_app
      ->add_option("--selection", options->selection,
                   "Pattern selection: static (Maslow classes) or dynamic (degree of satisfaction). "
                   "Default: dynamic with the tuned parameters shipped beside the scenario "
                   "(SCENARIO.WORLD.params.yaml) when there are any for these agents (its agents: "
                   "list), else static")
      ->check(CLI::IsMember({"static", "dynamic"}));
  run_app->add_option("--steps", options->steps, "Stop after this many world steps")
      ->check(whole_number_at_least(1));
  run_app->add_option("--seed", options->seed, "Seed for the world's noise (overrides the scenario's)");
  run_app
      ->add_option("--collect-terms-after", options->collect_terms_after,
                   "Collect the compound terms nothing holds after a step once this many were made "
                   "since the last collection (0: never)")
      ->check(whole_number_at_least(0))
      ->capture_default_str();
  run_app
      ->add_option("--threads", options->threads,
                   "Take the synchronous step, the agents' cycles on N threads: every agent perceives "
                   "and decides on the same world, and the world does their actions in agent order "
                   "after every cycle; the result is the same for any N (default: the sequential "
                   "step, agent after agent, each seeing the moves before it)")
      ->check(whole_number_in(1, 256));
  if (!outputs) return;
  run_app->add_option("--trace", options->trace, "Write the BBC trace, one JSON line per agent cycle");
  run_app
      ->add_option("--max-trace-bytes", options->max_trace_bytes,
                   "Largest trace file in bytes: past it the trace ends with a notice line and a warning "
                   "(default 1 GiB, at least 1024)")
      ->check(CLI::Range(domains::kMinMaxTraceBytes, std::numeric_limits<std::uint64_t>::max()));
  run_app->add_option("--summary-json", options->summary_json, "Write the run summary as JSON");
  run_app->add_flag("--quiet", options->quiet, "Print no summary and no progress bar");
  run_app->add_option("--svg", options->svg,
                      "Write a picture of the dock at the end, with every robot's path");
  run_app->add_option("--html", options->html, "Write a self-contained replay page (HTML)");
  run_app
      ->add_option("--record-every", options->record_every,
                   "Keep every K-th step for --svg and --html (default: every 0.5 s of simulated time)")
      ->check(whole_number_at_least(1));
}

std::vector<std::string> run_flags(const RunCommandOptions& options, bool outputs) {
  std::vector<std::string> args;
  auto flag = [&args](const char* name, const std::string& value) {
    args.push_back(name);
    args.push_back(value);
  };
  if (!options.scenario.empty()) args.push_back(options.scenario);
  flag("--world", options.world);
  flag("--agents", options.agents);
  for (const std::string& f : options.faults)
    flag("--fault", f);
  for (const std::string& p : options.patterns)
    flag("--patterns", p);
  if (!options.params.empty()) flag("--params", options.params);
  if (!options.selection.empty()) flag("--selection", options.selection);
  if (options.steps) flag("--steps", std::to_string(*options.steps));
  if (options.seed) flag("--seed", std::to_string(*options.seed));
  flag("--collect-terms-after", std::to_string(options.collect_terms_after));
  if (options.threads) flag("--threads", std::to_string(*options.threads));
  if (!outputs) return args;
  if (!options.trace.empty()) flag("--trace", options.trace);
  flag("--max-trace-bytes", std::to_string(options.max_trace_bytes));
  if (!options.summary_json.empty()) flag("--summary-json", options.summary_json);
  if (options.quiet) args.push_back("--quiet");
  if (!options.svg.empty()) flag("--svg", options.svg);
  if (!options.html.empty()) flag("--html", options.html);
  if (options.record_every) flag("--record-every", std::to_string(*options.record_every));
  return args;
}

void add_run_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<RunCommandOptions>();
  CLI::App* run_app = app.add_subcommand("run", "Run a loading-dock scenario with INTERRAP forklift agents");
  run_app->footer(
      "Without SCENARIO, runs the default dock (domains/forks/scenarios/default.yaml, built in).\n"
      "Exit 0 when every order was done, 1 when some failed, 2 for input errors. Ctrl-C stops the run\n"
      "and still prints the summary.\n\n"
      "A progress bar goes to stderr when it is a terminal and the run takes over a second.\n\n"
      "With --processes: a broker, a world process and one process per forklift on this machine, in\n"
      "lockstep: the same summary and trace as in one process (docs/distribution.md).\n\n"
      "Examples:\n  interrap run domains/forks/scenarios/tiny.yaml --world grid --trace run.jsonl\n"
      "  interrap run domains/forks/scenarios/crowded.yaml --world khepera --svg dock.svg --html "
      "replay.html");
  add_run_flags(*run_app, *options, true);
  run_app->add_flag("--processes", options->processes,
                    "Run the world and each agent in a process of its own, over a broker started for "
                    "the run (mosquitto, loopback, a password per agent)");
  run_app
      ->add_option("--step-deadline", options->step_deadline,
                   "With --processes: seconds an agent may take over one cycle before it counts as "
                   "crashed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run_app->add_option("--process-fault", options->process_faults,
                      "With --processes, for tests: F:kill@N kills agent F's process (SIGKILL) after its "
                      "N-th cycle, F:stall@N makes it never answer after its N-th cycle, broker:restart@N "
                      "stops the broker at world step N and starts it 3 s later (repeatable)");
  run_app->callback([options, &exit_code] {
    exit_code = options->processes ? run_in_processes(*options) : run_simulation(*options);
  });
}

}  // namespace interrap::cli
