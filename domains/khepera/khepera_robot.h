#pragma once
// The KHEPERA I miniature robot (K-Team) as the forklifts of section 5 are built on it: a 55 mm disc
// with two differentially driven wheels, eight infrared proximity sensors, two floor sensors and a
// gripper, simulated as one dynamic body of a Box2D world.
//
// Sources of the constants below, each cited where it is used:
//   [K-Team]  K-Team S.A., Khepera User Manual (the robot's specification and its serial protocol).
//   [Webots]  Cyberbotics Webots, projects/robots/k-team/khepera1/protos/Khepera1.proto (the model of
//             khepera.wbt) and docs/reference/distancesensor.md (how its DistanceSensor works).
//   [Enki]    Enki 2D robot simulator, enki/robots/khepera/Khepera.cpp (Magnenat, Waibel, Beyeler, EPFL).
//   [Player]  Player, server/drivers/mixed/khepera/khepera.cc (Toby Collett, 2004).
//   [KiKS]    KiKS Khepera simulator for Matlab (Theodor Storm), robots/Khepera.
// A constant that none of them gives is marked "modelling choice" with the reason for its value.
//
// Frames: the dock's x grows to the east and y to the north, in metres; a heading theta is measured
// counter-clockwise from east, in radians. In the robot's own frame x points forward and y to the left.

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "domains/scenario.h"

class b2Body;
class b2Fixture;
class b2World;

