#pragma once
// The KHEPERA world interface of section 4.1: "somewhere in between" the robot's hardware interface
// (set_speed, read_proximity_sensors, ...) and the abstract primitives of the grid simulation
// (walk_ahead, ...). Its primitives are khepera_primitives(): go(speed), right_curve(i), left_curve(i),
// turn_left, turn_right, stop, read_sensors, grasp_box, put_box. walk_ahead is a procedure pattern over
// them, not a primitive.
//
// Perception, written by perceive() under the same names as the grid world where both have the fact:
//
//   my_pos(X, Y)            the cell the robot's centre is in (integers; x east, y north from (0, 0)).
//   heading(D)              the nearest of north, east, south, west to the robot's heading (a symbol).
//   object_in_front         a front IR sensor (1 to 4) reads more than the static map explains
//                           (sensed_readings(): kUnexplainedReading over what the walls, shelves and
//                           truck bays the robot knows would give at its believed pose): something that
//                           is not on the map, another robot or the box it carries, within the sensors'
//                           5 cm.
//   object_behind           the same for the back IR sensors (6 and 7): something behind the robot that
//                           the map does not explain, which a robot backing up would drive into.
//   free(D)                 one fact for each direction D whose neighbouring cell is inside the dock and
//                           no wall, shelf or truck bay on the robot's map, and in which the IR sensors
//                           looking that way (front 1-4, right 4-5, back 6-7, left 0-1) see nothing
//                           unexplained, and to which the way is clear: the footprint driven straight
//                           from the robot's pose along D (its sideways offset kept) to abreast of that
//                           cell's centre meets no wall, shelf or truck bay of the map (way_blocked).
//   distance_to_nearest(M)  metres (a real, rounded to the millimetre) to the nearest thing an IR sensor
//                           sees, read back from its strongest reading; absent when no sensor sees
//                           anything.
//   collision_imminent      the wheels drive forward and a front IR sensor (1 to 4) reads at least
//                           kImminentReading (about 15 mm from the sensor): whatever it is, map or not.
//   stretch_blocked         the robot's footprint swept from its pose to the centre of the field ahead
//                           meets its world model (FCL against the static map plus a small box at every
//                           point the IR sensors see that the map does not explain): the guard of
//                           walk_ahead.
//   stalled                 the motors stall: for the last KheperaWorld::kStallSeconds the wheels drove the
//                           robot (or its box) into something it touches, a wall, shelf, truck or robot.
//                           What a real KHEPERA's motor controllers report as a position error that does
//                           not close.
//   proximity(I, V)         the reading V (0..1023, high when close) of IR sensor I (0..7, K-Team's
//                           numbering: 0 left, 2 and 3 front, 5 right, 6 and 7 back).
//   floor(L, R)             the readings of the left and right floor sensors (near 0 over a line).
//   on_line                 at least one floor sensor reads below kLineThreshold (500).
//   carrying(G)             the robot holds a box of goods G (a symbol), from DockState.
//   speed(L, R)             the wheel speeds the encoders measure, in units of 8 mm/s.
//   neighbour(D, X, Y)      the cell next to my_pos in direction D, when inside the dock (as in the grid).
//   ahead_of_centre(MM)     millimetres (an integer) the robot's centre is past the centre of its cell
//                           along its heading: negative while it approaches the centre.
//   facing(Place)           the shelf or truck on the cell ahead (as in the grid).
//   centred                 the robot's centre is within kCentredTolerance of its cell's centre, where a
//                           grid forklift always is.
//
// A fact is written only when its value changed since the last perceive() (or it went missing from the
// world model). Readings carry sensor noise, so floor(L, R) changes most cycles and proximity(I, V) while
// the sensor sees something; everything else changes only when the robot or its surroundings move.

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "domains/khepera/khepera_world.h"
#include "planner/floor_geometry.h"
#include "reactor/world_interface.h"

