#include "domains/khepera/khepera_interface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "domains/primitives.h"

namespace interrap::domains::khepera {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::array<Heading, 4> kHeadings{Heading::north, Heading::east, Heading::south, Heading::west};

struct Names {
  kb::Symbol go = kb::Symbol::intern("go");
  kb::Symbol right_curve = kb::Symbol::intern("right_curve");
  kb::Symbol left_curve = kb::Symbol::intern("left_curve");
  kb::Symbol turn_left = kb::Symbol::intern("turn_left");
  kb::Symbol turn_right = kb::Symbol::intern("turn_right");
  kb::Symbol stop = kb::Symbol::intern("stop");
  kb::Symbol read_sensors = kb::Symbol::intern("read_sensors");
  kb::Symbol grasp_box = kb::Symbol::intern("grasp_box");
  kb::Symbol put_box = kb::Symbol::intern("put_box");

  kb::Symbol my_pos = kb::Symbol::intern("my_pos");
  kb::Symbol heading = kb::Symbol::intern("heading");
  kb::Symbol object_in_front = kb::Symbol::intern("object_in_front");
  kb::Symbol free = kb::Symbol::intern("free");
  kb::Symbol distance_to_nearest = kb::Symbol::intern("distance_to_nearest");
  kb::Symbol collision_imminent = kb::Symbol::intern("collision_imminent");
  kb::Symbol stalled = kb::Symbol::intern("stalled");
  kb::Symbol proximity = kb::Symbol::intern("proximity");
  kb::Symbol floor = kb::Symbol::intern("floor");
  kb::Symbol on_line = kb::Symbol::intern("on_line");
  kb::Symbol carrying = kb::Symbol::intern("carrying");
  kb::Symbol speed = kb::Symbol::intern("speed");
  kb::Symbol neighbour = kb::Symbol::intern("neighbour");
  kb::Symbol ahead_of_centre = kb::Symbol::intern("ahead_of_centre");
  kb::Symbol facing = kb::Symbol::intern("facing");
  kb::Symbol centred = kb::Symbol::intern("centred");

