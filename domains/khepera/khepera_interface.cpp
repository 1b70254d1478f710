#include "domains/khepera/khepera_interface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "domains/forks/dock_floor.h"
#include "domains/primitives.h"
#include "planner/floor_geometry.h"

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
  kb::Symbol object_behind = kb::Symbol::intern("object_behind");
  kb::Symbol free = kb::Symbol::intern("free");
  kb::Symbol distance_to_nearest = kb::Symbol::intern("distance_to_nearest");
  kb::Symbol collision_imminent = kb::Symbol::intern("collision_imminent");
  kb::Symbol stalled = kb::Symbol::intern("stalled");
  kb::Symbol stretch_blocked = kb::Symbol::intern("stretch_blocked");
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

// The distance along the ray from (ox, oy) in direction (dx, dy) to the box, within `range`; `range`
// when the ray misses it (slab method).
double ray_to_box(double ox, double oy, double dx, double dy, const planner::FloorBox& b, double range) {
  double near = 0.0, far = range;
  const double o[2] = {ox, oy}, d[2] = {dx, dy}, lo[2] = {b.min_x, b.min_y}, hi[2] = {b.max_x, b.max_y};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return range;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    near = std::max(near, t0);
    far = std::min(far, t1);
    if (near > far) return range;
  }
  return near;
}

// The IR sensors that look towards each direction relative to the heading (front, right, back, left).
constexpr std::array<std::array<std::size_t, 4>, 4> kSensorsTowards{{
    {1, 2, 3, 4},  // ahead
    {4, 5, 5, 5},  // right
    {6, 7, 7, 7},  // behind
    {0, 1, 0, 0},  // left
}};

// Sensed obstacles in the stretch guard: boxes this wide (5 mm) at the points the sensors see.
constexpr double kSensedPointSize = 0.005;
// The stretch guard's footprint is this much narrower (1 mm) than the robot, so that the map's faces
// a robot on its guiding line passes at 22 mm do not count and a robot touching nothing is free.
constexpr double kGuardClearance = 0.001;

}  // namespace

KheperaInterface::KheperaInterface(KheperaWorld& world, std::size_t robot)
    : world_(world),
      robot_(robot),
      hardware_(world.hardware(robot)),
      map_(std::make_unique<planner::FloorGeometry>(dock_floor_map(world.scenario()))) {
  (void)names();  // intern every name now, not in the first cycle
}

KheperaInterface::~KheperaInterface() = default;
KheperaInterface::KheperaInterface(KheperaInterface&&) noexcept = default;

std::array<int, kProximitySensorCount> KheperaInterface::map_readings() const {
  std::array<int, kProximitySensorCount> out{};
  const Pose p = world_.pose(robot_);
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  const double cs = world_.scenario().cell_size;
  const Cell here = world_.cell_of(robot_);
  // Every cell within two of the robot's that is no floor: a wall, shelf, truck bay, or off the dock.
  std::array<planner::FloorBox, 25> boxes;
  std::size_t n = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const Cell k{here.x + dx, here.y + dy};
      if (world_.walkable(k)) continue;
      boxes[n++] = planner::FloorBox{k.x * cs, k.y * cs, (k.x + 1) * cs, (k.y + 1) * cs};
    }
  }
  if (n == 0) return out;
  const SensorFan& fan = sensor_fan();
  for (std::size_t i = 0; i < kProximitySensorCount; ++i) {
    const SensorMount& m = kProximitySensors[i];
    const double ox = p.x + c * m.x - s * m.y, oy = p.y + s * m.x + c * m.y;
    double distance = 0.0;
    for (const SensorRay& r : fan[i]) {
      const double dx = c * r.dx - s * r.dy, dy = s * r.dx + c * r.dy;
      double t = kProximityRange;
      for (std::size_t b = 0; b < n; ++b)
        t = std::min(t, ray_to_box(ox, oy, dx, dy, boxes[b], kProximityRange));
      distance += r.weight * t;
    }
    out[i] = static_cast<int>(std::lround(proximity_response(distance)));
  }
  return out;
}

bool KheperaInterface::sweep_meets_map(double x, double y, double angle, double length) const {
  const double radius = kRobotRadius - kGuardClearance;
  auto box = std::make_shared<fcl::Boxd>(length, 2 * radius, planner::kBoxHeight);
  fcl::CollisionObjectd swept(box);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tf.translation() = Eigen::Vector3d(x + std::cos(angle) * length / 2, y + std::sin(angle) * length / 2, 0.0);
  swept.setTransform(tf);
  swept.computeAABB();
  return map_->collides(swept);
}

