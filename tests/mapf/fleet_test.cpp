// The fleet of INTERRAP agents on movingai grids: every agent at its goal, no conflict (checked by the
// independent validator), sum of costs within 1.5 x the lower bound, and the same result for any number
// of threads. The warehouse cases need ../shared/data/mapf (INTERRAP_DATA_DIR) and skip without it.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <tuple>

#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace {

using namespace interrap::warehouse;

const std::string kWarehouseDir = std::string(INTERRAP_DATA_DIR) + "/mapf";
const std::string kMap = kWarehouseDir + "/warehouse-10-20-10-2-1.map";
const std::string kTestsDir = std::string(INTERRAP_SOURCE_DIR) + "/tests/mapf";

struct Instance {
  GridMap map;
  std::vector<Cell> starts;
  std::vector<Cell> goals;
};

// The first `n` agents of a scenario on its map; fails the test on any diagnostic.
Instance load(const std::string& map_path, const std::string& scen_path, int n) {
  interrap::kb::Diagnostics d;
  Instance instance;
  auto map = load_map(map_path, d);
  auto scen = load_scen(scen_path, d);
  EXPECT_TRUE(map && scen) << d.format();
  if (!map || !scen) return instance;
  auto agents = select_agents(*scen, *map, n, d);
  EXPECT_TRUE(agents) << d.format();
  if (!agents) return instance;
  instance.map = std::move(*map);
  instance.starts = starts_of(*agents);
  instance.goals = goals_of(*agents);
  return instance;
}

std::string scen_path(int k) {
  return kWarehouseDir + "/warehouse-10-20-10-2-1-even-" + std::to_string(k) + ".scen";
}

// Two agents swap the ends of a corridor with one passing place: the lower-priority one hears the other's
// route and steps aside.
//   0 1 2 3 4 5
// 0 @ @ @ @ . @
// 1 . . . . . .
TEST(Fleet, TwoAgentsSwapEndsOfACorridorWithOnePassingPlace) {
  interrap::kb::Diagnostics d;
  auto map = parse_map("type octile\nheight 2\nwidth 6\nmap\n@@@@.@\n......\n", "corridor.map", d);
  ASSERT_TRUE(map) << d.format();
  const std::vector<Cell> starts = {{0, 1}, {5, 1}};
  const std::vector<Cell> goals = {{5, 1}, {0, 1}};
  const FleetRun run = run_one_shot(*map, starts, goals, FleetOptions{});
  ASSERT_TRUE(run.solved) << run.failure;
  const Validation v = validate(*map, starts, goals, run.plan);
  EXPECT_EQ(v.violation_count, 0u);
  // Agent 1 waits in the passing place (4, 0) while agent 0 passes: 5 + 9 steps.
  EXPECT_EQ(v.sum_of_costs_lb, 10);
  EXPECT_EQ(v.sum_of_costs, 14);
  EXPECT_EQ(v.makespan, 9);
  bool stepped_aside = false;
  for (const auto& step : run.plan)
    stepped_aside = stepped_aside || step[1] == Cell{4, 0};
  EXPECT_TRUE(stepped_aside);
  EXPECT_GE(run.statistics.rounds, 2u);
  EXPECT_EQ(run.statistics.collisions, 0u);
  // Every move and wait of a route went through a BBC cycle and the WIF.
  EXPECT_EQ(run.statistics.bbc_cycles, static_cast<std::uint64_t>(v.sum_of_costs));
  EXPECT_EQ(run.statistics.moves, run.statistics.bbc_cycles);
}

TEST(Fleet, GoodMapScenarioIsSolvedWithTwoStepsOverItsLowerBound) {
  const Instance instance = load(kTestsDir + "/good.map", kTestsDir + "/good.scen", 3);
  const FleetRun run = run_one_shot(instance.map, instance.starts, instance.goals, FleetOptions{});
  ASSERT_TRUE(run.solved) << run.failure;
  const Validation v = validate(instance.map, instance.starts, instance.goals, run.plan);
  EXPECT_TRUE(v.valid());
  EXPECT_EQ(v.sum_of_costs_lb, 19);
  EXPECT_EQ(v.sum_of_costs, 21);
}

TEST(Fleet, UnreachableGoalIsReportedNotSearched) {
  interrap::kb::Diagnostics d;
  auto map = parse_map("type octile\nheight 1\nwidth 3\nmap\n.@.\n", "wall.map", d);
  ASSERT_TRUE(map);
  const FleetRun run = run_one_shot(*map, {{0, 0}}, {{2, 0}}, FleetOptions{});
  EXPECT_FALSE(run.solved);
  EXPECT_EQ(run.failure, "agent 0 cannot reach its goal (2, 0) from (0, 0)");
}

