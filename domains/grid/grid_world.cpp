#include "domains/grid/grid_world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "domains/primitives.h"

namespace interrap::domains::grid {
namespace {

using detail::Percept;

bool operator<(const Percept& a, const Percept& b) {
  if (a.predicate.id() != b.predicate.id()) return a.predicate.id() < b.predicate.id();
  if (a.arity != b.arity) return a.arity < b.arity;
  for (std::size_t i = 0; i < a.arity; ++i) {
    if (a.arguments[i].bits() != b.arguments[i].bits()) return a.arguments[i].bits() < b.arguments[i].bits();
    if (a.arguments[i].kind() != b.arguments[i].kind()) return a.arguments[i].kind() < b.arguments[i].kind();
  }
  return false;
}

struct Symbols {
  kb::Symbol my_pos = kb::Symbol::intern("my_pos");
  kb::Symbol heading = kb::Symbol::intern("heading");
  kb::Symbol neighbour = kb::Symbol::intern("neighbour");
  kb::Symbol free = kb::Symbol::intern("free");
  kb::Symbol object_in_front = kb::Symbol::intern("object_in_front");
  kb::Symbol facing = kb::Symbol::intern("facing");
  kb::Symbol agent_at = kb::Symbol::intern("agent_at");
  kb::Symbol goods_at = kb::Symbol::intern("goods_at");
  kb::Symbol carrying = kb::Symbol::intern("carrying");
  kb::Symbol distance_to_nearest = kb::Symbol::intern("distance_to_nearest");
  kb::Symbol collision_imminent = kb::Symbol::intern("collision_imminent");
  kb::Symbol time = kb::Symbol::intern("time");
  kb::Symbol centred = kb::Symbol::intern("centred");
  kb::Symbol walk_ahead = kb::Symbol::intern("walk_ahead");
  kb::Symbol turn_left = kb::Symbol::intern("turn_left");
  kb::Symbol turn_right = kb::Symbol::intern("turn_right");
  kb::Symbol grasp_box = kb::Symbol::intern("grasp_box");
  kb::Symbol put_box = kb::Symbol::intern("put_box");
  std::array<kb::Term, 4> directions{kb::Term::symbol("north"), kb::Term::symbol("east"),
                                     kb::Term::symbol("south"), kb::Term::symbol("west")};
};

const Symbols& symbols() {
  static const Symbols s;
  return s;
}

}  // namespace

GridWorld::GridWorld(const Scenario& scenario, DockState& dock)
    : scenario_(scenario),
      dock_(dock),
      occupant_(static_cast<std::size_t>(scenario.width * scenario.height), -1),
      floor_(static_cast<std::size_t>(scenario.width * scenario.height), 1) {
  for (const Cell& w : scenario.walls)
    floor_[static_cast<std::size_t>(w.y * scenario.width + w.x)] = 0;
  for (const Shelf& s : scenario.shelves)
    floor_[static_cast<std::size_t>(s.cell.y * scenario.width + s.cell.x)] = 0;
  for (const Truck& t : scenario.trucks)
    floor_[static_cast<std::size_t>(t.bay.y * scenario.width + t.bay.x)] = 0;
  for (std::size_t i = 0; i < scenario.forklifts.size(); ++i) {
    const Forklift& f = scenario.forklifts[i];
    agents_.push_back(Agent{f.start, f.heading, 0, {}, {}, false});
    occupant_[static_cast<std::size_t>(f.start.y * scenario.width + f.start.x)] = static_cast<int>(i);
    interfaces_.push_back(std::make_unique<GridInterface>(*this, i));
    agent_ids_.push_back(kb::Term::symbol(f.id));
  }
  place_terms_.resize(floor_.size());
  for (int y = 0; y < scenario.height; ++y) {
    for (int x = 0; x < scenario.width; ++x) {
      if (dock_.goods_at(Cell{x, y}) != nullptr)
        place_terms_[static_cast<std::size_t>(y * scenario.width + x)] = symbol(dock_.place_at(Cell{x, y}));
    }
  }
}

void GridWorld::step() {
  for (Agent& a : agents_) {
    a.collisions.end_step(a.pushed, kStepSeconds, time_ + kStepSeconds);
    a.pushed = false;
  }
  std::swap(step_collisions_, ended_step_collisions_);
  step_collisions_.clear();
  time_ += kStepSeconds;
}

bool GridWorld::walkable(Cell c) const {
  return scenario_.inside(c) && floor_[static_cast<std::size_t>(c.y * scenario_.width + c.x)] != 0;
}

kb::Term GridWorld::symbol(std::string_view name) {
  auto it = symbols_.find(name);
  if (it != symbols_.end()) return it->second;
  const kb::Term t = kb::Term::symbol(name);
  symbols_.emplace(std::string(name), t);
  return t;
}

int GridWorld::agent_on(Cell c) const {
  if (!scenario_.inside(c)) return -1;
  return occupant_[static_cast<std::size_t>(c.y * scenario_.width + c.x)];
}

std::span<const reactor::PrimitiveSignature> GridInterface::primitives() const {
  return grid_primitives();
}

reactor::ActionStatus GridInterface::execute(kb::Symbol name, std::span<const kb::Term> arguments) {
  (void)arguments;
  const Symbols& s = symbols();
  GridWorld::Agent& me = world_.agents_[agent_];
  const Cell ahead = step(me.cell, me.heading);
  if (name == s.walk_ahead) {
    const int other = world_.walkable(ahead) ? world_.agent_on(ahead) : -1;
    if (!world_.walkable(ahead) || other >= 0) {
      ++me.blocked;
      ++world_.blocked_moves_;
      // The mover caused the collision; the forklift ahead, if any, suffered it.
      me.pushed = true;
      me.collisions.count(true, false, other < 0);
      if (other >= 0) world_.agents_[static_cast<std::size_t>(other)].collisions.count(false, true, false);
      world_.step_collisions_.push_back(
          CollisionEvent{static_cast<int>(agent_), other, true, false, world_.time_});
      return reactor::ActionStatus::failure;
    }
    const int width = world_.scenario_.width;
    world_.occupant_[static_cast<std::size_t>(me.cell.y * width + me.cell.x)] = -1;
    world_.occupant_[static_cast<std::size_t>(ahead.y * width + ahead.x)] = static_cast<int>(agent_);
    me.cell = ahead;
    return reactor::ActionStatus::success;
  }
  if (name == s.turn_left) {
    me.heading = turned_left(me.heading);
    return reactor::ActionStatus::success;
  }
  if (name == s.turn_right) {
    me.heading = turned_right(me.heading);
    return reactor::ActionStatus::success;
  }
  if (name == s.grasp_box) {
    // grasp_box(Goods): a box of those goods (the checker guarantees one argument).
    if (arguments.size() != 1 || !arguments[0].is_symbol()) return reactor::ActionStatus::failure;
    return world_.dock_.grasp(agent_, ahead, arguments[0].as_symbol().name(), world_.time_)
               ? reactor::ActionStatus::success
               : reactor::ActionStatus::failure;
  }
  if (name == s.put_box) {
    return world_.dock_.put(agent_, ahead, world_.time_) ? reactor::ActionStatus::success
                                                         : reactor::ActionStatus::failure;
  }
  return reactor::ActionStatus::failure;
}

void GridInterface::perceive(kb::FactBase& wm) {
  const Symbols& s = symbols();
  const GridWorld::Agent& me = world_.agents_[agent_];
  const Scenario& sc = world_.scenario_;
  GridWorld::PerceptionScratch& scratch = world_.scratch_;
  std::vector<Percept>& now = scratch.now;
  now.clear();
  auto add = [&](kb::Symbol p, std::initializer_list<kb::Term> args) {
    Percept& f = now.emplace_back();
    f.predicate = p;
    for (const kb::Term& a : args)
      f.arguments[f.arity++] = a;
  };
  add(s.my_pos, {kb::Term::integer(me.cell.x), kb::Term::integer(me.cell.y)});
  add(s.heading, {s.directions[static_cast<std::size_t>(me.heading)]});
  for (int d = 0; d < 4; ++d) {
    const Cell n = step(me.cell, static_cast<Heading>(d));
    if (!sc.inside(n)) continue;
    add(s.neighbour,
        {s.directions[static_cast<std::size_t>(d)], kb::Term::integer(n.x), kb::Term::integer(n.y)});
    if (world_.walkable(n) && world_.agent_on(n) < 0)
      add(s.free, {s.directions[static_cast<std::size_t>(d)]});
  }
  const Cell ahead = step(me.cell, me.heading);
  const int other = world_.agent_on(ahead);
  if (other >= 0) {
    add(s.object_in_front, {});
    add(s.collision_imminent, {});
  }
  if (sc.inside(ahead)) {
    const kb::Term& place = world_.place_terms_[static_cast<std::size_t>(ahead.y * sc.width + ahead.x)];
    if (!place.is_none() && !place.as_symbol().name().empty()) add(s.facing, {place});
  }
  // Distance to the nearest obstacle ahead, in metres, looking as far as the perception range.
  int free_fields = 0;
  for (Cell c = ahead; free_fields < sc.perception_range && world_.walkable(c) && world_.agent_on(c) < 0;
       c = step(c, me.heading)) {
    ++free_fields;
  }
  add(s.distance_to_nearest, {kb::Term::real(free_fields * sc.cell_size)});
  const int k = sc.perception_range;
  for (int dy = -k; dy <= k; ++dy) {
    const int y = me.cell.y + dy;
    if (y < 0 || y >= sc.height) continue;
    for (int dx = -k; dx <= k; ++dx) {
      const Cell c{me.cell.x + dx, y};
      if (c.x < 0 || c.x >= sc.width || (dx == 0 && dy == 0)) continue;
      const auto field = static_cast<std::size_t>(y * sc.width + c.x);
      const int a = world_.occupant_[field];
      if (a >= 0) {
        add(s.agent_at,
            {world_.agent_ids_[static_cast<std::size_t>(a)], kb::Term::integer(c.x), kb::Term::integer(c.y)});
      }
      const kb::Term& place = world_.place_terms_[field];
      if (place.is_none()) continue;  // goods are only at shelves and trucks
      if (const auto* goods = world_.dock_.goods_at(c); goods != nullptr && !goods->empty()) {
        // Boxes per type of goods, in the order the types first appear: a place holds few types.
        std::array<std::pair<std::string_view, int>, 8> counts{};
        std::size_t types = 0;
        for (const auto& g : *goods) {
          std::size_t k = 0;
          while (k < types && counts[k].first != g)
            ++k;
          if (k == types) {
            if (types == counts.size()) continue;  // more types than perceived at once
            counts[types++] = {g, 0};
          }
          ++counts[k].second;
        }
        for (std::size_t k = 0; k < types; ++k) {
          const auto& [g, n] = counts[k];
          add(s.goods_at, {place, world_.symbol(g), kb::Term::integer(n)});
        }
      }
    }
  }
  if (const auto& carried = world_.dock_.carried(agent_)) add(s.carrying, {world_.symbol(*carried)});
  add(s.centred, {});

  // Sorted through indices: moving the percepts themselves would cost more than comparing them. No two
  // percepts are equal, so the order is the same whatever the sort.
  std::vector<std::uint32_t>& order = scratch.order;
  order.resize(now.size());
  for (std::size_t i = 0; i < now.size(); ++i)
    order[i] = static_cast<std::uint32_t>(i);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return now[a] < now[b]; });

  // Write the difference with the last perception. A fact that went and one that came with the same
  // predicate and first argument (my_pos, neighbour(north, ...), distance_to_nearest) are one
  // replace_fact, done in place; the rest are retracts and asserts.
  const std::vector<Percept>& previous = perceived_;
  auto& gone = scratch.gone;
  auto& came = scratch.came;
  gone.clear();
  came.clear();
  std::size_t i = 0, j = 0;
  while (i < previous.size() || j < now.size()) {
    if (j == now.size() || (i < previous.size() && previous[i] < now[order[j]])) {
      gone.push_back(&previous[i++]);
    } else if (i == previous.size() || now[order[j]] < previous[i]) {
      came.push_back(&now[order[j++]]);
    } else {
      ++i;
      ++j;
    }
  }
  auto same_key = [](const Percept* a, const Percept* b) {
    return a->predicate == b->predicate && a->arity == b->arity &&
           (a->arity == 0 || a->arguments[0] == b->arguments[0]);
  };
  for (const Percept* g : gone) {
    const Percept* c = nullptr;
    for (std::size_t m = 0; m < came.size(); ++m) {
      if (came[m] != nullptr && same_key(came[m], g)) {
        c = came[m];
        came[m] = nullptr;
        break;
      }
    }
    if (c != nullptr) {
      wm.replace_fact(g->predicate, g->args(), c->args());
    } else {
      wm.retract_fact(g->predicate, g->args());
    }
  }
  for (const Percept* c : came) {
    if (c != nullptr) wm.assert_fact(c->predicate, c->args());
  }
  perceived_.resize(now.size());
  for (std::size_t n = 0; n < now.size(); ++n)
    perceived_[n] = now[order[n]];
}

std::vector<kb::Term> GridInterface::receive() {
  return std::exchange(world_.agents_[agent_].inbox, {});
}

void GridInterface::send(const kb::Term& message) {
  (void)message;
}

}  // namespace interrap::domains::grid
