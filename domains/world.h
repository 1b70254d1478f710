#pragma once
// One world interface for the simulation (domains/simulation.h): the FORKS grid and the KHEPERA robots
// on Box2D behind the same calls, so that a run asks what happened, not which world it is in.
//
// Two kinds of call: the agents' side (interface(i), each robot's WIF, which the agent's BBC alone
// uses) and the observer's side (where a robot really is, the collisions, the dock's true state), which
// the simulation uses for measurement, pictures and the order office, and no agent reaches.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "domains/collisions.h"
#include "domains/dock_state.h"
#include "domains/faults.h"
#include "domains/scenario.h"
#include "planner/floor.h"
#include "reactor/world_interface.h"

namespace interrap::domains {

enum class WorldKind : std::uint8_t { grid, khepera };
std::string_view to_string(WorldKind w);

class World {
 public:
  virtual ~World() = default;

  /// Simulated seconds since the start.
  virtual double time() const = 0;
  /// Advances the world one fixed step.
  virtual void step() = 0;
  /// The WIF of robot `i` (scenario order), owned by the world: the agent's only door to it.
  virtual reactor::WorldInterface& interface(std::size_t i) = 0;
  /// Injects a fault into the world's robots (domains/faults.h: a crash stops the robot, wheel and
  /// sensor faults where the world models wheels and sensors); the grid has nothing to break.
  virtual void apply_fault(const Fault& fault) { (void)fault; }

  // --- The synchronous step (RunOptions::agent_threads) --------------------------------------------
  // Sequential (the default): a robot's primitives take effect at once, so an agent sees the moves of
  // the agents that acted before it in the same step. Synchronous: every agent perceives and decides on
  // the world as the step found it, its primitives that act on what others perceive are answered from
  // that world and kept, and apply_actions() does them robot by robot in scenario order after every
  // cycle; a kept primitive that then comes out otherwise reports its real status through the WIF's
  // poll_status. Between prepare_cycles() and apply_actions() the robots' interfaces may perceive and
  // execute on several threads at once, each interface on one thread at a time.

  /// Turns the synchronous step on or off, before the first step.
  virtual void set_synchronous(bool on) = 0;
  /// Before the agents' cycles of a synchronous step: what perception caches is brought up to date,
  /// so that the cycles only read the shared world.
  virtual void prepare_cycles() {}
  /// After them: every robot's kept primitives, in scenario order.
  virtual void apply_actions() = 0;

  // --- The observer's side: ground truth, for measurement only -------------------------------------

  /// The dock's shelves, trucks and boxes as they are.
  virtual DockState& dock() = 0;
  /// The cell robot `i` is on, and the heading it is closest to.
  virtual Cell cell_of(std::size_t i) const = 0;
  virtual Heading heading_of(std::size_t i) const = 0;
  /// Where robot `i` is, in cells ((2.5, 1.5) is the centre of cell (2, 1)), and its heading in radians.
  virtual planner::Pose pose_in_cells(std::size_t i) const = 0;
  /// Who caused robot `i`'s collisions, and its pushing (domains/collisions.h).
  virtual const RobotCollisions& collisions(std::size_t i) const = 0;
  /// Every collision so far: blocked moves in the grid, contacts in Box2D.
  virtual std::uint64_t collision_count() const = 0;
  /// Moves into an occupied field (the grid; 0 in a world without fields).
  virtual std::uint64_t blocked_moves() const { return 0; }
  virtual std::uint64_t blocked_moves(std::size_t i) const {
    (void)i;
    return 0;
  }
  /// The collisions that began in the last step.
  virtual const std::vector<CollisionEvent>& step_collisions() const = 0;
  /// Collisions no robot's motion caused (a robot pushed against a wall by another).
  virtual std::uint64_t uncaused_collisions() const { return 0; }
};

/// The world of `kind` for `scenario`, which must outlive it.
std::unique_ptr<World> make_world(WorldKind kind, const Scenario& scenario);

}  // namespace interrap::domains
