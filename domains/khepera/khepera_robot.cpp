#include "domains/khepera/khepera_robot.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace interrap::domains::khepera {

namespace {

constexpr double kScale = kBox2dUnitsPerMetre;

/// [Webots] khepera_gripper.wbt: ContactProperties of material "khepera", coulombFriction 0.1.
constexpr float kFriction = 0.1f;
/// Modelling choice: plastic discs at a few cm/s do not bounce noticeably.
constexpr float kRestitution = 0.0f;
/// How far from the robot's centre a proximity sensor can see: the farthest mount plus the range.
constexpr double kSensorReach = 0.0285 + kProximityRange;

constexpr std::uintptr_t kKindShift = 40;

double sinc(double x) {
  return std::abs(x) < 1e-9 ? 1.0 : std::sin(x) / x;
}

struct FixtureCollector final : b2QueryCallback {
  std::vector<b2Fixture*>* out = nullptr;
  const b2Body* self = nullptr;
  const b2Body* self_box = nullptr;
  bool ReportFixture(b2Fixture* fixture) override {
    const b2Body* b = fixture->GetBody();
    if (b != self && b != self_box) out->push_back(fixture);
    return true;
  }
};

bool overlaps(const b2AABB& a, const b2AABB& b) {
  return a.lowerBound.x <= b.upperBound.x && b.lowerBound.x <= a.upperBound.x &&
         a.lowerBound.y <= b.upperBound.y && b.lowerBound.y <= a.upperBound.y;
}

// The rays of the sensors: their weights ([Webots] distancesensor.md, "Weight distribution formulas")
// and, per sensor, each ray's direction in the robot's frame.
struct RayFan {
  std::array<double, kRaysPerSensor> offsets{};
  std::array<double, kRaysPerSensor> weights{};
  std::array<std::array<std::array<double, 2>, kRaysPerSensor>, kProximitySensorCount> directions{};
};

RayFan make_fan() {
  RayFan fan;
  double total = 0.0;
  for (int i = 0; i < kRaysPerSensor; ++i) {
    const double t =
        kRaysPerSensor == 1 ? 0.0 : -kProximityAperture / 2 + kProximityAperture * i / (kRaysPerSensor - 1);
    const double u = t / (kProximityAperture * kProximityGaussianWidth);
    fan.offsets[i] = t;
    fan.weights[i] = std::exp(-u * u);
    total += fan.weights[i];
  }
  for (double& w : fan.weights)
    w /= total;
  for (std::size_t k = 0; k < kProximitySensorCount; ++k) {
    for (int i = 0; i < kRaysPerSensor; ++i) {
      const double a = kProximitySensors[k].angle + fan.offsets[i];
      fan.directions[k][i] = {std::cos(a), std::sin(a)};
    }
  }
  return fan;
}

const RayFan& fan() {
  static const RayFan f = make_fan();
  return f;
}

}  // namespace

const SensorFan& sensor_fan() {
  static const SensorFan f = [] {
    SensorFan out{};
    const RayFan& rays = fan();
    for (std::size_t k = 0; k < kProximitySensorCount; ++k) {
      for (int r = 0; r < kRaysPerSensor; ++r)
        out[k][r] = SensorRay{rays.directions[k][r][0], rays.directions[k][r][1], rays.weights[r]};
    }
    return out;
  }();
  return f;
}

Twist twist_of(WheelSpeeds speeds) {
  const double left = speeds.left * kSpeedUnit;
  const double right = speeds.right * kSpeedUnit;
  return Twist{(left + right) / 2, (right - left) / kWheelBase};
}

double proximity_response(double distance) {
  if (distance <= 0.0) return kProximityMaximum;
  if (distance >= kProximityRange) return 0.0;
  return kProximityMaximum * (1.0 - distance / kProximityRange);
}

std::uintptr_t shape_tag(ShapeKind kind, std::size_t index) {
  return (static_cast<std::uintptr_t>(kind) << kKindShift) | static_cast<std::uintptr_t>(index);
}

ShapeKind tag_kind(std::uintptr_t tag) {
  return static_cast<ShapeKind>(tag >> kKindShift);
}

std::size_t tag_index(std::uintptr_t tag) {
  return static_cast<std::size_t>(tag & ((std::uintptr_t{1} << kKindShift) - 1));
}

// --- FloorMap ----------------------------------------------------------------------------------------

