// Solve time and plan length of every IPC 2020 HTN problem under INTERRAP_DATA_DIR/hddl, one benchmark per
// problem file, found when the program starts. Each plan is checked by the independent verifier.
//
//   build/release/bench/planner/planner_bench --benchmark_filter='Transport/'
//   build/release/bench/planner/planner_bench --pull_up=false --learn_failures=false --time_limit=2
//
// The last three flags are this program's own: the planner's two prunings, to measure what they buy,
// and the time limit per problem.
//
// Counters: solved and verified (1 or 0), plan_length (primitive actions), decompositions, nodes (search
// nodes). The label is the planner's status. The time is the planner's own (compile and search); the
// files are parsed outside of it.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "planner/hddl_parser.h"
#include "planner/htn_planner.h"
#include "planner/plan_verifier.h"

namespace {

namespace fs = std::filesystem;
using namespace interrap::planner;

// kTimeLimitSeconds: the goal set for the planner, every problem within 10 s on a 2-core machine (the
// IPC 2020 limit was 1800 s).
constexpr double kTimeLimitSeconds = 10.0;

// The planner's options, set from the flags.
PlannerOptions options{kTimeLimitSeconds, kDefaultNodeLimit};

struct Instance {
  std::shared_ptr<const Domain> domain;
  Problem problem;
};

void solve_problem(benchmark::State& state, const Instance& instance) {
  for (auto _ : state) {
    const PlanResult result = solve(*instance.domain, instance.problem, options);
    state.SetIterationTime(result.statistics.seconds);
    interrap::kb::Diagnostics diagnostics;
    const bool verified =
        result && verify_plan(*instance.domain, instance.problem, result.plan, "plan", diagnostics);
    state.counters["solved"] = result ? 1 : 0;
    state.counters["verified"] = verified ? 1 : 0;
    state.counters["plan_length"] = static_cast<double>(result.plan.actions.size());
    state.counters["decompositions"] = static_cast<double>(result.plan.decompositions.size());
    state.counters["nodes"] = static_cast<double>(result.statistics.nodes);
    state.SetLabel(std::string(result.status.name()) + (result && !verified ? ", NOT VERIFIED" : ""));
    if (result && !verified) std::cerr << diagnostics.format();
  }
}

void register_problem(const fs::path& folder, const fs::path& file, std::shared_ptr<const Domain> domain,
                      interrap::kb::Diagnostics& diagnostics) {
  auto problem = load_problem(file.string(), *domain, diagnostics);
  if (!problem) {
    std::cerr << diagnostics.format();
    return;
  }
  const std::string name = folder.filename().string() + "/" + file.stem().string();
  benchmark::RegisterBenchmark(name.c_str(), solve_problem, Instance{std::move(domain), std::move(*problem)})
      ->Iterations(1)
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond);
}

// Registers one benchmark per problem of every domain folder: one domain.hddl for all its problems, or
// (Entertainment, Monroe-Fully-Observable) pfileNN-domain.hddl beside each pfileNN.hddl. False when
// there is no data.
bool register_problems(const fs::path& root) {
  if (!fs::is_directory(root)) return false;
  std::vector<fs::path> folders;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory()) folders.push_back(e.path());
  }
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    interrap::kb::Diagnostics diagnostics;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(folder)) {
      const std::string name = e.path().filename().string();
      if (e.path().extension() == ".hddl" && name != "domain.hddl" && !name.ends_with("-domain.hddl"))
        files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    std::shared_ptr<const Domain> shared;
    if (fs::exists(folder / "domain.hddl")) {
      auto domain = load_domain((folder / "domain.hddl").string(), diagnostics);
      if (!domain) {
        std::cerr << diagnostics.format();
        continue;
      }
      shared = std::make_shared<const Domain>(std::move(*domain));
    }
    for (const auto& file : files) {
      if (shared) {
        register_problem(folder, file, shared, diagnostics);
        continue;
      }
      const fs::path own = folder / (file.stem().string() + "-domain.hddl");
      if (!fs::exists(own)) continue;
      auto domain = load_domain(own.string(), diagnostics);
      if (!domain) {
        std::cerr << diagnostics.format();
        continue;
      }
      register_problem(folder, file, std::make_shared<const Domain>(std::move(*domain)), diagnostics);
    }
  }
  return true;
}

}  // namespace

// Takes this program's flags out of argv; false on a malformed one.
bool own_flags(int& argc, char** argv) {
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const std::string& flag) {
      return arg.rfind(flag + "=", 0) == 0 ? arg.substr(flag.size() + 1) : "";
    };
    if (auto v = value("--pull_up"); !v.empty()) {
      options.pull_up = v != "false";
    } else if (auto v = value("--learn_failures"); !v.empty()) {
      options.learn_failures = v != "false";
    } else if (auto v = value("--restarts"); !v.empty()) {
      options.restarts = v != "false";
    } else if (auto v = value("--time_limit"); !v.empty()) {
      try {
        options.time_limit_seconds = std::stod(v);
      } catch (const std::exception&) {
        std::cerr << "planner_bench: --time_limit wants seconds, found '" << v << "'\n";
        return false;
      }
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  return true;
}

int main(int argc, char** argv) {
  if (!own_flags(argc, argv)) return 1;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const fs::path root = fs::path(INTERRAP_DATA_DIR) / "hddl";
  if (!register_problems(root)) {
    std::cerr << "planner_bench: no HDDL data at " << root.string()
              << " (INTERRAP_DATA_DIR); nothing to run\n";
    return 0;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
