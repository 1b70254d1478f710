// Tests of the KHEPERA world: the robot model (sensors, kinematics, gripper), the Box2D world with its
// collision counting, the FCL perception predicates, the hardware interface and the world interface.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "domains/khepera/khepera_interface.h"
#include "domains/khepera/khepera_robot.h"
#include "domains/khepera/khepera_world.h"
#include "domains/primitives.h"
#include "kb/fact_base.h"

namespace interrap::domains::khepera {
namespace {

constexpr double kPi = std::numbers::pi;

// A dock of `width` x `height` cells of 10 cm with no walls inside; tests add what they need.
Scenario dock(int width, int height, std::uint64_t seed = 7) {
  Scenario s;
  s.name = "khepera_test";
  s.width = width;
  s.height = height;
  s.cell_size = 0.1;
  s.seed = seed;
  return s;
}

void add_robot(Scenario& s, Cell start, Heading heading = Heading::east) {
  Forklift f;
  f.id = "k" + std::to_string(s.forklifts.size());
  f.start = start;
  f.heading = heading;
  s.forklifts.push_back(f);
}

// A wall column at cell x, over the dock's whole height: its west face is at x * cell_size.
void add_wall_column(Scenario& s, int x) {
  for (int y = 0; y < s.height; ++y)
    s.walls.push_back(Cell{x, y});
}

void run_periods(KheperaWorld& world, int periods) {
  for (int i = 0; i < periods; ++i)
    world.step();
}

// The reading a sensor pointing straight at a flat wall should give, from the geometry alone: rays at
// 0 and +-aperture/2, each the distance to the wall along it (at most the range), averaged with the
// Gaussian weights of Webots' infra-red sensor, then the linear lookup table.
double expected_reading(double gap) {
  const double half = kProximityAperture / 2;
  const double side_weight = std::exp(-0.25);  // exp(-(t / a)^2) at t = a / 2
  const double centre = std::min(gap, kProximityRange);
  const double side = std::min(gap / std::cos(half), kProximityRange);
  const double distance = (centre + 2 * side_weight * side) / (1 + 2 * side_weight);
  return kProximityMaximum * std::max(0.0, 1.0 - distance / kProximityRange);
}

// --- The robot model ---------------------------------------------------------------------------------

// --- Collision attribution (domains/collisions.h) ------------------------------------------------------

TEST(KheperaCollisions, ARobotDrivingIntoAWallCausedItPushesAndStalls) {
  Scenario s = dock(10, 5);
  add_wall_column(s, 6);
  add_robot(s, {5, 2});
  KheperaWorld world(s);
  world.robot(0).set_wheel_speeds(WheelSpeeds{10, 10});
  run_periods(world, 20);  // 2 s: 16 cm at 8 cm/s, the wall is 2.25 cm away
  EXPECT_EQ(world.robot_static_collisions(), 1u);
  EXPECT_EQ(world.attribution(0).caused, 1u);
  EXPECT_EQ(world.attribution(0).caused_static, 1u);
  EXPECT_EQ(world.uncaused_collisions(), 0u);
  EXPECT_GT(world.attribution(0).pushing_seconds, 1.5);
  EXPECT_FALSE(world.stalled(0));  // not yet kStallSeconds without a break
  run_periods(world, 10);
  EXPECT_TRUE(world.stalled(0));
  const double pushed = world.attribution(0).pushing_seconds;
  // Stopped, it no longer pushes; after the break the run is over.
  world.robot(0).set_wheel_speeds(WheelSpeeds{0, 0});
  run_periods(world, 30);
  EXPECT_FALSE(world.stalled(0));
  EXPECT_DOUBLE_EQ(world.attribution(0).pushing_seconds, 0.0);
  EXPECT_NEAR(world.attribution(0).max_pushing_seconds, pushed, 0.011);
  EXPECT_EQ(world.attribution(0).caused, 1u);  // still the one contact
}

TEST(KheperaCollisions, TheMoverCausedAContactWithAStandingRobot) {
  Scenario s = dock(12, 5);
  add_robot(s, {2, 2});
  add_robot(s, {5, 2});
  KheperaWorld world(s);
  world.robot(0).set_wheel_speeds(WheelSpeeds{10, 10});
  std::vector<CollisionEvent> seen;
  for (int k = 0; k < 40 && seen.empty(); ++k) {
    world.step();
    seen = world.step_collisions();
  }
  ASSERT_EQ(seen.size(), 1u);
  const bool zero_first = seen[0].robot == 0;
  EXPECT_EQ(zero_first ? seen[0].other : seen[0].robot, 1);
  EXPECT_TRUE(zero_first ? seen[0].robot_caused : seen[0].other_caused);
  EXPECT_FALSE(zero_first ? seen[0].other_caused : seen[0].robot_caused);
  EXPECT_EQ(world.attribution(0).caused, 1u);
  EXPECT_EQ(world.attribution(1).caused, 0u);
  EXPECT_EQ(world.attribution(1).suffered, 1u);
  world.step();
  EXPECT_TRUE(world.step_collisions().empty());  // cleared at the next period
}

TEST(KheperaCollisions, TwoRobotsHeadOnBothCausedTheContact) {
  Scenario s = dock(12, 5);
  add_robot(s, {3, 2}, Heading::east);
  add_robot(s, {6, 2}, Heading::west);
  KheperaWorld world(s);
  world.robot(0).set_wheel_speeds(WheelSpeeds{10, 10});
  world.robot(1).set_wheel_speeds(WheelSpeeds{10, 10});
  run_periods(world, 30);
  EXPECT_EQ(world.robot_robot_collisions(), 1u);
  EXPECT_EQ(world.attribution(0).caused, 1u);
  EXPECT_EQ(world.attribution(1).caused, 1u);
  EXPECT_EQ(world.attribution(0).suffered + world.attribution(1).suffered, 0u);
  EXPECT_GT(world.attribution(0).pushing_seconds, 0.0);
  EXPECT_GT(world.attribution(1).pushing_seconds, 0.0);
}

TEST(KheperaModel, ProximityResponseFollowsTheWebotsLookupTable) {
  EXPECT_DOUBLE_EQ(proximity_response(0.0), 1023.0);
  EXPECT_DOUBLE_EQ(proximity_response(0.025), 511.5);
  EXPECT_DOUBLE_EQ(proximity_response(0.05), 0.0);
  EXPECT_DOUBLE_EQ(proximity_response(0.2), 0.0);
}

TEST(KheperaModel, SensorMountsAreOnTheBodyAndLookOutwards) {
  for (const SensorMount& m : kProximitySensors) {
    EXPECT_NEAR(std::hypot(m.x, m.y), kRobotRadius, 0.001);
    // Looking outwards: the direction has a positive component along the mount's radius.
    EXPECT_GT(std::cos(m.angle) * m.x + std::sin(m.angle) * m.y, 0.0);
  }
  // Six at the front and sides, two at the back.
  EXPECT_EQ(std::count_if(kProximitySensors.begin(), kProximitySensors.end(),
                          [](const SensorMount& m) { return m.x < 0; }),
            2);
}

TEST(KheperaModel, WallInFrontGivesTheExpectedFrontReadingsAndNothingBehind) {
  Scenario s = dock(10, 5);
  add_wall_column(s, 6);  // west face at x = 0.6
  add_robot(s, Cell{3, 2});
  KheperaWorld world(s);
  for (double gap : {0.010, 0.018, 0.030, 0.045}) {
    world.set_pose(0, Pose{0.6 - 0.027 - gap, 0.25, 0.0});
    const auto readings = world.hardware(0).read_proximity_sensors();
    const double expected = expected_reading(gap);
    SCOPED_TRACE("gap " + std::to_string(gap));
    // Noise is 1% of the value; 4% is four standard deviations.
    EXPECT_NEAR(readings[2], expected, 0.04 * expected + 1.0);
    EXPECT_NEAR(readings[3], expected, 0.04 * expected + 1.0);
    EXPECT_EQ(readings[6], 0);
    EXPECT_EQ(readings[7], 0);
    EXPECT_EQ(readings[0], 0);  // the side sensors look along the wall, not at it
    EXPECT_EQ(readings[5], 0);
  }
}

TEST(KheperaModel, NothingWithinRangeReadsZeroOnEverySensor) {
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5});
  KheperaWorld world(s);
  const auto readings = world.hardware(0).read_proximity_sensors();
  for (int v : readings)
    EXPECT_EQ(v, 0);
}

