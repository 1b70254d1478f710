#include "domains/khepera/khepera_world.h"

#include <box2d/box2d.h>
#include <fcl/fcl.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "kb/hash.h"
#include "planner/floor_geometry.h"

namespace interrap::domains::khepera {

namespace {

constexpr double kScale = kBox2dUnitsPerMetre;
constexpr double kPi = std::numbers::pi;
/// Height of the FCL boxes of the dock. The robots' spheres sit at z = 0 inside the boxes' height, so
/// every sphere-box distance FCL computes is the planar circle-rectangle distance.
constexpr double kFclHeight = 0.06;
/// collision_imminent shrinks the swept footprint by this much (see its comment in the header).
constexpr double kSweepTolerance = 0.001;
/// The largest turn one swept capsule stands for; the chord of a 22.5 degree arc of the robot's
/// smallest turning circle strays less than a millimetre from the arc.
constexpr double kSweepSegmentAngle = kPi / 8;
/// place_in_reach: how far from a place's direction a robot may face and still grasp.
constexpr double kGraspAngleTolerance = 20.0 * kPi / 180.0;
/// [Webots] khepera_gripper.wbt: ContactProperties of material "khepera", coulombFriction 0.1.
constexpr float kStaticFriction = 0.1f;

Cell neighbour(Cell c, Heading h) {
  switch (h) {
    case Heading::north:
      return Cell{c.x, c.y + 1};
    case Heading::east:
      return Cell{c.x + 1, c.y};
    case Heading::south:
      return Cell{c.x, c.y - 1};
    case Heading::west:
      return Cell{c.x - 1, c.y};
  }
  return c;
}

bool robot_like(ShapeKind k) {
  return k == ShapeKind::robot || k == ShapeKind::box;
}

fcl::Transform3d planar(double x, double y, double theta) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, 0.0);
  return t;
}

void* fcl_tag(ShapeKind kind, std::size_t index) {
  return reinterpret_cast<void*>(shape_tag(kind, index));
}
std::uintptr_t fcl_tag_of(const fcl::CollisionObjectd* o) {
  return reinterpret_cast<std::uintptr_t>(o->getUserData());
}

// What an FCL query leaves out: the asking robot and its box, and optionally everything static.
struct QueryFilter {
  std::size_t self = 0;
  bool movable_only = false;

  bool operator()(const fcl::CollisionObjectd& o) const {
    const std::uintptr_t tag = fcl_tag_of(&o);
    const ShapeKind kind = tag_kind(tag);
    if (robot_like(kind) && tag_index(tag) == self) return true;
    return movable_only && !robot_like(kind);
  }
};

}  // namespace

// Counts contacts as Box2D begins them, during b2World::Step, and tells who caused them and who pushes
// (domains/collisions.h). Both callbacks run in the step's collision phase, before the solver: a
// robot's body velocity is then what its wheels command (KheperaRobot::drive), not the result of a push.
struct ContactCounter final : b2ContactListener {
  KheperaWorld* world = nullptr;

  // How fast fixture A's and B's bodies approach each other at the contact, in metres per second.
  static std::array<double, 2> approach(b2Contact* contact) {
    b2WorldManifold m;
    contact->GetWorldManifold(&m);
    const int points = contact->GetManifold()->pointCount;
    if (points <= 0) return {0.0, 0.0};
    b2Vec2 point = m.points[0];
    if (points > 1) point = 0.5f * (m.points[0] + m.points[1]);
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    const b2Vec2 va = a->GetLinearVelocityFromWorldPoint(point);
    const b2Vec2 vb = b->GetLinearVelocityFromWorldPoint(point);
    // The normal points from A to B.
    return {b2Dot(va, m.normal) / kScale, -b2Dot(vb, m.normal) / kScale};
  }

  // The two fixtures of a contact, by tag; it counts when one is a robot's and the other not the same
  // robot's.
  struct Touch {
    std::uintptr_t a = 0, b = 0;
    bool robot_a = false, robot_b = false;
    bool counts() const {
      return (robot_a || robot_b) && !(robot_a && robot_b && tag_index(a) == tag_index(b));
    }
  };
  static Touch touch(b2Contact* contact) {
    Touch t;
    t.a = contact->GetFixtureA()->GetUserData().pointer;
    t.b = contact->GetFixtureB()->GetUserData().pointer;
    t.robot_a = robot_like(tag_kind(t.a));
    t.robot_b = robot_like(tag_kind(t.b));
    return t;
  }

