#pragma once
// Motion subplans of the PBC: the `goto`-like tasks of the plan library, solved by OMPL (Sucan, Moll,
// Kavraki: "The Open Motion Planning Library", IEEE Robotics & Automation Magazine 19(4), 2012) with an
// FCL-backed validity checker (Pan, Chitta, Manocha: "FCL: A General Purpose Library for Collision and
// Proximity Queries", ICRA 2012) over a floor's static geometry and the obstacles added to it.
//
// A plan ends in landmarks: the vertices of the simplified path, with no obstacle on the straight segment
// between neighbours, which is when section 5's goto_landmark applies. On a grid floor the same holds
// for cell centres on one row or column with only walkable cells between them (grid_route).
//
// Frames and units are those of planner/floor_geometry.h: metres, x east, y north, headings in radians
// counter-clockwise from east. Poses that come back are OMPL's, with headings in [-pi, pi) (west is -pi).
//
// OMPL logs through its own console (ompl::msg); a caller that wants quiet lowers its level.

#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/SimpleSetup.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "planner/floor_geometry.h"

namespace ompl::base {
class DubinsStateSpace;
class ReedsSheppStateSpace;
}  // namespace ompl::base

namespace interrap::planner {

/// kFootprintThickness: the z extent in metres of a square footprint's box. Thin, so that FCL's bounding
/// box of a rotated footprint (from its bounding sphere) stays close to the square's own.
inline constexpr double kFootprintThickness = 0.01;
/// kContactClearance: Footprint::cell_square is this much (1 mm) smaller than a cell, because FCL's
/// box-box test counts faces that touch as a collision and a one-cell robot in a one-cell passage touches
/// both sides.
inline constexpr double kContactClearance = 0.001;
/// kSweepStepFraction: where a motion is checked by discrete footprints (squares; curved Dubins and
/// Reeds-Shepp motions) no point of the footprint moves more than this fraction of the footprint's half
/// size between two checks: an obstacle corner can reach unseen at most 0.8% of the radius (0.2 mm for the
/// KHEPERA) into the area a disc sweeps.
inline constexpr double kSweepStepFraction = 0.25;
/// kMaxLandmarkSubdivisions: a straight segment between two path vertices that meets an obstacle (a
/// chord of a curved Dubins or Reeds-Shepp motion) is split at the middle of the motion at most this many
/// times over (64 pieces); the chords of a curve with some clearance are free long before.
inline constexpr int kMaxLandmarkSubdivisions = 6;

/// The outline of a robot on the floor, centred on its pose.
struct Footprint {
  enum class Shape : std::uint8_t { circle, square };
  Shape shape = Shape::circle;
  /// The circle's radius, or half the square's side, in metres; by default a disc 55 mm across, the
  /// size of a KHEPERA robot (K-Team's Khepera User Manual).
  double half_size = 0.0275;

  /// A disc of `radius` metres.
  static Footprint circle(double radius) { return Footprint{Shape::circle, radius}; }
  /// A square one cell of `cell_size` metres across, less kContactClearance: a robot that fills its cell.
  static Footprint cell_square(double cell_size) {
    return Footprint{Shape::square, (cell_size - kContactClearance) / 2};
  }
};

/// The state validity checker: the footprint at an SE2 state (Dubins and Reeds-Shepp states are SE2
/// states) against every box of a FloorGeometry, through its broad-phase manager. It does not check the
/// state space's bounds: the floor's boundary boxes already keep the footprint on the floor.
///
/// The geometry must outlive the checker. Each check moves a scratch FCL object, so a checker serves one
/// thread at a time (OMPL's planners used here check from one thread).
class FootprintChecker final : public ompl::base::StateValidityChecker {
 public:
  FootprintChecker(ompl::base::SpaceInformation* si, const FloorGeometry& geometry, Footprint footprint);
  FootprintChecker(const ompl::base::SpaceInformationPtr& si, const FloorGeometry& geometry,
                   Footprint footprint);

  /// True when the footprint at `state` meets no box.
  bool isValid(const ompl::base::State* state) const override;
  /// The distance in metres from the footprint at `state` to the nearest box; 0 when they meet.
  double clearance(const ompl::base::State* state) const override;

  /// True when the footprint at `pose` meets no box.
  bool free(const Pose& pose) const;
  /// True when the footprint meets no box anywhere on the straight motion from `from` to `to`, both ends
  /// included, its heading turning evenly from one to the other. A circle is swept exactly (its two end
  /// discs and the rectangle between them); a square is checked at steps of kSweepStepFraction.
  bool segment_free(const Pose& from, const Pose& to) const;
  /// segment_free without checking `from`, which the caller knows is free.
  bool segment_free_after(const Pose& from, const Pose& to) const;

  const Footprint& footprint() const { return footprint_; }
  const FloorGeometry& geometry() const { return *geometry_; }

 private:
  bool rectangle_free(const Pose& from, const Pose& to) const;