TEST(KheperaModel, AnotherRobotBehindIsSeenByTheBackSensors) {
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5});
  add_robot(s, Cell{4, 5});
  KheperaWorld world(s);
  world.set_pose(1, Pose{0.55 - 0.055 - 0.015, 0.55, 0.0});  // 15 mm behind robot 0
  const auto readings = world.hardware(0).read_proximity_sensors();
  EXPECT_GT(readings[6], 300);
  EXPECT_GT(readings[7], 300);
  EXPECT_EQ(readings[2], 0);
  EXPECT_EQ(readings[3], 0);
}

TEST(KheperaModel, StraightLineCoversSpeedTimesTime) {
  Scenario s = dock(20, 10);
  add_robot(s, Cell{2, 5});
  KheperaWorld world(s);
  const Pose start = world.pose(0);
  world.hardware(0).set_speed(10, 10);  // 80 mm/s
  run_periods(world, 20);               // 2 s
  const Pose end = world.pose(0);
  EXPECT_NEAR(world.time(), 2.0, 1e-12);
  EXPECT_NEAR(end.x - start.x, 10 * kSpeedUnit * 2.0, 0.0005);
  EXPECT_NEAR(end.y, start.y, 0.0001);
  EXPECT_NEAR(end.theta, start.theta, 1e-6);
  EXPECT_EQ(world.hardware(0).read_speed(), (WheelSpeeds{10, 10}));
}

TEST(KheperaModel, SpinInPlaceKeepsPosition) {
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5});
  KheperaWorld world(s);
  const Pose start = world.pose(0);
  world.hardware(0).set_speed(-5, 5);
  run_periods(world, 10);  // 1 s
  const Pose end = world.pose(0);
  EXPECT_NEAR(end.x, start.x, 0.0001);
  EXPECT_NEAR(end.y, start.y, 0.0001);
  const double omega = 10 * kSpeedUnit / kWheelBase;
  EXPECT_NEAR(end.theta, omega * 1.0, 0.005 * omega);
  EXPECT_EQ(world.hardware(0).read_speed(), (WheelSpeeds{-5, 5}));
}

TEST(KheperaModel, ArcRadiusMatchesWheelSpeeds) {
  Scenario s = dock(20, 10);
  add_robot(s, Cell{10, 3});
  KheperaWorld world(s);
  const Pose start = world.pose(0);
  const double vl = 5 * kSpeedUnit, vr = 10 * kSpeedUnit;
  const double radius = kWheelBase / 2 * (vl + vr) / (vr - vl);  // r = (b/2)(vl+vr)/(vr-vl)
  const double cx = start.x - radius * std::sin(start.theta), cy = start.y + radius * std::cos(start.theta);
  world.hardware(0).set_speed(5, 10);
  for (int i = 0; i < 40; ++i) {  // 4 s, most of a circle
    world.step();
    const Pose p = world.pose(0);
    EXPECT_NEAR(std::hypot(p.x - cx, p.y - cy), radius, 0.0005) << "after " << world.time() << " s";
  }
}