bool KheperaInterface::way_blocked(const Pose& pose, Heading towards) const {
  const double angle = heading_angle(towards);
  const double ux = std::cos(angle), uy = std::sin(angle);
  const auto centre = world_.centre_of(domains::step(world_.cell_of(robot_), towards));
  const double along = (centre[0] - pose.x) * ux + (centre[1] - pose.y) * uy;
  return sweep_meets_map(pose.x, pose.y, angle, std::max(along, 0.0) + kRobotRadius - kGuardClearance);
}

std::vector<planner::ObstacleId> KheperaInterface::add_sensed(
    const Pose& pose, const std::array<int, kProximitySensorCount>& readings,
    const std::array<int, kProximitySensorCount>& expected) {
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  // The points the sensors see that the map does not explain, from the strongest reading of each.
  const SensorFan& fan = sensor_fan();
  std::vector<planner::ObstacleId> sensed;
  for (std::size_t i = 0; i < kProximitySensorCount; ++i) {
    if (readings[i] - expected[i] <= kUnexplainedReading) continue;
    const SensorMount& m = kProximitySensors[i];
    const double d = kProximityRange * (1.0 - readings[i] / kProximityMaximum);
    const SensorRay& axis = fan[i][kRaysPerSensor / 2];
    const double px = pose.x + c * m.x - s * m.y + d * (c * axis.dx - s * axis.dy);
    const double py = pose.y + s * m.x + c * m.y + d * (s * axis.dx + c * axis.dy);
    const double h = kSensedPointSize / 2;
    sensed.push_back(map_->add_obstacle(planner::FloorBox{px - h, py - h, px + h, py + h}));
  }
  return sensed;
}

bool KheperaInterface::stretch_blocked(const Pose& pose, Cell target) const {
  // The rectangle the footprint sweeps from the pose to the target's centre, with square ends.
  const auto centre = world_.centre_of(target);
  const double ex = centre[0] - pose.x, ey = centre[1] - pose.y;
  const double length = std::hypot(ex, ey);
  const double angle = length > 1e-6 ? std::atan2(ey, ex) : pose.theta;
  const double r = kRobotRadius - kGuardClearance;
  return sweep_meets_map(pose.x - r * std::cos(angle), pose.y - r * std::sin(angle), angle, length + 2 * r);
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
    if (synchronous_) return keep(true, arguments[0]);
    return hardware_.grasp(arguments[0].as_symbol().name()) ? ActionStatus::success : ActionStatus::failure;
  }
  if (name == n.put_box) {
    if (synchronous_) return keep(false, {});
    return hardware_.release() ? ActionStatus::success : ActionStatus::failure;
  }

  if (name == n.turn_left || name == n.turn_right) {
    if (turn_) finish_turn(ActionStatus::failure);  // a new turn replaces the one under way
    const double quarter = name == n.turn_left ? kPi / 2 : -kPi / 2;
    // With a box, back onto the centre first (kTurnCentreTolerance), unless something is behind.
    const double ahead = ahead_of_centre();
    const bool back =
        world_.dock().carried(robot_).has_value() && ahead > kTurnCentreTolerance && !last_.object_behind;
    turn_ = Turn{name, std::remainder(heading_angle(world_.heading_of(robot_)) + quarter, 2 * kPi),
                 world_.time(), back};
    // Turning to face a shelf, truck or wall with a box: about the pivot (kMaxPivotOffset). Other turns
    // keep to the centre, which leaves the robot on the line it drives along next.
    const Heading facing = name == n.turn_left ? turned_left(world_.heading_of(robot_))
                                               : turned_right(world_.heading_of(robot_));
    turn_->pivot_wanted = world_.dock().carried(robot_).has_value() &&
                          !world_.walkable(domains::step(world_.cell_of(robot_), facing));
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
    // Skewed from its heading by more than kMaxSkew (pushed, a turn cut short), the robot first turns
    // back onto it on the spot: driving on would take it off its field at an angle, and pressed against
    // a shelf row it could never move again (collision_imminent stops it at once).
    const double skew =
        std::remainder(heading_angle(world_.heading_of(robot_)) - world_.theta(robot_), 2 * kPi);
    if (s != 0 && std::abs(skew) > kMaxSkew) {
      const double wheel = skew / world_.period() * kWheelBase / 2 / kSpeedUnit;
      int u = static_cast<int>(std::lround(std::clamp(wheel, -double{kTurnSpeed}, double{kTurnSpeed})));
      if (u == 0) u = skew > 0 ? 1 : -1;
      left = -u;
      right = u;
    }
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
  drive(left, right);
  return ActionStatus::success;
}