class WarehouseFleet : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(WarehouseFleet, AllAtGoalsNoConflictsSocWithinOneAndAHalfTimesTheBound) {
  if (!std::filesystem::exists(kMap)) GTEST_SKIP() << "no movingai data at " << kWarehouseDir;
  const auto [scen, agents] = GetParam();
  const Instance instance = load(kMap, scen_path(scen), agents);
  FleetOptions options;
  options.threads = 2;
  const FleetRun run = run_one_shot(instance.map, instance.starts, instance.goals, options);
  ASSERT_TRUE(run.solved) << run.failure;
  const Validation v = validate(instance.map, instance.starts, instance.goals, run.plan);
  EXPECT_EQ(v.violation_count, 0u) << (v.violations.empty() ? "" : v.violations.front());
  for (std::size_t i = 0; i < instance.goals.size(); ++i)
    EXPECT_EQ(run.plan.back()[i], instance.goals[i]);
  EXPECT_LE(static_cast<double>(v.sum_of_costs), 1.5 * static_cast<double>(v.sum_of_costs_lb));
  EXPECT_EQ(run.statistics.collisions, 0u);
  EXPECT_EQ(run.statistics.moves, static_cast<std::uint64_t>(v.sum_of_costs));
}

INSTANTIATE_TEST_SUITE_P(EvenScenarios, WarehouseFleet,
                         ::testing::Combine(::testing::Values(1, 2, 3, 4, 5),
                                            ::testing::Values(100, 200, 400)),
                         [](const auto& info) {
                           return "even" + std::to_string(std::get<0>(info.param)) + "_agents" +
                                  std::to_string(std::get<1>(info.param));
                         });

// Fleets of the same family as the scenarios but not from any file: starts and goals drawn from a seed
// over the warehouse's largest region (random_instance). The same bounds hold: nothing is tuned to the
// five files.
class SeededWarehouseFleet : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(SeededWarehouseFleet, AllAtGoalsNoConflictsSocWithinOneAndAHalfTimesTheBound) {
  const auto [seed, agents] = GetParam();
  const auto fleet = interrap::warehouse::test_fleets::seeded_warehouse_fleet(agents, seed);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << kWarehouseDir;
  FleetOptions options;
  options.threads = 2;
  const FleetRun run = run_one_shot(fleet->map, fleet->starts, fleet->goals, options);
  ASSERT_TRUE(run.solved) << run.failure;
  const Validation v = validate(fleet->map, fleet->starts, fleet->goals, run.plan);
  EXPECT_EQ(v.violation_count, 0u) << (v.violations.empty() ? "" : v.violations.front());
  EXPECT_EQ(run.plan.back(), fleet->goals);
  EXPECT_LE(static_cast<double>(v.sum_of_costs), 1.5 * static_cast<double>(v.sum_of_costs_lb));
  EXPECT_EQ(run.statistics.collisions, 0u);
  EXPECT_EQ(run.statistics.moves, static_cast<std::uint64_t>(v.sum_of_costs));
}

INSTANTIATE_TEST_SUITE_P(Seeds, SeededWarehouseFleet,
                         ::testing::Combine(::testing::Values(11, 12, 13), ::testing::Values(100, 200, 400)),
                         [](const auto& info) {
                           return "seed" + std::to_string(std::get<0>(info.param)) + "_agents" +
                                  std::to_string(std::get<1>(info.param));
                         });

// 1,000 agents, more than any scenario file of the map holds (431 - 461 rows): prioritised planning
// spends its budget and the configuration search over the guided step negotiation (with the swap)
// brings every agent home with no conflict, checked by the independent validator.
TEST(WarehouseFleetThousand, ThousandSeededAgentsFinishWithZeroConflicts) {
  for (const int seed : {1, 2}) {
    const auto fleet = interrap::warehouse::test_fleets::seeded_warehouse_fleet(1000, seed);
    if (!fleet) GTEST_SKIP() << "no movingai data at " << kWarehouseDir;
    ASSERT_EQ(fleet->starts.size(), 1000u);
    FleetOptions options;
    options.threads = 2;
    const FleetRun run = run_one_shot(fleet->map, fleet->starts, fleet->goals, options);
    ASSERT_TRUE(run.solved) << "seed " << seed << ": " << run.failure;
    EXPECT_TRUE(run.statistics.fallback);
    EXPECT_GT(run.statistics.swaps, 0u);
    const Validation v = validate(fleet->map, fleet->starts, fleet->goals, run.plan);
    EXPECT_EQ(v.violation_count, 0u) << (v.violations.empty() ? "" : v.violations.front());
    EXPECT_EQ(run.plan.back(), fleet->goals);
    EXPECT_EQ(run.statistics.collisions, 0u);
    EXPECT_EQ(run.statistics.moves, static_cast<std::uint64_t>(v.sum_of_costs));
  }
}

TEST(WarehouseFleetThreads, TwoThreadsGiveTheSamePlanAndCountsAsOne) {
  if (!std::filesystem::exists(kMap)) GTEST_SKIP() << "no movingai data at " << kWarehouseDir;
  const Instance instance = load(kMap, scen_path(4), 300);
  FleetOptions one;
  FleetOptions two;
  two.threads = 2;
  const FleetRun a = run_one_shot(instance.map, instance.starts, instance.goals, one);
  const FleetRun b = run_one_shot(instance.map, instance.starts, instance.goals, two);
  ASSERT_TRUE(a.solved) << a.failure;
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.rounds, b.statistics.rounds);
  EXPECT_EQ(a.statistics.restarts, b.statistics.restarts);
  EXPECT_EQ(a.statistics.replans, b.statistics.replans);
  EXPECT_EQ(a.statistics.expansions, b.statistics.expansions);
  EXPECT_EQ(a.statistics.deliveries, b.statistics.deliveries);
  EXPECT_EQ(a.statistics.bbc_cycles, b.statistics.bbc_cycles);
}

}  // namespace