  void BeginContact(b2Contact* contact) override {
    const Touch t = touch(contact);
    if (!t.counts()) return;
    const std::uintptr_t a = t.a, b = t.b;
    const bool ra = t.robot_a, rb = t.robot_b;
    const std::array<double, 2> speed = approach(contact);
    const double fastest = std::max(speed[0], speed[1]);
    auto caused = [&](std::size_t k) {
      return speed[k] > kMinApproachSpeed && speed[k] >= kCauseShare * fastest;
    };
    CollisionEvent e;
    e.time = world->time() + 1.0 / world->options_.physics_rate;
    if (ra && rb) {
      ++world->robot_robot_;
      ++world->per_robot_[tag_index(a)];
      ++world->per_robot_[tag_index(b)];
      e.robot = static_cast<int>(tag_index(a));
      e.other = static_cast<int>(tag_index(b));
      e.robot_caused = caused(0);
      e.other_caused = caused(1);
      world->attribution_[tag_index(a)].count(e.robot_caused, e.other_caused, false);
      world->attribution_[tag_index(b)].count(e.other_caused, e.robot_caused, false);
    } else {
      ++world->robot_static_;
      const std::size_t r = tag_index(ra ? a : b);
      ++world->per_robot_[r];
      e.robot = static_cast<int>(r);
      e.robot_caused = speed[ra ? 0 : 1] > kMinApproachSpeed;
      world->attribution_[r].count(e.robot_caused, false, true);
    }
    if (!e.robot_caused && !e.other_caused) ++world->uncaused_;
    if (world->step_collisions_.size() < KheperaWorld::kMaxStepCollisions)
      world->step_collisions_.push_back(e);
  }

  // Every touching contact, every physics step: a robot that drives into what it touches pushes.
  void PreSolve(b2Contact* contact, const b2Manifold* old_manifold) override {
    (void)old_manifold;
    const Touch t = touch(contact);
    if (!t.counts()) return;
    const std::uintptr_t a = t.a, b = t.b;
    const bool ra = t.robot_a, rb = t.robot_b;
    const std::array<double, 2> speed = approach(contact);
    if (ra && speed[0] > kMinApproachSpeed) world->pushing_[tag_index(a)] = 1;
    if (rb && speed[1] > kMinApproachSpeed) world->pushing_[tag_index(b)] = 1;
  }
};

struct KheperaWorld::Physics {
  b2World world{b2Vec2(0.0f, 0.0f)};
  ContactCounter contacts;
  std::vector<KheperaRobot> robots;

  struct SensorCache {
    std::uint64_t proximity_step = std::numeric_limits<std::uint64_t>::max();
    std::array<int, kProximitySensorCount> proximity{};
    std::uint64_t floor_step = std::numeric_limits<std::uint64_t>::max();
    std::array<int, kFloorSensorCount> floor{};
  };
  std::vector<SensorCache> sensors;

  fcl::DynamicAABBTreeCollisionManager<double> manager;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> statics;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot_objects;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> box_objects;  // registered only while carried
  std::vector<fcl::CollisionObjectd*> moved;                        // scratch of sync_perception

  // Scratch query shapes, reused so that a perception query does not allocate.
  std::shared_ptr<fcl::Sphered> sweep_sphere = std::make_shared<fcl::Sphered>(kRobotRadius - kSweepTolerance);
  std::shared_ptr<fcl::Capsuled> sweep_capsule =
      std::make_shared<fcl::Capsuled>(kRobotRadius - kSweepTolerance, 0.01);
  std::unique_ptr<fcl::CollisionObjectd> sweep_sphere_object;
  std::unique_ptr<fcl::CollisionObjectd> sweep_capsule_object;
  std::unique_ptr<fcl::CollisionObjectd> corridor_object;
};

// --- Construction ------------------------------------------------------------------------------------

