// Label tsan: the warehouse fleets' phases on two workers give the same result as on one, under
// ThreadSanitizer too. The step negotiation (one-shot fallback) and the lifelong fleet.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/lifelong.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"
#include "warehouse/worker_pool.h"

namespace {

using namespace interrap::warehouse;

TEST(MapfThreads, StepNegotiationGivesTheSamePlanOnTwoThreadsAsOnOne) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(100, 1);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  const std::vector<Cell>& goals = fleet->goals;
  FleetOptions one;
  one.max_restarts = 0;
  one.step_negotiation_only = true;
  FleetOptions two = one;
  two.threads = 2;
  const FleetRun a = run_one_shot(*map, starts, goals, one);
  const FleetRun b = run_one_shot(*map, starts, goals, two);
  ASSERT_TRUE(a.solved) << a.failure;
  EXPECT_TRUE(a.statistics.fallback);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.pushes, b.statistics.pushes);
  EXPECT_EQ(a.statistics.refusals, b.statistics.refusals);
  EXPECT_EQ(a.statistics.bbc_cycles, b.statistics.bbc_cycles);
  EXPECT_EQ(a.statistics.swaps, b.statistics.swaps);
  EXPECT_EQ(a.statistics.guide_meetings, b.statistics.guide_meetings);
  EXPECT_EQ(validate(*map, starts, goals, a.plan).violation_count, 0u);
}

// A fleet on a pool its caller made (FleetOptions::pool, as interrap mapf does: the workers start
// before the files are read), used twice and then for the validator, plans as on a pool of its own,
// and the validator's lower bounds on it are the one-thread ones.
TEST(MapfThreads, AFleetOnTheCallersPoolPlansAsOnItsOwn) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(200, 3);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  FleetOptions own;
  own.threads = 2;
  const FleetRun a = run_one_shot(fleet->map, fleet->starts, fleet->goals, own);
  ASSERT_TRUE(a.solved) << a.failure;
  WorkerPool pool(2);
  FleetOptions callers;
  callers.pool = &pool;
  for (int run = 0; run < 2; ++run) {
    const FleetRun b = run_one_shot(fleet->map, fleet->starts, fleet->goals, callers);
    EXPECT_EQ(a.plan, b.plan) << "run " << run;
    EXPECT_EQ(a.statistics.replans, b.statistics.replans) << "run " << run;
    EXPECT_EQ(a.statistics.rounds, b.statistics.rounds) << "run " << run;
  }
  const Validation on_pool = validate(fleet->map, fleet->starts, fleet->goals, a.plan, pool);
  const Validation alone = validate(fleet->map, fleet->starts, fleet->goals, a.plan, 1);
  EXPECT_EQ(on_pool.violation_count, 0u);
  EXPECT_EQ(on_pool.lower_bounds, alone.lower_bounds);
  EXPECT_EQ(on_pool.sum_of_costs_lb, alone.sum_of_costs_lb);
  EXPECT_EQ(on_pool.sum_of_costs, alone.sum_of_costs);
}

// Prioritised planning over its budget (a small one here, so that it runs out fast), then the guided
// configuration search: the budget is counted in states, not time, so where it runs out is the same
// on any number of threads.
TEST(MapfThreads, PlanningBudgetAndFallbackAreTheSameOnTwoThreadsAsOnOne) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(400, 2);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  FleetOptions one;
  one.planning_budget = 500;
  FleetOptions two = one;
  two.threads = 2;
  const FleetRun a = run_one_shot(fleet->map, fleet->starts, fleet->goals, one);
  const FleetRun b = run_one_shot(fleet->map, fleet->starts, fleet->goals, two);
  ASSERT_TRUE(a.solved) << a.failure;
  EXPECT_TRUE(a.statistics.fallback);
  EXPECT_GT(a.statistics.expansions, 500u * 400u);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.rounds, b.statistics.rounds);
  EXPECT_EQ(a.statistics.expansions, b.statistics.expansions);
  EXPECT_EQ(a.statistics.configurations, b.statistics.configurations);
  EXPECT_EQ(a.statistics.pushes, b.statistics.pushes);
  EXPECT_EQ(a.statistics.swaps, b.statistics.swaps);
  EXPECT_EQ(validate(fleet->map, fleet->starts, fleet->goals, a.plan).violation_count, 0u);
}

// Prioritised planning converges at 100 agents; with the speculation threshold lowered the fallback
// starts beside it on two threads and is cancelled unread: the run is the one-thread run.
TEST(MapfThreads, CancelledSpeculativeFallbackLeavesTheOneThreadResult) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(100, 3);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  FleetOptions one;
  one.speculate_from = 50;
  FleetOptions two = one;
  two.threads = 2;
  const FleetRun a = run_one_shot(fleet->map, fleet->starts, fleet->goals, one);
  const FleetRun b = run_one_shot(fleet->map, fleet->starts, fleet->goals, two);
  ASSERT_TRUE(a.solved) << a.failure;
  ASSERT_TRUE(b.solved) << b.failure;
  EXPECT_FALSE(a.statistics.fallback);
  EXPECT_FALSE(b.statistics.fallback);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.rounds, b.statistics.rounds);
  EXPECT_EQ(a.statistics.expansions, b.statistics.expansions);
  EXPECT_EQ(b.statistics.configurations, 0u);
  EXPECT_EQ(validate(fleet->map, fleet->starts, fleet->goals, b.plan, 2).violation_count, 0u);
}