TEST(KheperaModel, WheelSpeedsAreClampedToTheLimit) {
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5});
  KheperaWorld world(s);
  world.hardware(0).set_speed(500, -500);
  EXPECT_EQ(world.robot(0).commanded_speeds(), (WheelSpeeds{kMaxSpeed, -kMaxSpeed}));
}

// --- Floor sensors -----------------------------------------------------------------------------------

TEST(KheperaModel, FloorSensorsReadDarkOverTheLineAndBrightOffIt) {
  Scenario s = dock(20, 10);
  s.lines.push_back(GuidingLine{Cell{2, 5}, Cell{15, 5}, {}});  // along y = 0.55
  add_robot(s, Cell{6, 5});
  KheperaWorld world(s);

  world.set_pose(0, Pose{0.6, 0.55, 0.0});  // centred on the line
  auto on = world.hardware(0).read_floor_sensors();
  EXPECT_LT(on[0], 100);
  EXPECT_LT(on[1], 100);

  world.set_pose(0, Pose{0.6, 0.75, 0.0});  // two cells off it
  auto off = world.hardware(0).read_floor_sensors();
  EXPECT_GT(off[0], 900);
  EXPECT_GT(off[1], 900);

  // 10 mm north of the centre line, heading east: the left sensor is past the edge, the right one on it.
  world.set_pose(0, Pose{0.6, 0.56, 0.0});
  auto edge = world.hardware(0).read_floor_sensors();
  EXPECT_GT(edge[0], 900);
  EXPECT_LT(edge[1], 100);

  // Beyond the end of the line there is only floor.
  world.set_pose(0, Pose{1.75, 0.55, 0.0});
  auto past = world.hardware(0).read_floor_sensors();
  EXPECT_GT(past[0], 900);
}

// --- Gripper and DockState ---------------------------------------------------------------------------

Scenario shelf_dock() {
  Scenario s = dock(10, 5);
  Shelf shelf;
  shelf.id = "s1";
  shelf.cell = Cell{5, 2};
  shelf.goods = {"apples", "pears"};
  shelf.capacity = 4;
  s.shelves.push_back(shelf);
  add_robot(s, Cell{4, 2}, Heading::east);
  return s;
}

TEST(KheperaGripper, GraspsTheOldestBoxAndPutsItBack) {
  KheperaWorld world(shelf_dock());
  KheperaHardware& hw = world.hardware(0);
  ASSERT_TRUE(world.place_in_reach(0).has_value());
  ASSERT_TRUE(hw.grasp());
  ASSERT_TRUE(world.dock().carried(0).has_value());
  EXPECT_EQ(*world.dock().carried(0), "apples");
  EXPECT_EQ(*world.dock().goods_at(Cell{5, 2}), std::vector<std::string>{"pears"});
  EXPECT_TRUE(world.robot(0).carrying());
  const Pose box = world.robot(0).box_pose();
  EXPECT_NEAR(box.x - world.x(0), kRobotRadius + kBoxGap + kBoxSize / 2, 1e-4);
  EXPECT_FALSE(hw.grasp());  // the gripper is full

  // Back off and turn: the box stays welded in front.
  hw.set_speed(-10, -10);
  run_periods(world, 5);
  hw.set_speed(-5, 5);
  run_periods(world, 5);
  hw.set_speed(0, 0);
  world.step();
  const Pose r = world.pose(0);
  const Pose b = world.robot(0).box_pose();
  EXPECT_NEAR(std::hypot(b.x - r.x, b.y - r.y), kRobotRadius + kBoxGap + kBoxSize / 2, 0.0005);
  EXPECT_NEAR(std::remainder(b.theta - r.theta, 2 * kPi), 0.0, 0.01);

  // Facing away from the shelf, nothing is in reach.
  EXPECT_FALSE(hw.release());
  world.set_pose(0, Pose{0.45, 0.25, 0.0});
  ASSERT_TRUE(hw.release());
  EXPECT_FALSE(world.robot(0).carrying());
  EXPECT_EQ(*world.dock().goods_at(Cell{5, 2}), (std::vector<std::string>{"pears", "apples"}));
  EXPECT_FALSE(hw.release());  // nothing carried
  ASSERT_EQ(world.dock().transfers().size(), 2u);
  EXPECT_TRUE(world.dock().transfers()[0].grasped);
  EXPECT_FALSE(world.dock().transfers()[1].grasped);
}

TEST(KheperaGripper, FailsOutOfReachOrFacingAway) {
  KheperaWorld world(shelf_dock());
  KheperaHardware& hw = world.hardware(0);
  world.set_pose(0, Pose{0.35, 0.25, 0.0});  // two cells before the shelf
  EXPECT_FALSE(hw.grasp());
  world.set_pose(0, Pose{0.45, 0.25, kPi});  // in the right cell, facing west
  EXPECT_FALSE(hw.grasp());
  world.set_pose(0, Pose{0.45, 0.25, 0.5});  // facing 29 degrees off the shelf
  EXPECT_FALSE(hw.grasp());
  EXPECT_FALSE(world.dock().carried(0).has_value());
  EXPECT_EQ(world.dock().goods_at(Cell{5, 2})->size(), 2u);
}

// --- FCL perception ----------------------------------------------------------------------------------

