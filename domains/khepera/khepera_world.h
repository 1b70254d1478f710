#pragma once
// The KHEPERA world of section 5: the loading dock of a scenario as a top-down Box2D world in which
// KHEPERA robots drive, and an FCL broad-phase manager over the same geometry for the perception
// predicates (object_in_front, free(D), distance_to_nearest, collision_imminent) the patterns test.
//
// Also the robots' hardware interface of section 4.1 (KheperaHardware): what the real robot's serial
// protocol offers, set_speed, read_speed, read_proximity_sensors, read_floor_sensors and the gripper.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "domains/collisions.h"
#include "domains/dock_state.h"
#include "domains/khepera/khepera_robot.h"
#include "domains/scenario.h"

namespace interrap::domains::khepera {

/// How the world steps. The defaults are the ones the benchmarks and tests use.
struct WorldOptions {
  /// Physics steps per second. 100 Hz: a robot at its top speed of 1 m/s moves 1 cm a step, far less
  /// than its radius, so no contact is missed without continuous collision (which is off).
  double physics_rate = 100.0;
  /// Physics steps per BBC period: 10, the BBC cycling at 10 Hz.
  int steps_per_period = 10;
  /// Box2D solver iterations: 8 velocity and 3 position iterations, the values the Box2D manual
  /// recommends (section "Simulating the World"); contacts here are few and slow, so more buy nothing.
  int velocity_iterations = 8;
  int position_iterations = 3;
};

class KheperaWorld;

/// The hardware interface (HI, section 4.1) of one robot, after the K-Team serial protocol: commands D
/// (set speed), E (read speed), N (read proximity sensors), the floor sensors and the gripper turret.
/// A view into the world; the world owns it.
class KheperaHardware {
 public:
  KheperaHardware(KheperaWorld& world, std::size_t robot) : world_(&world), robot_(robot) {}

  /// Sets the wheel speeds in units of 8 mm/s, each clamped to +-kMaxSpeed (protocol command D).
  void set_speed(int left, int right);
  /// The wheel speeds the encoders measure, in the same units (protocol command E).
  WheelSpeeds read_speed() const;
  /// The eight IR proximity readings, 0..1023, high when close (protocol command N). Sampled once per
  /// physics step: reading twice in one step gives the same values.
  std::array<int, kProximitySensorCount> read_proximity_sensors();
  /// The two floor readings, left then right: near 0 over a guiding line, about 1000 over the floor.
  std::array<int, kFloorSensorCount> read_floor_sensors();
  /// Closes the gripper on a box of `goods` (empty: the oldest box) in the shelf or truck in front; false
  /// when there is none in reach,
  /// the robot already carries one, or the dock refuses (DockState::grasp).
  bool grasp(std::string_view goods = {});
  /// Puts the carried box onto the shelf or truck in front; false when nothing is carried, no place is
  /// in reach, or the dock refuses (DockState::put).
  bool release();

  std::size_t robot() const { return robot_; }

 private:
  KheperaWorld* world_;
  std::size_t robot_;
};

/// The dock and its robots. Built from a scenario, which it copies; robot i is scenario.forklifts[i]
/// and DockState forklift i. Deterministic: a pure function of the scenario (and its seed), the options
/// and the sequence of calls. Not thread-safe.
class KheperaWorld {
 public:
  explicit KheperaWorld(const Scenario& scenario, WorldOptions options = {});
  ~KheperaWorld();
  KheperaWorld(const KheperaWorld&) = delete;
  KheperaWorld& operator=(const KheperaWorld&) = delete;

  /// Advances one BBC period: options().steps_per_period physics steps, then trucks whose time is up
  /// leave and the FCL manager and the cell occupancy are brought up to date.
  void step();
  /// Advances one physics step only (tests, and callers that run their own period). The perception
  /// geometry follows lazily, at the next perception query.
  void step_physics();
  /// Simulated seconds since the start.
  double time() const;
  /// Physics steps since the start.
  std::uint64_t physics_steps() const { return physics_steps_; }
  /// The length of one BBC period in seconds.
  double period() const { return options_.steps_per_period / options_.physics_rate; }
  const WorldOptions& options() const { return options_; }