// What KheperaWorld::grasp or put would answer now, the robot's own kept primitives of the step
// counted; reads the world only.
reactor::ActionStatus KheperaInterface::keep(bool grasp, const kb::Term& goods) {
  bool carrying = world_.dock().carried(robot_).has_value();
  for (const Intent& i : intents_) {
    if (i.told == reactor::ActionStatus::success) carrying = i.grasp;
  }
  const std::optional<Cell> place = world_.place_in_reach(robot_);
  bool ok = place.has_value();
  if (ok && grasp) ok = !carrying && world_.dock().can_grasp(*place, goods.as_symbol().name());
  if (ok && !grasp) ok = carrying && world_.dock().can_put(*place);
  const reactor::ActionStatus told = ok ? reactor::ActionStatus::success : reactor::ActionStatus::failure;
  intents_.push_back(Intent{grasp, goods, told});
  return told;
}

void KheperaInterface::apply_actions() {
  const Names& n = names();
  for (const Intent& i : intents_) {
    if (i.told == reactor::ActionStatus::failure) continue;  // told it failed: nothing to do
    const bool ok = i.grasp ? hardware_.grasp(i.goods.as_symbol().name()) : hardware_.release();
    if (!ok) statuses_.emplace_back(i.grasp ? n.grasp_box : n.put_box, reactor::ActionStatus::failure);
  }
  intents_.clear();
}

void KheperaInterface::drive(int left, int right) {
  commanded_ = WheelSpeeds{left, right};
  hardware_.set_speed(left, right);
}

void KheperaInterface::step() {
  if (turn_ && world_.crashed(robot_)) {
    finish_turn(reactor::ActionStatus::failure);
    return;
  }
  if (turn_) control_turn();
}

double KheperaInterface::ahead_of_centre() const {
  const Heading heading = world_.heading_of(robot_);
  const auto centre = world_.centre_of(world_.cell_of(robot_));
  return (world_.x(robot_) - centre[0]) * (heading == Heading::east   ? 1.0
                                           : heading == Heading::west ? -1.0
                                                                      : 0.0) +
         (world_.y(robot_) - centre[1]) * (heading == Heading::north   ? 1.0
                                           : heading == Heading::south ? -1.0
                                                                       : 0.0);
}

