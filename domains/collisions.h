#pragma once
// Collision attribution in the worlds (docs/reliability.md, "Collision attribution"): every collision
// that begins names the robots in it and which of them caused it, and every robot's continuous time
// of pushing into an obstacle is measured.
//
// Who causes a collision: the robot whose own motion command drove it into the other body.
//   - Grid world: a collision is a blocked move (walk_ahead into a wall, shelf, truck, the dock's edge
//     or another forklift's field). The mover caused it; a forklift standing on the field did not.
//   - KHEPERA world: a collision is a Box2D contact that begins (a carried box counts as its robot's).
//     A robot caused it when its velocity at the contact point, along the contact normal towards the
//     other body, is more than kMinApproachSpeed and at least kCauseShare of the larger of the two
//     robots' approach speeds: a robot driving into a standing one caused the contact alone, two that
//     drive into each other head-on both did, and a contact that nobody's motion made (a robot pushed
//     against a wall by a third) has no cause.
//
// Pushing into an obstacle: the grid robot's walk_ahead was blocked in a step; the KHEPERA robot is in
// a touching contact and approaches the other body at the contact point by more than kMinApproachSpeed
// in a physics step. The pushing time runs from the start of the first such step to the end of the
// last, over steps less than kPushBreakSeconds apart.

#include <cstdint>

namespace interrap::domains {

/// A robot's approach speed along a contact normal below this (metres per second) is no drive into
/// the other body. 1 mm/s: an eighth of the KHEPERA's smallest wheel speed (8 mm/s), more than the
/// solver's correction of a resting contact within Box2D's 0.5 mm slop in a step.
inline constexpr double kMinApproachSpeed = 0.001;
/// A run of pushing ends when more than this many seconds pass between two pushes: in the grid two
/// steps without a blocked move, for a KHEPERA robot twenty BBC cycles. A robot that backs off and
/// drives into the same wall again within the break keeps pushing; one that waits longer starts anew.
inline constexpr double kPushBreakSeconds = 2.0;
/// Share of the faster approach speed the slower robot must reach to share the cause of a contact.
inline constexpr double kCauseShare = 0.5;

/// One collision that began in a world step.
struct CollisionEvent {
  int robot = -1;             ///< a robot in it (the cause, when only one robot caused it)
  int other = -1;             ///< the other robot, or -1: a wall, shelf, truck or the dock's edge
  bool robot_caused = false;  ///< `robot`'s motion drove into the other
  bool other_caused = false;  ///< `other`'s motion drove into `robot`
  double time = 0.0;          ///< simulated seconds
};

/// One robot's collisions and pushing, over a run.
struct RobotCollisions {
  std::uint64_t caused = 0;          ///< collisions it caused
  std::uint64_t caused_static = 0;   ///< of those, into a wall, shelf, truck or the dock's edge
  std::uint64_t suffered = 0;        ///< collisions with it that only another robot caused
  double pushing_seconds = 0.0;      ///< its present unbroken time of pushing into an obstacle
  double max_pushing_seconds = 0.0;  ///< the longest such time so far

  /// Counts a collision it was in: `caused` by it, `by_other` caused by the other robot.
  void count(bool caused_it, bool by_other, bool into_static) {
    if (caused_it) {
      ++caused;
      if (into_static) ++caused_static;
    } else if (by_other) {
      ++suffered;
    }
  }
  /// Ends a step that lasted `seconds` and ends at `now`: a step in which it pushed starts or continues
  /// a run of pushing; the run ends when kPushBreakSeconds pass without a push.
  void end_step(bool pushed, double seconds, double now) {
    if (pushed) {
      if (last_push < 0.0 || now - last_push > kPushBreakSeconds) push_start = now - seconds;
      last_push = now;
      pushing_seconds = now - push_start;
      if (pushing_seconds > max_pushing_seconds) max_pushing_seconds = pushing_seconds;
    } else if (last_push >= 0.0 && now - last_push > kPushBreakSeconds) {
      pushing_seconds = 0.0;
    }
  }
  double push_start = 0.0;  ///< when the present run of pushing began
  double last_push = -1.0;  ///< the end of its last pushing step; negative: none yet
};

}  // namespace interrap::domains