KheperaWorld::KheperaWorld(const Scenario& scenario, WorldOptions options)
    : scenario_(scenario),
      options_(options),
      dock_(scenario_),
      floor_(scenario_),
      physics_(std::make_unique<Physics>()),
      per_robot_(scenario_.forklifts.size(), 0),
      attribution_(scenario_.forklifts.size()),
      pushing_(scenario_.forklifts.size(), 0),
      stall_seconds_(scenario_.forklifts.size(), 0.0) {
  assert(scenario_.cell_size > 0.0 && "a scenario is validated before a world is built from it");
  Physics& p = *physics_;
  p.world.SetContinuousPhysics(false);  // see WorldOptions::physics_rate
  p.contacts.world = this;
  p.world.SetContactListener(&p.contacts);

  const int w = std::max(0, scenario_.width), h = std::max(0, scenario_.height);
  const double cs = scenario_.cell_size;
  blocked_.assign(static_cast<std::size_t>(w) * h, 0);
  occupancy_.assign(static_cast<std::size_t>(w) * h, 0);
  auto mark = [&](Cell c, std::uint8_t kind) {
    if (c.x >= 0 && c.y >= 0 && c.x < w && c.y < h) blocked_[static_cast<std::size_t>(c.y) * w + c.x] = kind;
  };
  for (Cell c : scenario_.walls)
    mark(c, static_cast<std::uint8_t>(ShapeKind::wall));
  for (const Shelf& s : scenario_.shelves)
    mark(s.cell, static_cast<std::uint8_t>(ShapeKind::shelf));
  for (const Truck& t : scenario_.trucks)
    mark(t.bay, static_cast<std::uint8_t>(ShapeKind::truck));

  // The static dock: one Box2D body with a box fixture per wall rectangle, shelf and truck bay, and the
  // same boxes as FCL objects. Walls are merged into rectangles so that a robot sliding along a wall
  // meets few seams.
  b2BodyDef ground_def;
  b2Body* ground = p.world.CreateBody(&ground_def);
  auto add_box = [&](double min_x, double min_y, double max_x, double max_y, ShapeKind kind,
                     std::size_t index) {
    const double hx = (max_x - min_x) / 2, hy = (max_y - min_y) / 2;
    const double cx = (min_x + max_x) / 2, cy = (min_y + max_y) / 2;
    b2PolygonShape shape;
    shape.SetAsBox(static_cast<float>(hx * kScale), static_cast<float>(hy * kScale),
                   b2Vec2(static_cast<float>(cx * kScale), static_cast<float>(cy * kScale)), 0.0f);
    b2FixtureDef def;
    def.shape = &shape;
    def.friction = kStaticFriction;
    def.userData.pointer = shape_tag(kind, index);
    ground->CreateFixture(&def);
    auto object = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Boxd>(2 * hx, 2 * hy, kFclHeight), planar(cx, cy, 0.0));
    object->setUserData(fcl_tag(kind, index));
    p.statics.push_back(std::move(object));
  };
  // Wall cells become rectangles (planner::merge_cells).
  std::vector<std::uint8_t> walls(blocked_.size(), 0);
  for (std::size_t k = 0; k < blocked_.size(); ++k)
    walls[k] = blocked_[k] == static_cast<std::uint8_t>(ShapeKind::wall);
  for (const planner::CellRect& r : planner::merge_cells(walls, w, h))
    add_box(r.x0 * cs, r.y0 * cs, r.x1 * cs, r.y1 * cs, ShapeKind::wall, 0);
  for (std::size_t i = 0; i < scenario_.shelves.size(); ++i) {
    const Cell c = scenario_.shelves[i].cell;
    add_box(c.x * cs, c.y * cs, (c.x + 1) * cs, (c.y + 1) * cs, ShapeKind::shelf, i);
  }
  for (std::size_t i = 0; i < scenario_.trucks.size(); ++i) {
    const Cell c = scenario_.trucks[i].bay;
    add_box(c.x * cs, c.y * cs, (c.x + 1) * cs, (c.y + 1) * cs, ShapeKind::truck, i);
  }
  // The dock's edge: a wall one cell thick all around, so nothing leaves the floor.
  add_box(-cs, -cs, (w + 1) * cs, 0.0, ShapeKind::wall, 0);
  add_box(-cs, h * cs, (w + 1) * cs, (h + 1) * cs, ShapeKind::wall, 0);
  add_box(-cs, 0.0, 0.0, h * cs, ShapeKind::wall, 0);
  add_box(w * cs, 0.0, (w + 1) * cs, h * cs, ShapeKind::wall, 0);

  // The robots, at the centres of their start cells.
  const std::size_t n = scenario_.forklifts.size();
  p.robots.reserve(n);
  p.sensors.resize(n);
  hardware_.reserve(n);
  auto robot_shape = std::make_shared<fcl::Sphered>(kRobotRadius);
  auto box_shape = std::make_shared<fcl::Boxd>(kBoxSize, kBoxSize, kFclHeight);
  for (std::size_t i = 0; i < n; ++i) {
    const Forklift& f = scenario_.forklifts[i];
    const auto centre = centre_of(f.start);
    const std::uint64_t seed = kb::mix(scenario_.seed ^ kb::mix(static_cast<std::uint64_t>(i) + 1));
    p.robots.emplace_back(p.world, i, Pose{centre[0], centre[1], heading_angle(f.heading)}, seed);
    hardware_.emplace_back(*this, i);
    auto object = std::make_unique<fcl::CollisionObjectd>(robot_shape, planar(centre[0], centre[1], 0.0));
    object->setUserData(fcl_tag(ShapeKind::robot, i));
    p.robot_objects.push_back(std::move(object));
    auto box = std::make_unique<fcl::CollisionObjectd>(box_shape, fcl::Transform3d::Identity());
    box->setUserData(fcl_tag(ShapeKind::box, i));
    p.box_objects.push_back(std::move(box));
  }

  std::vector<fcl::CollisionObjectd*> all;
  for (auto& o : p.statics)
    all.push_back(o.get());
  for (auto& o : p.robot_objects)
    all.push_back(o.get());
  p.manager.registerObjects(all);
  p.manager.setup();

  p.sweep_sphere_object = std::make_unique<fcl::CollisionObjectd>(p.sweep_sphere);
  p.sweep_capsule_object = std::make_unique<fcl::CollisionObjectd>(p.sweep_capsule);
  p.corridor_object =
      std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(cs, kRobotDiameter, kFclHeight));
  sync_perception();
}

