// The lifelong fleet: tasks allocated by contract net and carried from pick-up to drop-off, no
// collision, every move through a BBC cycle, the same run from the same seed.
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

GridMap room() {
  interrap::kb::Diagnostics d;
  // An 8 x 6 room with a shelf in the middle.
  auto map = parse_map(
      "type octile\nheight 6\nwidth 8\nmap\n........\n........\n..@@@@..\n..@@@@..\n"
      "........\n........\n",
      "room.map", d);
  EXPECT_TRUE(map) << d.format();
  return map ? *map : GridMap{};
}

// No vertex and no swap conflict in a recorded lifelong plan (the validator, with the last step as the
// goals, so that only conflicts can be reported).
void expect_no_conflict(const GridMap& map, const Plan& plan) {
  const Validation v = validate(map, plan.front(), plan.back(), plan);
  EXPECT_EQ(v.violation_count, 0u) << (v.violations.empty() ? "" : v.violations.front());
}

TEST(Lifelong, SixAgentsInARoomFinishTasksWithNoCollision) {
  const GridMap map = room();
  const std::vector<Cell> starts = {{0, 0}, {7, 0}, {0, 5}, {7, 5}, {3, 0}, {4, 5}};
  LifelongOptions options;
  options.steps = 500;
  options.seed = 3;
  options.record_plan = true;
  const LifelongRun run = run_lifelong(map, starts, options);
  const LifelongStatistics& s = run.statistics;
  EXPECT_EQ(s.steps, 500u);
  EXPECT_EQ(s.collisions, 0u);
  // Trips in an 8 x 6 room are about 6 steps each way: six agents finish dozens of tasks in 500 steps.
  EXPECT_GT(s.tasks_finished, 50u);
  EXPECT_LE(s.tasks_finished, s.tasks_awarded);
  EXPECT_LE(s.tasks_awarded, s.tasks_revealed);
  // Six tasks open at once (one per agent): at most six revealed that are not finished.
  EXPECT_LE(s.tasks_revealed, s.tasks_finished + 6);
  EXPECT_DOUBLE_EQ(s.throughput, static_cast<double>(s.tasks_finished) * 1000.0 / 500.0);
  EXPECT_EQ(s.bbc_cycles, s.moves);
  EXPECT_GT(s.bids, 0u);
  ASSERT_EQ(run.plan.size(), 501u);
  EXPECT_EQ(run.plan.front(), starts);
  expect_no_conflict(map, run.plan);
}

TEST(Lifelong, AFloorOfOneCellHasNoTasksAndEnds) {
  interrap::kb::Diagnostics d;
  const auto map = parse_map("type octile\nheight 1\nwidth 2\nmap\n.@\n", "one.map", d);
  ASSERT_TRUE(map) << d.format();
  LifelongOptions options;
  options.steps = 10;
  const LifelongRun run = run_lifelong(*map, {{0, 0}}, options);
  EXPECT_EQ(run.statistics.steps, 10u);
  EXPECT_EQ(run.statistics.tasks_revealed, 0u);
  EXPECT_EQ(run.statistics.moves, 0u);
}

TEST(Lifelong, TheSameSeedGivesTheSameRunAndAnotherSeedAnother) {
  const GridMap map = room();
  const std::vector<Cell> starts = {{0, 0}, {7, 0}, {0, 5}, {7, 5}};
  LifelongOptions options;
  options.steps = 200;
  options.seed = 5;
  options.record_plan = true;
  const LifelongRun a = run_lifelong(map, starts, options);
  const LifelongRun b = run_lifelong(map, starts, options);
  EXPECT_EQ(a.plan, b.plan);
  EXPECT_EQ(a.statistics.tasks_finished, b.statistics.tasks_finished);
  EXPECT_EQ(a.statistics.messages, b.statistics.messages);
  options.seed = 6;
  const LifelongRun c = run_lifelong(map, starts, options);
  EXPECT_NE(a.plan, c.plan);
}

TEST(Lifelong, FourHundredAgentsOnTheWarehouseServeTasks) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(400, 2);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  LifelongOptions options;
  options.steps = 500;
  options.seed = 2;
  options.threads = 2;
  const LifelongRun run = run_lifelong(*map, starts, options);
  const LifelongStatistics& s = run.statistics;
  EXPECT_EQ(s.collisions, 0u);
  EXPECT_EQ(s.bbc_cycles, s.moves);
  // A task is two trips of about 60 steps on the 161 x 63 floor: 400 agents finish well over 1,000
  // tasks in 500 steps when nothing jams.
  EXPECT_GT(s.tasks_finished, 1000u);
}

}  // namespace