namespace interrap::domains::khepera {

// --- Units -------------------------------------------------------------------------------------------

/// Box2D length units per metre. Box2D 2.4 is tuned for bodies of 0.1 to 10 m: its linear slop is 5 mm,
/// its polygon skin 1 cm and its broad-phase margin 10 cm, so a 55 mm robot in metres would rest 5 mm
/// off a wall. The Player khepera driver scales the robot by 10 for the same reason ([Player]: option
/// scale_factor, default 10, "as the khepera is so small the actual geometry doesnt make much sense");
/// at 10 units per metre the slop is 0.5 mm, the skin 1 mm and the margin 1 cm of the real robot.
inline constexpr double kBox2dUnitsPerMetre = 10.0;

// --- Body and drive ----------------------------------------------------------------------------------

/// [K-Team]: the Khepera is 55 mm across (Webots' bounding cylinder is 57 mm, Enki's 52 mm).
inline constexpr double kRobotDiameter = 0.055;
inline constexpr double kRobotRadius = kRobotDiameter / 2;
/// [Enki]: Khepera::Khepera sets mass = 80 (grams).
inline constexpr double kRobotMass = 0.080;
/// [KiKS]: KIKS_ROBOT_DISTANCE_BETWEEN_WHEELS = 53 mm ([Webots] puts the wheels at x = +-26 mm, [Enki]
/// uses 5.2 cm).
inline constexpr double kWheelBase = 0.053;
/// Metres per second of one speed unit. [K-Team]: speeds are given in encoder pulses per 10 ms and one
/// pulse is 0.08 mm of wheel travel, so one unit is 8 mm/s ([Player]'s encoder_res of 1/12 mm agrees).
inline constexpr double kSpeedUnit = 0.008;
/// The speed limit of each wheel in units: 1 m/s, [Enki]'s Khepera maximum (DifferentialWheeled(5.2,
/// 100, ...) with maxSpeed in cm/s), 125 units of 8 mm/s.
inline constexpr int kMaxSpeed = 125;

/// Wheel speeds in encoder units (see kSpeedUnit); positive drives forward.
struct WheelSpeeds {
  int left = 0;
  int right = 0;
  friend bool operator==(const WheelSpeeds&, const WheelSpeeds&) = default;
};

/// A position on the dock floor and a heading (see the frames above).
using Pose = planner::Pose;

/// Forward speed (m/s) and turn rate (rad/s) of a differential drive with these wheel speeds:
/// v = (vl + vr) / 2, omega = (vr - vl) / b.
struct Twist {
  double forward = 0.0;
  double turn = 0.0;
};
Twist twist_of(WheelSpeeds speeds);

// --- Infrared proximity sensors ----------------------------------------------------------------------

inline constexpr std::size_t kProximitySensorCount = 8;

/// Where a sensor sits on the robot (metres, robot frame) and where it looks (radians from forward).
struct SensorMount {
  double x = 0.0;
  double y = 0.0;
  double angle = 0.0;
};

/// The eight IR sensors of the Khepera I, numbered as K-Team does: 0 on the left, clockwise over the
/// front to 5 on the right, 6 and 7 at the back (right and left). Positions and directions are those of
/// [Webots] (ds0..ds7; its y-up frame has forward = -z and left = -x); [Player]'s ir_poses agree within
/// 3 mm and 5 degrees, [Enki] has the same directions (90, 45, 0, 0, -45, -90, 180, 180 degrees).
inline constexpr std::array<SensorMount, kProximitySensorCount> kProximitySensors{{
    {0.0120, 0.0245, 1.4835},                    // ds0: left, 85 degrees
    {0.0210, 0.0185, 0.7854},                    // ds1: front left, 45 degrees
    {0.0270, 0.0075, 0.0},                       // ds2: front
    {0.0270, -0.0075, 0.0},                      // ds3: front
    {0.0210, -0.0185, -0.7854},                  // ds4: front right
    {0.0120, -0.0245, -1.4835},                  // ds5: right
    {-0.0260, -0.0090, 3.14159265358979323846},  // ds6: back right
    {-0.0260, 0.0090, 3.14159265358979323846},   // ds7: back left
}};

/// [Webots]: the Khepera1 lookup table [0 1023 0, 0.05 0 0.01]: 1023 at contact, falling linearly to 0
/// at 5 cm, with Gaussian noise of standard deviation 1% of the value (so no noise when nothing is seen).
inline constexpr double kProximityRange = 0.05;
inline constexpr double kProximityMaximum = 1023.0;
inline constexpr double kProximityNoise = 0.01;
/// Rays cast per sensor, spread evenly over the aperture. [Webots] casts one ray for the Khepera1 and
/// more for a better model of a real emitter; three is the fewest with a left/right spread.
inline constexpr int kRaysPerSensor = 3;
/// The full opening angle of a sensor's cone (30 degrees). Modelling choice: none of the sources gives
/// the beam of the Khepera's SFH900 emitters ([Webots] and [Enki] cast a single ray).
inline constexpr double kProximityAperture = 0.5235987755982988;
/// [Webots] infra-red sensors average the distances of their rays with Gaussian weights
/// w_i = exp(-(t_i / (a g))^2), t_i the ray's angle off the axis, a the aperture, g the gaussianWidth
/// (default 1); a ray that hits nothing counts as the full range.
inline constexpr double kProximityGaussianWidth = 1.0;

/// The noise-free response of a proximity sensor to an obstacle at `distance` metres ([Webots] table).
double proximity_response(double distance);

/// One ray of a sensor's fan: its direction in the robot frame and its weight in the sensor's average.
struct SensorRay {
  double dx = 0.0;
  double dy = 0.0;
  double weight = 0.0;
};
/// The rays sense_proximity casts, per sensor.
using SensorFan = std::array<std::array<SensorRay, kRaysPerSensor>, kProximitySensorCount>;
const SensorFan& sensor_fan();

// --- Floor sensors -----------------------------------------------------------------------------------

inline constexpr std::size_t kFloorSensorCount = 2;
/// The two floor sensors under the front of the robot (robot frame, metres): 20 mm ahead of the axle,
/// 10 mm apart, left first. The Khepera I has no floor sensors of its own; these follow the downward IR
/// sensors of [Webots]' ground-sensor module for the e-puck (E-puckGroundSensors.proto: sensors 10 mm
/// apart under the front), the kind K-Team later built into its robots. Their distance ahead is a
/// modelling choice: under the body, in front of the wheels.
inline constexpr std::array<SensorMount, kFloorSensorCount> kFloorSensors{{
    {0.020, 0.005, 0.0},   // left
    {0.020, -0.005, 0.0},  // right
}};
/// The reading over the bare floor: [Webots]' e-puck ground sensor gives 1000 over a white floor.
inline constexpr double kFloorBright = 1000.0;
/// The reading over a guiding line of black tape. Modelling choice: near 0 over black and high over the
/// floor, as K-Team's floor sensors read (black tape reflects a few percent of the IR white paper does).
inline constexpr double kFloorDark = 30.0;
/// Relative standard deviation of the floor readings; modelling choice, the same 1% as the IR sensors.
inline constexpr double kFloorNoise = 0.01;
/// The radius of the floor a sensor sees (its spot): a reading blends line and floor over a 4 mm wide
/// edge instead of jumping. Modelling choice for a sensor a few millimetres above the floor.
inline constexpr double kFloorSpotRadius = 0.002;
/// Width of a guiding line: 20 mm, wider than the 10 mm between the two floor sensors, so a robot centred
/// on the line sees it with both and drifting 5 mm uncovers one. Modelling choice for tape lines.
inline constexpr double kLineWidth = 0.020;
/// A floor reading below this is "over the line" (half-way between the dark and the bright reading).
inline constexpr int kLineThreshold = 500;

/// The guiding lines of a scenario as rectangles on the floor, indexed by cell for quick lookup.
class FloorMap {
 public:
  FloorMap() = default;
  explicit FloorMap(const Scenario& scenario);

