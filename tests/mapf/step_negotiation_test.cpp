// The step-by-step negotiation (PIBT) of the warehouse agents and the configuration search over it
// (LaCAM): pushes and yields on small floors drawn below, a seeded 100-agent warehouse fleet that
// finishes with no conflict (the independent validator). One and two threads:
// tests/mapf/mapf_threads_test.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/movingai.h"
#include "warehouse/route_planner.h"
#include "warehouse/step_negotiation.h"
#include "warehouse/validator.h"
#include "warehouse/worker_pool.h"

namespace {

using namespace interrap::warehouse;

GridMap parse(const std::string& rows, int width, int height) {
  interrap::kb::Diagnostics d;
  auto map = parse_map(
      "type octile\nheight " + std::to_string(height) + "\nwidth " + std::to_string(width) + "\nmap\n" + rows,
      "test.map", d);
  EXPECT_TRUE(map) << d.format();
  return map ? *map : GridMap{};
}

// Runs the step negotiation alone from `starts` to `goals` for at most `steps` steps; plan[t][i].
Plan negotiate(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals, int steps,
               unsigned threads, StepNegotiationCounters* counters = nullptr) {
  const FloorGraph graph(map);
  const std::size_t n = starts.size();
  std::vector<std::vector<std::uint16_t>> fields(n);
  StepNegotiation negotiation(graph, n, 1);
  std::vector<CellIndex> here(n);
  for (std::size_t i = 0; i < n; ++i) {
    distances_to(graph, static_cast<CellIndex>(map.index(goals[i].x, goals[i].y)), fields[i]);
    negotiation.set_distances(i, fields[i]);
    here[i] = static_cast<CellIndex>(map.index(starts[i].x, starts[i].y));
  }
  WorkerPool pool(threads);
  std::vector<CellIndex> next(n);
  Plan plan;
  auto record = [&] {
    std::vector<Cell>& step = plan.emplace_back();
    for (const CellIndex c : here)
      step.push_back(Cell{static_cast<int>(c % map.width), static_cast<int>(c / map.width)});
  };
  record();
  for (int t = 0; t < steps; ++t) {
    bool done = true;
    for (std::size_t i = 0; i < n; ++i)
      done = done && fields[i][here[i]] == 0;
    if (done) break;
    negotiation.step(here, next, pool);
    here.swap(next);
    record();
  }
  if (counters != nullptr) *counters = negotiation.counters();
  return plan;
}

// Agent 0 (0, 1) goes east to (4, 1); agent 1 stands on its goal (2, 1) in the way. It is pushed into
// the pocket (2, 0), agent 0 passes, and it steps back onto its goal.
//   0 1 2 3 4
// 0 @ @ . @ @
// 1 . . . . .
TEST(StepNegotiation, AgentOnItsGoalIsPushedAsideAndReturns) {
  const GridMap map = parse("@@.@@\n.....\n", 5, 2);
  const std::vector<Cell> starts = {{0, 1}, {2, 1}};
  const std::vector<Cell> goals = {{4, 1}, {2, 1}};
  StepNegotiationCounters counters;
  const Plan plan = negotiate(map, starts, goals, 20, 1, &counters);
  const Validation v = validate(map, starts, goals, plan);
  ASSERT_TRUE(v.valid()) << v.violations.front();
  // Agent 0 never waits: 4 steps; agent 1 leaves at t=1 (into the pocket or ahead) and is back by the end.
  EXPECT_EQ(v.costs[0], 4);
  bool left = false;
  for (const auto& step : plan)
    left = left || step[1] != Cell{2, 1};
  EXPECT_TRUE(left);
  EXPECT_EQ(plan.back()[1], (Cell{2, 1}));
  EXPECT_GE(counters.pushes, 1u);
}

// Two agents swap the ends of a corridor with one passing place. The negotiation alone cannot: the
// corridor's ends are dead ends, outside the paper's guarantee, and the agent pushed back into one has
// no cell to yield to, so the two wait on each other. The configuration search over the negotiation's
// steps finds the way through the pocket (4, 0).
//   0 1 2 3 4 5
// 0 @ @ @ @ . @
// 1 . . . . . .
TEST(StepNegotiation, CorridorWithDeadEndsNeedsTheConfigurationSearch) {
  const GridMap map = parse("@@@@.@\n......\n", 6, 2);
  const std::vector<Cell> starts = {{0, 1}, {5, 1}};
  const std::vector<Cell> goals = {{5, 1}, {0, 1}};
  const Plan alone = negotiate(map, starts, goals, 60, 1);
  EXPECT_EQ(alone.size(), 61u);
  EXPECT_NE(alone.back(), goals);
  FleetOptions options;
  options.step_negotiation_only = true;
  const FleetRun run = run_one_shot(map, starts, goals, options);
  ASSERT_TRUE(run.solved) << run.failure;
  EXPECT_TRUE(run.statistics.fallback);
  const Validation v = validate(map, starts, goals, run.plan);
  ASSERT_TRUE(v.valid()) << v.violations.front();
  bool pocket = false;
  for (const auto& step : run.plan)
    pocket = pocket || step[0] == Cell{4, 0} || step[1] == Cell{4, 0};
  EXPECT_TRUE(pocket);
  EXPECT_GT(run.statistics.configurations, 2u);
  EXPECT_EQ(run.statistics.moves, static_cast<std::uint64_t>(v.sum_of_costs));
}

// Three agents in a 2 x 3 room rotate: every one moves every step, none waits, no swap.
TEST(StepNegotiation, NoVertexOrSwapConflictInACrowdedRoom) {
  const GridMap map = parse("...\n...\n", 3, 2);
  const std::vector<Cell> starts = {{0, 0}, {1, 0}, {2, 0}, {0, 1}, {1, 1}};
  const std::vector<Cell> goals = {{2, 1}, {0, 1}, {1, 1}, {2, 0}, {0, 0}};
  const Plan plan = negotiate(map, starts, goals, 100, 1);
  const Validation v = validate(map, starts, goals, plan);
  ASSERT_TRUE(v.valid()) << v.violations.front();
  EXPECT_EQ(plan.back(), goals);
}

// A seeded 100-agent fleet on the warehouse from the configuration search alone: two of its agents
// push each other up and down the bottom corridor for ever under the negotiation alone (their goals lie
// on each other's side, with no side cell between); the search leaves that loop.
TEST(StepNegotiation, HundredAgentsOnTheWarehouseByTheConfigurationSearch) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(100, 1);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  const std::vector<Cell>& goals = fleet->goals;
  const Plan alone = negotiate(*map, starts, goals, 1000, 1);
  EXPECT_NE(alone.back(), goals);
  FleetOptions options;
  options.threads = 2;
  options.step_negotiation_only = true;
  const FleetRun run = run_one_shot(*map, starts, goals, options);
  ASSERT_TRUE(run.solved) << run.failure;
  const Validation v = validate(*map, starts, goals, run.plan);
  EXPECT_EQ(v.violation_count, 0u) << (v.violations.empty() ? "" : v.violations.front());
  EXPECT_EQ(run.plan.back(), goals);
  EXPECT_EQ(run.statistics.collisions, 0u);
  EXPECT_EQ(run.statistics.moves, static_cast<std::uint64_t>(v.sum_of_costs));
  EXPECT_GT(run.statistics.pushes, 0u);
}

}  // namespace