  const Scenario& scenario() const { return scenario_; }
  DockState& dock() { return dock_; }
  const DockState& dock() const { return dock_; }
  const FloorMap& floor() const { return floor_; }

  /// The number of robots: one per scenario forklift.
  std::size_t robot_count() const;
  /// The model of robot i (body, wheels, sensors, gripper).
  KheperaRobot& robot(std::size_t i);
  const KheperaRobot& robot(std::size_t i) const;
  /// The hardware interface of robot i; it lives as long as the world.
  KheperaHardware& hardware(std::size_t i) { return hardware_[i]; }

  /// Robot i's position in metres and heading in radians (-pi, pi], 0 facing east.
  Pose pose(std::size_t i) const;
  double x(std::size_t i) const { return pose(i).x; }
  double y(std::size_t i) const { return pose(i).y; }
  double theta(std::size_t i) const { return pose(i).theta; }
  /// Puts robot i at `pose`, at rest, and updates the perception geometry at once.
  void set_pose(std::size_t i, const Pose& pose);

  /// The cell the robot's centre is in (possibly outside the dock when it was pushed out).
  Cell cell_of(std::size_t i) const;
  /// The cell of a point on the floor.
  Cell cell_at(double x, double y) const;
  /// The centre of a cell, in metres.
  std::array<double, 2> centre_of(Cell c) const;
  /// The nearest of north, east, south, west to the robot's heading.
  Heading heading_of(std::size_t i) const;

  /// True for a cell inside the dock that is no wall, shelf or truck bay.
  bool walkable(Cell c) const;
  /// The number of robots whose centre is in the cell.
  int robots_in(Cell c) const;
  /// The free(D) predicate: the neighbouring cell in direction `d` is walkable and holds no robot.
  bool free(std::size_t i, Heading d) const;

  /// Contacts begun between two robots (a carried box counts as its robot's).
  std::uint64_t robot_robot_collisions() const { return robot_robot_; }
  /// Contacts begun between a robot and a wall, shelf or truck.
  std::uint64_t robot_static_collisions() const { return robot_static_; }
  /// Contacts begun by robot i, with anything.
  std::uint64_t collisions_of(std::size_t i) const { return per_robot_[i]; }
  /// Who caused robot i's contacts, and its pushing into obstacles (domains/collisions.h).
  const RobotCollisions& attribution(std::size_t i) const { return attribution_[i]; }
  /// True when robot i has driven into something it touches (domains/collisions.h) in every physics step
  /// of the last kStallSeconds: the interface's `stalled`.
  bool stalled(std::size_t i) const { return stall_seconds_[i] >= kStallSeconds - 1e-9; }
  /// How long a push must last without a break before the motors count as stalled: 2 s, twenty BBC
  /// cycles. Shorter pushes (a box brushing a shelf in a turn, arriving against a robot) are part of
  /// driving in a crowded dock; a robot that drives into the same thing for two seconds is stuck.
  /// Measured (docs/reliability.md): 1 s made walk_ahead give up moves that a short push would have
  /// finished (10 of the default dock's 12 orders by local planning instead of 12).
  static constexpr double kStallSeconds = 2.0;
  /// The contacts begun since the present BBC period began (step() clears them first), at most
  /// kMaxStepCollisions of them: a caller that only runs step_physics() keeps the first ones.
  const std::vector<CollisionEvent>& step_collisions() const { return step_collisions_; }
  static constexpr std::size_t kMaxStepCollisions = 4096;
  /// Contacts begun that no robot's motion caused (a robot pushed against a wall or another by a third).
  std::uint64_t uncaused_collisions() const { return uncaused_; }

  // --- Perception through FCL ----------------------------------------------------------------------

  /// The distance in metres from robot i's footprint to the nearest wall, shelf, truck, other robot or
  /// carried box (its own excepted); 0 when touching; infinity when there is nothing.
  double distance_to_nearest(std::size_t i) const;
  /// True when the robot's footprint, swept along the arc its commanded wheel speeds drive for the next
  /// `horizon` seconds, meets anything but itself and its box. The footprint is shrunk by 1 mm so that
  /// resting contact (Box2D lets bodies overlap by its 0.5 mm slop) is not a collision to come.
  bool collision_imminent(std::size_t i, double horizon = kImminentHorizon) const;
  /// True when another robot or a carried box is in the corridor of the robot's width that reaches one
  /// cell (scenario cell_size) ahead of its front.
  bool object_in_front(std::size_t i) const;