KheperaWorld::~KheperaWorld() = default;

// --- Stepping ----------------------------------------------------------------------------------------

void KheperaWorld::step_physics() {
  Physics& p = *physics_;
  const double dt = 1.0 / options_.physics_rate;
  for (KheperaRobot& r : p.robots)
    r.drive(dt);
  p.world.Step(static_cast<float>(dt), options_.velocity_iterations, options_.position_iterations);
  ++physics_steps_;
  for (std::size_t i = 0; i < attribution_.size(); ++i) {
    attribution_[i].end_step(pushing_[i] != 0, dt, time());
    stall_seconds_[i] = pushing_[i] != 0 ? stall_seconds_[i] + dt : 0.0;
    pushing_[i] = 0;
  }
}

void KheperaWorld::step() {
  step_collisions_.clear();
  for (int k = 0; k < options_.steps_per_period; ++k)
    step_physics();
  for (const Truck& t : scenario_.trucks) {
    if (t.leaves_at && time() >= *t.leaves_at && !dock_.truck_gone(t.id)) dock_.truck_leaves(t.id);
  }
  sync_perception();
}

double KheperaWorld::time() const {
  return static_cast<double>(physics_steps_) / options_.physics_rate;
}

void KheperaWorld::sync_perception() const {
  Physics& p = *physics_;
  p.moved.clear();
  for (std::size_t i = 0; i < p.robots.size(); ++i) {
    const KheperaRobot& r = p.robots[i];
    const Pose q = r.pose();
    fcl::CollisionObjectd& o = *p.robot_objects[i];
    o.setTransform(planar(q.x, q.y, q.theta));
    o.computeAABB();
    p.moved.push_back(&o);
    if (r.carrying()) {
      const Pose b = r.box_pose();
      fcl::CollisionObjectd& box = *p.box_objects[i];
      box.setTransform(planar(b.x, b.y, b.theta));
      box.computeAABB();
      p.moved.push_back(&box);
    }
  }
  p.manager.update(p.moved);
  rebuild_occupancy();
  synced_step_ = physics_steps_;
}