FloorMap::FloorMap(const Scenario& scenario)
    : width_(scenario.width), height_(scenario.height), cell_size_(scenario.cell_size) {
  by_cell_.resize(static_cast<std::size_t>(std::max(0, width_)) *
                  static_cast<std::size_t>(std::max(0, height_)));
  const double half = kLineWidth / 2;
  for (const GuidingLine& line : scenario.lines) {
    const double ax = (line.from.x + 0.5) * cell_size_, ay = (line.from.y + 0.5) * cell_size_;
    const double bx = (line.to.x + 0.5) * cell_size_, by = (line.to.y + 0.5) * cell_size_;
    const Rect r{std::min(ax, bx) - half, std::min(ay, by) - half, std::max(ax, bx) + half,
                 std::max(ay, by) + half};
    const auto id = static_cast<std::uint32_t>(lines_.size());
    lines_.push_back(r);
    // Every cell a sensor spot touching the line can be in.
    const double m = kFloorSpotRadius;
    const int x0 = std::max(0, static_cast<int>(std::floor((r.min_x - m) / cell_size_)));
    const int y0 = std::max(0, static_cast<int>(std::floor((r.min_y - m) / cell_size_)));
    const int x1 = std::min(width_ - 1, static_cast<int>(std::floor((r.max_x + m) / cell_size_)));
    const int y1 = std::min(height_ - 1, static_cast<int>(std::floor((r.max_y + m) / cell_size_)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x)
        by_cell_[static_cast<std::size_t>(y) * width_ + x].push_back(id);
    }
  }
}

double FloorMap::line_coverage(double x, double y) const {
  const int cx = static_cast<int>(std::floor(x / cell_size_));
  const int cy = static_cast<int>(std::floor(y / cell_size_));
  if (cx < 0 || cy < 0 || cx >= width_ || cy >= height_) return 0.0;
  double coverage = 0.0;
  for (std::uint32_t id : by_cell_[static_cast<std::size_t>(cy) * width_ + cx]) {
    const Rect& r = lines_[id];
    const double dx = std::max(r.min_x - x, x - r.max_x);
    const double dy = std::max(r.min_y - y, y - r.max_y);
    // Signed distance from the rectangle's edge: negative inside.
    const double signed_distance =
        (dx <= 0 && dy <= 0) ? std::max(dx, dy) : std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
    coverage = std::max(coverage, std::clamp(0.5 - signed_distance / (2 * kFloorSpotRadius), 0.0, 1.0));
  }
  return coverage;
}

// --- KheperaRobot ------------------------------------------------------------------------------------

KheperaRobot::KheperaRobot(b2World& world, std::size_t index, Pose start, std::uint64_t seed)
    : index_(index), rng_(seed) {
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.position.Set(static_cast<float>(start.x * kScale), static_cast<float>(start.y * kScale));
  def.angle = static_cast<float>(start.theta);
  body_ = world.CreateBody(&def);

  b2CircleShape circle;
  circle.m_radius = static_cast<float>(kRobotRadius * kScale);
  b2FixtureDef fixture;
  fixture.shape = &circle;
  const double r = kRobotRadius * kScale;
  fixture.density = static_cast<float>(kRobotMass / (std::numbers::pi * r * r));
  fixture.friction = kFriction;
  fixture.restitution = kRestitution;
  fixture.userData.pointer = shape_tag(ShapeKind::robot, index);
  body_->CreateFixture(&fixture);
  candidates_.reserve(16);
}

Pose KheperaRobot::pose() const {
  const b2Vec2 p = body_->GetPosition();
  return Pose{p.x / kScale, p.y / kScale,
              std::remainder(static_cast<double>(body_->GetAngle()), 2 * std::numbers::pi)};
}

void KheperaRobot::set_pose(const Pose& pose) {
  const b2Vec2 p(static_cast<float>(pose.x * kScale), static_cast<float>(pose.y * kScale));
  body_->SetTransform(p, static_cast<float>(pose.theta));
  body_->SetLinearVelocity(b2Vec2_zero);
  body_->SetAngularVelocity(0.0f);
  body_->SetAwake(true);
  if (box_ != nullptr) {
    const double ahead = (kRobotRadius + kBoxGap + kBoxSize / 2) * kScale;
    const b2Vec2 q(p.x + static_cast<float>(ahead * std::cos(pose.theta)),
                   p.y + static_cast<float>(ahead * std::sin(pose.theta)));
    box_->SetTransform(q, static_cast<float>(pose.theta));
    box_->SetLinearVelocity(b2Vec2_zero);
    box_->SetAngularVelocity(0.0f);
    box_->SetAwake(true);
  }
  last_turn_step_ = 0.0;
}

