#include "domains/order_feasibility.h"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <map>
#include <numeric>
#include <utility>

namespace interrap::domains {

namespace {

std::string boxes(int n, const std::string& goods) {
  return std::to_string(n) + (n == 1 ? " box of " : " boxes of ") + goods;
}

std::string ordinal(int n) {
  const int tens = n % 100;
  const char* suffix = tens >= 11 && tens <= 13 ? "th"
                       : n % 10 == 1            ? "st"
                       : n % 10 == 2            ? "nd"
                       : n % 10 == 3            ? "rd"
                                                : "th";
  return std::to_string(n) + suffix;
}

}  // namespace

std::vector<std::optional<std::string>> impossible_orders(const Scenario& scenario) {
  const std::vector<Order>& orders = scenario.orders;
  std::vector<std::optional<std::string>> why(orders.size());
  std::map<std::string, const Truck*> trucks;
  for (const Truck& t : scenario.trucks)
    trucks[t.id] = &t;

  // Released orders first, file order on ties: the ones released last are the ones refused.
  std::vector<std::size_t> by_release(orders.size());
  std::iota(by_release.begin(), by_release.end(), std::size_t{0});
  std::stable_sort(by_release.begin(), by_release.end(),
                   [&](std::size_t a, std::size_t b) { return orders[a].release < orders[b].release; });

  // A truck that has left takes nothing and gives nothing.
  for (std::size_t i : by_release) {
    const Order& o = orders[i];
    const auto t = trucks.find(o.truck);
    if (t == trucks.end()) continue;  // a scenario is validated: never
    if (t->second->leaves_at && o.release >= *t->second->leaves_at) {
      char at[64];
      std::snprintf(at, sizeof at, "%g s", *t->second->leaves_at);
      why[i] = "truck " + o.truck + " leaves at " + at + ", before the order is released";
    }
  }

  // The most boxes of each kind that could ever be on a truck (its load and every load order onto it)
  // and on the shelves (the stock and every unload order): the upper bounds of the relaxation.
  std::map<std::pair<std::string, std::string>, int> on_truck;  // (truck, goods)
  std::map<std::string, int> on_shelves;                        // goods
  for (const Truck& t : scenario.trucks) {
    for (const std::string& g : t.goods)
      ++on_truck[{t.id, g}];
  }
  for (const Shelf& s : scenario.shelves) {
    for (const std::string& g : s.goods)
      ++on_shelves[g];
  }
  for (std::size_t i = 0; i < orders.size(); ++i) {
    if (why[i]) continue;
    const Order& o = orders[i];
    if (o.kind == Order::Kind::load) {
      ++on_truck[{o.truck, o.goods}];
    } else {
      ++on_shelves[o.goods];
    }
  }

  // Unloads of a kind from a truck beyond what it could ever hold of it; loads of a kind beyond what
  // the shelves could ever hold; loads onto a truck beyond its room (capacity less its load, plus every
  // unload from it).
  std::map<std::pair<std::string, std::string>, int> unloads;
  std::map<std::string, int> loads;
  std::map<std::string, int> loads_onto;
  std::map<std::string, int> unloads_from;  // every unload that a departure does not rule out
  for (std::size_t i = 0; i < orders.size(); ++i) {
    if (!why[i] && orders[i].kind == Order::Kind::unload) ++unloads_from[orders[i].truck];
  }
  for (std::size_t i : by_release) {
    if (why[i]) continue;
    const Order& o = orders[i];
    if (o.kind == Order::Kind::unload) {
      const int n = ++unloads[{o.truck, o.goods}];
      const int supply = on_truck[{o.truck, o.goods}];
      if (n > supply)
        why[i] = "truck " + o.truck + " never holds more than " + boxes(supply, o.goods) +
                 " and this is the " + ordinal(n) + " order to unload them";
      continue;
    }
    const int n = ++loads[o.goods];
    const int supply = on_shelves[o.goods];
    if (n > supply) {
      why[i] = "the shelves never hold more than " + boxes(supply, o.goods) + " and this is the " +
               ordinal(n) + " order to load them";
      continue;
    }
    const Truck& t = *trucks.at(o.truck);
    const int room = t.capacity - static_cast<int>(t.goods.size()) + unloads_from[t.id];
    const int onto = ++loads_onto[t.id];
    if (onto > room)
      why[i] = "truck " + t.id + " never has room for more than " + std::to_string(std::max(room, 0)) +
               " loaded boxes and this is the " + ordinal(onto) + " order to load it";
  }
  return why;
}

}  // namespace interrap::domains
