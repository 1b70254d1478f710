#pragma once
// The FORKS grid world (section 5): the loading dock as a grid of fields, forklifts that move one
// field at a time, and the primitives of the loading-dock simulation (section 4.1): walk_ahead,
// turn_left, turn_right, grasp_box, put_box. Primitives take effect at once, in the order the agents
// act; two forklifts never share a field, and a move into an occupied field fails and is counted as
// a blocked move.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "domains/collisions.h"
#include "domains/dock_state.h"
#include "domains/scenario.h"
#include "reactor/world_interface.h"

namespace interrap::domains::grid {

/// kStepSeconds: one grid step is one second of simulated time: a forklift moves or turns once a step.
inline constexpr double kStepSeconds = 1.0;

class GridWorld;

namespace detail {
/// A perceived fact without an interned compound term: perception is compared with the last one and
/// only the difference is written to the world model.
struct Percept {
  /// kMaxArity: the widest perceived fact (neighbour, agent_at, goods_at). Every agent keeps its last
  /// perception, and with a thousand agents those arrays are most of the memory a step reads, so a
  /// percept has no room to spare.
  static constexpr std::size_t kMaxArity = 3;
  kb::Symbol predicate;
  std::uint8_t arity = 0;
  /// Where it stands in a perception, which perceive() makes in this order: the kind of percept, then
  /// its direction or field (and goods). Two percepts of one perception never share a key; a percept
  /// with the key of one of the last perception is its new value.
  std::uint64_t key = 0;
  std::array<kb::Term, kMaxArity> arguments;
  std::span<const kb::Term> args() const { return {arguments.data(), arity}; }
};
}  // namespace detail

/// The WIF of one forklift in the grid world.
///
/// Perception (facts of the world model, rewritten each cycle, only what changed):
///   my_pos(X, Y)              the forklift's field
///   heading(D)                north, east, south or west
///   neighbour(D, X, Y)        the field next to it in direction D, when inside the dock
///   free(D)                   that field is floor and no forklift stands on it
///   object_in_front           another forklift stands on the field ahead
///   facing(Place)             the shelf or truck on the field ahead
///   agent_at(Id, X, Y)        another forklift within the perception range (Chebyshev distance)
///   goods_at(Place, Goods, N) N boxes of Goods at a shelf or truck within the range
///   carrying(Goods)           the box on the fork
///   distance_to_nearest(M)    metres to the nearest forklift or wall ahead (within the range)
///   collision_imminent        a forklift on the field ahead, or one about to enter it

///   centred                   always: a grid forklift stands on the centre of its field
///
/// In the synchronous step (GridWorld::set_synchronous) execute() changes nothing: it answers what the
/// primitive would do in the world as the step found it (and after the forklift's own earlier primitives
/// of the step) and keeps the primitive for GridWorld::apply_actions, which does it. A primitive that
/// then comes out otherwise (two forklifts walked into one field; the first in scenario order got it)
/// reports its real status through poll_status at the next cycle.
class GridInterface final : public reactor::WorldInterface {
 public:
  GridInterface(GridWorld& world, std::size_t agent) : world_(world), agent_(agent) {}
  std::span<const reactor::PrimitiveSignature> primitives() const override;
  reactor::ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override;
  void perceive(kb::FactBase& world) override;
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> poll_status() override;

 private:
  friend class GridWorld;
  // A primitive of the synchronous step, kept for apply_actions: what the forklift was told, and for a
  // walk into an occupied field, the forklift that stood there (-1: a wall or nobody).
  struct Intent {
    kb::Symbol name;
    kb::Term goods;  // grasp_box's argument
    reactor::ActionStatus told = reactor::ActionStatus::failure;
    int other = -1;
  };
  // What the forklift's own primitives of the present synchronous step have made of it so far.
  struct Shadow {
    Cell cell;
    Heading heading = Heading::north;
    bool carrying = false;
  };
  // Does the primitive now: the sequential step, and apply_actions.
  reactor::ActionStatus act(kb::Symbol name, std::span<const kb::Term> arguments);
  // A walk into an occupied field: counted and attributed (domains/collisions.h).
  void blocked(int other);
  reactor::ActionStatus predict(kb::Symbol name, std::span<const kb::Term> arguments, Intent& intent);
  void apply_intents();

  GridWorld& world_;
  std::size_t agent_;
  std::vector<detail::Percept> perceived_;  // what the last perceive wrote, by key
  std::vector<Intent> intents_;             // the synchronous step's primitives, in the order given
  Shadow shadow_;                           // valid while intents_ is not empty
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> statuses_;  // for poll_status
};

class GridWorld {
 public:
  /// The scenario and dock state must outlive the world.
  GridWorld(const Scenario& scenario, DockState& dock);