  const FloorGeometry* geometry_;
  Footprint footprint_;
  std::shared_ptr<fcl::Boxd> sweep_box_;                 // the rectangle a circle sweeps, resized per check
  mutable std::unique_ptr<fcl::CollisionObjectd> body_;  // the footprint, moved to each checked pose
  mutable std::unique_ptr<fcl::CollisionObjectd> sweep_;
};

/// Validates motions with the footprint: on the SE2 space with a circle footprint, FootprintChecker's
/// exact sweep of the straight segment; otherwise (a square, or the curves of Dubins and Reeds-Shepp)
/// discrete footprints along the state space's interpolation, kSweepStepFraction apart.
class FootprintMotionValidator final : public ompl::base::MotionValidator {
 public:
  /// `checker` must be the space information's validity checker and outlive this validator;
  /// `turning_radius` is that of a Dubins or Reeds-Shepp space in metres, 0 for SE2.
  FootprintMotionValidator(ompl::base::SpaceInformation* si, const FootprintChecker& checker,
                           double turning_radius = 0.0);

  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  // The number of discrete steps from s1 to s2, at least 1.
  unsigned steps(const ompl::base::State* s1, const ompl::base::State* s2) const;
  // Walks the motion from s1 to s2 in n steps, computing a Dubins or Reeds-Shepp curve only once; calls
  // `visit(previous, state)` at each and stops at the first false. Returns that step (1..n), or n + 1.
  template <class Visit>
  unsigned walk(const ompl::base::State* s1, const ompl::base::State* s2, unsigned n, Visit&& visit) const;

  const ompl::base::DubinsStateSpace* dubins_ = nullptr;
  const ompl::base::ReedsSheppStateSpace* reeds_shepp_ = nullptr;
  double turning_radius_;
  bool exact_ = false;  // SE2 and a circle
  const FootprintChecker* checker_;
};

/// The state space of a motion subplan.
enum class MotionSpace : std::uint8_t {
  se2,          ///< position and heading, straight motions (a differential drive turns on the spot)
  dubins,       ///< forward only, turning radius bounded (Dubins 1957)
  reeds_shepp,  ///< forward and backward, turning radius bounded (Reeds and Shepp 1990)
};
std::string_view to_string(MotionSpace space);

/// The planners plan() knows by name, RRTConnect first (the default).
std::span<const std::string_view> motion_planner_names();

/// How one motion subplan is solved.
struct MotionOptions {
  /// One of motion_planner_names(): RRTConnect, PRMstar, RRTstar, BITstar or KPIECE1.
  std::string planner = "RRTConnect";
  MotionSpace space = MotionSpace::se2;
  /// The turning radius in metres of Dubins and Reeds-Shepp; absent: half a cell, the tightest turn
  /// that keeps a robot turning at a crossing inside the crossing's cell.
  std::optional<double> turning_radius;
  Footprint footprint;
  /// Seconds of planning, through a termination condition. RRTConnect and KPIECE1 stop at their first
  /// solution; RRTstar, PRMstar and BITstar improve it until the time is up.
  double time_limit = 1.0;
  /// Shorten the planner's path (simplify_path); without it the landmarks are the raw path's vertices.
  bool simplify = true;
  /// Seconds for simplification at most.
  double simplify_time_limit = 0.05;
  /// When set, ompl::RNG::setSeed(seed) before anything random is made, so that a planner which stops
  /// at its first solution returns the same path every time. Seeds OMPL's process-wide generator.
  std::optional<std::uint32_t> seed;
  /// When set, this query draws every random number from generators of its own seeded from it
  /// (ompl::RNG::setLocalSeed): the state samplers, RRTConnect's and the simplifier's generators; its
  /// trees are searched linearly (OMPL's GNAT picks pivots with a generator of its own). The same query
  /// with the same local seed gives the same path in any process, whatever ran before. Only for
  /// RRTConnect; other planners keep the process-wide generator.
  std::optional<std::uint32_t> local_seed;
  /// When set, the planner stops after this many iterations (RRTConnect: samples) instead of after
  /// time_limit, and simplification after its rounds, never by the clock: a run's paths then do not
  /// depend on the machine's speed.
  std::optional<std::uint32_t> max_iterations;
};

/// What plan() achieved; modelled on ompl::base::PlannerStatus.
class MotionStatus {
 public:
  enum Code : std::uint8_t {
    exact_solution,        ///< a path reaches the goal and its landmarks are free
    approximate_solution,  ///< the planner got only near the goal in time; not a usable plan
    timeout,               ///< no path within the time limit
    invalid_start,         ///< the start is off the floor or its footprint meets an obstacle
    invalid_goal,          ///< the goal is off the floor or its footprint meets an obstacle
    unknown_planner,       ///< MotionOptions::planner is none of motion_planner_names()
    invalid_options,       ///< a time limit or turning radius that is not positive
    landmarks_blocked,     ///< a path was found, but a straight landmark segment stays blocked
    crash,                 ///< the planner threw
  };