TEST(KheperaPerception, DistanceToNearestMatchesAnalyticDistances) {
  Scenario s = dock(20, 20);
  add_wall_column(s, 10);  // west face at x = 1.0
  add_robot(s, Cell{8, 10});
  add_robot(s, Cell{3, 10});
  KheperaWorld world(s);
  for (double gap : {0.0725, 0.030, 0.005}) {
    world.set_pose(0, Pose{1.0 - kRobotRadius - gap, 1.05, 0.3});
    EXPECT_NEAR(world.distance_to_nearest(0), gap, 0.002) << "gap " << gap;
  }
  // Robot to robot: centre distance minus both radii.
  world.set_pose(0, Pose{0.50, 1.05, 0.0});
  world.set_pose(1, Pose{0.35, 1.05, 0.0});
  EXPECT_NEAR(world.distance_to_nearest(0), 0.15 - kRobotDiameter, 0.002);
  EXPECT_NEAR(world.distance_to_nearest(1), 0.15 - kRobotDiameter, 0.002);
  // A shelf corner: the distance to the nearest point of a square.
  Scenario t = dock(10, 10);
  Shelf shelf;
  shelf.id = "s";
  shelf.cell = Cell{5, 5};  // [0.5, 0.6] x [0.5, 0.6]
  t.shelves.push_back(shelf);
  add_robot(t, Cell{3, 3});
  KheperaWorld corner(t);
  corner.set_pose(0, Pose{0.45, 0.45, 0.0});
  EXPECT_NEAR(corner.distance_to_nearest(0), std::hypot(0.05, 0.05) - kRobotRadius, 0.002);
}

TEST(KheperaPerception, FollowsSinglePhysicsStepsToo) {
  Scenario s = dock(20, 10);
  add_wall_column(s, 10);  // west face at x = 1.0
  add_robot(s, Cell{8, 5});
  KheperaWorld world(s);
  world.hardware(0).set_speed(10, 10);
  for (int i = 0; i < 7; ++i)
    world.step_physics();
  EXPECT_NEAR(world.distance_to_nearest(0), 1.0 - world.x(0) - kRobotRadius, 0.002);
  EXPECT_NEAR(world.x(0), 0.85 + 7 * 0.01 * 10 * kSpeedUnit, 1e-5);
}

TEST(KheperaPerception, CollisionImminentSweepsTheNextTwoTenthsOfASecond) {
  Scenario s = dock(20, 10);
  add_wall_column(s, 10);  // west face at x = 1.0
  add_robot(s, Cell{8, 5});
  KheperaWorld world(s);
  KheperaHardware& hw = world.hardware(0);
  world.set_pose(0, Pose{1.0 - kRobotRadius - 0.030, 0.55, 0.0});
  EXPECT_FALSE(world.collision_imminent(0));  // standing
  hw.set_speed(20, 20);                       // 16 cm/s: 32 mm in 0.2 s
  EXPECT_TRUE(world.collision_imminent(0));
  hw.set_speed(10, 10);  // 16 mm in 0.2 s
  EXPECT_FALSE(world.collision_imminent(0));
  hw.set_speed(-20, -20);  // backing away
  EXPECT_FALSE(world.collision_imminent(0));
  hw.set_speed(40, 40);  // 64 mm, but turned away from the wall
  world.set_pose(0, Pose{1.0 - kRobotRadius - 0.030, 0.55, kPi / 2});
  EXPECT_FALSE(world.collision_imminent(0));
  // A right arc from facing north curves east, into the wall: radius 53 mm, 69 degrees in 0.2 s, which
  // brings the robot 34 mm east.
  hw.set_speed(60, 20);
  EXPECT_TRUE(world.collision_imminent(0));
  hw.set_speed(20, 60);  // the same arc to the left, away from the wall
  EXPECT_FALSE(world.collision_imminent(0));
}

TEST(KheperaPerception, ObjectInFrontIsAnotherRobotAheadWithinOneCell) {
  Scenario s = dock(20, 10);
  add_wall_column(s, 12);
  add_robot(s, Cell{3, 5});
  add_robot(s, Cell{4, 5});
  KheperaWorld world(s);
  EXPECT_TRUE(world.object_in_front(0));   // robot 1 in the next cell
  EXPECT_FALSE(world.object_in_front(1));  // robot 0 is behind it
  world.set_pose(1, Pose{0.65, 0.55, 0.0});
  EXPECT_FALSE(world.object_in_front(0));  // three cells ahead
  world.set_pose(1, Pose{0.45, 0.59, 0.0});
  EXPECT_TRUE(world.object_in_front(0));  // ahead and off to the side, still in the corridor
  world.set_pose(1, Pose{0.45, 0.75, 0.0});
  EXPECT_FALSE(world.object_in_front(0));  // beside the corridor
  world.set_pose(0, Pose{1.15, 0.55, 0.0});
  EXPECT_FALSE(world.object_in_front(0));  // a wall ahead is not an object
}

TEST(KheperaPerception, FreeDirectionsAreWalkableUnoccupiedNeighbours) {
  Scenario s = dock(10, 10);
  s.walls.push_back(Cell{2, 3});
  Shelf shelf;
  shelf.id = "s";
  shelf.cell = Cell{4, 3};
  s.shelves.push_back(shelf);
  add_robot(s, Cell{3, 3});
  add_robot(s, Cell{3, 4});
  KheperaWorld world(s);
  EXPECT_FALSE(world.free(0, Heading::east));   // shelf
  EXPECT_FALSE(world.free(0, Heading::west));   // wall
  EXPECT_FALSE(world.free(0, Heading::north));  // robot 1
  EXPECT_TRUE(world.free(0, Heading::south));
  EXPECT_FALSE(world.free(1, Heading::south));  // robot 0
  Scenario edge = dock(4, 4);
  add_robot(edge, Cell{0, 0});
  KheperaWorld corner(edge);
  EXPECT_FALSE(corner.free(0, Heading::south));  // off the dock
  EXPECT_FALSE(corner.free(0, Heading::west));
  EXPECT_TRUE(corner.free(0, Heading::north));
}

// --- Collisions --------------------------------------------------------------------------------------