void KheperaRobot::set_wheel_speeds(WheelSpeeds speeds) {
  if (crashed_) return;
  commanded_.left = left_stopped_ ? 0 : std::clamp(speeds.left, -kMaxSpeed, kMaxSpeed);
  commanded_.right = right_stopped_ ? 0 : std::clamp(speeds.right, -kMaxSpeed, kMaxSpeed);
}

void KheperaRobot::stop_wheel(Wheel w) {
  (w == Wheel::left ? left_stopped_ : right_stopped_) = true;
  (w == Wheel::left ? commanded_.left : commanded_.right) = 0;
}

void KheperaRobot::crash() {
  crashed_ = true;
  commanded_ = WheelSpeeds{};
}

void KheperaRobot::drive(double dt) {
  if (chord_.speeds != commanded_ || chord_.dt != dt) {
    const Twist t = twist_of(commanded_);
    chord_.speeds = commanded_;
    chord_.dt = dt;
    chord_.turn = t.turn;
    chord_.half = t.turn * dt / 2;
    chord_.cos_half = std::cos(chord_.half);
    chord_.sin_half = std::sin(chord_.half);
    chord_.speed = t.forward * sinc(chord_.half) * kScale;
  }
  last_turn_step_ = chord_.half;
  if (commanded_.left == 0 && commanded_.right == 0) {
    // The motors hold the wheels: whatever a push gave the body last step does not carry on.
    if (body_->IsAwake()) {
      body_->SetLinearVelocity(b2Vec2_zero);
      body_->SetAngularVelocity(0.0f);
      if (box_ != nullptr) {
        box_->SetLinearVelocity(b2Vec2_zero);
        box_->SetAngularVelocity(0.0f);
      }
    }
    return;
  }
  // The chord's direction: the present heading (Box2D keeps its cosine and sine) turned by half.
  const b2Rot& q = body_->GetTransform().q;
  const double c = q.c * chord_.cos_half - q.s * chord_.sin_half;
  const double s = q.s * chord_.cos_half + q.c * chord_.sin_half;
  const b2Vec2 v(static_cast<float>(chord_.speed * c), static_cast<float>(chord_.speed * s));
  body_->SetLinearVelocity(v);
  body_->SetAngularVelocity(static_cast<float>(chord_.turn));
  if (box_ != nullptr) {
    // The box moves rigidly with the robot, so the weld has nothing to correct.
    const b2Vec2 r = box_->GetPosition() - body_->GetPosition();
    const auto w = static_cast<float>(chord_.turn);
    box_->SetLinearVelocity(b2Vec2(v.x - w * r.y, v.y + w * r.x));
    box_->SetAngularVelocity(w);
  }
}

WheelSpeeds KheperaRobot::measured_speeds() const {
  const b2Vec2 v = body_->GetLinearVelocity();
  const double omega = body_->GetAngularVelocity();
  // The body moved along the chord, half a step's turn behind its present heading.
  const double heading = body_->GetAngle() - last_turn_step_;
  const double forward = (v.x * std::cos(heading) + v.y * std::sin(heading)) / kScale / sinc(last_turn_step_);
  const double left = (forward - omega * kWheelBase / 2) / kSpeedUnit;
  const double right = (forward + omega * kWheelBase / 2) / kSpeedUnit;
  return WheelSpeeds{static_cast<int>(std::lround(left)), static_cast<int>(std::lround(right))};
}

int KheperaRobot::noisy(double value, double relative_noise, double maximum) {
  if (value <= 0.0) return 0;
  const double v = value + relative_noise * value * gauss_(rng_);
  return static_cast<int>(std::lround(std::clamp(v, 0.0, maximum)));
}

bool KheperaRobot::own(const b2Fixture* fixture) const {
  return fixture->GetBody() == body_ || fixture->GetBody() == box_;
}

