// Motion subplans (planner/motion_planner.h, planner/floor_geometry.h) on the shipped default dock.
//
// Landmark segments are checked here with FCL directly, not with the planner's own sweep: a capsule of
// the robot's radius (FCL's GJK) against every box of the geometry one by one, without the broad phase;
// a square footprint by discrete boxes at a millimetre apart.
#include <gtest/gtest.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/util/Console.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "domains/forks/dock_floor.h"
#include "domains/khepera/khepera_robot.h"
#include "domains/scenario.h"
#include "planner/floor_geometry.h"
#include "planner/motion_planner.h"

namespace {

namespace fs = std::filesystem;
using interrap::domains::Cell;
using interrap::domains::Heading;
using interrap::domains::Scenario;
namespace domains = interrap::domains;
using namespace interrap::planner;

const fs::path kDefaultDock =
    fs::path(INTERRAP_SOURCE_DIR) / "domains" / "forks" / "scenarios" / "default.yaml";

const Scenario& default_dock() {
  static const Scenario scenario = [] {
    interrap::kb::Diagnostics diagnostics;
    std::optional<Scenario> s = interrap::domains::load_scenario(kDefaultDock.string(), diagnostics);
    EXPECT_TRUE(s.has_value()) << diagnostics.format();
    return s.value_or(Scenario{});
  }();
  return scenario;
}

fcl::Transform3d planar(double x, double y, double theta) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, 0.0);
  return t;
}

// True when `shape` at `tf` meets any box of the geometry, each box tested on its own.
bool meets_any_box(const FloorGeometry& geometry, const std::shared_ptr<fcl::CollisionGeometryd>& shape,
                   const fcl::Transform3d& tf) {
  for (const Obstacle& o : geometry.obstacles()) {
    auto box = std::make_shared<fcl::Boxd>(o.box.max_x - o.box.min_x, o.box.max_y - o.box.min_y, kBoxHeight);
    const fcl::Transform3d box_tf =
        planar((o.box.min_x + o.box.max_x) / 2, (o.box.min_y + o.box.max_y) / 2, 0);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    if (fcl::collide(shape.get(), tf, box.get(), box_tf, request, result) > 0) return true;
  }
  return false;
}

// The swept check of the tests: a capsule from a to b for a circle, squares a millimetre apart for a
// square (the heading turning the shorter way round, as SE2 interpolates).
bool swept_free(const FloorGeometry& geometry, const Footprint& footprint, const Pose& a, const Pose& b) {
  if (footprint.shape == Footprint::Shape::circle) {
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    if (length < 1e-9) {
      return !meets_any_box(geometry, std::make_shared<fcl::Sphered>(footprint.half_size),
                            planar(a.x, a.y, 0));
    }
    // FCL's capsule lies along its z axis: turn z onto the segment.
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                                     Eigen::Vector3d(b.x - a.x, b.y - a.y, 0.0))
                      .toRotationMatrix();
    tf.translation() = Eigen::Vector3d((a.x + b.x) / 2, (a.y + b.y) / 2, 0.0);
    return !meets_any_box(geometry, std::make_shared<fcl::Capsuled>(footprint.half_size, length), tf);
  }
  auto square = std::make_shared<fcl::Boxd>(2 * footprint.half_size, 2 * footprint.half_size, 0.01);
  double turn = std::remainder(b.theta - a.theta, 2 * std::numbers::pi);
  const double travel = std::hypot(b.x - a.x, b.y - a.y) + std::abs(turn) * footprint.half_size * 1.5;
  const int n = std::max(1, static_cast<int>(std::ceil(travel / 0.001)));
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    if (meets_any_box(geometry, square,
                      planar(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.theta + turn * t)))
      return false;
  }
  return true;
}

void expect_landmarks_free(const FloorGeometry& geometry, const Footprint& footprint,
                           const std::vector<Pose>& landmarks) {
  for (std::size_t i = 1; i < landmarks.size(); ++i) {
    EXPECT_TRUE(swept_free(geometry, footprint, landmarks[i - 1], landmarks[i]))
        << "landmark segment " << i << " of " << landmarks.size() - 1 << ": (" << landmarks[i - 1].x << ", "
        << landmarks[i - 1].y << ") to (" << landmarks[i].x << ", " << landmarks[i].y << ")";
  }
}