namespace interrap::domains::khepera {

/// Speed (units of 8 mm/s) that curves use before any go(): 20 units, 16 cm/s, about 3 body lengths a
/// second. Modelling choice: a speed at which 100 ms BBC periods move a robot 1.6 cm.
inline constexpr int kDefaultCruiseSpeed = 20;
/// Wheel speed of turn_left/turn_right on the spot: 15 units per wheel, 4.5 rad/s, a quarter turn in
/// about 0.35 s plus the slow-down. Modelling choice.
inline constexpr int kTurnSpeed = 15;
/// A turn is done when the heading is within this of its target (1 degree): finer than the 1.7 degrees
/// one speed unit turns in a 0.1 s period, so the controller can always get there.
inline constexpr double kTurnTolerance = 3.14159265358979323846 / 180.0;
/// A turn that has not finished after this many seconds (something blocks the robot) fails.
inline constexpr double kTurnTimeout = 3.0;
/// A robot carrying a box turns only within this of its cell's centre along its heading (1.5 mm). The
/// disc sweeps nothing as it turns, but the box swings from the front to the side 44 mm from the
/// centre, and the next cell begins 50 mm from it: from further ahead (a move that stopped early, a box
/// grasped past the centre) it swings into that cell's shelf, truck or forklift. So the turn first backs
/// onto the centre, unless the back sensors see something the map does not explain.
inline constexpr double kTurnCentreTolerance = 0.0015;
/// Wheel speed of that backing (2 units, 16 mm/s): 1.6 mm a period, so it stops within the tolerance.
inline constexpr int kTurnBackSpeed = 2;
/// A robot carrying a box turns to face a shelf, truck or wall about the point of its axle line nearest its
/// cell's centre, up to this far (12 mm, kCentredTolerance) from its own centre, not about its centre. Line
/// following leaves a robot up to 12 mm to the side of the line; turned about its centre, the box (44 mm out
/// at its far corners) then ends up to 56 mm towards the side it turns to, into the shelf or truck 50 mm away
/// it turns to face: measured, most contacts with shelves in crowded.yaml. Turned about that point, the box
/// ends over the cell's centre line (and the robot moves by up to 17 mm, within its cell).
inline constexpr double kMaxPivotOffset = 0.012;
/// The offset towards the side it turns to that a robot with a box keeps in such a turn: 1 mm. Its box
/// then ends 45 mm from the centre line, short of the place's face 50 mm away by more than Box2D's 1 mm
/// skin; a robot nearer the line, or off it to the other side, turns about its centre as without a box.
inline constexpr double kPivotSlack = 0.001;

/// go(speed) with the robot's true heading more than this (10 degrees) off its heading(D) turns it on
/// the spot towards D instead, and drives only once it is within. A push or a turn cut short leaves
/// more; so do long line-seeking curves (13 cycles of right_curve(2) turn about 34 degrees), which now
/// end in such a spin. Measured: a robot at 16 degrees, 4 mm from a shelf row's face, never left its
/// field again (crowded.yaml, KHEPERA, seed 10). Spinning only with something close ahead left that
/// seed's two deadlocks unresolved again, so the spin is unconditional.
inline constexpr double kMaxSkew = 10.0 * 3.14159265358979323846 / 180.0;

/// A robot counts as standing on its cell (`centred`) within 12 mm of the cell's centre on both axes:
/// the gripper (35 mm reach) then reaches a shelf or truck on the next cell. Modelling choice.
inline constexpr double kCentredTolerance = 0.012;

/// A reading that exceeds what the static map explains by more than this (about 3 mm nearer than the
/// map's nearest surface) is something not on the map: ten times the sensors' noise at mid range (1% of
/// the value, [Webots]). Modelling choice.
inline constexpr int kUnexplainedReading = 40;
/// A front reading of at least this (15 mm from the sensor on [Webots]'s linear table) with the wheels
/// driving forward is a collision to come: a robot driving at the cruise speed covers it in a BBC period
/// less a margin. Modelling choice.
inline constexpr int kImminentReading = 700;

/// The world interface of one robot. Holds references to the world; the world must outlive it.
class KheperaInterface : public reactor::WorldInterface {
 public:
  KheperaInterface(KheperaWorld& world, std::size_t robot);
  ~KheperaInterface() override;
  KheperaInterface(KheperaInterface&&) noexcept;

  std::span<const reactor::PrimitiveSignature> primitives() const override;
  /// go, right_curve, left_curve, stop, read_sensors, grasp_box, put_box finish at once (success or
  /// failure); turn_left and turn_right return running and finish through poll_status. A bad argument
  /// (not a number, an intensity outside 0..10) is a failure, and so is every primitive of a crashed
  /// robot (KheperaWorld::crash).
  reactor::ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override;
  void perceive(kb::FactBase& world) override;
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> poll_status() override;

  /// Call once per BBC period after KheperaWorld::step(): runs the turn controller (wheel speeds that
  /// bring the heading to its target by the end of the next period) and records finished turns for
  /// poll_status. A turn under way when the robot crashed fails.
  void step();