TEST(KheperaWorldTest, CountsRobotStaticAndRobotRobotContactsSeparately) {
  Scenario s = dock(20, 10);
  add_wall_column(s, 10);
  add_robot(s, Cell{8, 2});                 // drives into the wall
  add_robot(s, Cell{2, 6}, Heading::east);  // these two drive into each other
  add_robot(s, Cell{6, 6}, Heading::west);
  KheperaWorld world(s);
  EXPECT_EQ(world.robot_static_collisions(), 0u);
  EXPECT_EQ(world.robot_robot_collisions(), 0u);
  world.hardware(0).set_speed(20, 20);
  world.hardware(1).set_speed(20, 20);
  world.hardware(2).set_speed(20, 20);
  run_periods(world, 20);
  EXPECT_EQ(world.robot_static_collisions(), 1u);
  EXPECT_EQ(world.robot_robot_collisions(), 1u);
  EXPECT_EQ(world.collisions_of(0), 1u);
  EXPECT_EQ(world.collisions_of(1), 1u);
  EXPECT_EQ(world.collisions_of(2), 1u);
  // Pushing against the wall does not go through it.
  EXPECT_LE(world.x(0), 1.0 - kRobotRadius + 0.001);
}

// --- Determinism -------------------------------------------------------------------------------------

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h;
}

struct RunHashes {
  std::uint64_t poses = 0;
  std::uint64_t readings = 0;
};

RunHashes drive_and_hash(std::uint64_t seed) {
  Scenario s = dock(20, 12, seed);
  for (int x = 4; x < 16; x += 3) {
    Shelf shelf;
    shelf.id = "s" + std::to_string(x);
    shelf.cell = Cell{x, 6};
    s.shelves.push_back(shelf);
  }
  s.lines.push_back(GuidingLine{Cell{1, 4}, Cell{18, 4}, {}});
  for (int i = 0; i < 6; ++i)
    add_robot(s, Cell{2 + 3 * i, i % 2 == 0 ? 4 : 8}, i % 2 == 0 ? Heading::east : Heading::west);
  KheperaWorld world(s);
  RunHashes h;
  for (int period = 0; period < 150; ++period) {
    for (std::size_t i = 0; i < world.robot_count(); ++i) {
      const auto ir = world.hardware(i).read_proximity_sensors();
      const auto floor = world.hardware(i).read_floor_sensors();
      for (int v : ir)
        h.readings = mix(h.readings, static_cast<std::uint64_t>(v));
      for (int v : floor)
        h.readings = mix(h.readings, static_cast<std::uint64_t>(v));
      const int turn = static_cast<int>((period / 15 + i) % 3) - 1;
      world.hardware(i).set_speed(15 + 5 * turn, 15 - 5 * turn);
    }
    world.step();
    for (std::size_t i = 0; i < world.robot_count(); ++i) {
      const Pose p = world.pose(i);
      h.poses = mix(h.poses, std::bit_cast<std::uint64_t>(p.x));
      h.poses = mix(h.poses, std::bit_cast<std::uint64_t>(p.y));
      h.poses = mix(h.poses, std::bit_cast<std::uint64_t>(p.theta));
    }
  }
  h.poses = mix(h.poses, world.robot_robot_collisions());
  h.poses = mix(h.poses, world.robot_static_collisions());
  return h;
}

TEST(KheperaWorldTest, SameSeedGivesTheSameRunAndTheSeedOnlyMovesTheNoise) {
  const RunHashes a = drive_and_hash(11);
  const RunHashes b = drive_and_hash(11);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.readings, b.readings);
  const RunHashes c = drive_and_hash(12);
  EXPECT_EQ(a.poses, c.poses);  // noise is in the sensors only
  EXPECT_NE(a.readings, c.readings);
}

// --- The world interface -----------------------------------------------------------------------------

kb::Symbol sym(const char* name) {
  return kb::Symbol::intern(name);
}

TEST(KheperaInterfaceTest, OffersTheKheperaPrimitives) {
  Scenario s = dock(5, 5);
  add_robot(s, Cell{2, 2});
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  const auto offered = wif.primitives();
  const auto expected = khepera_primitives();
  ASSERT_EQ(offered.size(), expected.size());
  for (std::size_t i = 0; i < offered.size(); ++i)
    EXPECT_EQ(offered[i].name, expected[i].name);
}

TEST(KheperaInterfaceTest, GoAndCurvesSetTheWheelSpeeds) {
  using reactor::ActionStatus;
  Scenario s = dock(5, 5);
  add_robot(s, Cell{2, 2});
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  auto speeds = [&] { return world.robot(0).commanded_speeds(); };
  const std::array<kb::Term, 1> twenty{kb::Term::integer(20)};
  EXPECT_EQ(wif.execute(sym("go"), twenty), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{20, 20}));
  EXPECT_EQ(wif.execute(sym("right_curve"), std::array{kb::Term::integer(5)}), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{20, 10}));
  EXPECT_EQ(wif.execute(sym("left_curve"), std::array{kb::Term::real(10.0)}), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{0, 20}));
  EXPECT_EQ(wif.execute(sym("right_curve"), std::array{kb::Term::integer(0)}), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{20, 20}));
  EXPECT_EQ(wif.execute(sym("right_curve"), std::array{kb::Term::integer(11)}), ActionStatus::failure);
  EXPECT_EQ(wif.execute(sym("go"), std::array{kb::Term::symbol("fast")}), ActionStatus::failure);
  EXPECT_EQ(speeds(), (WheelSpeeds{20, 20}));  // failed primitives leave the wheels alone
  EXPECT_EQ(wif.execute(sym("go"), std::array{kb::Term::integer(-8)}), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{-8, -8}));
  EXPECT_EQ(wif.execute(sym("stop"), {}), ActionStatus::success);
  EXPECT_EQ(speeds(), (WheelSpeeds{0, 0}));
  EXPECT_EQ(wif.execute(sym("walk_ahead"), {}), ActionStatus::failure);
}