bool same_place(const Pose& a, const Pose& b) {
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6;
}

class MotionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); }
  MotionPlanner planner{domains::dock_floor_map(default_dock())};
};

// --- Geometry ----------------------------------------------------------------------------------------

TEST_F(MotionTest, GeometryCoversExactlyTheBlockedCells) {
  const Scenario& dock = default_dock();
  const FloorGeometry& g = planner.geometry();
  EXPECT_DOUBLE_EQ(g.width(), 2.0);
  EXPECT_DOUBLE_EQ(g.height(), 1.2);
  // Walls merge into rectangles and the twelve shelves into four; two bays, four boundary boxes.
  EXPECT_LT(g.static_count(), dock.walls.size());
  int trucks = 0, boundary = 0;
  for (const Obstacle& o : g.obstacles()) {
    trucks +=
        o.kind == ObstacleKind::fixed && o.label == static_cast<std::uint32_t>(domains::DockObstacle::truck);
    boundary += o.kind == ObstacleKind::boundary;
  }
  EXPECT_EQ(trucks, 2);
  EXPECT_EQ(boundary, 4);
  for (int y = 0; y < dock.height; ++y) {
    for (int x = 0; x < dock.width; ++x) {
      const Cell c{x, y};
      const bool blocked = dock.is_wall(c) || dock.shelf_at(c) != nullptr || dock.truck_at(c) != nullptr;
      EXPECT_EQ(g.walkable(c), !blocked) << x << ", " << y;
    }
  }
  EXPECT_FALSE(g.walkable(Cell{-1, 3}));
  EXPECT_FALSE(g.walkable(Cell{20, 3}));
}

TEST_F(MotionTest, FootprintsAtCellCentresAreValidExactlyOnFloorCells) {
  const Scenario& dock = default_dock();
  MotionOptions options;
  for (const Footprint footprint :
       {Footprint::circle(domains::khepera::kRobotRadius), Footprint::cell_square(dock.cell_size)}) {
    options.footprint = footprint;
    auto setup = planner.make_setup(options);
    ASSERT_TRUE(setup);
    const auto& checker = static_cast<const FootprintChecker&>(*setup->getStateValidityChecker());
    for (int y = 0; y < dock.height; ++y) {
      for (int x = 0; x < dock.width; ++x) {
        for (Heading h : {Heading::north, Heading::east}) {
          const Pose p = planner.pose_of(Cell{x, y}, domains::heading_angle(h));
          EXPECT_EQ(checker.free(p), planner.geometry().walkable(Cell{x, y}))
              << x << ", " << y << (footprint.shape == Footprint::Shape::circle ? " circle" : " square");
        }
      }
    }
  }
  // A square turned 45 degrees reaches into the shelves of the narrow aisle; the disc does not.
  options.footprint = Footprint::cell_square(dock.cell_size);
  auto setup = planner.make_setup(options);
  const auto& square = static_cast<const FootprintChecker&>(*setup->getStateValidityChecker());
  const Pose in_aisle = planner.pose_of(Cell{4, 7});
  EXPECT_FALSE(square.free(Pose{in_aisle.x, in_aisle.y, std::numbers::pi / 4}));
}

TEST_F(MotionTest, CheckerAgreesWithBoxByBoxFcl) {
  const FloorGeometry& g = planner.geometry();
  std::mt19937 random(42);
  std::uniform_real_distribution<double> x(0.0, g.width()), y(0.0, g.height()), theta(-3.14, 3.14);
  for (const Footprint footprint :
       {Footprint::circle(domains::khepera::kRobotRadius), Footprint::cell_square(g.cell_size())}) {
    MotionOptions options;
    options.footprint = footprint;
    auto setup = planner.make_setup(options);
    const auto& checker = static_cast<const FootprintChecker&>(*setup->getStateValidityChecker());
    std::shared_ptr<fcl::CollisionGeometryd> shape;
    if (footprint.shape == Footprint::Shape::circle) {
      shape = std::make_shared<fcl::Sphered>(footprint.half_size);
    } else {
      shape = std::make_shared<fcl::Boxd>(2 * footprint.half_size, 2 * footprint.half_size, 0.01);
    }
    int valid = 0;
    for (int i = 0; i < 2000; ++i) {
      const Pose p{x(random), y(random), theta(random)};
      ompl::base::ScopedState<ompl::base::SE2StateSpace> state(setup->getStateSpace());
      state->setXY(p.x, p.y);
      state->setYaw(p.theta);
      const bool expected = !meets_any_box(g, shape, planar(p.x, p.y, p.theta));
      ASSERT_EQ(checker.isValid(state.get()), expected) << p.x << ", " << p.y << ", " << p.theta;
      valid += expected;
      if (expected) {
        EXPECT_GT(checker.clearance(state.get()), 0.0);
      } else {
        EXPECT_EQ(checker.clearance(state.get()), 0.0);
      }
    }
    EXPECT_GT(valid, 500);  // the sample is not all wall
  }
}

