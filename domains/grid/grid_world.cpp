#include "domains/grid/grid_world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "domains/primitives.h"

namespace interrap::domains::grid {
namespace {

using detail::Percept;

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
    agents_.push_back(Agent{f.start, f.heading, 0, {}, false});
    occupant_[static_cast<std::size_t>(f.start.y * scenario.width + f.start.x)] = static_cast<int>(i);
    interfaces_.push_back(std::make_unique<GridInterface>(*this, i));
    agent_ids_.push_back(kb::Term::symbol(f.id));
  }
  place_of_field_.assign(floor_.size(), -1);
  for (int y = 0; y < scenario.height; ++y) {
    for (int x = 0; x < scenario.width; ++x) {
      const Cell c{x, y};
      if (dock_.goods_at(c) == nullptr) continue;
      place_of_field_[static_cast<std::size_t>(y * scenario.width + x)] =
          static_cast<std::int32_t>(place_views_.size());
      PlaceView& view = place_views_.emplace_back();
      view.name = symbol(dock_.place_at(c));
      view.cell = c;
    }
  }
}

const GridWorld::PlaceView& GridWorld::place_view(std::size_t place) {
  PlaceView& view = place_views_[place];
  const std::uint32_t revision = dock_.revision_at(view.cell);
  if (view.counted && view.revision == revision) return view;
  view.counted = true;
  view.revision = revision;
  // Boxes per type of goods, types in the order their first box lies (oldest first), then ordered
  // by their symbols; types beyond kMaxTypes are not perceived.
  std::array<std::pair<std::string_view, int>, PlaceView::kMaxTypes> named{};
  std::size_t types = 0;
  for (const auto& g : *dock_.goods_at(view.cell)) {
    std::size_t i = 0;
    while (i < types && named[i].first != g)
      ++i;
    if (i == types) {
      if (types == named.size()) continue;
      named[types++] = {g, 0};
    }
    ++named[i].second;
  }
  view.counts = {};
  for (std::size_t i = 0; i < types; ++i)
    view.counts[i] = {symbol(named[i].first), named[i].second};
  std::sort(view.counts.begin(), view.counts.begin() + static_cast<std::ptrdiff_t>(types),
            [](const auto& a, const auto& b) { return a.first.bits() < b.first.bits(); });
  view.types = static_cast<std::uint8_t>(types);
  return view;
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

void GridWorld::prepare_cycles() {
  for (std::size_t place = 0; place < place_views_.size(); ++place)
    place_view(place);
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    if (const auto& carried = dock_.carried(i)) symbol(*carried);
  }
}

void GridWorld::apply_actions() {
  for (auto& wif : interfaces_)
    wif->apply_intents();
}

kb::Term GridWorld::cached_symbol(std::string_view name) const {
  auto it = symbols_.find(name);
  return it != symbols_.end() ? it->second : kb::Term::symbol(name);
}

kb::Term GridWorld::symbol(std::string_view name) {
  auto it = symbols_.find(name);
  if (it != symbols_.end()) return it->second;
  const kb::Term t = kb::Term::symbol(name);
  symbols_.emplace(std::string(name), t);
  return t;
}

std::span<const reactor::PrimitiveSignature> GridInterface::primitives() const {
  return grid_primitives();
}

reactor::ActionStatus GridInterface::execute(kb::Symbol name, std::span<const kb::Term> arguments) {
  if (!world_.synchronous_) return act(name, arguments);
  if (intents_.empty()) {
    const GridWorld::Agent& me = world_.agents_[agent_];
    shadow_ = Shadow{me.cell, me.heading, world_.dock_.carried(agent_).has_value()};
  }
  Intent& intent = intents_.emplace_back();
  intent.name = name;
  intent.told = predict(name, arguments, intent);
  return intent.told;
}