  MotionStatus(Code code = timeout) : code_(code) {}  // NOLINT: a status converts from its code
  Code code() const { return code_; }
  /// True for exact_solution.
  explicit operator bool() const { return code_ == exact_solution; }
  /// "exact solution", "approximate solution", "timeout", "invalid start", "invalid goal", "unknown
  /// planner", "invalid options", "landmarks blocked" or "crash".
  std::string_view name() const;
  friend bool operator==(MotionStatus a, MotionStatus b) { return a.code_ == b.code_; }

 private:
  Code code_;
};

/// The answer to one motion query.
struct MotionResult {
  MotionStatus status;
  std::string planner;          ///< the planner that ran (MotionOptions::planner)
  std::vector<Pose> raw_path;   ///< the planner's path, start to goal; empty without a solution
  std::vector<Pose> path;       ///< raw_path after simplification (the same when it was off)
  double raw_length = 0.0;      ///< raw_path's length in the state space's metric (OMPL's length)
  double length = 0.0;          ///< path's length in the same metric
  std::vector<Pose> landmarks;  ///< path's vertices, more where a straight segment needed them
  double planning_seconds = 0.0;
  double simplification_seconds = 0.0;
  explicit operator bool() const { return static_cast<bool>(status); }
};

/// The sum of the straight distances in metres between consecutive poses.
double planar_length(std::span<const Pose> poses);

/// Shortens `path` in place while every motion of it stays valid, stopping early when `ptc` fires:
/// greedy removal of vertices, then OMPL's random shortcuts and vertex reduction, then greedy removal
/// again. No B-spline smoothing: landmarks want few vertices. Returns true when the path changed.
/// `local_seed` seeds the generator of OMPL's shortcuts (MotionOptions::local_seed).
bool simplify_path(ompl::geometric::PathGeometric& path, const ompl::base::PlannerTerminationCondition& ptc,
                   std::optional<std::uint32_t> local_seed = std::nullopt);

/// The landmarks of `path`: its vertices as poses; where the straight segment between two of them is
/// not segment_free, the motion between them is split at its middle state (at most
/// kMaxLandmarkSubdivisions times over). Nothing when some segment stays blocked.
std::optional<std::vector<Pose>> landmarks_of(const ompl::geometric::PathGeometric& path,
                                              const FootprintChecker& checker);

/// A route on a grid floor: the cells a robot walks through and its landmarks.
struct GridRoute {
  std::vector<Cell> cells;      ///< start to goal, each a step from the one before; empty: none
  std::vector<Cell> landmarks;  ///< the first cell, every cell where the route turns, the last
  explicit operator bool() const { return !cells.empty(); }
};

/// A* over the walkable cells of `geometry` (added obstacles count), four-connected: a shortest route,
/// with the fewest turns among the shortest. Empty when either end is not walkable or no route exists.
GridRoute grid_route(const FloorGeometry& geometry, Cell from, Cell to);
/// The landmarks of a cell path (see GridRoute::landmarks). Empty when the path is empty, a cell of it
/// is not walkable or two consecutive cells are not neighbours.
std::vector<Cell> grid_landmarks(const FloorGeometry& geometry, std::span<const Cell> path);
/// True when `a` and `b` share a row or a column and every cell from `a` to `b`, both included, is
/// walkable.
bool straight_walkable(const FloorGeometry& geometry, Cell a, Cell b);

/// Plans motion subplans on one floor. Owns the floor's geometry; obstacles added to geometry() count from
/// the next plan on. Not thread-safe: one planner per thread.
class MotionPlanner {
 public:
  explicit MotionPlanner(const FloorMap& map);

  /// Plans from `start` to `goal` (the goal's heading included).
  MotionResult plan(const Pose& start, const Pose& goal, const MotionOptions& options = {});
  /// The route and landmarks on the grid (grid_route on geometry()).
  GridRoute plan_grid(Cell from, Cell to) const { return grid_route(geometry_, from, to); }

  /// The pose at the centre of a cell, facing `theta` (radians, counter-clockwise from east).
  Pose pose_of(Cell cell, double theta = 0.0) const;

  FloorGeometry& geometry() { return geometry_; }
  const FloorGeometry& geometry() const { return geometry_; }

  /// The OMPL setup plan() uses, without start, goal or planner: the state space over the floor, the
  /// FootprintChecker and the FootprintMotionValidator. For tools that run OMPL themselves (the
  /// benchmark); the planner's geometry must outlive it. Null when the options are invalid.
  std::shared_ptr<ompl::geometric::SimpleSetup> make_setup(const MotionOptions& options) const;
  /// The planner called `name` on `si`, or null when the name is unknown.
  static ompl::base::PlannerPtr make_planner(std::string_view name,
                                             const ompl::base::SpaceInformationPtr& si);

 private:
  FloorGeometry geometry_;
};

}  // namespace interrap::planner