  /// The readings the static map (walls, shelves, truck bays of the scenario; what the robot is told
  /// of its dock) gives the eight IR sensors at the robot's believed pose, noise-free: the same ray fan
  /// and lookup table as the sensors.
  std::array<int, kProximitySensorCount> map_readings() const;

  /// The synchronous step (domains/world.h). On, grasp_box and put_box (the primitives that change the
  /// dock and the Box2D world other robots sense) are answered from the world as it is and kept for
  /// apply_actions(); the wheel primitives, which only set this robot's commanded speeds, take effect at
  /// once as always, since no robot senses them before the world steps. A kept primitive that comes
  /// out otherwise when done (another robot took the box first) reports its real status through
  /// poll_status.
  void set_synchronous(bool on) { synchronous_ = on; }
  /// Does the kept primitives, in the order given. Call for robot after robot, in scenario order.
  void apply_actions();

  KheperaHardware& hardware() { return hardware_; }
  std::size_t robot() const { return robot_; }
  /// True while a turn_left or turn_right is under way.
  bool turning() const { return turn_.has_value(); }

 private:
  struct Turn {
    kb::Symbol primitive;
    double target = 0.0;   // radians
    double started = 0.0;  // seconds
    bool backing = false;  // still backing onto the cell's centre (kTurnCentreTolerance)
    // Turning with a box to face a shelf, truck or wall: the point the robot turns about, on its axle
    // line (kMaxPivotOffset, kPivotSlack), in metres; set when the backing ends.
    bool pivot_wanted = false;
    bool pivot = false;
    double pivot_x = 0.0, pivot_y = 0.0;
  };
  struct Perceived {
    bool written = false;
    Cell cell;
    Heading heading = Heading::east;
    bool object_in_front = false;
    bool object_behind = false;
    std::array<bool, 4> free{};
    std::optional<double> distance;
    bool collision_imminent = false;
    bool stalled = false;
    bool stretch_blocked = false;
    std::array<int, kProximitySensorCount> proximity{};
    std::array<int, kFloorSensorCount> floor{};
    bool on_line = false;
    std::optional<kb::Term> carrying;  // the goods as a symbol
    WheelSpeeds speed;
    int ahead_of_centre = 0;
    bool centred = false;
  };

  void control_turn();
  /// Metres the robot's centre is past its cell's centre along its heading (negative before it).
  double ahead_of_centre() const;

  // Sets the wheel speeds and remembers them: the robot knows what it commands.
  void drive(int left, int right);
  // Adds a small box (kSensedPointSize) to the map at every point the IR sensors see that the map does
  // not explain (`readings` over `expected`), from `pose`; the caller removes them.
  std::vector<planner::ObstacleId> add_sensed(const Pose& pose,
                                              const std::array<int, kProximitySensorCount>& readings,
                                              const std::array<int, kProximitySensorCount>& expected);
  // Whether a footprint's rectangle (the robot's width less kGuardClearance) from (x, y) `length` metres
  // along `angle` meets the map (with the sensed points added).
  bool sweep_meets_map(double x, double y, double angle, double length) const;
  // free(D)'s test of the way: the footprint driven straight from `pose` along `towards` (its lateral
  // offset kept) to abreast of the neighbouring field's centre meets the map.
  bool way_blocked(const Pose& pose, Heading towards) const;
  // stretch_blocked: the footprint from `pose` to the centre of the field `ahead` meets the map.
  bool stretch_blocked(const Pose& pose, Cell ahead) const;
  void finish_turn(reactor::ActionStatus status);
  // A grasp_box or put_box of the synchronous step: what the robot was told.
  struct Intent {
    bool grasp = false;
    kb::Term goods;
    reactor::ActionStatus told = reactor::ActionStatus::failure;
  };
  reactor::ActionStatus keep(bool grasp, const kb::Term& goods);

  KheperaWorld& world_;
  std::size_t robot_;
  KheperaHardware& hardware_;
  int cruise_speed_ = kDefaultCruiseSpeed;
  WheelSpeeds commanded_;
  std::optional<Turn> turn_;
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> statuses_;
  bool synchronous_ = false;
  std::vector<Intent> intents_;
  Perceived last_;
  // The static map as FCL boxes, for the stretch guard; sensed points are added and removed per check.
  std::unique_ptr<planner::FloorGeometry> map_;
  // The goods last seen carried and their symbol, so a cycle interns a name only when it changes.
  std::string carried_name_;
  kb::Term carried_symbol_;
};

}  // namespace interrap::domains::khepera