  // Indexed by Heading's value (north, east, south, west).
  std::array<kb::Term, 4> directions{kb::Term::symbol("north"), kb::Term::symbol("east"),
                                     kb::Term::symbol("south"), kb::Term::symbol("west")};
};

const Names& names() {
  static const Names n;
  return n;
}

const kb::Term& direction(Heading h) {
  return names().directions[static_cast<std::size_t>(h)];
}

std::optional<double> number(std::span<const kb::Term> arguments, std::size_t i) {
  if (i >= arguments.size() || !arguments[i].is_number()) return std::nullopt;
  const double v = arguments[i].as_number();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// Brings `predicate(now)` into the world model, replacing the value written last time.
template <std::size_t N>
void write_value(kb::FactBase& world, kb::Symbol predicate, const std::array<kb::Term, N>& old, bool had_old,
                 const std::array<kb::Term, N>& now) {
  if (world.contains(predicate, now)) return;
  world.replace_fact(predicate, had_old ? std::span<const kb::Term>(old) : std::span<const kb::Term>(now),
                     now);
}

void write_flag(kb::FactBase& world, kb::Symbol predicate, bool now) {
  const bool present = world.contains(predicate, {});
  if (now && !present) world.assert_fact(predicate, {});
  if (!now && present) world.retract_fact(predicate, {});
}

kb::Term millimetres(double metres) {
  return kb::Term::real(std::round(metres * 1000.0) / 1000.0);
}

}  // namespace

KheperaInterface::KheperaInterface(KheperaWorld& world, std::size_t robot)
    : world_(world), robot_(robot), hardware_(world.hardware(robot)) {
  (void)names();  // intern every name now, not in the first cycle
}

std::span<const reactor::PrimitiveSignature> KheperaInterface::primitives() const {
  return khepera_primitives();
}

reactor::ActionStatus KheperaInterface::execute(kb::Symbol name, std::span<const kb::Term> arguments) {
  using reactor::ActionStatus;
  const Names& n = names();
  if (world_.crashed(robot_)) return ActionStatus::failure;  // a crashed robot ignores every command
  if (name == n.read_sensors) {
    hardware_.read_proximity_sensors();
    hardware_.read_floor_sensors();
    return ActionStatus::success;
  }
  if (name == n.grasp_box) {
    if (arguments.size() != 1 || !arguments[0].is_symbol()) return ActionStatus::failure;
    return hardware_.grasp(arguments[0].as_symbol().name()) ? ActionStatus::success : ActionStatus::failure;
  }
  if (name == n.put_box) return hardware_.release() ? ActionStatus::success : ActionStatus::failure;

  if (name == n.turn_left || name == n.turn_right) {
    if (turn_) finish_turn(ActionStatus::failure);  // a new turn replaces the one under way
    const double quarter = name == n.turn_left ? kPi / 2 : -kPi / 2;
    turn_ = Turn{name, std::remainder(heading_angle(world_.heading_of(robot_)) + quarter, 2 * kPi),
                 world_.time()};
    control_turn();
    return turn_ ? ActionStatus::running : statuses_.back().second;
  }

  // Every other primitive takes over the wheels: a turn under way is abandoned.
  int left = 0, right = 0;
  if (name == n.go) {
    const std::optional<double> speed = number(arguments, 0);
    if (!speed) return ActionStatus::failure;
    const int s =
        std::clamp(static_cast<int>(std::lround(std::clamp(*speed, -1e6, 1e6))), -kMaxSpeed, kMaxSpeed);
    if (s != 0) cruise_speed_ = s;
    left = right = s;
  } else if (name == n.right_curve || name == n.left_curve) {
    const std::optional<double> intensity = number(arguments, 0);
    if (!intensity || *intensity < 0.0 || *intensity > 10.0) return ActionStatus::failure;
    // The inner wheel slows from the cruise speed (intensity 0) to standing (intensity 10).
    const int inner = static_cast<int>(std::lround(cruise_speed_ * (10.0 - *intensity) / 10.0));
    left = name == n.right_curve ? cruise_speed_ : inner;
    right = name == n.right_curve ? inner : cruise_speed_;
  } else if (name != n.stop) {
    return ActionStatus::failure;  // not a primitive of this interface
  }
  if (turn_) finish_turn(ActionStatus::failure);
  hardware_.set_speed(left, right);
  return ActionStatus::success;
}

void KheperaInterface::step() {
  if (turn_ && world_.crashed(robot_)) {
    finish_turn(reactor::ActionStatus::failure);
    return;
  }
  if (turn_) control_turn();
}

void KheperaInterface::control_turn() {
  const double error = std::remainder(turn_->target - world_.theta(robot_), 2 * kPi);
  if (std::abs(error) <= kTurnTolerance) {
    hardware_.set_speed(0, 0);
    finish_turn(reactor::ActionStatus::success);
    return;
  }
  if (world_.time() - turn_->started > kTurnTimeout) {
    hardware_.set_speed(0, 0);
    finish_turn(reactor::ActionStatus::failure);
    return;
  }
  // Wheel speeds that turn the remaining angle in one period, within the turn speed; at least one unit.
  const double omega = error / world_.period();
  const double wheel = omega * kWheelBase / 2 / kSpeedUnit;
  int u = static_cast<int>(std::lround(std::clamp(wheel, -double{kTurnSpeed}, double{kTurnSpeed})));
  if (u == 0) u = error > 0 ? 1 : -1;
  hardware_.set_speed(-u, u);
}

void KheperaInterface::finish_turn(reactor::ActionStatus status) {
  statuses_.emplace_back(turn_->primitive, status);
  turn_.reset();
}

std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> KheperaInterface::poll_status() {
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> out;
  out.swap(statuses_);
  return out;
}

void KheperaInterface::perceive(kb::FactBase& world) {
  const Names& n = names();
  Perceived now;
  now.written = true;
  now.cell = world_.cell_of(robot_);
  now.heading = world_.heading_of(robot_);
  now.object_in_front = world_.object_in_front(robot_);
  for (Heading h : kHeadings)
    now.free[static_cast<std::size_t>(h)] = world_.free(robot_, h);
  const double d = world_.distance_to_nearest(robot_);
  if (std::isfinite(d)) now.distance = std::round(d * 1000.0) / 1000.0;
  now.collision_imminent = world_.collision_imminent(robot_);
  now.stalled = world_.stalled(robot_);
  now.proximity = hardware_.read_proximity_sensors();
  now.floor = hardware_.read_floor_sensors();
  now.on_line = std::any_of(now.floor.begin(), now.floor.end(), [](int v) { return v < kLineThreshold; });
  if (const auto& goods = world_.dock().carried(robot_)) {
    if (carried_symbol_.is_none() || *goods != carried_name_) {
      carried_name_ = *goods;
      carried_symbol_ = kb::Term::symbol(*goods);
    }
    now.carrying = carried_symbol_;
  }
  now.speed = hardware_.read_speed();
  {
    const auto centre = world_.centre_of(now.cell);
    const double along = (world_.x(robot_) - centre[0]) * (now.heading == Heading::east   ? 1.0
                                                           : now.heading == Heading::west ? -1.0
                                                                                          : 0.0) +
                         (world_.y(robot_) - centre[1]) * (now.heading == Heading::north   ? 1.0
                                                           : now.heading == Heading::south ? -1.0
                                                                                           : 0.0);
    now.ahead_of_centre = static_cast<int>(std::lround(along * 1000.0));
    now.centred = std::abs(world_.x(robot_) - centre[0]) < kCentredTolerance &&
                  std::abs(world_.y(robot_) - centre[1]) < kCentredTolerance;
  }

  const bool had = last_.written;
  if (!had || !(now.cell == last_.cell)) {
    // The neighbouring cells and the place ahead change only when the robot changes cell or heading.
    for (Heading h : kHeadings) {
      if (had) {
        const Cell old = domains::step(last_.cell, h);
        const std::array<kb::Term, 3> args{direction(h), kb::Term::integer(old.x), kb::Term::integer(old.y)};
        world.retract_fact(n.neighbour, args);
      }
      const Cell c = domains::step(now.cell, h);
      if (c.x < 0 || c.y < 0 || c.x >= world_.scenario().width || c.y >= world_.scenario().height) continue;
      const std::array<kb::Term, 3> args{direction(h), kb::Term::integer(c.x), kb::Term::integer(c.y)};
      world.assert_fact(n.neighbour, args);
    }
  }
  if (!had || !(now.cell == last_.cell) || now.heading != last_.heading) {
    if (had) {
      const std::string_view old = world_.dock().place_at(domains::step(last_.cell, last_.heading));
      if (!old.empty()) world.retract_fact(n.facing, std::array<kb::Term, 1>{kb::Term::symbol(old)});
    }
    const std::string_view place = world_.dock().place_at(domains::step(now.cell, now.heading));
    if (!place.empty()) world.assert_fact(n.facing, std::array<kb::Term, 1>{kb::Term::symbol(place)});
  }
  write_value<1>(world, n.ahead_of_centre, {kb::Term::integer(last_.ahead_of_centre)}, had,
                 {kb::Term::integer(now.ahead_of_centre)});
  write_value<2>(world, n.my_pos, {kb::Term::integer(last_.cell.x), kb::Term::integer(last_.cell.y)}, had,
                 {kb::Term::integer(now.cell.x), kb::Term::integer(now.cell.y)});
  write_value<1>(world, n.heading, {direction(last_.heading)}, had, {direction(now.heading)});
  write_flag(world, n.object_in_front, now.object_in_front);
  for (Heading h : kHeadings) {
    const std::array<kb::Term, 1> args{direction(h)};
    const bool present = world.contains(n.free, args);
    if (now.free[static_cast<std::size_t>(h)] && !present) world.assert_fact(n.free, args);
    if (!now.free[static_cast<std::size_t>(h)] && present) world.retract_fact(n.free, args);
  }
  if (now.distance) {
    write_value<1>(world, n.distance_to_nearest, {millimetres(last_.distance.value_or(0.0))},
                   had && last_.distance.has_value(), {millimetres(*now.distance)});
  } else if (last_.distance) {
    world.retract_fact(n.distance_to_nearest, std::array<kb::Term, 1>{millimetres(*last_.distance)});
  }
  write_flag(world, n.collision_imminent, now.collision_imminent);
  write_flag(world, n.stalled, now.stalled);
  for (std::size_t i = 0; i < kProximitySensorCount; ++i) {
    const kb::Term sensor = kb::Term::integer(static_cast<std::int64_t>(i));
    write_value<2>(world, n.proximity, {sensor, kb::Term::integer(last_.proximity[i])}, had,
                   {sensor, kb::Term::integer(now.proximity[i])});
  }
  write_value<2>(world, n.floor, {kb::Term::integer(last_.floor[0]), kb::Term::integer(last_.floor[1])}, had,
                 {kb::Term::integer(now.floor[0]), kb::Term::integer(now.floor[1])});
  write_flag(world, n.on_line, now.on_line);
  write_flag(world, n.centred, now.centred);
  if (now.carrying != last_.carrying && last_.carrying)
    world.retract_fact(n.carrying, std::array<kb::Term, 1>{*last_.carrying});
  if (now.carrying) {
    const std::array<kb::Term, 1> args{*now.carrying};
    if (!world.contains(n.carrying, args)) world.assert_fact(n.carrying, args);
  }
  write_value<2>(world, n.speed, {kb::Term::integer(last_.speed.left), kb::Term::integer(last_.speed.right)},
                 had, {kb::Term::integer(now.speed.left), kb::Term::integer(now.speed.right)});
  last_ = std::move(now);
}

}  // namespace interrap::domains::khepera