  std::size_t agent_count() const { return agents_.size(); }
  reactor::WorldInterface& interface(std::size_t agent) { return *interfaces_[agent]; }
  /// Ends the step: every forklift's pushing time (RobotCollisions::end_step) and the step's collisions
  /// (step_collisions) are brought up to date, and the clock advances by one step.
  void step();
  double time() const { return time_; }

  /// The synchronous step (domains/world.h): on, the forklifts' primitives are kept and done by
  /// apply_actions, so that every forklift of a step perceives and decides on the same world, and
  /// perceive() may run for several forklifts on several threads at once. Off (the default), a
  /// primitive takes effect at once, in the order the forklifts act.
  void set_synchronous(bool on) { synchronous_ = on; }
  bool synchronous() const { return synchronous_; }
  /// Before the cycles of a synchronous step: brings what perceive() caches (the places' goods, the
  /// names of carried goods) up to date, so that perceive() only reads the world.
  void prepare_cycles();
  /// After them: every forklift's kept primitives, forklift by forklift in scenario order.
  void apply_actions();

  Cell position(std::size_t agent) const { return agents_[agent].cell; }
  Heading heading(std::size_t agent) const { return agents_[agent].heading; }
  /// Moves into occupied fields (another forklift, a wall, a shelf, a truck) that failed.
  std::uint64_t blocked_moves() const { return blocked_moves_; }
  std::uint64_t blocked_moves(std::size_t agent) const { return agents_[agent].blocked; }
  /// Who caused collisions with whom (domains/collisions.h): a blocked move is a collision the mover
  /// caused, with the forklift on the field ahead (which suffered it) or with a wall.
  const RobotCollisions& collisions(std::size_t agent) const { return agents_[agent].collisions; }
  /// The collisions of the last step that ended (step()), in the order the forklifts moved.
  const std::vector<CollisionEvent>& step_collisions() const { return ended_step_collisions_; }
  /// True when the field is floor: inside the dock, not a wall, shelf or truck.
  bool walkable(Cell c) const {
    return scenario_.inside(c) && floor_[static_cast<std::size_t>(c.y * scenario_.width + c.x)] != 0;
  }
  /// The agent on a field, or -1.
  int agent_on(Cell c) const {
    return scenario_.inside(c) ? occupant_[static_cast<std::size_t>(c.y * scenario_.width + c.x)] : -1;
  }

  const Scenario& scenario() const { return scenario_; }
  DockState& dock() { return dock_; }

 private:
  friend class GridInterface;
  struct Agent {
    Cell cell;
    Heading heading;
    std::uint64_t blocked = 0;
    RobotCollisions collisions;
    bool pushed = false;  // a blocked move in the present step
  };
  const Scenario& scenario_;
  DockState& dock_;
  std::vector<Agent> agents_;
  std::vector<int> occupant_;        // field index -> agent, or -1
  std::vector<std::uint8_t> floor_;  // field index -> 1 when walkable (computed once: walls never move)
  std::vector<std::unique_ptr<GridInterface>> interfaces_;
  // Symbols of names the perception writes every step, so a step interns nothing.
  struct NameHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };
  kb::Term symbol(std::string_view name);
  // The same without caching a new name: what perceive() may call on several threads at once.
  kb::Term cached_symbol(std::string_view name) const;
  std::vector<kb::Term> agent_ids_;
  // A shelf or truck as the perception sees it: its name, and its boxes counted per type of goods
  // (at most kMaxTypes, ordered by their symbols), counted again only when the dock's revision of the
  // place changed, so that a step neither walks box lists nor looks names up.
  struct PlaceView {
    static constexpr std::size_t kMaxTypes = 8;  // types of goods perceived at one place at once
    kb::Term name;
    Cell cell;
    bool counted = false;
    std::uint32_t revision = 0;
    std::uint8_t types = 0;
    std::array<std::pair<kb::Term, int>, kMaxTypes> counts{};
  };
  const PlaceView& place_view(std::size_t place);
  // Field index -> index into place_views_, or -1: places never move.
  std::vector<std::int32_t> place_of_field_;
  std::vector<PlaceView> place_views_;
  // Scratch of GridInterface::perceive, one per thread (grid_world.cpp), shared by the agents that
  // perceive on it one after the other: one buffer stays in the cache where a thousand would not.
  struct PerceptionScratch {
    std::vector<detail::Percept> now;
    std::vector<detail::Percept> agents;  // agent_at percepts, made field by field, sorted by forklift
    std::vector<detail::Percept> goods;   // goods_at percepts, made with agent_at, placed after them
  };
  bool synchronous_ = false;
  std::unordered_map<std::string, kb::Term, NameHash, std::equal_to<>> symbols_;
  std::uint64_t blocked_moves_ = 0;
  double time_ = 0.0;
  std::vector<CollisionEvent> step_collisions_, ended_step_collisions_;  // this step's, the last one's
};

}  // namespace interrap::domains::grid