TEST(KheperaInterfaceTest, TurnsAreDurativeAndEndOnTheNextHeading) {
  using reactor::ActionStatus;
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5}, Heading::east);
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  const Pose start = world.pose(0);
  ASSERT_EQ(wif.execute(sym("turn_left"), {}), ActionStatus::running);
  std::vector<std::pair<kb::Symbol, ActionStatus>> done;
  int periods = 0;
  while (done.empty() && periods < 30) {
    world.step();
    wif.step();
    done = wif.poll_status();
    ++periods;
  }
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].first, sym("turn_left"));
  EXPECT_EQ(done[0].second, ActionStatus::success);
  EXPECT_LE(periods, 10);
  EXPECT_NEAR(world.theta(0), kPi / 2, kTurnTolerance);
  EXPECT_EQ(world.heading_of(0), Heading::north);
  EXPECT_NEAR(world.x(0), start.x, 0.001);
  EXPECT_NEAR(world.y(0), start.y, 0.001);
  EXPECT_EQ(world.robot(0).commanded_speeds(), (WheelSpeeds{0, 0}));

  // A turn abandoned for another primitive reports failure.
  ASSERT_EQ(wif.execute(sym("turn_right"), {}), ActionStatus::running);
  world.step();
  wif.step();
  EXPECT_TRUE(wif.poll_status().empty());
  EXPECT_EQ(wif.execute(sym("stop"), {}), ActionStatus::success);
  done = wif.poll_status();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].first, sym("turn_right"));
  EXPECT_EQ(done[0].second, ActionStatus::failure);
}

TEST(KheperaInterfaceTest, PerceiveWritesTheGridNamesAndOnlyWhatChanged) {
  Scenario s = dock(10, 10);
  s.lines.push_back(GuidingLine{Cell{1, 5}, Cell{8, 5}, {}});
  Shelf shelf;
  shelf.id = "s";
  shelf.cell = Cell{5, 6};
  s.shelves.push_back(shelf);
  add_robot(s, Cell{5, 5}, Heading::east);
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  kb::FactBase facts;
  wif.perceive(facts);

  auto has = [&](const char* predicate, std::vector<kb::Term> args) {
    return facts.contains(sym(predicate), args);
  };
  EXPECT_TRUE(has("my_pos", {kb::Term::integer(5), kb::Term::integer(5)}));
  EXPECT_TRUE(has("heading", {kb::Term::symbol("east")}));
  EXPECT_TRUE(has("free", {kb::Term::symbol("east")}));
  EXPECT_TRUE(has("free", {kb::Term::symbol("west")}));
  EXPECT_TRUE(has("free", {kb::Term::symbol("south")}));
  EXPECT_FALSE(has("free", {kb::Term::symbol("north")}));  // the shelf
  EXPECT_TRUE(has("on_line", {}));
  EXPECT_FALSE(has("object_in_front", {}));
  EXPECT_FALSE(has("collision_imminent", {}));
  EXPECT_TRUE(has("speed", {kb::Term::integer(0), kb::Term::integer(0)}));
  // The shelf's face is 5 cm from the centre, 25.5 mm from the left sensor (0): its reading, read back.
  const kb::Relation* nearest = facts.relation(kb::PredicateKey{sym("distance_to_nearest"), 1});
  ASSERT_NE(nearest, nullptr);
  ASSERT_EQ(nearest->size(), 1u);
  EXPECT_NEAR(nearest->row(nearest->rows()[0])[0].as_number(), 0.0255, 0.002);
  EXPECT_FALSE(has("stretch_blocked", {}));  // the field ahead is free
  const kb::Relation* proximity = facts.relation(kb::PredicateKey{sym("proximity"), 2});
  ASSERT_NE(proximity, nullptr);
  EXPECT_EQ(proximity->size(), kProximitySensorCount);
  EXPECT_TRUE(has("proximity", {kb::Term::integer(6), kb::Term::integer(0)}));
  const kb::Relation* floor = facts.relation(kb::PredicateKey{sym("floor"), 2});
  ASSERT_NE(floor, nullptr);
  EXPECT_EQ(floor->size(), 1u);
  EXPECT_LT(floor->row(floor->rows()[0])[0].as_integer(), kLineThreshold);
  EXPECT_FALSE(facts.relation(kb::PredicateKey{sym("carrying"), 1}) != nullptr &&
               facts.relation(kb::PredicateKey{sym("carrying"), 1})->size() != 0);

  // Nothing moved, no physics step: nothing to write.
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_TRUE(facts.journal().empty()) << facts.journal().size() << " changes";

  // Driving one cell east changes the position by a replace, and keeps one fact per predicate.
  wif.execute(sym("go"), std::array{kb::Term::integer(20)});
  for (int i = 0; i < 7; ++i) {
    world.step();
    wif.step();
  }
  wif.execute(sym("stop"), {});
  world.step();
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_TRUE(has("my_pos", {kb::Term::integer(6), kb::Term::integer(5)}));
  EXPECT_EQ(facts.relation(kb::PredicateKey{sym("my_pos"), 2})->size(), 1u);
  EXPECT_EQ(facts.relation(kb::PredicateKey{sym("floor"), 2})->size(), 1u);
  EXPECT_EQ(facts.relation(kb::PredicateKey{sym("proximity"), 2})->size(), kProximitySensorCount);
  EXPECT_LE(facts.relation(kb::PredicateKey{sym("distance_to_nearest"), 1})->size(), 1u);
  EXPECT_TRUE(has("free", {kb::Term::symbol("north")}));  // the shelf is now to the north-west

  // A fact the world model lost is written again.
  facts.retract_fact(sym("heading"), std::array{kb::Term::symbol("east")});
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_TRUE(has("heading", {kb::Term::symbol("east")}));
}