TEST_F(MotionTest, SegmentSweepCatchesWhatItsEndsMiss) {
  MotionOptions options;
  auto setup = planner.make_setup(options);
  const auto& checker = static_cast<const FootprintChecker&>(*setup->getStateValidityChecker());
  // From the floor west of the upper shelf block straight through shelf s2 to the floor east of it:
  // both ends free, the middle not.
  const Pose west = planner.pose_of(Cell{2, 8}), east = planner.pose_of(Cell{6, 8});
  EXPECT_TRUE(checker.free(west));
  EXPECT_TRUE(checker.free(east));
  EXPECT_FALSE(checker.segment_free(west, east));
  EXPECT_FALSE(swept_free(planner.geometry(), options.footprint, west, east));
  // Along the narrow aisle is free.
  EXPECT_TRUE(checker.segment_free(planner.pose_of(Cell{2, 7}), planner.pose_of(Cell{6, 7})));
  EXPECT_TRUE(swept_free(planner.geometry(), options.footprint, planner.pose_of(Cell{2, 7}),
                         planner.pose_of(Cell{6, 7})));
  // A diagonal past the south-west corner of shelf s1, (0.3, 0.8), at 14 mm: both ends are 5 cm clear
  // of every box, the sweep meets the corner.
  const Pose a{0.25, 0.83, 0.0}, b{0.33, 0.75, 0.0};
  EXPECT_TRUE(checker.free(a));
  EXPECT_TRUE(checker.free(b));
  EXPECT_FALSE(checker.segment_free(a, b));
  EXPECT_FALSE(swept_free(planner.geometry(), options.footprint, a, b));
}

// --- Planning ----------------------------------------------------------------------------------------

struct Query {
  Cell from;
  Heading from_heading;
  Cell to;
  Heading to_heading;
};

// From corridor to corridor, into the narrow aisle, round the pillar, to the cells in front of both bays.
const std::vector<Query> kQueries{
    {{2, 1}, Heading::east, {13, 10}, Heading::west},  {{1, 10}, Heading::south, {4, 7}, Heading::east},
    {{16, 1}, Heading::north, {18, 8}, Heading::east}, {{12, 5}, Heading::east, {18, 3}, Heading::east},
    {{6, 9}, Heading::west, {9, 5}, Heading::north},
};

TEST_F(MotionTest, EveryPlannerFindsPathsWithFreeLandmarks) {
  for (std::string_view name : motion_planner_names()) {
    for (const Query& q : kQueries) {
      MotionOptions options;
      options.planner = std::string(name);
      // A whole second for every planner: the anytime ones (PRM*, RRT*, BIT*) spend their budget, and on a
      // loaded machine (CI, the sanitizer build) a short one may end with only an approximate solution.
      options.time_limit = 1.0;
      options.seed = 3;
      const Pose start = planner.pose_of(q.from, domains::heading_angle(q.from_heading)),
                 goal = planner.pose_of(q.to, domains::heading_angle(q.to_heading));
      const MotionResult r = planner.plan(start, goal, options);
      SCOPED_TRACE(std::string(name) + " from " + std::to_string(q.from.x) + "," + std::to_string(q.from.y) +
                   " to " + std::to_string(q.to.x) + "," + std::to_string(q.to.y));
      ASSERT_TRUE(r) << r.status.name();
      EXPECT_EQ(r.status.name(), "exact solution");
      EXPECT_EQ(r.planner, name);
      ASSERT_GE(r.raw_path.size(), 2u);
      ASSERT_GE(r.landmarks.size(), 2u);
      EXPECT_TRUE(same_place(r.raw_path.front(), start));
      EXPECT_TRUE(same_place(r.raw_path.back(), goal));
      EXPECT_TRUE(same_place(r.landmarks.front(), start));
      EXPECT_TRUE(same_place(r.landmarks.back(), goal));
      EXPECT_NEAR(std::remainder(r.landmarks.back().theta - goal.theta, 2 * std::numbers::pi), 0.0, 1e-6);
      EXPECT_LE(r.length, r.raw_length + 1e-9);
      EXPECT_GE(planar_length(r.landmarks),
                std::hypot(goal.x - start.x, goal.y - start.y) - 1e-9);  // no shorter than straight
      expect_landmarks_free(planner.geometry(), options.footprint, r.landmarks);
    }
  }
}