void KheperaWorld::rebuild_occupancy() const {
  std::fill(occupancy_.begin(), occupancy_.end(), 0);
  for (std::size_t i = 0; i < robot_count(); ++i) {
    const Cell c = cell_of(i);
    if (c.x >= 0 && c.y >= 0 && c.x < scenario_.width && c.y < scenario_.height)
      ++occupancy_[static_cast<std::size_t>(c.y) * scenario_.width + c.x];
  }
}

// --- Robots ------------------------------------------------------------------------------------------

std::size_t KheperaWorld::robot_count() const {
  return physics_->robots.size();
}
KheperaRobot& KheperaWorld::robot(std::size_t i) {
  return physics_->robots[i];
}
const KheperaRobot& KheperaWorld::robot(std::size_t i) const {
  return physics_->robots[i];
}
Pose KheperaWorld::pose(std::size_t i) const {
  return physics_->robots[i].pose();
}

void KheperaWorld::set_pose(std::size_t i, const Pose& pose) {
  physics_->robots[i].set_pose(pose);
  physics_->sensors[i] = Physics::SensorCache{};
  sync_perception();
}

Cell KheperaWorld::cell_at(double x, double y) const {
  return Cell{static_cast<int>(std::floor(x / scenario_.cell_size)),
              static_cast<int>(std::floor(y / scenario_.cell_size))};
}

Cell KheperaWorld::cell_of(std::size_t i) const {
  const Pose p = pose(i);
  return cell_at(p.x, p.y);
}

std::array<double, 2> KheperaWorld::centre_of(Cell c) const {
  return {(c.x + 0.5) * scenario_.cell_size, (c.y + 0.5) * scenario_.cell_size};
}

Heading KheperaWorld::heading_of(std::size_t i) const {
  const long quarter = std::lround(theta(i) / (kPi / 2));
  switch (((quarter % 4) + 4) % 4) {
    case 0:
      return Heading::east;
    case 1:
      return Heading::north;
    case 2:
      return Heading::west;
    default:
      return Heading::south;
  }
}

bool KheperaWorld::walkable(Cell c) const {
  if (c.x < 0 || c.y < 0 || c.x >= scenario_.width || c.y >= scenario_.height) return false;
  return blocked_[static_cast<std::size_t>(c.y) * scenario_.width + c.x] == 0;
}

int KheperaWorld::robots_in(Cell c) const {
  ensure_synced();
  if (c.x < 0 || c.y < 0 || c.x >= scenario_.width || c.y >= scenario_.height) return 0;
  return occupancy_[static_cast<std::size_t>(c.y) * scenario_.width + c.x];
}

bool KheperaWorld::free(std::size_t i, Heading d) const {
  const Cell n = neighbour(cell_of(i), d);
  return walkable(n) && robots_in(n) == 0;
}

std::array<int, kProximitySensorCount> KheperaWorld::proximity(std::size_t i) {
  Physics::SensorCache& cache = physics_->sensors[i];
  if (cache.proximity_step != physics_steps_) {
    cache.proximity = physics_->robots[i].sense_proximity(physics_->world);
    cache.proximity_step = physics_steps_;
    if (!sensor_faults_.empty()) {
      const SensorFaults& f = sensor_faults_[i];
      for (std::size_t k = 0; k < kProximitySensorCount; ++k) {
        int& reading = cache.proximity[k];
        if (f.dead[k]) {
          reading = 0;
        } else if (const int a = f.noise[k]; a > 0) {
          // A uniform integer in [-a, a] from a hash of (seed, robot, sensor, step): 32 bits scaled to
          // 2a + 1 values by multiply-and-shift.
          const std::uint64_t h = kb::mix(
              scenario_.seed ^ kb::mix(physics_steps_ ^ kb::mix(((static_cast<std::uint64_t>(i) << 3) | k) +
                                                                0x6e6f697365ULL)));  // "noise"
          const auto offset = static_cast<int>(((h >> 32) * static_cast<std::uint64_t>(2 * a + 1)) >> 32) - a;
          reading = std::clamp(reading + offset, 0, static_cast<int>(kProximityMaximum));
        }
      }
    }
  }
  return cache.proximity;
}

// --- Faults ------------------------------------------------------------------------------------------

static_assert(kFaultSensorCount == static_cast<int>(kProximitySensorCount),
              "a sensor fault names one of the robot's IR proximity sensors");

