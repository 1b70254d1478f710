// The PBC's route search (route_planner.h): a goal that the parked routes wall in is given up after
// kHopelessCheckAfter states, and a goal that a route closes in only after the agent can be there is
// not.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

#include "warehouse/movingai.h"
#include "warehouse/route_planner.h"

namespace {

using namespace interrap::warehouse;

// A 30 x 30 room with a pocket of two cells off its top row, at (30, 0) and (31, 0).
GridMap room_with_pocket() {
  std::string text = "type octile\nheight 30\nwidth 32\nmap\n" + std::string(32, '.') + "\n";
  for (int y = 1; y < 30; ++y)
    text += std::string(30, '.') + "@@\n";
  interrap::kb::Diagnostics d;
  auto map = parse_map(text, "room.map", d);
  EXPECT_TRUE(map) << d.format();
  return map ? std::move(*map) : GridMap{};
}

// A route builder: waits and straight walks along one axis.
struct Walk {
  const GridMap& map;
  Route route;
  int x;
  int y;
  Walk(const GridMap& m, int x0, int y0) : map(m), x(x0), y(y0) { route.push_back(here()); }
  CellIndex here() const { return static_cast<CellIndex>(map.index(x, y)); }
  Walk& wait(int steps) {
    for (int i = 0; i < steps; ++i)
      route.push_back(here());
    return *this;
  }
  Walk& to(int x1, int y1) {
    while (x != x1 || y != y1) {
      if (x != x1) {
        x += x1 > x ? 1 : -1;
      } else {
        y += y1 > y ? 1 : -1;
      }
      route.push_back(here());
    }
    return *this;
  }
};

// The agent's search in the room: from its bottom-left corner (0, 29) to the pocket's end (31, 0).
class RoutePlanner : public ::testing::Test {
 protected:
  RoutePlanner() : map(room_with_pocket()), graph(map), distances(graph.cells) {
    distances_to(graph, goal, distances);
  }
  void reserve(int rows, std::initializer_list<Route> routes) {
    scratch.prepare(graph, rows);
    scratch.begin(graph);
    for (const Route& route : routes)
      scratch.reserve(route);
  }
  Route plan(CellIndex from) { return scratch.plan(graph, from, goal, distances); }
  // A route from `from` to the goal, found by a search that ran past the walled-in check.
  void expect_found_past_the_check(const Route& route, CellIndex from) {
    ASSERT_FALSE(route.empty());
    EXPECT_FALSE(scratch.walled());
    EXPECT_GT(scratch.expansions(), kHopelessCheckAfter);
    EXPECT_EQ(route.front(), from);
    EXPECT_EQ(route.back(), goal);
  }

  const GridMap map;
  const FloorGraph graph;
  const CellIndex goal = static_cast<CellIndex>(map.index(31, 0));
  const CellIndex start = static_cast<CellIndex>(map.index(0, 29));
  std::vector<std::uint16_t> distances;
  RouteScratch scratch;
};

TEST_F(RoutePlanner, AGoalWalledInByAParkedRouteIsGivenUpAfterTheCheck) {
  ASSERT_EQ(distances[start], 60);
  // Parks in the pocket's mouth at t = 50; the agent needs 59 steps to get there. (Without the check
  // the search would expand every state of the room up to t = 50 before it gave up.)
  reserve(64, {Walk(map, 0, 0).wait(20).to(30, 0).route});
  EXPECT_TRUE(plan(start).empty());
  EXPECT_TRUE(scratch.walled());
  EXPECT_EQ(scratch.expansions(), kHopelessCheckAfter);
}

TEST_F(RoutePlanner, AGoalClosedInOnlyAfterTheAgentCanBeThereIsReached) {
  // The first parks in the pocket's mouth at t = 240. The second visits the goal at t = 150 and
  // leaves: the agent may arrive for good only after it, so the search spreads over the room in time
  // until then and runs past the check.
  reserve(256, {Walk(map, 0, 10).wait(200).to(0, 0).to(30, 0).route,
                Walk(map, 20, 5).wait(134).to(20, 0).to(31, 0).to(29, 0).to(29, 5).route});
  const Route route = plan(start);
  expect_found_past_the_check(route, start);
  // In the pocket after the visitor has left it (t = 152 at its mouth) and before the mouth is parked.
  EXPECT_GE(route.size() - 1, 152u);
  EXPECT_LT(route.size() - 1, 240u);
}

TEST_F(RoutePlanner, AnAgentOnItsGoalThatMustMakeWayLateIsNotWalledIn) {
  // Its start is its goal, and a route crosses the goal at t = 150: the agent steps into the room
  // and back after it, a search that runs past the check.
  reserve(256, {Walk(map, 20, 5).wait(134).to(20, 0).to(31, 0).to(29, 0).to(29, 5).route});
  const Route route = plan(goal);
  expect_found_past_the_check(route, goal);
  EXPECT_GT(route.size() - 1, 150u);
}

}  // namespace
