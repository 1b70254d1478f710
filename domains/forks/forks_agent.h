#pragma once
// The planning layer of a FORKS forklift: a PlanningComponent over the plan library
// domains/forks/plans/forks.hddl with the binding table forks.bindings, fed by the abstraction interface
// (domains/forks_problem.h), with motion subplans on the dock. This is what `interrap run` gives its
// agents unless `--agents reactive` asks for behaviour-only forklifts.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/diagnostic.h"
#include "planner/floor_geometry.h"
#include "planner/hddl.h"
#include "planner/motion_planner.h"
#include "planner/plan_compiler.h"
#include "planner/planning_component.h"

namespace interrap::domains {

/// The FORKS plan library: the checked domain and the resolved binding table, shared by every agent.
struct ForksPlanLibrary {
  planner::Domain domain;
  planner::BindingTable bindings;

  /// Loads the embedded forks.hddl and forks.bindings; nothing, with diagnostics, on any error.
  static std::optional<ForksPlanLibrary> load(kb::Diagnostics& diagnostics);
};

/// The landmarks of a motion subplan on the dock grid from `from` to `to`: the first field, the fields
/// where the route turns, the last; consecutive landmarks share a row or column with nothing static
/// between them. Fields in `avoid` (forklifts seen in the way) are kept out of the route when a route
/// around them exists; fields in `never` (forklifts presumed crashed) always. Nothing when no route
/// exists.
std::optional<std::vector<Cell>> forks_landmarks(planner::FloorGeometry& geometry, Cell from, Cell to,
                                                 std::span<const Cell> avoid,
                                                 std::span<const Cell> never = {});

/// The fields a KHEPERA robot drives through to follow an OMPL path from `from` to `to`: `path` is the
/// simplified path's landmarks in metres; each is snapped to the field it lies in, and where two
/// consecutive fields do not share a row or column with only walkable fields between them (the robot's
/// walk_ahead follows the guiding lines between field centres) the corner that keeps both legs walkable
/// is put between them, or else the shortest grid route between the two. The result starts with `from`,
/// ends with `to`, has no landmark in line between its neighbours, and consecutive landmarks share a row
/// or column with nothing static between them. Nothing when no such sequence exists.
std::optional<std::vector<Cell>> landmark_fields(const planner::FloorGeometry& geometry, Cell from, Cell to,
                                                 std::span<const planner::Pose> path);

/// The options of a KHEPERA `move`'s OMPL query: RRTConnect on SE2 for the robot's disc, its random
/// numbers from `local_seed`, stopped after a fixed number of iterations (never by the clock).
planner::MotionOptions khepera_motion_options(std::uint32_t local_seed);

/// What a FORKS forklift's planning layer offers the cooperation layer above it (section 3: "the
/// possibility and the cost of locally solving a specific subproblem"), from the agent's own beliefs.
class ForksPlanner {
 public:
  virtual ~ForksPlanner() = default;
  /// The fields the forklift would drive for order(Id, Goods, From, To): from where it believes it is
  /// (my_pos) to the nearest field next to From (its place facts, its map of the floor), and on to the
  /// nearest next to To; nothing when it believes no route exists or the term is no order.
  virtual std::optional<double> order_cost(const kb::Term& order) = 0;
  /// True while the PBC has the order: order_goal(Id, Goal) in the mental model.
  virtual bool works_on(std::string_view order) const = 0;
  /// True while the PBC has any order.
  virtual bool has_order() const = 0;
  /// Withdraws the order's goal, with `reason` (its contract ended).
  virtual void drop_order(std::string_view order, std::string_view reason) = 0;

  // What the agent believes, for the CC's joint plans (the CC sees the world model only through here).
  /// The field it believes it is on (my_pos) and the way it believes it faces (heading).
  virtual std::optional<Cell> my_field() const = 0;
  virtual std::optional<Heading> my_heading() const = 0;
  /// The forklifts it sees now (agent_at(Id, X, Y)), sorted by name.
  virtual std::vector<std::pair<std::string, Cell>> forklifts_seen() const = 0;
  /// True while its sensors see something ahead that its map does not explain (object_in_front): a
  /// KHEPERA robot sees a robot there but not which.
  virtual bool object_in_front() const = 0;
  /// True while it carries a box (carrying(Me, Goods)).
  virtual bool carrying() const = 0;
  /// The fields its order still takes it through, from where it believes it is to the field serving its
  /// next place (the source, or the destination once it carries the box), without its own field: a
  /// shortest route on its map. Empty without an order or a route.
  virtual std::vector<Cell> order_route() const = 0;
  /// Its map of the floor (walls, shelves, truck bays).
  virtual const planner::FloorGeometry& floor() const = 0;

  // The agent's part of a joint plan its CC agreed (section 3, the cooperative planning path).
  /// It makes way: drives to `field` and waits there, then plans its orders again.
  virtual void make_way(Cell field) = 0;
  /// Another makes way for it along a yield path of `fields` fields: it plans again once that is driven.
  virtual void passed_by(std::size_t fields) = 0;
  /// While held, its plans fail against the robots a joint plan moves: they do not count as attempts.
  virtual void hold_goals(bool held) = 0;
  /// The fields of the forklifts its CC presumes crashed (they never answered while it waited for
  /// them): its routes and the fields it serves places from go round them from now on.
  virtual void presume_crashed(std::vector<Cell> fields) = 0;
};

/// The cooperation layer above a FORKS PBC, in the same agent: it hears every message after the PBC,
/// runs after it in each cycle, and is told when the PBC gives an order up.
class ForksCooperationLayer : public AgentLayers {
 public:
  /// The PBC gave the order up with `reason`: true when the CC reports it to the order's manager.
  virtual bool order_given_up(std::string_view order, std::string_view reason, double now) = 0;
};

/// Builds an agent's cooperation layer over its PBC.
using ForksCooperationFactory =
    std::function<std::unique_ptr<ForksCooperationLayer>(AgentContext& context, ForksPlanner& planner)>;

/// Builds the planning layer of each agent of a run, and over it the cooperation layer `cooperation`
/// makes (none when empty). `library` must outlive the run.
AgentLayersFactory forks_planning_layers(const ForksPlanLibrary& library,
                                         planner::PlanningOptions options = {},
                                         ForksCooperationFactory cooperation = {});

}  // namespace interrap::domains