void KheperaWorld::stop_wheel(std::size_t i, Wheel w) {
  physics_->robots[i].stop_wheel(w);
}

bool KheperaWorld::wheel_stopped(std::size_t i, Wheel w) const {
  return physics_->robots[i].wheel_stopped(w);
}

void KheperaWorld::kill_sensor(std::size_t i, int sensor) {
  if (sensor < 0 || sensor >= kFaultSensorCount) return;
  if (sensor_faults_.empty()) sensor_faults_.resize(robot_count());
  sensor_faults_[i].dead[static_cast<std::size_t>(sensor)] = true;
}

bool KheperaWorld::sensor_dead(std::size_t i, int sensor) const {
  return !sensor_faults_.empty() && sensor >= 0 && sensor < kFaultSensorCount &&
         sensor_faults_[i].dead[static_cast<std::size_t>(sensor)];
}

void KheperaWorld::add_sensor_noise(std::size_t i, int sensor, int amplitude) {
  if (sensor < 0 || sensor >= kFaultSensorCount) return;
  if (sensor_faults_.empty()) sensor_faults_.resize(robot_count());
  sensor_faults_[i].noise[static_cast<std::size_t>(sensor)] =
      std::clamp(amplitude, 0, static_cast<int>(kProximityMaximum));
}

int KheperaWorld::sensor_noise(std::size_t i, int sensor) const {
  if (sensor_faults_.empty() || sensor < 0 || sensor >= kFaultSensorCount) return 0;
  return sensor_faults_[i].noise[static_cast<std::size_t>(sensor)];
}

void KheperaWorld::crash(std::size_t i) {
  physics_->robots[i].crash();
}

bool KheperaWorld::crashed(std::size_t i) const {
  return physics_->robots[i].crashed();
}

std::array<int, kFloorSensorCount> KheperaWorld::floor_readings(std::size_t i) {
  Physics::SensorCache& cache = physics_->sensors[i];
  if (cache.floor_step != physics_steps_) {
    cache.floor = physics_->robots[i].sense_floor(floor_);
    cache.floor_step = physics_steps_;
  }
  return cache.floor;
}

// --- Perception through FCL --------------------------------------------------------------------------

double KheperaWorld::distance_to_nearest(std::size_t i) const {
  ensure_synced();
  Physics& p = *physics_;
  const QueryFilter skip{.self = i};
  return planner::nearest_distance(p.manager, *p.robot_objects[i], skip);
}

bool KheperaWorld::collision_imminent(std::size_t i, double horizon) const {
  ensure_synced();
  Physics& p = *physics_;
  const KheperaRobot& r = p.robots[i];
  const Pose start = r.pose();
  const Twist t = twist_of(r.commanded_speeds());
  const QueryFilter skip{.self = i};
  auto collides = [&](fcl::CollisionObjectd& object) { return planner::collides(p.manager, object, skip); };
  if (t.forward == 0.0) {
    // Standing or turning on the spot: the footprint stays where it is.
    fcl::CollisionObjectd& sphere = *p.sweep_sphere_object;
    sphere.setTransform(planar(start.x, start.y, 0.0));
    sphere.computeAABB();
    return collides(sphere);
  }
  const int segments =
      std::max(1, static_cast<int>(std::ceil(std::abs(t.turn) * horizon / kSweepSegmentAngle)));
  auto pose_at = [&](double s) {
    // The exact arc of a differential drive with constant wheel speeds.
    if (std::abs(t.turn) < 1e-9)
      return Pose{start.x + t.forward * s * std::cos(start.theta),
                  start.y + t.forward * s * std::sin(start.theta), start.theta};
    const double radius = t.forward / t.turn;
    const double a = start.theta + t.turn * s;
    return Pose{start.x + radius * (std::sin(a) - std::sin(start.theta)),
                start.y - radius * (std::cos(a) - std::cos(start.theta)), a};
  };
  Pose from = start;
  fcl::CollisionObjectd& capsule = *p.sweep_capsule_object;
  for (int k = 1; k <= segments; ++k) {
    const Pose to = pose_at(horizon * k / segments);
    const double dx = to.x - from.x, dy = to.y - from.y;
    const double length = std::hypot(dx, dy);
    p.sweep_capsule->lz = std::max(length, 1e-6);
    p.sweep_capsule->computeLocalAABB();
    // The capsule's axis is its local z; turn it into the plane along the chord.
    const double c = dx / std::max(length, 1e-12), s = dy / std::max(length, 1e-12);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    fcl::Matrix3d rotation;
    rotation << 0.0, s, c,  //
        0.0, -c, s,         //
        1.0, 0.0, 0.0;
    tf.linear() = rotation;
    tf.translation() = Eigen::Vector3d((from.x + to.x) / 2, (from.y + to.y) / 2, 0.0);
    capsule.setTransform(tf);
    capsule.computeAABB();
    if (collides(capsule)) return true;
    from = to;
  }
  return false;
}

