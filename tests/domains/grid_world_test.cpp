// The FORKS grid world: primitives, blocking, perception, and the behaviour-only forklift at work.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "domains/dock_state.h"
#include "domains/grid/grid_world.h"
#include "domains/primitives.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/fact_base.h"
#include "kb/printer.h"
#include "reactor/pattern_library.h"

namespace interrap::domains {
namespace {

// A 6 x 4 dock: a shelf at (2, 3) with two apples, a truck at the east edge (5, 1), two forklifts.
Scenario small_dock() {
  Scenario s;
  s.name = "small";
  s.width = 6;
  s.height = 4;
  s.shelves.push_back(Shelf{"s1", {2, 3}, {"apples", "apples"}, 4, {}});
  s.trucks.push_back(Truck{"t1", {5, 1}, {}, 4, std::nullopt, {}});
  s.forklifts.push_back(Forklift{"f1", {0, 1}, Heading::east, {}});
  s.forklifts.push_back(Forklift{"f2", {2, 1}, Heading::west, {}});
  return s;
}

reactor::ActionStatus act(grid::GridWorld& w, std::size_t agent, const char* primitive) {
  return w.interface(agent).execute(kb::Symbol::intern(primitive), {});
}

reactor::ActionStatus grasp(grid::GridWorld& w, std::size_t agent, const char* goods) {
  return w.interface(agent).execute(kb::Symbol::intern("grasp_box"), std::array{kb::Term::symbol(goods)});
}

std::string facts_of(grid::GridWorld& w, std::size_t agent) {
  kb::FactBase wm;
  w.interface(agent).perceive(wm);
  return kb::format_facts(wm);
}

TEST(GridWorld, WalkAheadMovesOneFieldAndTurnsTurn) {
  Scenario s = small_dock();
  DockState dock(s);
  grid::GridWorld w(s, dock);
  EXPECT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::success);
  EXPECT_EQ(w.position(0), (Cell{1, 1}));
  EXPECT_EQ(act(w, 0, "turn_left"), reactor::ActionStatus::success);
  EXPECT_EQ(w.heading(0), Heading::north);
  EXPECT_EQ(act(w, 0, "turn_right"), reactor::ActionStatus::success);
  EXPECT_EQ(act(w, 0, "turn_right"), reactor::ActionStatus::success);
  EXPECT_EQ(w.heading(0), Heading::south);
}

TEST(GridWorld, AMoveIntoAnOccupiedFieldFailsAndIsCounted) {
  Scenario s = small_dock();
  DockState dock(s);
  grid::GridWorld w(s, dock);
  ASSERT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::success);  // f1 to (1, 1), f2 stands on (2, 1)
  EXPECT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::failure);
  EXPECT_EQ(w.position(0), (Cell{1, 1}));
  EXPECT_EQ(w.blocked_moves(), 1u);
  EXPECT_EQ(w.blocked_moves(0), 1u);
  // Leaving the dock and entering a shelf fail the same way; two forklifts never share a field.
  ASSERT_EQ(act(w, 1, "turn_left"), reactor::ActionStatus::success);   // f2 faces south
  ASSERT_EQ(act(w, 1, "walk_ahead"), reactor::ActionStatus::success);  // (2, 0)
  EXPECT_EQ(act(w, 1, "walk_ahead"), reactor::ActionStatus::failure);  // off the dock
  EXPECT_EQ(w.blocked_moves(), 2u);
  EXPECT_NE(w.position(0), w.position(1));
}

// Collision attribution (domains/collisions.h): the mover caused a blocked move, the forklift on the
// field suffered it; pushing lasts while blocked moves are at most kPushBreakSeconds apart.
TEST(GridWorld, ABlockedMoveIsCausedByTheMoverAndPushingIsTimed) {
  Scenario s = small_dock();
  DockState dock(s);
  grid::GridWorld w(s, dock);
  ASSERT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::success);  // f1 to (1, 1), next to f2
  w.step();
  EXPECT_TRUE(w.step_collisions().empty());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::failure);  // into f2, three steps running
    w.step();
  }
  ASSERT_EQ(w.step_collisions().size(), 1u);
  const CollisionEvent& e = w.step_collisions()[0];
  EXPECT_EQ(e.robot, 0);
  EXPECT_EQ(e.other, 1);
  EXPECT_TRUE(e.robot_caused);
  EXPECT_FALSE(e.other_caused);
  EXPECT_EQ(w.collisions(0).caused, 3u);
  EXPECT_EQ(w.collisions(0).caused_static, 0u);
  EXPECT_EQ(w.collisions(1).suffered, 3u);
  EXPECT_EQ(w.collisions(1).caused, 0u);
  EXPECT_DOUBLE_EQ(w.collisions(0).pushing_seconds, 3.0);
  // One step without a push continues the run, two end it.
  w.step();
  EXPECT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::failure);
  w.step();
  EXPECT_DOUBLE_EQ(w.collisions(0).pushing_seconds, 5.0);
  w.step();
  w.step();
  w.step();
  EXPECT_DOUBLE_EQ(w.collisions(0).pushing_seconds, 0.0);
  EXPECT_DOUBLE_EQ(w.collisions(0).max_pushing_seconds, 5.0);
  // Into the dock's edge: a collision with no other robot, into something static.
  ASSERT_EQ(act(w, 1, "turn_left"), reactor::ActionStatus::success);
  ASSERT_EQ(act(w, 1, "walk_ahead"), reactor::ActionStatus::success);  // (2, 0)
  EXPECT_EQ(act(w, 1, "walk_ahead"), reactor::ActionStatus::failure);
  w.step();
  ASSERT_EQ(w.step_collisions().size(), 1u);
  EXPECT_EQ(w.step_collisions()[0].other, -1);
  EXPECT_EQ(w.collisions(1).caused_static, 1u);
  EXPECT_DOUBLE_EQ(w.collisions(1).pushing_seconds, 1.0);
}

