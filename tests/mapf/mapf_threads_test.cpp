// Label tsan: the warehouse fleets' phases on two workers give the same result as on one, under
// ThreadSanitizer too. The step negotiation (one-shot fallback) and the lifelong fleet.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/lifelong.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"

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