std::array<int, kProximitySensorCount> KheperaRobot::sense_proximity(const b2World& world) {
  std::array<int, kProximitySensorCount> readings{};
  const b2Vec2 centre = body_->GetPosition();
  const auto reach = static_cast<float>(kSensorReach * kScale);
  b2AABB query;
  query.lowerBound = centre - b2Vec2(reach, reach);
  query.upperBound = centre + b2Vec2(reach, reach);
  candidates_.clear();
  FixtureCollector collector;
  collector.out = &candidates_;
  collector.self = body_;
  collector.self_box = box_;
  world.QueryAABB(&collector, query);
  if (candidates_.empty()) return readings;  // the common case: nothing within 5 cm

  const double theta = body_->GetAngle();
  const double c = std::cos(theta), s = std::sin(theta);
  const RayFan& rays = fan();
  const double range = kProximityRange * kScale;
  for (std::size_t i = 0; i < kProximitySensorCount; ++i) {
    const SensorMount& m = kProximitySensors[i];
    const b2Vec2 origin(centre.x + static_cast<float>((c * m.x - s * m.y) * kScale),
                        centre.y + static_cast<float>((s * m.x + c * m.y) * kScale));
    std::array<b2Vec2, kRaysPerSensor> ends;
    b2AABB fan_box{origin, origin};
    for (int r = 0; r < kRaysPerSensor; ++r) {
      const auto& d = rays.directions[i][r];
      ends[r] = origin + b2Vec2(static_cast<float>(range * (c * d[0] - s * d[1])),
                                static_cast<float>(range * (s * d[0] + c * d[1])));
      fan_box.lowerBound = b2Min(fan_box.lowerBound, ends[r]);
      fan_box.upperBound = b2Max(fan_box.upperBound, ends[r]);
    }
    std::array<double, kRaysPerSensor> fraction;
    fraction.fill(1.0);
    bool any = false;
    for (b2Fixture* f : candidates_) {
      const int children = f->GetShape()->GetChildCount();
      for (int child = 0; child < children; ++child) {
        if (!overlaps(fan_box, f->GetAABB(child))) continue;
        any = true;
        if (f->TestPoint(origin)) {
          fraction.fill(0.0);
          continue;
        }
        for (int r = 0; r < kRaysPerSensor; ++r) {
          b2RayCastInput input;
          input.p1 = origin;
          input.p2 = ends[r];
          input.maxFraction = static_cast<float>(fraction[r]);
          b2RayCastOutput output;
          if (f->RayCast(&output, input, child))
            fraction[r] = std::min(fraction[r], static_cast<double>(output.fraction));
        }
      }
    }
    if (!any) continue;
    double distance = 0.0;
    for (int r = 0; r < kRaysPerSensor; ++r)
      distance += rays.weights[r] * fraction[r] * kProximityRange;
    readings[i] = noisy(proximity_response(distance), kProximityNoise, kProximityMaximum);
  }
  return readings;
}

std::array<int, kFloorSensorCount> KheperaRobot::sense_floor(const FloorMap& floor) {
  std::array<int, kFloorSensorCount> readings{};
  const Pose p = pose();
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  for (std::size_t i = 0; i < kFloorSensorCount; ++i) {
    const SensorMount& m = kFloorSensors[i];
    const double coverage = floor.line_coverage(p.x + c * m.x - s * m.y, p.y + s * m.x + c * m.y);
    readings[i] =
        noisy(kFloorBright + (kFloorDark - kFloorBright) * coverage, kFloorNoise, kProximityMaximum);
  }
  return readings;
}

void KheperaRobot::attach_box(b2World& world) {
  if (box_ != nullptr) return;
  const Pose p = pose();
  const double ahead = kRobotRadius + kBoxGap + kBoxSize / 2;
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.position.Set(static_cast<float>((p.x + ahead * std::cos(p.theta)) * kScale),
                   static_cast<float>((p.y + ahead * std::sin(p.theta)) * kScale));
  def.angle = static_cast<float>(p.theta);
  def.linearVelocity = body_->GetLinearVelocity();
  box_ = world.CreateBody(&def);

  b2PolygonShape square;
  const double half = kBoxSize / 2 * kScale;
  square.SetAsBox(static_cast<float>(half), static_cast<float>(half));
  b2FixtureDef fixture;
  fixture.shape = &square;
  fixture.density = static_cast<float>(kBoxMass / (4 * half * half));
  fixture.friction = kFriction;
  fixture.restitution = kRestitution;
  fixture.userData.pointer = shape_tag(ShapeKind::box, index_);
  box_->CreateFixture(&fixture);

  b2WeldJointDef weld;
  weld.Initialize(body_, box_, box_->GetPosition());
  weld.collideConnected = false;
  world.CreateJoint(&weld);
}

void KheperaRobot::detach_box(b2World& world) {
  if (box_ == nullptr) return;
  world.DestroyBody(box_);  // also destroys the weld
  box_ = nullptr;
}

Pose KheperaRobot::box_pose() const {
  if (box_ == nullptr) return pose();
  const b2Vec2 p = box_->GetPosition();
  return Pose{p.x / kScale, p.y / kScale,
              std::remainder(static_cast<double>(box_->GetAngle()), 2 * std::numbers::pi)};
}

}  // namespace interrap::domains::khepera