TEST_F(MotionTest, RRTConnectSolvesRandomQueriesQuickly) {
  // Statistics over fixed seeds: 40 random pairs of floor cells, every one solved within 1 s and the
  // median far below it.
  const Scenario& dock = default_dock();
  std::vector<Cell> floor;
  for (int y = 0; y < dock.height; ++y) {
    for (int x = 0; x < dock.width; ++x) {
      if (planner.geometry().walkable(Cell{x, y})) floor.push_back(Cell{x, y});
    }
  }
  std::mt19937 random(11);
  std::uniform_int_distribution<std::size_t> pick(0, floor.size() - 1);
  std::vector<double> seconds;
  for (int i = 0; i < 40; ++i) {
    const Cell a = floor[pick(random)], b = floor[pick(random)];
    MotionOptions options;
    options.seed = static_cast<std::uint32_t>(100 + i);
    const MotionResult r =
        planner.plan(planner.pose_of(a), planner.pose_of(b, domains::heading_angle(Heading::north)), options);
    ASSERT_TRUE(r) << r.status.name() << " from " << a.x << "," << a.y << " to " << b.x << "," << b.y;
    expect_landmarks_free(planner.geometry(), options.footprint, r.landmarks);
    seconds.push_back(r.planning_seconds);
  }
  std::sort(seconds.begin(), seconds.end());
  EXPECT_LT(seconds[seconds.size() / 2], 0.05);  // the goal is 1 ms; 50x margin for a loaded machine
}

TEST_F(MotionTest, BadQueriesFailCleanlyWithAStatus) {
  const Pose floor = planner.pose_of(Cell{2, 1});
  const Pose in_shelf = planner.pose_of(Cell{3, 8});  // shelf s1
  MotionResult r = planner.plan(floor, in_shelf);
  EXPECT_FALSE(r);
  EXPECT_EQ(r.status, MotionStatus::invalid_goal);
  EXPECT_EQ(r.status.name(), "invalid goal");
  EXPECT_TRUE(r.raw_path.empty());
  EXPECT_TRUE(r.landmarks.empty());

  r = planner.plan(in_shelf, floor);
  EXPECT_EQ(r.status, MotionStatus::invalid_start);
  EXPECT_EQ(r.status.name(), "invalid start");
  r = planner.plan(floor, Pose{2.5, 0.5, 0.0});  // east of the dock
  EXPECT_EQ(r.status, MotionStatus::invalid_goal);
  MotionOptions unknown;
  unknown.planner = "RRT#";
  r = planner.plan(floor, planner.pose_of(Cell{2, 2}, domains::heading_angle(Heading::north)), unknown);
  EXPECT_EQ(r.status, MotionStatus::unknown_planner);
  EXPECT_EQ(r.status.name(), "unknown planner");
  MotionOptions no_time;
  no_time.time_limit = 0.0;
  r = planner.plan(floor, planner.pose_of(Cell{2, 2}), no_time);
  EXPECT_EQ(r.status, MotionStatus::invalid_options);
  EXPECT_EQ(r.status.name(), "invalid options");
  EXPECT_FALSE(planner.make_setup(no_time));
  MotionOptions no_radius;
  no_radius.space = MotionSpace::dubins;
  no_radius.turning_radius = -0.1;
  EXPECT_EQ(planner.plan(floor, planner.pose_of(Cell{2, 2}), no_radius).status,
            MotionStatus::invalid_options);
}

