// Orders no fleet could do (domains/order_feasibility.h): each rule of the relaxation, which orders it
// picks, its words, and that the shipped scenarios have none.
#include "domains/order_feasibility.h"

#include <gtest/gtest.h>

#include <string>

#include "domains/embedded.h"
#include "kb/diagnostic.h"

namespace interrap::domains {
namespace {

Scenario shipped(const std::string& name) {
  const std::string path = "domains/forks/scenarios/" + name;
  kb::Diagnostics d;
  auto s = parse_scenario(embedded_file(path), path, d);
  EXPECT_TRUE(s.has_value()) << d.format();
  return s ? *s : Scenario{};
}

// A dock with one shelf (two apples, room for four) and one truck (a pear, room for three).
Scenario small_dock() {
  Scenario s;
  s.width = 6;
  s.height = 4;
  s.shelves.push_back(Shelf{"s1", Cell{1, 2}, {"apples", "apples"}, 4, {}});
  Truck t;
  t.id = "t1";
  t.bay = Cell{5, 1};
  t.goods = {"pears"};
  t.capacity = 3;
  s.trucks.push_back(t);
  return s;
}

void add(Scenario& s, std::string id, Order::Kind kind, std::string goods, double release) {
  Order o;
  o.id = std::move(id);
  o.kind = kind;
  o.truck = "t1";
  o.goods = std::move(goods);
  o.release = release;
  s.orders.push_back(o);
}

TEST(OrderFeasibility, TheShippedScenariosHaveNoImpossibleOrder) {
  for (const char* name : {"default.yaml", "tiny.yaml", "crowded.yaml"}) {
    const Scenario s = shipped(name);
    ASSERT_FALSE(s.orders.empty()) << name;
    for (const auto& why : impossible_orders(s))
      EXPECT_FALSE(why.has_value()) << name << ": " << why.value_or("");
  }
}

TEST(OrderFeasibility, UnloadsBeyondWhatATruckEverHoldsAreTheLastReleased) {
  Scenario s = small_dock();
  add(s, "late", Order::Kind::unload, "pears", 50);
  add(s, "early", Order::Kind::unload, "pears", 10);
  const auto why = impossible_orders(s);
  ASSERT_EQ(why.size(), 2u);
  EXPECT_EQ(why[0].value_or(""),
            "truck t1 never holds more than 1 box of pears and this is the 2nd order to unload them");
  EXPECT_FALSE(why[1].has_value());
}

TEST(OrderFeasibility, ALoadOntoTheTruckCountsAsSupplyForAnUnload) {
  Scenario s = small_dock();
  add(s, "u1", Order::Kind::unload, "pears", 0);
  add(s, "u2", Order::Kind::unload, "apples", 0);
  add(s, "l1", Order::Kind::load, "apples", 0);
  const auto why = impossible_orders(s);
  for (const auto& w : why)
    EXPECT_FALSE(w.has_value()) << w.value_or("");
}

TEST(OrderFeasibility, LoadsBeyondTheStockAndEveryUnloadAreRefusedInFileOrderOnTies) {
  Scenario s = small_dock();
  add(s, "l1", Order::Kind::load, "apples", 0);
  add(s, "l2", Order::Kind::load, "apples", 0);
  add(s, "l3", Order::Kind::load, "apples", 0);
  const auto why = impossible_orders(s);
  EXPECT_FALSE(why[0].has_value());
  EXPECT_FALSE(why[1].has_value());
  EXPECT_EQ(why[2].value_or(""),
            "the shelves never hold more than 2 boxes of apples and this is the 3rd order to load them");
}

TEST(OrderFeasibility, LoadsBeyondTheTrucksRoomAreRefused) {
  Scenario s = small_dock();
  s.shelves[0].goods = {"apples", "apples", "apples", "apples"};
  for (int i = 1; i <= 4; ++i)
    add(s, "l" + std::to_string(i), Order::Kind::load, "apples", i);
  const auto why = impossible_orders(s);
  // Room for three, one taken by the pear.
  EXPECT_FALSE(why[0].has_value());
  EXPECT_FALSE(why[1].has_value());
  EXPECT_EQ(why[2].value_or(""),
            "truck t1 never has room for more than 2 loaded boxes and this is the 3rd order to load it");
  EXPECT_EQ(why[3].value_or(""),
            "truck t1 never has room for more than 2 loaded boxes and this is the 4th order to load it");
}

TEST(OrderFeasibility, AnOrderReleasedWhenItsTruckHasLeftIsRefusedAndGivesNothing) {
  Scenario s = small_dock();
  s.trucks[0].leaves_at = 30.0;
  add(s, "gone", Order::Kind::unload, "pears", 30);
  add(s, "then", Order::Kind::load, "pears", 40);
  const auto why = impossible_orders(s);
  EXPECT_EQ(why[0].value_or(""), "truck t1 leaves at 30 s, before the order is released");
  EXPECT_EQ(why[1].value_or(""), "truck t1 leaves at 30 s, before the order is released");
}

TEST(OrderFeasibility, AnUnloadRefusedForItsDepartureSuppliesNoLoad) {
  Scenario s = small_dock();
  s.shelves[0].goods.clear();
  Truck t2;
  t2.id = "t2";
  t2.bay = Cell{5, 2};
  t2.leaves_at = 5.0;
  t2.goods = {"plums"};
  s.trucks.push_back(t2);
  Order u;
  u.id = "u";
  u.kind = Order::Kind::unload;
  u.truck = "t2";
  u.goods = "plums";
  u.release = 10;
  s.orders.push_back(u);
  add(s, "l", Order::Kind::load, "plums", 20);
  const auto why = impossible_orders(s);
  EXPECT_EQ(why[0].value_or(""), "truck t2 leaves at 5 s, before the order is released");
  EXPECT_EQ(why[1].value_or(""),
            "the shelves never hold more than 0 boxes of plums and this is the 1st order to load them");
}

// --- After the faults (orders_lost_to_faults) ---------------------------------------------------

FaultAftermath::Crashed crashed_at(std::string id, Cell c) {
  return FaultAftermath::Crashed{std::move(id), c, std::nullopt, {}};
}

TEST(OrdersLostToFaults, ATruckWhoseEveryServingFieldACrashedForkliftHoldsIsLost) {
  Scenario s = small_dock();  // t1's bay (5, 1) is served from (4, 1), (5, 0) and (5, 2)
  add(s, "u", Order::Kind::unload, "pears", 0);
  add(s, "l", Order::Kind::load, "apples", 0);
  FaultAftermath a;
  a.crashed = {crashed_at("c1", {4, 1}), crashed_at("c2", {5, 0}), crashed_at("c3", {5, 2})};
  a.working = {{0, 0}};
  const auto why = orders_lost_to_faults(s, a, {true, true});
  const std::string words =
      "no working forklift can reach a field serving truck t1 (crashed: c1 on (4, 1), c2 on (5, 0), c3 on "
      "(5, 2))";
  EXPECT_EQ(why[0].value_or(""), words);
  EXPECT_EQ(why[1].value_or(""), words);
}

TEST(OrdersLostToFaults, AServingFieldLeftFreeAndReachableKeepsTheOrderPossible) {
  Scenario s = small_dock();
  add(s, "u", Order::Kind::unload, "pears", 0);
  FaultAftermath a;
  a.crashed = {crashed_at("c1", {4, 1})};
  a.working = {{0, 0}};  // reaches (5, 0) by (4, 0)
  EXPECT_FALSE(orders_lost_to_faults(s, a, {true})[0].has_value());
  // Walled in by the crashed ones, the working forklift reaches none.
  a.crashed = {crashed_at("c1", {1, 0}), crashed_at("c2", {0, 1})};
  const auto why = orders_lost_to_faults(s, a, {true});
  EXPECT_EQ(why[0].value_or(""),
            "no working forklift can reach a field serving truck t1 (crashed: c1 on (1, 0), c2 on (0, 1))");
}

TEST(OrdersLostToFaults, ABoxLostOnACrashedForkliftTakesTheLastReleasedOpenOrder) {
  Scenario s = small_dock();
  s.trucks[0].goods = {"pears", "pears"};
  add(s, "late", Order::Kind::unload, "pears", 20);
  add(s, "early", Order::Kind::unload, "pears", 10);
  FaultAftermath a;
  a.crashed = {FaultAftermath::Crashed{"c1", Cell{2, 2}, std::string("pears"), "t1"}};
  a.working = {{0, 0}};
  const std::string words =
      "1 box of pears was lost with a crashed forklift (c1 on (2, 2)), which leaves fewer than the orders "
      "for "
      "them";
  auto why = orders_lost_to_faults(s, a, {true, true});
  EXPECT_EQ(why[0].value_or(""), words);
  EXPECT_FALSE(why[1].has_value());
  // The late one done, the early one is the order the lost box leaves without.
  why = orders_lost_to_faults(s, a, {false, true});
  EXPECT_FALSE(why[0].has_value());
  EXPECT_EQ(why[1].value_or(""), words);
  // With a box to spare (three pears, two orders), nothing is lost.
  s.trucks[0].goods.push_back("pears");
  why = orders_lost_to_faults(s, a, {true, true});
  EXPECT_FALSE(why[0].has_value());
  EXPECT_FALSE(why[1].has_value());
}

TEST(OrdersLostToFaults, WithoutACrashNothingIsLost) {
  Scenario s = small_dock();
  add(s, "u", Order::Kind::unload, "pears", 0);
  FaultAftermath a;
  a.working = {{0, 0}};
  EXPECT_FALSE(orders_lost_to_faults(s, a, {true})[0].has_value());
}

}  // namespace
}  // namespace interrap::domains