// The speculative fallback used (400 agents over the default budget): the plan, the search's and the
// guides' counters are the one-thread run's, and so is the validator's verdict on two threads.
TEST(MapfThreads, SpeculativeFallbackGivesTheOneThreadPlan) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(400, 5);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  FleetOptions one;
  FleetOptions two = one;
  two.threads = 2;
  const FleetRun a = run_one_shot(fleet->map, fleet->starts, fleet->goals, one);
  const FleetRun b = run_one_shot(fleet->map, fleet->starts, fleet->goals, two);
  ASSERT_TRUE(a.solved) << a.failure;
  EXPECT_TRUE(a.statistics.fallback);
  EXPECT_TRUE(b.statistics.fallback);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.rounds, b.statistics.rounds);
  EXPECT_EQ(a.statistics.configurations, b.statistics.configurations);
  EXPECT_EQ(a.statistics.guide_passes, b.statistics.guide_passes);
  EXPECT_EQ(a.statistics.guide_meetings, b.statistics.guide_meetings);
  EXPECT_EQ(a.statistics.swaps, b.statistics.swaps);
  const Validation va = validate(fleet->map, fleet->starts, fleet->goals, a.plan, 1);
  const Validation vb = validate(fleet->map, fleet->starts, fleet->goals, b.plan, 2);
  EXPECT_EQ(vb.violation_count, 0u);
  EXPECT_EQ(va.sum_of_costs, vb.sum_of_costs);
  EXPECT_EQ(va.lower_bounds, vb.lower_bounds);
  EXPECT_EQ(va.sum_of_costs_lb, vb.sum_of_costs_lb);
}

// The pool itself: every item of every phase runs once, on a worker the pool has, whatever the
// items and grain (a phase of one block runs on the caller); thousands of short phases back to back,
// as the fleets' time steps are. The counts are plain ints, each written by one item a phase: the
// phases must order the workers' writes (ThreadSanitizer checks it in the tsan stage).
TEST(MapfThreads, WorkerPoolRunsEveryItemOnceInEveryPhase) {
  for (const unsigned threads : {1u, 2u, 3u}) {
    WorkerPool pool(threads);
    std::vector<int> hits(1000, 0);
    std::vector<int> expected(1000, 0);
    std::atomic<bool> bad_worker{false};
    for (int phase = 0; phase < 3000; ++phase) {
      const std::size_t items = static_cast<std::size_t>(phase % 7 == 0 ? 1 : phase % 1000);
      const std::size_t grain = static_cast<std::size_t>(1 + phase % 17);
      pool.run(
          items,
          [&](std::size_t i, unsigned worker) {
            if (worker >= threads) bad_worker = true;
            hits[i] += 1 + phase % 3;
          },
          grain);
      for (std::size_t i = 0; i < items; ++i)
        expected[i] += 1 + phase % 3;
    }
    EXPECT_EQ(hits, expected) << threads << " threads";
    EXPECT_FALSE(bad_worker.load()) << threads << " threads";
  }
}

// A task beside the phases (the speculative fallback's way): it runs on the last worker while the
// caller's phases go on without it (every item still once), and the worker serves phases after it.
TEST(MapfThreads, WorkerPoolRunsATaskBesideThePhases) {
  WorkerPool pool(2);
  long beside_sum = 0;
  std::atomic<bool> release{false};
  pool.start_beside([&] {
    while (!release.load())
      std::this_thread::yield();
    for (long k = 1; k <= 1000; ++k)
      beside_sum += k;
  });
  std::vector<int> hits(300, 0);
  std::vector<unsigned> worker_of(300, 99);
  // The worker is held in the task: these phases run on the caller alone.
  for (int phase = 0; phase < 100; ++phase)
    pool.run(hits.size(), [&](std::size_t i, unsigned worker) {
      ++hits[i];
      worker_of[i] = worker;
    });
  EXPECT_EQ(std::count(worker_of.begin(), worker_of.end(), 0u), 300);
  release = true;
  pool.wait_beside();
  EXPECT_EQ(beside_sum, 500500);
  for (int phase = 0; phase < 100; ++phase)
    pool.run(
        hits.size(), [&](std::size_t i, unsigned) { ++hits[i]; }, 1);
  EXPECT_EQ(hits, std::vector<int>(300, 200));
}

TEST(MapfThreads, LifelongRunIsTheSameOnTwoThreadsAsOnOne) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(200, 4);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  LifelongOptions one;
  one.steps = 200;
  one.seed = 4;
  one.record_plan = true;
  LifelongOptions two = one;
  two.threads = 2;
  const LifelongRun a = run_lifelong(*map, starts, one);
  const LifelongRun b = run_lifelong(*map, starts, two);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.tasks_finished, b.statistics.tasks_finished);
  EXPECT_EQ(a.statistics.messages, b.statistics.messages);
  EXPECT_EQ(a.statistics.pushes, b.statistics.pushes);
  EXPECT_EQ(a.statistics.collisions, 0u);
  EXPECT_GT(a.statistics.tasks_finished, 0u);
}

}  // namespace