TEST_F(MotionTest, UnreachableGoalIsNotASolution) {
  // Wall the cell in front of bay t1 off on its three floor sides: reachable by nobody.
  planner.geometry().block_cell(Cell{17, 3});
  planner.geometry().block_cell(Cell{18, 2});
  planner.geometry().block_cell(Cell{18, 4});
  MotionOptions options;
  options.time_limit = 0.2;
  options.seed = 5;
  const MotionResult r = planner.plan(planner.pose_of(Cell{2, 1}), planner.pose_of(Cell{18, 3}), options);
  EXPECT_FALSE(r);
  EXPECT_TRUE(r.status == MotionStatus::approximate_solution || r.status == MotionStatus::timeout)
      << r.status.name();
  EXPECT_TRUE(r.landmarks.empty());
  EXPECT_FALSE(planner.plan_grid(Cell{2, 1}, Cell{18, 3}));
}

TEST_F(MotionTest, ReplanningAfterTheAisleIsBlockedAvoidsIt) {
  // From the west end of the narrow aisle to its east end: straight through it while it is open.
  const Pose start = planner.pose_of(Cell{2, 7}), goal = planner.pose_of(Cell{6, 7});
  MotionOptions options;
  options.seed = 9;
  const MotionResult open = planner.plan(start, goal, options);
  ASSERT_TRUE(open) << open.status.name();
  EXPECT_LT(planar_length(open.landmarks), 0.45);  // 0.4 m straight

  // A forklift broke down in the middle of the aisle.
  const FloorBox blocked{0.4, 0.7, 0.5, 0.8};
  const ObstacleId id = planner.geometry().add_obstacle(blocked);
  EXPECT_EQ(planner.geometry().added_count(), 1u);
  EXPECT_FALSE(planner.geometry().walkable(Cell{4, 7}));
  EXPECT_TRUE(planner.geometry().walkable(Cell{3, 7}));
  EXPECT_FALSE(
      swept_free(planner.geometry(), options.footprint, open.landmarks.front(), open.landmarks.back()));

  const MotionResult around = planner.plan(start, goal, options);
  ASSERT_TRUE(around) << around.status.name();
  expect_landmarks_free(planner.geometry(), options.footprint, around.landmarks);
  EXPECT_GT(planar_length(around.landmarks), 0.6);  // round a shelf block: about 0.7 m at least
  // None of the new path's segments comes near the blocked box.
  for (std::size_t i = 1; i < around.landmarks.size(); ++i) {
    const Pose& a = around.landmarks[i - 1];
    const Pose& b = around.landmarks[i];
    for (int k = 0; k <= 100; ++k) {
      const double t = k / 100.0;
      const double px = a.x + (b.x - a.x) * t, py = a.y + (b.y - a.y) * t;
      const double dx = std::max({blocked.min_x - px, 0.0, px - blocked.max_x});
      const double dy = std::max({blocked.min_y - py, 0.0, py - blocked.max_y});
      EXPECT_GE(std::hypot(dx, dy), options.footprint.half_size - 1e-9);
    }
  }

  // The grid route goes round too, and both come back when the obstacle is removed.
  const GridRoute grid = planner.plan_grid(Cell{2, 7}, Cell{6, 7});
  ASSERT_TRUE(grid);
  EXPECT_EQ(std::count(grid.cells.begin(), grid.cells.end(), Cell{4, 7}), 0);
  EXPECT_GT(grid.cells.size(), 5u);
  EXPECT_TRUE(planner.geometry().remove_obstacle(id));
  EXPECT_FALSE(planner.geometry().remove_obstacle(id));
  EXPECT_TRUE(planner.geometry().walkable(Cell{4, 7}));
  EXPECT_EQ(planner.plan_grid(Cell{2, 7}, Cell{6, 7}).cells.size(), 5u);
  const MotionResult again = planner.plan(start, goal, options);
  ASSERT_TRUE(again);
  EXPECT_LT(planar_length(again.landmarks), 0.45);
}