bool KheperaWorld::object_in_front(std::size_t i) const {
  ensure_synced();
  Physics& p = *physics_;
  const Pose r = pose(i);
  const double ahead = kRobotRadius + scenario_.cell_size / 2;
  fcl::CollisionObjectd& corridor = *p.corridor_object;
  corridor.setTransform(planar(r.x + ahead * std::cos(r.theta), r.y + ahead * std::sin(r.theta), r.theta));
  corridor.computeAABB();
  const QueryFilter skip{.self = i, .movable_only = true};
  return planner::collides(p.manager, corridor, skip);
}

// --- Gripper -----------------------------------------------------------------------------------------

std::optional<Cell> KheperaWorld::place_in_reach(std::size_t i) const {
  const Heading h = heading_of(i);
  const Cell here = cell_of(i);
  const Cell there = neighbour(here, h);
  if (dock_.place_at(there).empty()) return std::nullopt;
  const Pose r = pose(i);
  if (std::abs(std::remainder(r.theta - heading_angle(h), 2 * kPi)) > kGraspAngleTolerance)
    return std::nullopt;
  // The face of the place towards the robot, and the robot's front along its heading.
  const double cs = scenario_.cell_size;
  double gap = 0.0;
  switch (h) {
    case Heading::east:
      gap = there.x * cs - r.x;
      break;
    case Heading::west:
      gap = r.x - (there.x + 1) * cs;
      break;
    case Heading::north:
      gap = there.y * cs - r.y;
      break;
    case Heading::south:
      gap = r.y - (there.y + 1) * cs;
      break;
  }
  gap -= kRobotRadius;
  if (gap > kGripperReach) return std::nullopt;
  return there;
}

bool KheperaWorld::grasp(std::size_t i, std::string_view goods) {
  ensure_synced();
  KheperaRobot& r = physics_->robots[i];
  if (r.crashed() || r.carrying()) return false;
  const std::optional<Cell> place = place_in_reach(i);
  if (!place || !dock_.grasp(i, *place, goods, time())) return false;
  r.attach_box(physics_->world);
  fcl::CollisionObjectd& box = *physics_->box_objects[i];
  const Pose b = r.box_pose();
  box.setTransform(planar(b.x, b.y, b.theta));
  box.computeAABB();
  physics_->manager.registerObject(&box);
  physics_->manager.setup();
  return true;
}

bool KheperaWorld::put(std::size_t i) {
  ensure_synced();
  KheperaRobot& r = physics_->robots[i];
  if (r.crashed() || !r.carrying()) return false;
  const std::optional<Cell> place = place_in_reach(i);
  if (!place || !dock_.put(i, *place, time())) return false;
  r.detach_box(physics_->world);
  physics_->manager.unregisterObject(physics_->box_objects[i].get());
  physics_->manager.setup();
  return true;
}

// --- KheperaHardware ---------------------------------------------------------------------------------

void KheperaHardware::set_speed(int left, int right) {
  world_->robot(robot_).set_wheel_speeds(WheelSpeeds{left, right});
}

WheelSpeeds KheperaHardware::read_speed() const {
  return world_->robot(robot_).measured_speeds();
}

std::array<int, kProximitySensorCount> KheperaHardware::read_proximity_sensors() {
  return world_->proximity(robot_);
}

std::array<int, kFloorSensorCount> KheperaHardware::read_floor_sensors() {
  return world_->floor_readings(robot_);
}

bool KheperaHardware::grasp(std::string_view goods) {
  return world_->grasp(robot_, goods);
}

bool KheperaHardware::release() {
  return world_->put(robot_);
}

}  // namespace interrap::domains::khepera