  /// The fraction (0..1) of a floor sensor's spot at (x, y) that lies over a guiding line.
  double line_coverage(double x, double y) const;

 private:
  struct Rect {
    double min_x, min_y, max_x, max_y;
  };
  std::vector<Rect> lines_;
  std::vector<std::vector<std::uint32_t>> by_cell_;  // cell index -> lines within reach of that cell
  int width_ = 0;
  int height_ = 0;
  double cell_size_ = 0.1;
};

// --- Gripper -----------------------------------------------------------------------------------------

/// The carried box: a 15 mm cube of 5 g. Modelling choice: a small load the K-Team gripper turret can
/// hold, narrow enough to leave the robot's outline in a 10 cm cell.
inline constexpr double kBoxSize = 0.015;
inline constexpr double kBoxMass = 0.005;
/// The gap between the robot's front and the carried box. Modelling choice.
inline constexpr double kBoxGap = 0.001;
/// How far beyond its front the gripper reaches a shelf or truck. Modelling choice: a robot standing in
/// the cell before a place (front 22.5 mm from the place in 10 cm cells) reaches it with room to spare.
inline constexpr double kGripperReach = 0.035;

// --- The robot ---------------------------------------------------------------------------------------

/// The tag stored in a Box2D fixture's user data and an FCL object's user data: what the shape is and
/// which robot (or place) it belongs to.
enum class ShapeKind : std::uint8_t { wall = 1, shelf = 2, truck = 3, robot = 4, box = 5 };
std::uintptr_t shape_tag(ShapeKind kind, std::size_t index);
ShapeKind tag_kind(std::uintptr_t tag);
std::size_t tag_index(std::uintptr_t tag);

/// One KHEPERA robot in a Box2D world: its body, its wheels, its sensors and its gripper. The world
/// owns the body (and the carried box's body); the robot only points at them. Not thread-safe.
class KheperaRobot {
 public:
  /// Creates the robot's body in `world` at `start`. `seed` seeds the sensor noise.
  KheperaRobot(b2World& world, std::size_t index, Pose start, std::uint64_t seed);
  KheperaRobot(const KheperaRobot&) = delete;
  KheperaRobot& operator=(const KheperaRobot&) = delete;
  KheperaRobot(KheperaRobot&&) = default;
  KheperaRobot& operator=(KheperaRobot&&) = default;

