// The step-by-step negotiation (PIBT) of the warehouse agents and the configuration search over it
// (LaCAM): pushes and yields on small floors drawn below, a seeded 100-agent warehouse fleet that
// finishes with no conflict (the independent validator). One and two threads:
// tests/mapf/mapf_threads_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/guide_paths.h"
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
               unsigned threads, StepNegotiationCounters* counters = nullptr, bool swap = true) {
  const FloorGraph graph(map);
  const std::size_t n = starts.size();
  std::vector<std::vector<std::uint16_t>> fields(n, std::vector<std::uint16_t>(graph.cells));
  StepNegotiation negotiation(graph, n, 1);
  negotiation.set_swap(swap);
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

// Two agents swap the ends of a corridor with one passing place. Without the swap the negotiation
// alone cannot: the corridor's ends are dead ends, outside the paper's guarantee, and the agent pushed
// back into one has no cell to yield to, so the two wait on each other; the configuration search over
// the negotiation's steps finds the way through the pocket (4, 0). With the swap the agent that meets
// the other head-on backs off and pulls it along until one of them can step into the pocket.
//   0 1 2 3 4 5
// 0 @ @ @ @ . @
// 1 . . . . . .
TEST(StepNegotiation, CorridorWithDeadEndsIsPassedByTheSwapAlone) {
  const GridMap map = parse("@@@@.@\n......\n", 6, 2);
  const std::vector<Cell> starts = {{0, 1}, {5, 1}};
  const std::vector<Cell> goals = {{5, 1}, {0, 1}};
  StepNegotiationCounters counters;
  const Plan swapped = negotiate(map, starts, goals, 60, 1, &counters);
  ASSERT_EQ(swapped.back(), goals);
  const Validation v = validate(map, starts, goals, swapped);
  ASSERT_TRUE(v.valid()) << v.violations.front();
  // 9 steps where 5 suffice without the other agent: one of them went through the pocket.
  EXPECT_EQ(swapped.size(), 10u);
  bool pocket = false;
  for (const auto& step : swapped)
    pocket = pocket || step[0] == Cell{4, 0} || step[1] == Cell{4, 0};
  EXPECT_TRUE(pocket);
  EXPECT_GE(counters.swaps, 1u);
  EXPECT_GE(counters.pulls, 1u);

  const Plan alone = negotiate(map, starts, goals, 60, 1, nullptr, /*swap=*/false);
  EXPECT_EQ(alone.size(), 61u);
  EXPECT_NE(alone.back(), goals);
}

// The same corridor by the configuration search over the negotiation's steps
// (here with the swap, as the fleet runs it) solves it with no conflict.
TEST(StepNegotiation, CorridorWithDeadEndsByTheConfigurationSearch) {
  const GridMap map = parse("@@@@.@\n......\n", 6, 2);
  const std::vector<Cell> starts = {{0, 1}, {5, 1}};
  const std::vector<Cell> goals = {{5, 1}, {0, 1}};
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
  EXPECT_GE(run.statistics.configurations, 2u);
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

// Two agents whose shortest paths meet head-on along the top row of a ring: their guide paths take
// the two sides of the ring (the second, planning in one batch with the first, sees the first's
// announced path meet its own and plans again, along the bottom: 4 steps longer, within the margin
// of 10), so that they never meet.
//   0 1 2 3 4 5 6
// 0 . . . . . . .
// 1 . @ @ @ @ @ .
// 2 . . . . . . .
TEST(GuidePaths, HeadOnAgentsTakeTheTwoSidesOfARing) {
  const GridMap map = parse(".......\n.@@@@@.\n.......\n", 7, 3);
  const FloorGraph graph(map);
  const std::vector<CellIndex> starts = {static_cast<CellIndex>(map.index(0, 0)),
                                         static_cast<CellIndex>(map.index(6, 0))};
  const std::vector<CellIndex> goals = {starts[1], starts[0]};
  std::vector<std::vector<std::uint16_t>> fields(2, std::vector<std::uint16_t>(graph.cells));
  std::vector<std::span<const std::uint16_t>> views(2);
  for (std::size_t i = 0; i < 2; ++i) {
    distances_to(graph, goals[i], fields[i]);
    views[i] = fields[i];
  }
  WorkerPool pool(1);
  GuideCounters counters;
  const std::vector<Route> guides = plan_guide_paths(graph, starts, goals, views, 1, pool, counters);
  ASSERT_EQ(guides.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(guides[i].front(), starts[i]);
    EXPECT_EQ(guides[i].back(), goals[i]);
    for (std::size_t t = 0; t + 1 < guides[i].size(); ++t)
      EXPECT_NE(direction_of_move(guides[i][t], guides[i][t + 1]), kStay) << "a guide never waits";
  }
  // One along the top (6 steps), one along the bottom (10).
  std::vector<std::size_t> lengths = {guides[0].size() - 1, guides[1].size() - 1};
  std::sort(lengths.begin(), lengths.end());
  EXPECT_EQ(lengths, (std::vector<std::size_t>{6, 10}));
  EXPECT_EQ(counters.meetings_last, 0u);
  EXPECT_EQ(counters.replans, 1u);
  EXPECT_EQ(counters.passes, 1);
  // No cell shared at one time and no swap (each staying at its goal after its guide ends).
  auto at = [&](std::size_t i, std::size_t t) { return guides[i][std::min(t, guides[i].size() - 1)]; };
  for (std::size_t t = 0; t < 12; ++t) {
    EXPECT_NE(at(0, t), at(1, t)) << "t=" << t;
    EXPECT_FALSE(at(0, t) == at(1, t + 1) && at(1, t) == at(0, t + 1)) << "t=" << t;
  }
}

// A seeded 100-agent fleet on the warehouse. Without the swap two of its agents push each other up and
// down the bottom corridor for ever under the negotiation alone (their goals lie on each other's side,
// with no side cell between); with the swap the negotiation alone brings every agent home. The
// configuration search over the guided negotiation (the fleet's fallback) solves it with no conflict
// and no backtracking: one configuration a time step.
TEST(StepNegotiation, HundredAgentsOnTheWarehouseByTheSwapAndByTheConfigurationSearch) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(100, 1);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  const std::vector<Cell>& goals = fleet->goals;
  const Plan alone = negotiate(*map, starts, goals, 1000, 1, nullptr, /*swap=*/false);
  EXPECT_NE(alone.back(), goals);
  StepNegotiationCounters counters;
  const Plan swapped = negotiate(*map, starts, goals, 1000, 1, &counters);
  EXPECT_EQ(swapped.back(), goals);
  EXPECT_LT(swapped.size(), 1000u);
  EXPECT_GT(counters.swaps, 0u);
  const Validation alone_v = validate(*map, starts, goals, swapped);
  EXPECT_EQ(alone_v.violation_count, 0u) << (alone_v.violations.empty() ? "" : alone_v.violations.front());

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
  EXPECT_EQ(run.statistics.configurations, run.plan.size());
  EXPECT_GT(run.statistics.guide_passes, 0u);
  // The guides keep it near the lower bound (unguided: 1.27 x).
  EXPECT_LE(static_cast<double>(v.sum_of_costs), 1.05 * static_cast<double>(v.sum_of_costs_lb));
}

}  // namespace