// A robot with a box, 10 mm off its field's centre line towards a shelf it turns to face: turned about
// its centre, the box's far corner (44 mm out) would end 54 mm towards the shelf, whose face is 50 mm
// away. It turns about a pivot instead (kMaxPivotOffset), touches nothing and puts the box.
TEST(KheperaInterfaceTest, ATurnWithABoxToFaceAShelfPivotsClearOfIt) {
  using reactor::ActionStatus;
  Scenario s = shelf_dock();  // shelf s1 east of the robot on (4, 2)
  Shelf north;
  north.id = "s2";
  north.cell = Cell{4, 3};
  north.capacity = 4;
  s.shelves.push_back(north);
  KheperaWorld world(s);
  const auto centre = world.centre_of(Cell{4, 2});
  world.set_pose(0, Pose{centre[0], centre[1] + 0.010, 0.0});
  KheperaInterface wif(world, 0);
  ASSERT_EQ(wif.execute(sym("grasp_box"), std::array{kb::Term::symbol("apples")}), ActionStatus::success);
  ASSERT_EQ(wif.execute(sym("turn_left"), {}), ActionStatus::running);
  std::vector<std::pair<kb::Symbol, ActionStatus>> done;
  for (int periods = 0; done.empty() && periods < 40; ++periods) {
    world.step();
    wif.step();
    done = wif.poll_status();
  }
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].second, ActionStatus::success);
  EXPECT_NEAR(world.theta(0), kPi / 2, kTurnTolerance);
  EXPECT_EQ(world.robot_static_collisions(), 0u);
  EXPECT_EQ(world.robot_robot_collisions(), 0u);
  // It ends at most kPivotSlack (and the controller's last millimetre) past the centre towards s2,
  // still on its field, and reaches s2.
  EXPECT_LE(world.y(0) - centre[1], kPivotSlack + 0.001);
  EXPECT_EQ(world.cell_of(0), (Cell{4, 2}));
  EXPECT_EQ(wif.execute(sym("put_box"), {}), ActionStatus::success);
  EXPECT_EQ(*world.dock().goods_at(Cell{4, 3}), std::vector<std::string>{"apples"});
}

// go() with the robot skewed 16 degrees off its heading turns it on the spot until it is within
// kMaxSkew; only then do both wheels drive forward.
TEST(KheperaInterfaceTest, GoTurnsASkewedRobotBackOntoItsHeadingFirst) {
  using reactor::ActionStatus;
  Scenario s = dock(10, 10);
  add_robot(s, Cell{5, 5}, Heading::east);
  KheperaWorld world(s);
  const auto centre = world.centre_of(Cell{5, 5});
  world.set_pose(0, Pose{centre[0], centre[1], -16.0 * kPi / 180.0});
  KheperaInterface wif(world, 0);
  const std::array<kb::Term, 1> fifteen{kb::Term::integer(15)};
  ASSERT_EQ(wif.execute(sym("go"), fifteen), ActionStatus::success);
  const WheelSpeeds spin = world.robot(0).commanded_speeds();
  EXPECT_LT(spin.left, 0);  // anticlockwise, back towards east
  EXPECT_EQ(spin.right, -spin.left);
  int periods = 0;
  while (world.robot(0).commanded_speeds() != (WheelSpeeds{15, 15}) && periods < 20) {
    world.step();
    ASSERT_EQ(wif.execute(sym("go"), fifteen), ActionStatus::success);
    ++periods;
  }
  EXPECT_LE(periods, 5);
  EXPECT_LE(std::abs(world.theta(0)), kMaxSkew);
  EXPECT_NEAR(world.x(0), centre[0], 0.002);  // it turned on the spot
}

// free(D) is the way the robot would drive, not only the field: 41 mm west of its field's centre (a
// dodge that turned before reaching it), the footprint driven south scrapes the wall on the field
// south-west, so south is not free (crowded.yaml, KHEPERA, reactive: f11 drove into the partition's
// corner four times so on 15 of 20 seeds). On the centre line, south is free.
TEST(KheperaInterfaceTest, FreeIsTheWayDrivenStraightNotOnlyTheField) {
  Scenario s = dock(10, 10);
  s.walls.push_back(Cell{4, 4});
  add_robot(s, Cell{5, 5}, Heading::east);
  KheperaWorld world(s);
  const auto centre = world.centre_of(Cell{5, 5});
  world.set_pose(0, Pose{centre[0] - 0.041, centre[1], 0.0});
  KheperaInterface wif(world, 0);
  kb::FactBase facts;
  wif.perceive(facts);
  const std::array south{kb::Term::symbol("south")};
  EXPECT_TRUE(world.walkable(Cell{5, 4}));
  EXPECT_FALSE(facts.contains(sym("free"), south));
  EXPECT_TRUE(facts.contains(sym("free"), std::array{kb::Term::symbol("north")}));
  EXPECT_TRUE(facts.contains(sym("free"), std::array{kb::Term::symbol("east")}));
  world.set_pose(0, Pose{centre[0], centre[1], 0.0});
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_TRUE(facts.contains(sym("free"), south));
}

TEST(KheperaInterfaceTest, GraspAndPutReportDockStateAndCarrying) {
  using reactor::ActionStatus;
  KheperaWorld world(shelf_dock());
  KheperaInterface wif(world, 0);
  kb::FactBase facts;
  EXPECT_EQ(wif.execute(sym("put_box"), {}), ActionStatus::failure);
  const std::array apples{kb::Term::symbol("apples")};
  EXPECT_EQ(wif.execute(sym("grasp_box"), std::array{kb::Term::symbol("plums")}), ActionStatus::failure);
  EXPECT_EQ(wif.execute(sym("grasp_box"), apples), ActionStatus::success);
  wif.perceive(facts);
  EXPECT_TRUE(facts.contains(sym("carrying"), std::array{kb::Term::symbol("apples")}));
  EXPECT_TRUE(world.dock().carried(0).has_value());
  EXPECT_EQ(wif.execute(sym("grasp_box"), apples), ActionStatus::failure);
  EXPECT_EQ(wif.execute(sym("put_box"), {}), ActionStatus::success);
  wif.perceive(facts);
  EXPECT_FALSE(facts.contains(sym("carrying"), std::array{kb::Term::symbol("apples")}));
  EXPECT_EQ(wif.execute(sym("read_sensors"), {}), ActionStatus::success);
}