  /// The shelf or truck cell in front of robot i that its gripper reaches: the neighbouring cell in its
  /// heading_of direction holds a place, the robot faces it within 20 degrees and its front is within
  /// kGripperReach of the place's face.
  std::optional<Cell> place_in_reach(std::size_t i) const;
  /// The gripper of robot i: takes the newest box from the place in reach.
  bool grasp(std::size_t i, std::string_view goods);
  /// The gripper of robot i: puts the carried box onto the place in reach.
  bool put(std::size_t i);

  // --- Faults (domains/faults.h; apply_fault calls these) ------------------------------------------
  // Without any of these calls the world behaves exactly as it did before they existed: no extra
  // random draws, the same readings, the same trace.

  /// The motor of one wheel of robot i stops for good: that wheel's speed stays 0 whatever is commanded.
  void stop_wheel(std::size_t i, Wheel w);
  bool wheel_stopped(std::size_t i, Wheel w) const;
  /// IR proximity sensor `sensor` (0..7) of robot i dies: it reads 0 from the next physics step on
  /// (readings of the present step are sampled already), over any noise it has.
  void kill_sensor(std::size_t i, int sensor);
  bool sensor_dead(std::size_t i, int sensor) const;
  /// IR sensor `sensor` of robot i reads off by a uniform integer in [-amplitude, amplitude] (clamped to
  /// 0..1023), on top of its own 1% noise. The noise is a function of the scenario's seed, the robot,
  /// the sensor and the physics step, so it does not depend on who reads when. From the next physics
  /// step on; a second call replaces the amplitude, 0 removes the noise.
  void add_sensor_noise(std::size_t i, int sensor, int amplitude);
  int sensor_noise(std::size_t i, int sensor) const;
  /// Robot i crashes: it stops at once and for good, ignores every command (wheels, gripper). Its
  /// sensors still read, for nobody: the simulation stops its agent.
  void crash(std::size_t i);
  bool crashed(std::size_t i) const;

  /// The seconds collision_imminent looks ahead by default.
  static constexpr double kImminentHorizon = 0.2;

 private:
  struct Physics;  // Box2D world, contact listener and FCL manager
  friend class KheperaHardware;
  friend struct ContactCounter;

  void sync_perception() const;
  // Brings the FCL objects and the occupancy up to date when physics stepped since the last sync.
  void ensure_synced() const {
    if (synced_step_ != physics_steps_) sync_perception();
  }
  void rebuild_occupancy() const;
  std::array<int, kProximitySensorCount> proximity(std::size_t i);
  std::array<int, kFloorSensorCount> floor_readings(std::size_t i);

  Scenario scenario_;
  WorldOptions options_;
  DockState dock_;
  FloorMap floor_;
  std::unique_ptr<Physics> physics_;
  std::vector<KheperaHardware> hardware_;
  std::vector<std::uint8_t> blocked_;             // per cell: wall, shelf or truck
  mutable std::vector<std::uint16_t> occupancy_;  // per cell: robots whose centre is in it
  std::uint64_t physics_steps_ = 0;
  mutable std::uint64_t synced_step_ = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t robot_robot_ = 0;
  std::uint64_t robot_static_ = 0;
  std::uint64_t uncaused_ = 0;
  std::vector<std::uint64_t> per_robot_;
  std::vector<RobotCollisions> attribution_;
  std::vector<std::uint8_t> pushing_;  // per robot: pushed into an obstacle in the present physics step
  std::vector<double> stall_seconds_;  // per robot: seconds of pushing in every physics step, up to now
  std::vector<CollisionEvent> step_collisions_;
  struct SensorFaults {
    std::array<bool, kProximitySensorCount> dead{};
    std::array<int, kProximitySensorCount> noise{};  // amplitude; 0: none
  };
  std::vector<SensorFaults> sensor_faults_;  // per robot; empty until the first sensor fault
};

}  // namespace interrap::domains::khepera
