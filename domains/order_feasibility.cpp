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

// The most boxes of each kind that could ever be on a truck (its load and every load order onto it)
// and on the shelves (the stock and every unload order), counting no order that `refused` rules out:
// the upper bounds of the relaxations.
struct SupplyBounds {
  std::map<std::pair<std::string, std::string>, int> on_truck;  // (truck, goods)
  std::map<std::string, int> on_shelves;                        // goods
};

SupplyBounds supply_bounds(const Scenario& scenario, const std::vector<std::optional<std::string>>& refused) {
  SupplyBounds b;
  for (const Truck& t : scenario.trucks) {
    for (const std::string& g : t.goods)
      ++b.on_truck[{t.id, g}];
  }
  for (const Shelf& s : scenario.shelves) {
    for (const std::string& g : s.goods)
      ++b.on_shelves[g];
  }
  for (std::size_t i = 0; i < scenario.orders.size(); ++i) {
    if (refused[i]) continue;
    const Order& o = scenario.orders[i];
    if (o.kind == Order::Kind::load) {
      ++b.on_truck[{o.truck, o.goods}];
    } else {
      ++b.on_shelves[o.goods];
    }
  }
  return b;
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

  SupplyBounds bounds = supply_bounds(scenario, why);
  auto& on_truck = bounds.on_truck;
  auto& on_shelves = bounds.on_shelves;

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

namespace interrap::domains {

namespace {

std::string cell_words(Cell c) {
  return "(" + std::to_string(c.x) + ", " + std::to_string(c.y) + ")";
}

// The fields of the dock that a working forklift can still reach, the crashed ones standing in the
// way: one breadth-first search from all of them at once, over a grid of the floor built here
// (Scenario::is_floor, linear in the walls per field, would make a large dock quadratic).
std::vector<char> reachable_fields(const Scenario& s, const FaultAftermath& a) {
  const auto index = [&](Cell c) { return static_cast<std::size_t>(c.y) * s.width + c.x; };
  std::vector<char> floor(static_cast<std::size_t>(s.width) * s.height, 0);
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x)
      floor[index({x, y})] = 1;
  }
  for (const Cell& w : s.walls)
    if (s.inside(w)) floor[index(w)] = 0;
  for (const Shelf& sh : s.shelves)
    floor[index(sh.cell)] = 0;
  for (const Truck& t : s.trucks)
    if (s.inside(t.bay)) floor[index(t.bay)] = 0;
  for (const FaultAftermath::Crashed& c : a.crashed)
    if (s.inside(c.cell)) floor[index(c.cell)] = 0;
  std::vector<char> seen(floor.size(), 0);
  std::vector<Cell> queue;
  for (const Cell& c : a.working) {
    if (s.inside(c) && floor[index(c)] && !seen[index(c)]) {
      seen[index(c)] = 1;
      queue.push_back(c);
    }
  }
  for (std::size_t k = 0; k < queue.size(); ++k) {
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell n = step(queue[k], h);
      if (s.inside(n) && floor[index(n)] && !seen[index(n)]) {
        seen[index(n)] = 1;
        queue.push_back(n);
      }
    }
  }
  return seen;
}

}  // namespace

std::vector<std::optional<std::string>> orders_lost_to_faults(const Scenario& scenario,
                                                              const FaultAftermath& aftermath,
                                                              const std::vector<bool>& open) {
  const std::vector<Order>& orders = scenario.orders;
  std::vector<std::optional<std::string>> why(orders.size());
  if (aftermath.crashed.empty()) return why;

  std::string crashed_words;
  for (const FaultAftermath::Crashed& c : aftermath.crashed)
    crashed_words += (crashed_words.empty() ? "" : ", ") + c.id + " on " + cell_words(c.cell);
  const std::vector<char> reach = reachable_fields(scenario, aftermath);
  const auto served = [&](Cell place) {
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell n = step(place, h);
      if (scenario.inside(n) && reach[static_cast<std::size_t>(n.y) * scenario.width + n.x]) return true;
    }
    return false;
  };
  const auto unserved = [&](const std::string& what) {
    return "no working forklift can reach a field serving " + what + " (crashed: " + crashed_words + ")";
  };
  bool any_shelf_served = false;
  for (const Shelf& s : scenario.shelves)
    any_shelf_served = any_shelf_served || served(s.cell);

  for (std::size_t i = 0; i < orders.size(); ++i) {
    if (i >= open.size() || !open[i]) continue;
    const Order& o = orders[i];
    const Truck* truck = nullptr;
    for (const Truck& t : scenario.trucks)
      if (t.id == o.truck) truck = &t;
    if (truck != nullptr && !served(truck->bay)) {
      why[i] = unserved("truck " + o.truck);
    } else if (o.shelf) {
      for (const Shelf& s : scenario.shelves)
        if (s.id == *o.shelf && !served(s.cell)) why[i] = unserved("shelf " + s.id);
    } else if (!any_shelf_served) {
      why[i] = unserved("any shelf");
    }
  }

  // Boxes gone with a crashed forklift: of a kind taken from a truck, the unloads of it from that
  // truck; taken from a shelf, the loads of it. Supply as in impossible_orders, less what was lost.
  std::map<std::pair<std::string, std::string>, int> lost;  // (truck or "", goods)
  for (const FaultAftermath::Crashed& c : aftermath.crashed) {
    if (!c.goods) continue;
    const bool from_truck = std::any_of(scenario.trucks.begin(), scenario.trucks.end(),
                                        [&](const Truck& t) { return t.id == c.box_from; });
    ++lost[{from_truck ? c.box_from : std::string(), *c.goods}];
  }
  const std::vector<std::optional<std::string>> before = impossible_orders(scenario);
  SupplyBounds bounds = supply_bounds(scenario, before);
  for (const auto& [key, n] : lost) {
    const auto& [truck, goods] = key;
    const bool unload = !truck.empty();
    const int supply = unload ? bounds.on_truck[key] : bounds.on_shelves[goods];
    std::vector<std::size_t> group;  // the orders that draw on that supply, released last first
    for (std::size_t i = 0; i < orders.size(); ++i) {
      const Order& o = orders[i];
      if (before[i] || o.goods != goods) continue;
      const bool draws =
          unload ? o.kind == Order::Kind::unload && o.truck == truck : o.kind == Order::Kind::load;
      if (draws) group.push_back(i);
    }
    int excess = static_cast<int>(group.size()) - (supply - n);
    std::stable_sort(group.begin(), group.end(),
                     [&](std::size_t a, std::size_t b) { return orders[a].release > orders[b].release; });
    for (std::size_t i : group) {
      if (excess <= 0) break;
      if (i >= open.size() || !open[i]) continue;
      if (why[i]) {  // explained already, it takes none of the supply
        --excess;
        continue;
      }
      why[i] = boxes(n, goods) + (n == 1 ? " was" : " were") + " lost with a crashed forklift (" +
               crashed_words + "), which leaves fewer than the orders for them";
      --excess;
    }
  }
  return why;
}

}  // namespace interrap::domains