// What act() would answer in the world as the step found it, with the forklift where its own earlier
// primitives of the step put it; reads the world only.
reactor::ActionStatus GridInterface::predict(kb::Symbol name, std::span<const kb::Term> arguments,
                                             Intent& intent) {
  using reactor::ActionStatus;
  const Symbols& s = symbols();
  const Cell ahead = step(shadow_.cell, shadow_.heading);
  if (name == s.walk_ahead) {
    // The forklift's own field, left by an earlier walk of this step, is free for it.
    const int other = world_.walkable(ahead) ? world_.agent_on(ahead) : -1;
    if (!world_.walkable(ahead) || (other >= 0 && other != static_cast<int>(agent_))) {
      intent.other = other;
      return ActionStatus::failure;
    }
    shadow_.cell = ahead;
    return ActionStatus::success;
  }
  if (name == s.turn_left || name == s.turn_right) {
    shadow_.heading = name == s.turn_left ? turned_left(shadow_.heading) : turned_right(shadow_.heading);
    return ActionStatus::success;
  }
  if (name == s.grasp_box) {
    if (arguments.size() != 1 || !arguments[0].is_symbol()) return ActionStatus::failure;
    intent.goods = arguments[0];
    if (shadow_.carrying || !world_.dock_.can_grasp(ahead, arguments[0].as_symbol().name()))
      return ActionStatus::failure;
    shadow_.carrying = true;
    return ActionStatus::success;
  }
  if (name == s.put_box) {
    if (!shadow_.carrying || !world_.dock_.can_put(ahead)) return ActionStatus::failure;
    shadow_.carrying = false;
    return ActionStatus::success;
  }
  return ActionStatus::failure;
}

// The kept primitives, in the order given. One the forklift was told failed changes nothing but the
// count of a blocked walk, with the forklift that stood ahead when it decided; one told success is done
// now, and when the world has changed under it since (another forklift got the field or the box
// first), its real status waits for poll_status.
void GridInterface::apply_intents() {
  for (const Intent& intent : intents_) {
    if (intent.told == reactor::ActionStatus::failure) {
      if (intent.name == symbols().walk_ahead) blocked(intent.other);
      continue;
    }
    const std::span<const kb::Term> arguments =
        intent.goods.is_none() ? std::span<const kb::Term>() : std::span<const kb::Term>(&intent.goods, 1);
    const reactor::ActionStatus status = act(intent.name, arguments);
    if (status != intent.told) statuses_.emplace_back(intent.name, status);
  }
  intents_.clear();
}

std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> GridInterface::poll_status() {
  return std::exchange(statuses_, {});
}

void GridInterface::blocked(int other) {
  GridWorld::Agent& me = world_.agents_[agent_];
  ++me.blocked;
  ++world_.blocked_moves_;
  // The mover caused the collision; the forklift ahead, if any, suffered it.
  me.pushed = true;
  me.collisions.count(true, false, other < 0);
  if (other >= 0) world_.agents_[static_cast<std::size_t>(other)].collisions.count(false, true, false);
  world_.step_collisions_.push_back(
      CollisionEvent{static_cast<int>(agent_), other, true, false, world_.time_});
}