TEST_F(MotionTest, BlockedCellsCountUntilCleared) {
  FloorGeometry& g = planner.geometry();
  const std::uint64_t revision = g.revision();
  const ObstacleId first = g.block_cell(Cell{6, 4});
  const ObstacleId second = g.block_cell(Cell{6, 4});
  EXPECT_NE(first, second);
  EXPECT_TRUE(g.remove_obstacle(first));
  EXPECT_FALSE(g.walkable(Cell{6, 4}));  // the second still covers it
  g.block_cell(Cell{6, 4});
  g.add_obstacle(FloorBox{0.7, 0.4, 0.8, 0.5});
  EXPECT_EQ(g.added_count(), 3u);
  EXPECT_FALSE(g.walkable(Cell{6, 4}));
  EXPECT_FALSE(g.walkable(Cell{7, 4}));
  EXPECT_TRUE(g.walkable(Cell{8, 4}));  // the box only touches it
  EXPECT_TRUE(g.walkable(Cell{7, 5}));
  EXPECT_GT(g.revision(), revision);
  g.clear_obstacles();
  EXPECT_EQ(g.added_count(), 0u);
  EXPECT_TRUE(g.walkable(Cell{6, 4}));
  EXPECT_TRUE(g.walkable(Cell{7, 4}));
  EXPECT_EQ(g.obstacles().size(), g.static_count());
}

TEST_F(MotionTest, SeededPlanningIsDeterministic) {
  for (const char* name : {"RRTConnect", "KPIECE1"}) {
    MotionOptions options;
    options.planner = name;
    options.seed = 1234;
    const Pose start = planner.pose_of(Cell{2, 1}),
               goal = planner.pose_of(Cell{13, 10}, domains::heading_angle(Heading::west));
    const MotionResult a = planner.plan(start, goal, options);
    const MotionResult b = planner.plan(start, goal, options);
    ASSERT_TRUE(a && b) << name;
    ASSERT_EQ(a.raw_path.size(), b.raw_path.size()) << name;
    for (std::size_t i = 0; i < a.raw_path.size(); ++i) {
      EXPECT_EQ(a.raw_path[i].x, b.raw_path[i].x);
      EXPECT_EQ(a.raw_path[i].y, b.raw_path[i].y);
      EXPECT_EQ(a.raw_path[i].theta, b.raw_path[i].theta);
    }
    ASSERT_EQ(a.landmarks.size(), b.landmarks.size()) << name;
    for (std::size_t i = 0; i < a.landmarks.size(); ++i) {
      EXPECT_EQ(a.landmarks[i].x, b.landmarks[i].x);
      EXPECT_EQ(a.landmarks[i].y, b.landmarks[i].y);
    }
    // Another seed, another tree.
    options.seed = 4321;
    const MotionResult c = planner.plan(start, goal, options);
    ASSERT_TRUE(c);
    EXPECT_FALSE(c.raw_path.size() == a.raw_path.size() && c.raw_path[1].x == a.raw_path[1].x) << name;
  }
}

TEST_F(MotionTest, CurvedSpacesGiveFreeStraightLandmarks) {
  for (MotionSpace space : {MotionSpace::dubins, MotionSpace::reeds_shepp}) {
    for (const Query& q : kQueries) {
      MotionOptions options;
      options.space = space;
      options.seed = 21;
      options.time_limit = 2.0;
      const Pose start = planner.pose_of(q.from, domains::heading_angle(q.from_heading)),
                 goal = planner.pose_of(q.to, domains::heading_angle(q.to_heading));
      const MotionResult r = planner.plan(start, goal, options);
      SCOPED_TRACE(std::string(to_string(space)) + " to " + std::to_string(q.to.x) + "," +
                   std::to_string(q.to.y));
      ASSERT_TRUE(r) << r.status.name();
      EXPECT_TRUE(same_place(r.landmarks.front(), start));
      EXPECT_TRUE(same_place(r.landmarks.back(), goal));
      // Chords of the curves: at least as many landmarks as path vertices.
      EXPECT_GE(r.landmarks.size(), r.path.size());
      expect_landmarks_free(planner.geometry(), options.footprint, r.landmarks);
    }
  }
}