void KheperaInterface::control_turn() {
  if (turn_->backing) {
    // Stop backing on the centre, at something behind (as last perceived), or once the robot stalls.
    if (ahead_of_centre() > kTurnCentreTolerance && !last_.object_behind && !world_.stalled(robot_) &&
        world_.time() - turn_->started < kTurnTimeout) {
      drive(-kTurnBackSpeed, -kTurnBackSpeed);
      return;
    }
    turn_->backing = false;
    turn_->started = world_.time();  // the turn's own timeout starts now
  }
  if (turn_->pivot_wanted && !turn_->pivot) {
    // Once, where the turn proper starts: the point of the axle line that leaves the robot at most
    // kPivotSlack off its cell's centre line towards the side it turns to (kMaxPivotOffset). An offset
    // towards the other side takes the box away from the place: the turn stays about the centre.
    const Pose at = world_.pose(robot_);
    const auto centre = world_.centre_of(world_.cell_of(robot_));
    const double lx = -std::sin(at.theta), ly = std::cos(at.theta);              // the robot's left
    const double to_centre = (centre[0] - at.x) * lx + (centre[1] - at.y) * ly;  // leftwards
    const double towards = turn_->primitive == names().turn_left ? -to_centre : to_centre;
    const double excess = std::clamp(towards - kPivotSlack, 0.0, kMaxPivotOffset);
    const double p = turn_->primitive == names().turn_left ? -excess : excess;
    turn_->pivot = true;
    turn_->pivot_x = at.x + p * lx;
    turn_->pivot_y = at.y + p * ly;
  }
  const double error = std::remainder(turn_->target - world_.theta(robot_), 2 * kPi);
  if (std::abs(error) <= kTurnTolerance) {
    drive(0, 0);
    finish_turn(reactor::ActionStatus::success);
    return;
  }
  if (world_.time() - turn_->started > kTurnTimeout) {
    drive(0, 0);
    finish_turn(reactor::ActionStatus::failure);
    return;
  }
  // Wheel speeds that turn the remaining angle in one period, within the turn speed; at least one unit.
  const double omega = error / world_.period();
  const double wheel = omega * kWheelBase / 2 / kSpeedUnit;
  int u = static_cast<int>(std::lround(std::clamp(wheel, -double{kTurnSpeed}, double{kTurnSpeed})));
  if (u == 0) u = error > 0 ? 1 : -1;
  if (!turn_->pivot) {
    drive(-u, u);
    return;
  }
  // About the pivot, `p` to the robot's left: a point `s` to the left of the centre moves forward at
  // -omega (s - p), so the left wheel (s = b/2) at -omega (b/2 - p) and the right (s = -b/2) at
  // omega (b/2 + p); the same turn rate as the wheels -u, u give about the centre.
  const Pose at = world_.pose(robot_);
  const double p =
      std::clamp((turn_->pivot_x - at.x) * -std::sin(at.theta) + (turn_->pivot_y - at.y) * std::cos(at.theta),
                 -kMaxPivotOffset, kMaxPivotOffset);
  const double half = kWheelBase / 2;
  double left = -u * (half - p) / half, right = u * (half + p) / half;
  const double top = std::max(std::abs(left), std::abs(right));
  if (top > kTurnSpeed) {
    left *= kTurnSpeed / top;
    right *= kTurnSpeed / top;
  }
  // |p| <= kMaxPivotOffset < b/2: both wheels keep at least 0.54 of |u| >= 1, so neither rounds to 0.
  const int l = static_cast<int>(std::lround(left)), r = static_cast<int>(std::lround(right));
  drive(l, r);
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
  // What the robot's own sensors tell, against the static map it knows at the pose it believes.
  now.proximity = hardware_.read_proximity_sensors();
  const std::array<int, kProximitySensorCount> expected = map_readings();
  auto unexplained = [&](std::size_t towards) {
    for (std::size_t k : kSensorsTowards[towards]) {
      if (now.proximity[k] - expected[k] > kUnexplainedReading) return true;
    }
    return false;
  };
  now.object_in_front = unexplained(0);
  now.object_behind = unexplained(2);
  const Pose pose = world_.pose(robot_);
  for (Heading h : kHeadings) {
    // 0 ahead, 1 right, 2 behind, 3 left of the heading.
    const auto towards =
        static_cast<std::size_t>((static_cast<int>(h) - static_cast<int>(now.heading) + 4) % 4);
    now.free[static_cast<std::size_t>(h)] =
        world_.walkable(domains::step(now.cell, h)) && !unexplained(towards) && !way_blocked(pose, h);
  }
  const int strongest = *std::max_element(now.proximity.begin(), now.proximity.end());
  if (strongest > 0)
    now.distance = std::round(kProximityRange * (1.0 - strongest / kProximityMaximum) * 1000.0) / 1000.0;
  {
    // A turn about a pivot (kMaxPivotOffset) drives one wheel faster than the other back, but turns.
    const bool forward = !turn_ && commanded_.left + commanded_.right > 0;
    bool close = false;
    for (std::size_t k : kSensorsTowards[0])
      close = close || now.proximity[k] >= kImminentReading;
    now.collision_imminent = forward && close;
  }
  now.stalled = world_.stalled(robot_);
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
    now.ahead_of_centre = static_cast<int>(std::lround(ahead_of_centre() * 1000.0));
    now.centred = std::abs(world_.x(robot_) - centre[0]) < kCentredTolerance &&
                  std::abs(world_.y(robot_) - centre[1]) < kCentredTolerance;
    // The stretch walk_ahead drives next: to this field's centre while approaching it, else to the
    // centre of the field ahead.
    const Cell target = now.ahead_of_centre < 0 ? now.cell : domains::step(now.cell, now.heading);
    // Against the static map and the points the sensors see that it does not explain.
    const std::vector<planner::ObstacleId> sensed = add_sensed(pose, now.proximity, expected);
    now.stretch_blocked = stretch_blocked(pose, target);
    for (planner::ObstacleId id : sensed)
      map_->remove_obstacle(id);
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
  write_flag(world, n.object_behind, now.object_behind);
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
  write_flag(world, n.stretch_blocked, now.stretch_blocked);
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
