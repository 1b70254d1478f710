#pragma once
// The lower layers of one warehouse agent: its world interface (the drive: move one 4-connected cell or
// wait, one step per time unit) and its BBC, a reactor::BehaviourComponent over its own blackboard and a
// one-pattern library that runs the move the planning layer asks for:
//
//   (PoB drive :type reactor :args (d) :activation msg(move_to(d)) :exec_body ex(move(d)))
//
// Both fleets (fleet.h, one-shot; lifelong.h) drive their agents through it, so every move and wait a
// plan holds goes through a BBC cycle and the WIF.

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "kb/blackboard.h"
#include "kb/term.h"
#include "reactor/behaviour_component.h"
#include "reactor/world_interface.h"
#include "warehouse/route_planner.h"

namespace interrap::warehouse {

/// The terms the agents exchange with their BBCs, made once before any thread starts and pinned
/// (kb::pin): the agents on different threads share them every cycle.
struct DriveVocabulary {
  DriveVocabulary();
  std::array<kb::Term, 5> direction;  ///< north, east, south, west, stay
  std::array<kb::Term, 5> move_to;    ///< move_to(direction)
  std::array<kb::Term, 5> drive;      ///< drive(direction): the calls the BBC makes of its pattern
  std::array<kb::Term, 5> move;       ///< move(direction): the primitive the pattern's body executes
};

/// The agent's WIF: its drive. `move(D)` commands one step; the world carries it out at the end of the
/// time step, for every robot at once.
class FloorDrive final : public reactor::WorldInterface {
 public:
  /// `vocabulary` must outlive the drive.
  explicit FloorDrive(const DriveVocabulary& vocabulary) : vocabulary_(vocabulary) {}
  /// The one primitive, move(D).
  std::span<const reactor::PrimitiveSignature> primitives() const override { return signatures(); }
  /// Records the commanded direction; failure for an argument that is no direction.
  reactor::ActionStatus execute(kb::Symbol, std::span<const kb::Term> arguments) override;
  /// The drive perceives nothing: where the robot is, the planning layer knows from its own moves.
  void perceive(kb::FactBase&) override {}
  /// The drive's primitive table, shared by every agent.
  static std::span<const reactor::PrimitiveSignature> signatures();

  int commanded = kStay;       ///< the step commanded in this time step, read by the world
  std::uint64_t executed = 0;  ///< primitives executed so far

 private:
  const DriveVocabulary& vocabulary_;
};

/// The WIF and BBC of one agent. Not copyable: the BBC holds references to the drive and blackboard.
class AgentBody {
 public:
  AgentBody();
  AgentBody(const AgentBody&) = delete;
  AgentBody& operator=(const AgentBody&) = delete;

  /// One time step: the PBC's wish `direction` posted as move_to(D), one BBC cycle runs it through the
  /// WIF.
  void drive(int direction);
  /// Nothing commanded this step: the robot stays, no cycle runs.
  void rest() { drive_.commanded = kStay; }
  /// The direction commanded in this time step.
  int commanded() const { return drive_.commanded; }
  /// Primitives the WIF executed so far.
  std::uint64_t executed() const { return drive_.executed; }
  /// BBC cycles run so far.
  std::uint64_t cycles() const { return cycles_; }

 private:
  kb::Blackboard blackboard_;
  FloorDrive drive_;
  reactor::BehaviourComponent bbc_;
  std::uint64_t cycles_ = 0;
};

/// The robots on the floor as the world sees them (ground truth, for measurement only): it carries out
/// the commanded steps of all robots at once and counts the vertex and swap conflicts it observes.
class FloorWorld {
 public:
  /// Robots at `cells` (distinct free cells of `graph`, which must outlive the world).
  FloorWorld(const FloorGraph& graph, std::span<const CellIndex> cells);
  /// Moves robot i one step in direction commanded[i] (a blocked direction leaves it where it is).
  void step(std::span<const int> commanded);
  /// Where each robot is.
  std::span<const CellIndex> cells() const { return cells_; }
  /// Vertex and swap conflicts observed so far (a swap counted once per robot of the pair).
  std::uint64_t collisions() const { return collisions_; }

 private:
  const FloorGraph& graph_;
  std::vector<CellIndex> cells_;
  std::vector<CellIndex> next_;
  std::vector<std::uint32_t> occupant_;
  std::vector<std::uint64_t> stamp_;
  std::uint64_t time_ = 0;
  std::uint64_t collisions_ = 0;
};

}  // namespace interrap::warehouse