reactor::ActionStatus GridInterface::act(kb::Symbol name, std::span<const kb::Term> arguments) {
  const Symbols& s = symbols();
  GridWorld::Agent& me = world_.agents_[agent_];
  const Cell ahead = step(me.cell, me.heading);
  if (name == s.walk_ahead) {
    const int other = world_.walkable(ahead) ? world_.agent_on(ahead) : -1;
    if (!world_.walkable(ahead) || other >= 0) {
      blocked(other);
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

// The kinds of percept, in the order a perception lists them (the high bits of Percept::key).
enum class PerceptKind : std::uint64_t {
  my_pos,
  heading,
  neighbour,
  free,
  object_in_front,
  collision_imminent,
  facing,
  distance_to_nearest,
  agent_at,
  goods_at,
  carrying,
  centred,
};

static_assert(kMaxCells <= (std::int64_t{1} << 28), "a field index must fit in the 28 bits of a percept key");

constexpr std::uint64_t percept_key(PerceptKind kind, std::uint64_t where = 0, std::uint64_t what = 0) {
  return static_cast<std::uint64_t>(kind) << 60 | (where & 0x0fffffffULL) << 32 | (what & 0xffffffffULL);
}

void GridInterface::perceive(kb::FactBase& wm) {
  // This forklift's last perception and world model are cold when a thousand perceive in turn: ask
  // for them now, so that their misses overlap with the making of the new perception.
  static_assert(sizeof(Percept) == 64, "a percept is one cache line long");
  for (std::size_t i = 0; i < perceived_.size(); ++i)
    __builtin_prefetch(perceived_.data() + i);
  if (!perceived_.empty())
    __builtin_prefetch(reinterpret_cast<const char*>(perceived_.data() + perceived_.size()) - 1);
  wm.prefetch();
  const Symbols& s = symbols();
  const GridWorld::Agent& me = world_.agents_[agent_];
  const Scenario& sc = world_.scenario_;
  // One scratch per thread: agents that perceive at once on several threads each have their own.
  thread_local GridWorld::PerceptionScratch scratch;
  std::vector<Percept>& now = scratch.now;
  now.clear();
  // A percept written whole, arguments and all: no loop over an initializer list per term.
  auto add_to = [](std::vector<Percept>& out, kb::Symbol p, std::uint64_t key, std::uint8_t arity,
                   const kb::Term& a = {}, const kb::Term& b = {}, const kb::Term& c = {}) {
    out.push_back(Percept{p, arity, key, {a, b, c}});
  };
  auto add = [&](kb::Symbol p, std::uint64_t key, std::uint8_t arity, const kb::Term& a = {},
                 const kb::Term& b = {}, const kb::Term& c = {}) { add_to(now, p, key, arity, a, b, c); };
  // Made in key order, so that the perception needs no sorting: kind by kind, directions in order,
  // forklifts in range by forklift, places row by row (the order of the fields in range is the order
  // of their absolute positions, wherever the forklift stands), goods of a place by their symbol.
  using K = PerceptKind;
  add(s.my_pos, percept_key(K::my_pos), 2, kb::Term::integer(me.cell.x), kb::Term::integer(me.cell.y));
  add(s.heading, percept_key(K::heading), 1, s.directions[static_cast<std::size_t>(me.heading)]);
  for (int d = 0; d < 4; ++d) {
    const Cell n = step(me.cell, static_cast<Heading>(d));
    if (!sc.inside(n)) continue;
    add(s.neighbour, percept_key(K::neighbour, static_cast<std::uint64_t>(d)), 3,
        s.directions[static_cast<std::size_t>(d)], kb::Term::integer(n.x), kb::Term::integer(n.y));
  }
  for (int d = 0; d < 4; ++d) {
    const Cell n = step(me.cell, static_cast<Heading>(d));
    if (world_.walkable(n) && world_.agent_on(n) < 0)
      add(s.free, percept_key(K::free, static_cast<std::uint64_t>(d)), 1,
          s.directions[static_cast<std::size_t>(d)]);
  }
  const Cell ahead = step(me.cell, me.heading);
  const int other = world_.agent_on(ahead);
  if (other >= 0) {
    add(s.object_in_front, percept_key(K::object_in_front), 0);
    add(s.collision_imminent, percept_key(K::collision_imminent), 0);
  }
  if (sc.inside(ahead)) {
    const std::int32_t place = world_.place_of_field_[static_cast<std::size_t>(ahead.y * sc.width + ahead.x)];
    if (place >= 0) {
      const kb::Term& name = world_.place_views_[static_cast<std::size_t>(place)].name;
      if (!name.as_symbol().name().empty()) add(s.facing, percept_key(K::facing), 1, name);
    }
  }
  // Distance to the nearest obstacle ahead, in metres, looking as far as the perception range.
  int free_fields = 0;
  for (Cell c = ahead; free_fields < sc.perception_range && world_.walkable(c) && world_.agent_on(c) < 0;
       c = step(c, me.heading)) {
    ++free_fields;
  }
  add(s.distance_to_nearest, percept_key(K::distance_to_nearest), 1,
      kb::Term::real(free_fields * sc.cell_size));
  std::vector<Percept>& goods_percepts = scratch.goods;
  goods_percepts.clear();
  std::vector<Percept>& agents_seen = scratch.agents;
  agents_seen.clear();
  // The fields within the range, row by row, clipped to the dock: other forklifts anywhere, goods
  // only where a shelf or truck stands (never on floor).
  const int k = sc.perception_range;
  const int x0 = std::max(0, me.cell.x - k), x1 = std::min(sc.width - 1, me.cell.x + k);
  const int y0 = std::max(0, me.cell.y - k), y1 = std::min(sc.height - 1, me.cell.y + k);
  const auto own = static_cast<std::size_t>(me.cell.y * sc.width + me.cell.x);
  const int* occupant = world_.occupant_.data();
  const std::uint8_t* floor = world_.floor_.data();
  for (int y = y0; y <= y1; ++y) {
    const auto row = static_cast<std::size_t>(y * sc.width);
    for (int x = x0; x <= x1; ++x) {
      const std::size_t field = row + static_cast<std::size_t>(x);
      if (field == own) continue;
      if (const int a = occupant[field]; a >= 0) {
        add_to(agents_seen, s.agent_at, percept_key(K::agent_at, static_cast<std::uint64_t>(a)), 3,
               world_.agent_ids_[static_cast<std::size_t>(a)], kb::Term::integer(x), kb::Term::integer(y));
      }
      if (floor[field] != 0) continue;
      const std::int32_t place = world_.place_of_field_[field];
      if (place < 0) continue;  // a wall
      const GridWorld::PlaceView& view = world_.place_view(static_cast<std::size_t>(place));
      for (std::size_t i = 0; i < view.types; ++i) {
        const auto& [g, n] = view.counts[i];
        add_to(goods_percepts, s.goods_at, percept_key(K::goods_at, field, g.bits()), 3, view.name, g,
               kb::Term::integer(n));
      }
    }
  }
  // The forklifts in range by forklift, so that one that moved is the same key with a new field (a
  // replace in place, its first argument unchanged); there are few, so an insertion sort.
  for (std::size_t m = 1; m < agents_seen.size(); ++m) {
    for (std::size_t at = m; at > 0 && agents_seen[at - 1].key > agents_seen[at].key; --at)
      std::swap(agents_seen[at - 1], agents_seen[at]);
  }
  now.insert(now.end(), agents_seen.begin(), agents_seen.end());
  now.insert(now.end(), goods_percepts.begin(), goods_percepts.end());
  if (const auto& carried = world_.dock_.carried(agent_))
    add(s.carrying, percept_key(K::carrying), 1,
        world_.synchronous_ ? world_.cached_symbol(*carried) : world_.symbol(*carried));
  add(s.centred, percept_key(K::centred), 0);

  // Write the difference with the last perception, both in key order: a key that went is a retract,
  // one that came an assert, and a key in both with other arguments a replace_fact, done in place (my
  // position, a neighbour, the distance, where another forklift is, how many boxes of a kind).
  const std::vector<Percept>& previous = perceived_;
  std::size_t i = 0, j = 0;
  while (i < previous.size() || j < now.size()) {
    if (j == now.size() || (i < previous.size() && previous[i].key < now[j].key)) {
      wm.retract_fact(previous[i].predicate, previous[i].args());
      ++i;
    } else if (i == previous.size() || now[j].key < previous[i].key) {
      wm.assert_fact(now[j].predicate, now[j].args());
      ++j;
    } else {
      const Percept& was = previous[i++];
      const Percept& is = now[j++];
      if (!std::equal(was.args().begin(), was.args().end(), is.args().begin()))
        wm.replace_fact(is.predicate, was.args(), is.args());
    }
  }
  perceived_.swap(now);
}

}  // namespace interrap::domains::grid