TEST(GridWorld, PerceptionNamesTheFieldsAroundTheForklift) {
  Scenario s = small_dock();
  DockState dock(s);
  grid::GridWorld w(s, dock);
  ASSERT_EQ(act(w, 0, "walk_ahead"), reactor::ActionStatus::success);
  const std::string facts = facts_of(w, 0);
  EXPECT_NE(facts.find("my_pos(1, 1)."), std::string::npos) << facts;
  EXPECT_NE(facts.find("heading(east)."), std::string::npos) << facts;
  EXPECT_NE(facts.find("object_in_front."), std::string::npos) << facts;  // f2 at (2, 1)
  EXPECT_NE(facts.find("agent_at(f2, 2, 1)."), std::string::npos) << facts;
  EXPECT_EQ(facts.find("free(east)."), std::string::npos) << facts;
  EXPECT_NE(facts.find("free(north)."), std::string::npos) << facts;
  EXPECT_NE(facts.find("neighbour(north, 1, 2)."), std::string::npos) << facts;
  EXPECT_NE(facts.find("goods_at(s1, apples, 2)."), std::string::npos) << facts;  // (2, 3) within range 2
  EXPECT_NE(facts.find("distance_to_nearest(0.0)."), std::string::npos) << facts;
}

TEST(GridWorld, PerceptionWritesOnlyWhatChanged) {
  Scenario s = small_dock();
  DockState dock(s);
  grid::GridWorld w(s, dock);
  kb::FactBase wm;
  w.interface(0).perceive(wm);
  wm.begin_cycle();
  w.interface(0).perceive(wm);
  EXPECT_EQ(wm.journal().size(), 0u) << "an unchanged world writes nothing";
  ASSERT_EQ(act(w, 0, "turn_left"), reactor::ActionStatus::success);
  w.interface(0).perceive(wm);
  // heading(east) went, heading(north) came, and the free run ahead grew from one field (f2 stands
  // on (2, 1)) to two (the perception range): nothing else changed.
  EXPECT_EQ(wm.journal().size(), 4u);
  EXPECT_TRUE(wm.contains(kb::Term::compound("distance_to_nearest", {kb::Term::real(0.2)})));
  EXPECT_TRUE(wm.contains(kb::Term::compound("heading", {kb::Term::symbol("north")})));
  EXPECT_FALSE(wm.contains(kb::Term::compound("heading", {kb::Term::symbol("east")})));
}

TEST(GridWorld, GraspAndPutMoveBoxesBetweenPlaces) {
  Scenario s = small_dock();
  s.forklifts = {Forklift{"f1", {2, 2}, Heading::north, {}}};
  DockState dock(s);
  grid::GridWorld w(s, dock);
  EXPECT_EQ(act(w, 0, "put_box"), reactor::ActionStatus::failure);  // nothing carried
  EXPECT_EQ(grasp(w, 0, "pears"), reactor::ActionStatus::failure);  // none of those there
  EXPECT_EQ(grasp(w, 0, "apples"), reactor::ActionStatus::success);
  EXPECT_EQ(dock.carried(0), std::optional<std::string>("apples"));
  EXPECT_EQ(dock.goods_at({2, 3})->size(), 1u);
  EXPECT_EQ(grasp(w, 0, "apples"), reactor::ActionStatus::failure);  // the fork is full
  EXPECT_EQ(act(w, 0, "put_box"), reactor::ActionStatus::success);
  EXPECT_EQ(dock.goods_at({2, 3})->size(), 2u);
  ASSERT_EQ(dock.transfers().size(), 2u);
  EXPECT_TRUE(dock.transfers()[0].grasped);
  EXPECT_EQ(dock.transfers()[1].place, "s1");
}

// The behaviour-only forklift (domains/forks/patterns) serves both orders of a small open dock.
TEST(GridWorld, BehaviourOnlyForkliftCompletesItsOrders) {
  Scenario s = small_dock();
  s.forklifts = {Forklift{"f1", {0, 1}, Heading::east, {}}};
  s.orders.push_back(Order{"o1", Order::Kind::load, "t1", "apples", std::nullopt, 0.0, {}});
  s.orders.push_back(Order{"o2", Order::Kind::load, "t1", "apples", std::nullopt, 5.0, {}});
  s.time_limit = 300;
  reactor::PatternLibrary library;
  kb::Diagnostics diagnostics;
  ASSERT_TRUE(load_forklift_library(WorldKind::grid, library, diagnostics)) << diagnostics.format();
  Simulation sim(s, library, RunOptions{});
  const RunSummary summary = sim.run();
  EXPECT_EQ(summary.orders_done, 2u) << summary.to_json();
  EXPECT_EQ(summary.orders_failed, 0u) << summary.to_json();
  EXPECT_EQ(summary.blocked_moves, 0u);
  EXPECT_LT(summary.sim_seconds, 300.0);
}

}  // namespace
}  // namespace interrap::domains