TEST_F(MotionTest, ForkliftSquareInTheOpen) {
  MotionOptions options;
  options.footprint = Footprint::cell_square(default_dock().cell_size);
  options.seed = 17;
  options.time_limit = 2.0;
  // Across the south corridor and up the staging area east of the pillar, two cells wide.
  const Pose start = planner.pose_of(Cell{2, 1}),
             goal = planner.pose_of(Cell{17, 9}, domains::heading_angle(Heading::north));
  const MotionResult r = planner.plan(start, goal, options);
  ASSERT_TRUE(r) << r.status.name();
  expect_landmarks_free(planner.geometry(), options.footprint, r.landmarks);
}

// --- Grid --------------------------------------------------------------------------------------------

TEST_F(MotionTest, GridLandmarksAreStraightWalkableRuns) {
  const Scenario& dock = default_dock();
  const FloorGeometry& g = planner.geometry();
  std::vector<Cell> floor;
  for (int y = 0; y < dock.height; ++y) {
    for (int x = 0; x < dock.width; ++x) {
      if (g.walkable(Cell{x, y})) floor.push_back(Cell{x, y});
    }
  }
  std::mt19937 random(5);
  std::uniform_int_distribution<std::size_t> pick(0, floor.size() - 1);
  for (int i = 0; i < 200; ++i) {
    const Cell a = floor[pick(random)], b = floor[pick(random)];
    const GridRoute route = planner.plan_grid(a, b);
    ASSERT_TRUE(route) << a.x << "," << a.y << " to " << b.x << "," << b.y;
    EXPECT_EQ(route.cells.front(), a);
    EXPECT_EQ(route.cells.back(), b);
    // The default dock's floor is connected round every obstacle: shortest is no shorter than Manhattan.
    EXPECT_GE(route.cells.size(), static_cast<std::size_t>(std::abs(a.x - b.x) + std::abs(a.y - b.y) + 1));
    ASSERT_FALSE(route.landmarks.empty());
    EXPECT_EQ(route.landmarks.front(), a);
    EXPECT_EQ(route.landmarks.back(), b);
    for (std::size_t k = 1; k < route.landmarks.size(); ++k) {
      const Cell p = route.landmarks[k - 1], q = route.landmarks[k];
      EXPECT_TRUE(p.x == q.x || p.y == q.y);
      EXPECT_TRUE(straight_walkable(g, p, q)) << p.x << "," << p.y << " to " << q.x << "," << q.y;
      // The KHEPERA disc can drive the run between the two cell centres.
      EXPECT_TRUE(swept_free(g, Footprint::circle(domains::khepera::kRobotRadius), planner.pose_of(p),
                             planner.pose_of(q)));
    }
  }
  // Along the south corridor and up the cross aisle: one turn.
  const GridRoute l = planner.plan_grid(Cell{2, 1}, Cell{6, 9});
  EXPECT_EQ(l.cells.size(), 13u);
  EXPECT_EQ(l.landmarks.size(), 3u);
}

TEST_F(MotionTest, GridLandmarksOfAGivenPath) {
  const FloorGeometry& g = planner.geometry();
  const std::vector<Cell> path{{1, 1}, {2, 1}, {3, 1}, {3, 2}, {3, 3}, {4, 3}};
  EXPECT_EQ(grid_landmarks(g, path), (std::vector<Cell>{{1, 1}, {3, 1}, {3, 3}, {4, 3}}));
  EXPECT_EQ(grid_landmarks(g, std::vector<Cell>{{5, 5}}), (std::vector<Cell>{{5, 5}}));
  EXPECT_TRUE(grid_landmarks(g, std::vector<Cell>{{1, 1}, {3, 1}}).empty());  // not neighbours
  EXPECT_TRUE(grid_landmarks(g, std::vector<Cell>{{2, 8}, {3, 8}}).empty());  // into shelf s1
  EXPECT_TRUE(grid_landmarks(g, std::vector<Cell>{}).empty());
  EXPECT_TRUE(straight_walkable(g, Cell{2, 7}, Cell{11, 7}));
  EXPECT_FALSE(straight_walkable(g, Cell{2, 8}, Cell{6, 8}));  // through s1-s3
  EXPECT_FALSE(straight_walkable(g, Cell{2, 1}, Cell{3, 2}));  // diagonal
  EXPECT_FALSE(planner.plan_grid(Cell{2, 1}, Cell{3, 8}));     // into a shelf
}

}  // namespace