  /// The robot's index in its world (and scenario.forklifts, and DockState).
  std::size_t index() const { return index_; }
  /// Position in metres and heading in radians (-pi, pi].
  Pose pose() const;
  /// Moves the robot (and its box) to `pose` at rest, as a scenario or a test places it.
  void set_pose(const Pose& pose);

  /// Sets the wheel speeds, each clamped to +-kMaxSpeed; a stopped wheel stays at 0, and a crashed
  /// robot ignores the call.
  void set_wheel_speeds(WheelSpeeds speeds);
  /// The wheel speeds last set, after clamping and the motor faults: what the motors drive.
  WheelSpeeds commanded_speeds() const { return commanded_; }

  /// Fault: the motor of wheel `w` stops for good; that wheel's speed is 0 from now on, whatever is
  /// commanded (the other wheel still drives, so the robot turns about the stopped one).
  void stop_wheel(Wheel w);
  bool wheel_stopped(Wheel w) const { return w == Wheel::left ? left_stopped_ : right_stopped_; }
  /// Fault: the robot stops for good and ignores every command from now on (set_wheel_speeds; the
  /// world refuses its gripper). Its body stays where it stopped, an obstacle to the others.
  void crash();
  bool crashed() const { return crashed_; }
  /// The wheel speeds the body actually moves with (what the encoders would count), in whole units.
  WheelSpeeds measured_speeds() const;
  /// Gives the body the velocity of the commanded wheel speeds for the next physics step of `dt`
  /// seconds: along the chord of the arc the wheels drive, so that a free robot follows the arc exactly.
  void drive(double dt);

  /// Reads the eight proximity sensors against the other shapes of `world`: one AABB query over the
  /// sensors' reach, then ray casts only against the shapes it found, only for the sensors whose fan
  /// can meet them.
  std::array<int, kProximitySensorCount> sense_proximity(const b2World& world);
  /// Reads the two floor sensors over the guiding lines of `floor`.
  std::array<int, kFloorSensorCount> sense_floor(const FloorMap& floor);

  /// True while the gripper holds a box.
  bool carrying() const { return box_ != nullptr; }
  /// Creates the carried box's body in front of the robot and welds it there.
  void attach_box(b2World& world);
  /// Destroys the carried box's body (the box went onto a shelf or truck).
  void detach_box(b2World& world);
  /// The pose of the carried box's centre; only meaningful while carrying.
  Pose box_pose() const;

  /// The robot's Box2D body, owned by the world.
  b2Body* body() const { return body_; }
  /// The carried box's Box2D body, owned by the world; null when nothing is carried.
  b2Body* box_body() const { return box_; }

 private:
  int noisy(double value, double relative_noise, double maximum);
  bool own(const b2Fixture* fixture) const;

  // What drive() needs of the commanded speeds, computed when they (or the step) change.
  struct Chord {
    WheelSpeeds speeds{0x7fffffff, 0x7fffffff};
    double dt = -1.0;
    double turn = 0.0;      // rad/s
    double half = 0.0;      // turn * dt / 2: the chord runs this far ahead of the heading
    double cos_half = 1.0;  // of half
    double sin_half = 0.0;
    double speed = 0.0;  // Box2D units per second along the chord
  };

  std::size_t index_ = 0;
  b2Body* body_ = nullptr;
  b2Body* box_ = nullptr;
  WheelSpeeds commanded_;
  Chord chord_;
  double last_turn_step_ = 0.0;  // Chord::half of the last drive(), to read the chord back
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::vector<b2Fixture*> candidates_;  // scratch of sense_proximity, kept to avoid allocation
  bool left_stopped_ = false;           // faults (domains/faults.h)
  bool right_stopped_ = false;
  bool crashed_ = false;
};

}  // namespace interrap::domains::khepera