TEST(KheperaInterfaceTest, ObjectInFrontAndCollisionImminentAreFacts) {
  Scenario s = dock(10, 10);
  add_robot(s, Cell{3, 5});
  add_robot(s, Cell{4, 5});
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  kb::FactBase facts;
  wif.execute(sym("go"), std::array{kb::Term::integer(30)});
  wif.perceive(facts);
  // The front sensors see robot 1, 45.5 mm away, which no shelf or wall on the map explains.
  EXPECT_TRUE(facts.contains(sym("object_in_front"), {}))
      << world.hardware(0).read_proximity_sensors()[2] << " " << wif.map_readings()[2];
  EXPECT_TRUE(facts.contains(sym("stretch_blocked"), {}));
  EXPECT_FALSE(facts.contains(sym("collision_imminent"), {}));  // not yet within 15 mm
  EXPECT_FALSE(facts.contains(sym("free"), std::array{kb::Term::symbol("east")}));
  EXPECT_TRUE(facts.contains(sym("free"), std::array{kb::Term::symbol("west")}));
  world.set_pose(1, Pose{0.42, 0.55, 0.0});  // 15.5 mm from the front sensors
  world.step_physics();                      // robot 0 drives 2.4 mm closer; the sensors sample anew
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_TRUE(facts.contains(sym("collision_imminent"), {}));
  wif.execute(sym("stop"), {});
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_FALSE(facts.contains(sym("collision_imminent"), {}));  // standing still
  EXPECT_TRUE(facts.contains(sym("object_in_front"), {}));
  world.set_pose(1, Pose{0.85, 0.55, 0.0});
  world.step_physics();
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_FALSE(facts.contains(sym("object_in_front"), {}));
  EXPECT_FALSE(facts.contains(sym("stretch_blocked"), {}));
  EXPECT_TRUE(facts.contains(sym("free"), std::array{kb::Term::symbol("east")}));
}

// A robot backing up (a turn with a box, khepera.pob) asks object_behind: the back sensors see another
// robot, which the map does not explain, but not a wall, which it does.
TEST(KheperaInterfaceTest, ObjectBehindIsWhatTheBackSensorsSeeOffTheMap) {
  Scenario s = dock(10, 10);
  add_wall_column(s, 2);
  add_robot(s, Cell{3, 5});
  add_robot(s, Cell{6, 5});
  KheperaWorld world(s);
  KheperaInterface wif(world, 1);
  kb::FactBase facts;
  world.set_pose(0, Pose{0.555, 0.55, 0.0});  // robot 0 just behind robot 1 (its back sensors, 18 mm)
  world.set_pose(1, Pose{0.63, 0.55, 0.0});
  world.step_physics();
  wif.perceive(facts);
  EXPECT_TRUE(facts.contains(sym("object_behind"), {})) << world.hardware(1).read_proximity_sensors()[6];
  EXPECT_FALSE(facts.contains(sym("object_in_front"), {}));
  // Robot 1 backs onto the wall of column 2 instead: the map explains the reading.
  world.set_pose(0, Pose{0.85, 0.55, 0.0});
  world.set_pose(1, Pose{0.335, 0.55, 0.0});
  world.step_physics();
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_GT(world.hardware(1).read_proximity_sensors()[6], 0);
  EXPECT_FALSE(facts.contains(sym("object_behind"), {}));
}

// A wall ahead is on the robot's map: it is no object in front, only a collision to come when close,
// and it blocks the stretch to the field ahead, which is the wall's.
TEST(KheperaInterfaceTest, WhatTheMapExplainsIsNoObjectInFront) {
  Scenario s = dock(10, 10);
  add_wall_column(s, 5);
  add_robot(s, Cell{4, 5});
  KheperaWorld world(s);
  KheperaInterface wif(world, 0);
  kb::FactBase facts;
  world.set_pose(0, Pose{0.44, 0.55, 0.0});  // 10 mm short of the centre: the wall 33 mm from ds2
  wif.perceive(facts);
  const auto expected = wif.map_readings();
  const auto readings = world.hardware(0).read_proximity_sensors();
  EXPECT_NEAR(expected[2], readings[2], 25) << "map " << expected[2] << ", sensor " << readings[2];
  EXPECT_NEAR(expected[2], 1023 * (1 - 0.034 / 0.05), 15);
  EXPECT_EQ(expected[6], 0);
  EXPECT_FALSE(facts.contains(sym("object_in_front"), {}));
  EXPECT_FALSE(facts.contains(sym("free"), std::array{kb::Term::symbol("east")}));
  EXPECT_TRUE(facts.contains(sym("free"), std::array{kb::Term::symbol("north")}));
  EXPECT_FALSE(facts.contains(sym("stretch_blocked"), {}));  // to this field's centre: free
  wif.execute(sym("go"), std::array{kb::Term::integer(10)});
  world.set_pose(0, Pose{0.468, 0.55, 0.0});
  world.step_physics();
  facts.begin_cycle();
  wif.perceive(facts);
  EXPECT_FALSE(facts.contains(sym("object_in_front"), {}));
  EXPECT_TRUE(facts.contains(sym("collision_imminent"), {}));
  EXPECT_TRUE(facts.contains(sym("stretch_blocked"), {}));  // past the centre: the wall's field
}

}  // namespace
}  // namespace interrap::domains::khepera
