// The warehouse fleet on movingai's warehouse-10-20-10-2-1 (161 x 63), scenario even-1:
// - BM_FleetOneShot: one one-shot run (negotiation, then execution) of 100, 200, 400 and 1,000
//   INTERRAP agents (1,000: seeded, the scenario has 450 rows), with one and two threads; engine 0 is
//   the fleet's default (prioritised planning within its budget, then the configuration search over
//   the guided step negotiation), engine 1 the configuration search alone.
// - BM_Lifelong: 1,000 steps of the lifelong fleet (lifelong.h) from the scenario's starts (1,000
//   agents: seeded free cells), one and two threads.
//
//   build/release/bench/mapf/mapf_bench
//
// The time is one whole run (the process start and the files are not in it). Counters per run:
// per_step (the run divided by its makespan: what one time step of the fleet costs, planning
// included), per_agent_step (divided by makespan x agents), execution_per_agent_step (the BBC cycles
// and the world's moves alone), soc_ratio (sum of costs over its lower bound), restarts, swaps,
// fallback and solved.
// Needs ../shared/data/mapf (INTERRAP_DATA_DIR); without it every benchmark skips with a message.
#include <benchmark/benchmark.h>

#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "warehouse/agent_body.h"
#include "warehouse/fleet.h"
#include "warehouse/lifelong.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"
#include "warehouse/worker_pool.h"

namespace {

using namespace interrap::warehouse;

const std::string kDir = std::string(INTERRAP_DATA_DIR) + "/mapf";

struct Instance {
  GridMap map;
  std::vector<Cell> starts;
  std::vector<Cell> goals;
};

std::optional<Instance> load(int agents) {
  interrap::kb::Diagnostics d;
  auto map = load_map(kDir + "/warehouse-10-20-10-2-1.map", d);
  auto scen = load_scen(kDir + "/warehouse-10-20-10-2-1-even-1.scen", d);
  if (!map || !scen) return std::nullopt;
  if (agents > static_cast<int>(scen->agents.size())) {
    // The scenario has 450 rows: larger fleets are drawn from a seed.
    Instance instance{std::move(*map), {}, {}};
    random_instance(instance.map, agents, 1, instance.starts, instance.goals);
    return instance;
  }
  auto rows = select_agents(*scen, *map, agents, d);
  if (!rows) return std::nullopt;
  return Instance{std::move(*map), starts_of(*rows), goals_of(*rows)};
}

// CPU time of the whole process so far, every thread's, in ms.
double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

void BM_FleetOneShot(benchmark::State& state) {
  const int agents = static_cast<int>(state.range(0));
  const std::optional<Instance> instance = load(agents);
  if (!instance) {
    state.SkipWithError(("no movingai data at " + kDir).c_str());
    return;
  }
  FleetOptions options;
  options.threads = static_cast<unsigned>(state.range(1));
  options.step_negotiation_only = state.range(2) == 1;
  // One pool for the benchmark's runs, made before them, as interrap mapf makes its pool before it
  // reads the files: a thread made just before a run's first phase may wait on its maker's core.
  WorkerPool pool(options.threads);
  options.pool = &pool;
  FleetRun run;
  double process_cpu = 0;
  for (auto _ : state) {
    const double before = process_cpu_ms();
    run = run_one_shot(instance->map, instance->starts, instance->goals, options);
    process_cpu += process_cpu_ms() - before;
    benchmark::DoNotOptimize(run.plan.data());
  }
  // The CPU of all the run's threads, beside the calling thread's (the CPU column): on a machine with
  // a free core for each, the wall is about the calling thread's share of the work.
  state.counters["process_cpu_ms"] = process_cpu / static_cast<double>(state.iterations());
  const Validation v = validate(instance->map, instance->starts, instance->goals, run.plan);
  const double steps = static_cast<double>(std::max<long>(1, v.makespan));
  state.counters["makespan"] = static_cast<double>(v.makespan);
  state.counters["soc_ratio"] = static_cast<double>(v.sum_of_costs) / static_cast<double>(v.sum_of_costs_lb);
  state.counters["restarts"] = static_cast<double>(run.statistics.restarts);
  state.counters["swaps"] = static_cast<double>(run.statistics.swaps);
  state.counters["fallback"] = run.statistics.fallback ? 1 : 0;
  state.counters["solved"] = run.solved && v.valid() ? 1 : 0;
  state.counters["negotiation_ms"] = run.statistics.negotiation_ms;
  state.counters["execution_ms"] = run.statistics.execution_ms;
  // Seconds per step and per agent-step, from the whole run's wall time of one iteration.
  state.counters["per_step"] =
      benchmark::Counter(steps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["per_agent_step"] = benchmark::Counter(
      steps * agents, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["execution_per_agent_step"] = run.statistics.execution_ms * 1e-3 / (steps * agents);
}

BENCHMARK(BM_FleetOneShot)
    ->ArgNames({"agents", "threads", "engine"})
    ->ArgsProduct({{100, 200, 400, 1000}, {1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3)
    ->Repetitions(3);

// The execution phase alone: `agents` warehouse agent bodies (WIF and BBC), one BBC cycle each a time
// step on the pool, 200 steps. Its time per agent-step against the thread count shows whether the
// cycles of different agents slow each other down (shared terms, locks) when they run at once.
void BM_BbcCycles(benchmark::State& state) {
  const auto agents = static_cast<std::size_t>(state.range(0));
  const auto threads = static_cast<unsigned>(state.range(1));
  WorkerPool pool(threads);
  std::vector<std::unique_ptr<AgentBody>> bodies(agents);
  for (auto& b : bodies)
    b = std::make_unique<AgentBody>();
  constexpr int kSteps = 200;
  std::vector<int> commanded(agents, kStay);
  for (auto _ : state) {
    for (int t = 0; t < kSteps; ++t) {
      pool.run(
          agents,
          [&](std::size_t i, unsigned) {
            bodies[i]->drive(static_cast<int>((i + static_cast<std::size_t>(t)) % 5));
            commanded[i] = bodies[i]->commanded();
          },
          16);
    }
    benchmark::DoNotOptimize(commanded.data());
  }
  state.counters["per_agent_step"] =
      benchmark::Counter(static_cast<double>(kSteps) * static_cast<double>(agents),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_BbcCycles)
    ->ArgNames({"agents", "threads"})
    ->ArgsProduct({{100, 400, 1000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(3);

// kLifelongSteps: the steps of one lifelong benchmark run, long enough that the start (every agent
// bidding for its first task at once) is a small part of it.
constexpr int kLifelongSteps = 1000;

void BM_Lifelong(benchmark::State& state) {
  const int agents = static_cast<int>(state.range(0));
  const std::optional<Instance> instance = load(agents);
  if (!instance) {
    state.SkipWithError(("no movingai data at " + kDir).c_str());
    return;
  }
  LifelongOptions options;
  options.threads = static_cast<unsigned>(state.range(1));
  options.steps = kLifelongSteps;
  options.seed = 1;
  LifelongRun run;
  for (auto _ : state) {
    run = run_lifelong(instance->map, instance->starts, options);
    benchmark::DoNotOptimize(run.statistics.tasks_finished);
  }
  const LifelongStatistics& s = run.statistics;
  const double steps = static_cast<double>(kLifelongSteps);
  state.counters["throughput"] = s.throughput;
  state.counters["collisions"] = static_cast<double>(s.collisions);
  state.counters["allocation_ms"] = s.allocation_ms;
  state.counters["negotiation_ms"] = s.negotiation_ms;
  state.counters["execution_ms"] = s.execution_ms;
  state.counters["per_step"] =
      benchmark::Counter(steps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["per_agent_step"] = benchmark::Counter(
      steps * agents, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_Lifelong)
    ->ArgNames({"agents", "threads"})
    ->ArgsProduct({{100, 200, 400, 1000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(3);

}  // namespace

BENCHMARK_MAIN();
