#pragma once
// A run of a loading-dock scenario: the world, one INTERRAP agent per forklift, and the dock's order
// dispatcher. Agents act in a fixed order within a step (or, in the synchronous step, all on the same
// world, their actions done in that order after every cycle), so a run is a function of scenario, seed
// and options: two runs give byte-identical traces, whatever the number of threads.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "domains/collisions.h"
#include "domains/dock_state.h"
#include "domains/faults.h"
#include "domains/scenario.h"
#include "domains/world.h"
#include "kb/blackboard.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"
#include "reactor/trace.h"

namespace interrap::domains {

/// What the upper layers of one agent (its PBC, its CC) sit on: the forklift's BBC, blackboard and own
/// pattern library (a copy of the run's, which the PBC extends with the plans it compiles).
struct AgentContext {
  std::string id;
  std::size_t index = 0;
  const Scenario& scenario;
  WorldKind world = WorldKind::grid;
  kb::Blackboard& blackboard;
  reactor::BehaviourComponent& bbc;
  reactor::PatternLibrary& library;
};

/// The layers above an agent's BBC. After every BBC cycle of the agent the simulation calls receive()
/// with each message the cycle read from the agent's WIF (BehaviourComponent::received_messages, which
/// the BBC also had as msg(M)), then after_cycle(). The layers send through the BBC
/// (BehaviourComponent::send_message): `tell(Receiver, Content)`, and `tell(dock, failed(Order,
/// Reason))` tells the dispatcher that an order cannot be done.
class AgentLayers {
 public:
  virtual ~AgentLayers() = default;
  virtual void after_cycle(double now) = 0;
  virtual void receive(const kb::Term& message) { (void)message; }
  /// Counters the run summary reports, by name (`plans`, `replans`, ...), summed over the agents.
  virtual std::vector<std::pair<std::string, double>> counters() const { return {}; }
  /// The wall time in seconds of each motion query the layers made, for the summary's distribution;
  /// never written to a trace.
  virtual std::vector<double> motion_query_seconds() const { return {}; }
};

/// The dock after one world step, for progress displays, pictures and replays (RunOptions::observer).
struct StepSnapshot {
  struct Robot {
    std::string id;
    Cell cell;
    /// Where the robot is, in cells: (x, y) = (2.5, 1.5) is the centre of cell (2, 1). A grid forklift
    /// is always on a centre.
    double x = 0.0;
    double y = 0.0;
    double theta = 0.0;  ///< heading in radians, 0 east, counter-clockwise
    std::optional<std::string> carrying;
    std::string selected;  ///< the pattern instance its BBC selected this step, or empty
    /// Its present unbroken time of pushing into a wall or another robot, and the collisions it caused
    /// so far (domains/collisions.h).
    double pushing_seconds = 0.0;
    std::uint64_t collisions_caused = 0;
  };
  /// Something that happened to a robot in the step: `blocked` (a move into an occupied field),
  /// `dodge` (a reactor resolved a situation: the reactive path), `replan` (its PBC planned again: the
  /// local planning path), `joint_plan` (it made way for another: the cooperative planning path).
  struct Event {
    std::string robot;
    std::string kind;
    double x = 0.0;  ///< where, in cells, as Robot::x and y
    double y = 0.0;
  };
  double time = 0.0;  ///< simulated seconds after the step
  std::uint64_t step = 0;
  std::vector<Robot> robots;
  std::vector<Event> events;
  /// The collisions that began in the step, with who caused them (robot indices into `robots`).
  std::vector<CollisionEvent> collisions_begun;
  std::size_t orders_done = 0;
  std::size_t orders_failed = 0;
  std::size_t orders_total = 0;
  std::uint64_t collisions = 0;
  std::uint64_t bbc_cycles = 0;
  /// Boxes per place (shelf or truck id, goods in order; a truck gone keeps the boxes it left with), and
  /// the trucks gone.
  std::vector<std::pair<std::string, std::vector<std::string>>> stock;
  std::vector<std::string> trucks_gone;
};

struct OrderRecord;

/// What the dock's order office offers an allocation strategy (OrderAllocation): the orders, the
/// forklifts, and the two decisions, assign and fail. Implemented by the simulation.
class OrderOffice {
 public:
  virtual ~OrderOffice() = default;
  virtual double now() const = 0;
  virtual const Scenario& scenario() const = 0;
  virtual std::size_t order_count() const = 0;
  virtual const OrderRecord& order(std::size_t i) const = 0;
  /// True for an order released and neither assigned nor ended whose box can move now; its `from` and
  /// `to` are then chosen.
  virtual bool ready(std::size_t i) = 0;
  /// What a waiting order that is not ready waits for, in words ("a box of pears on a shelf (none
  /// there, or every one promised to other orders)", "truck t2, which had left", "its release, at 300
  /// s"); empty when it is ready or not waiting. Failure reasons quote it.
  virtual std::string waiting_for(std::size_t i) const = 0;
  /// Gives a ready order to a forklift without one: it receives msg(order(Id, Goods, From, To)).
  /// False when the order is not ready or the forklift is busy.
  virtual bool assign(std::size_t order, std::size_t agent) = 0;
  /// Ends an order as failed with `reason` (a forklift that has it hears cancel(Id)).
  virtual void fail(std::size_t order, std::string reason) = 0;
  /// Takes an assigned order back from its forklift (which hears cancel(Id)): it is waiting again.
  virtual void take_back(std::size_t order) = 0;
  virtual std::size_t agent_count() const = 0;
  virtual const std::string& agent_id(std::size_t agent) const = 0;
  virtual Cell agent_cell(std::size_t agent) const = 0;
  virtual Heading agent_heading(std::size_t agent) const = 0;
  virtual bool agent_crashed(std::size_t agent) const = 0;
  /// Delivers `message` to a forklift's WIF: its BBC reads msg(message) next cycle and passes it up to
  /// its upper layers after that cycle (AgentLayers::receive). How a CC passes its commitments to its own
  /// agent.
  virtual void tell_agent(std::size_t agent, const kb::Term& message) = 0;
  /// True when the forklift has no order and works (has not crashed).
  virtual bool agent_idle(std::size_t agent) const = 0;
  virtual Cell place_cell(std::string_view place) const = 0;
  /// The run's message faults (domains/faults.h), for the allocation's messages: true when a message
  /// sent at `now` is lost; the delay every message takes.
  virtual bool drop_message(double now) = 0;
  virtual double message_delay() const = 0;
};

/// How released orders reach forklifts. Without one, the dock gives each ready order, in release order,
/// to the idle forklift nearest to its source.
class OrderAllocation {
 public:
  virtual ~OrderAllocation() = default;
  /// Once per world step, before the agents' cycles.
  virtual void step(double now) = 0;
  /// The order's box arrived, brought by `agent`.
  virtual void order_done(std::size_t order, std::size_t agent, double now) = 0;
  /// `agent` says it cannot do the order. Return true to keep the order (it is unassigned and the
  /// allocation gives it again, or fails it later); false fails it with `reason` now.
  virtual bool order_given_up(std::size_t order, std::size_t agent, std::string_view reason, double now) = 0;
  /// The dock ended the order as failed (its truck left, the run ended).
  virtual void order_failed(std::size_t order, double now) = 0;
  /// A message `agent` sent to the dock through its WIF (`tell(dock, Content)`), at `now`. Return true
  /// when it is the allocation's (its protocol's messages); false lets the dock read it.
  virtual bool receive(std::size_t agent, const kb::Term& content, double now) {
    (void)agent, (void)content, (void)now;
    return false;
  }
  /// Counters the run summary reports (`messages`, `awards`, ...).
  virtual std::vector<std::pair<std::string, double>> counters() const { return {}; }
};

struct AgentPort;
class AgentHost;
/// Builds the host of the agent of `port` (domains/agent_runtime.h); the port outlives the host.
using AgentHostFactory = std::function<std::unique_ptr<AgentHost>(AgentPort& port)>;

using OrderAllocationFactory = std::function<std::unique_ptr<OrderAllocation>(OrderOffice& office)>;

/// Builds the upper layers of one agent; an empty factory gives behaviour-only agents.
using AgentLayersFactory = std::function<std::unique_ptr<AgentLayers>(AgentContext& context)>;

struct RunOptions {
  WorldKind world = WorldKind::grid;
  std::optional<std::uint64_t> seed;        ///< overrides the scenario's
  std::optional<std::uint64_t> steps;       ///< at most this many world steps
  reactor::TraceSink* trace = nullptr;      ///< one JSON line per agent cycle; not owned
  const std::atomic<bool>* stop = nullptr;  ///< set (from a signal handler) to end the run early
  /// The agents' PBC and CC; empty: behaviour-only agents (the `reactive` agent type).
  AgentLayersFactory layers;
  /// Makes each agent's pattern selection (section 4.3); empty: StaticPrioritySelection.
  std::function<std::unique_ptr<reactor::SelectionStrategy>()> selection;
  /// Faults to inject besides the scenario's `faults:` (interrap run --fault).
  std::vector<Fault> faults;
  /// How orders reach forklifts; empty: the nearest idle forklift gets the next order.
  OrderAllocationFactory allocation;
  /// Runs to the time limit (or `steps`) even once every order has ended, as a dock that stays open; by
  /// default a run ends with its last order.
  bool until_time_limit = false;
  /// Called after every world step with the dock's state; not called when empty.
  std::function<void(const StepSnapshot&)> observer;
  /// Where the agents run; empty: each in this process (LocalAgentHost). A remote host runs the agent
  /// in another process (domains/remote/world_server.h).
  AgentHostFactory hosts;
  /// After a step, the compound terms nothing holds any more are freed (kb::collect_compounds_if_grown)
  /// once this many were made since the last collection (or half of those alive, if that is more), so
  /// a run of weeks stays bounded; 0: never. Precise (kb/term.h): safe with other threads running.
  std::size_t collect_terms_after = 2048;
  /// 0: the sequential step (the default): the agents' cycles run one after the other and a primitive
  /// takes effect at once, so an agent sees the moves of the agents before it in the same step. N >= 1:
  /// the synchronous step (domains/world.h) on N threads: every agent perceives and decides on the
  /// world as the step found it, its primitives and messages are kept, and the world does the
  /// primitives, then the dock routes the messages, agent by agent in scenario order after every
  /// cycle. Its traces and summaries are the same for any N. Agents in other processes
  /// (`hosts`) take the synchronous step on the calling thread.
  unsigned agent_threads = 0;
};

enum class OrderState : std::uint8_t { waiting, assigned, done, failed };
std::string_view to_string(OrderState s);
/// Done or failed: an order in one of these states stays there.
constexpr bool ended(OrderState s) {
  return s == OrderState::done || s == OrderState::failed;
}

/// What became of one order.
struct OrderRecord {
  std::string id;
  OrderState state = OrderState::waiting;
  std::string forklift;              ///< who had it last
  std::vector<std::string> holders;  ///< every forklift it was given to, in order
  std::string goods;
  std::string from;  ///< the shelf or truck the box comes from
  std::string to;    ///< where it goes
  double released = 0.0;
  double finished = 0.0;
  std::string reason;  ///< why it failed
  /// No fleet could do it (domains/order_feasibility.h): it fails at its release, never offered.
  bool impossible = false;
  /// Failed, and after the run's faults no fleet could have done it (orders_lost_to_faults in
  /// domains/order_feasibility.h), as the ground truth judges at the end.
  bool lost_to_faults = false;
  bool from_taken = false;  ///< the box has left its source
};

/// One robot's collisions over a run (domains/collisions.h).
struct RobotCollisionRecord {
  std::string id;
  std::uint64_t caused = 0;          ///< collisions its motion caused
  std::uint64_t caused_static = 0;   ///< of those, into a wall, shelf, truck or the dock's edge
  std::uint64_t suffered = 0;        ///< collisions only another robot caused
  double max_pushing_seconds = 0.0;  ///< its longest unbroken time of pushing into an obstacle
};

struct RunSummary {
  std::string scenario;
  WorldKind world = WorldKind::grid;
  std::size_t orders_total = 0;
  std::size_t orders_done = 0;
  std::size_t orders_failed = 0;
  /// Of the failed orders, those that no fleet could do (OrderRecord::impossible): the agents failed
  /// orders_failed - orders_impossible.
  std::size_t orders_impossible = 0;
  /// Of the failed orders, those that no fleet could have done after the faults
  /// (OrderRecord::lost_to_faults).
  std::size_t orders_lost_to_faults = 0;
  std::uint64_t collisions = 0;  ///< blocked moves in the grid; contacts in Box2D
  std::uint64_t blocked_moves = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  std::uint64_t bbc_cycles = 0;
  std::uint64_t steps = 0;
  std::uint64_t messages = 0;                ///< between agents, delivered, and the CCs' messages sent
  std::uint64_t undeliverable_messages = 0;  ///< sent to no agent
  std::uint64_t dropped_messages = 0;        ///< lost to a message_drop fault
  std::vector<std::string> faults;   ///< the faults that happened, as `interrap run --fault` writes them
  std::vector<std::string> crashed;  ///< forklifts that crashed
  bool interrupted = false;
  std::vector<OrderRecord> orders;
  /// Per robot, in scenario order: who caused the collisions, and the longest pushing.
  std::vector<RobotCollisionRecord> robot_collisions;
  /// Collisions that nobody's motion caused (KHEPERA: a robot pushed against a wall by another).
  std::uint64_t uncaused_collisions = 0;
  /// The upper layers' counters (AgentLayers::counters), summed over the agents, in first-seen order.
  std::vector<std::pair<std::string, double>> counters;
  /// How patterns were selected, as the caller set it (`interrap run`: "static", or "dynamic" and the
  /// parameter file); empty: not said.
  std::string selection;
  /// Every motion query's wall time in seconds (AgentLayers::motion_query_seconds), sorted.
  std::vector<double> motion_query_seconds;
  /// The q-quantile (0..1, nearest rank) of motion_query_seconds in seconds; 0 without queries.
  double motion_query_quantile(double q) const;
  /// Robot i's share (0..1) of the collisions a robot caused; 0 when none was caused.
  double collision_share(std::size_t i) const;
  /// Collections of compound terms (RunOptions::collect_terms_after): run, terms they freed, and
  /// collections that were due but could not run. They depend on what the process did before the run
  /// (its terms are process-wide), so they are not in to_json(), which two runs of a scenario must
  /// write the same.
  std::uint64_t term_collections = 0;
  std::uint64_t terms_freed = 0;
  std::uint64_t term_collections_skipped = 0;
  double term_collection_seconds = 0.0;  ///< wall time the collections took

  double cycles_per_second() const {
    return wall_seconds > 0 ? static_cast<double>(bbc_cycles) / wall_seconds : 0.0;
  }
  /// The summary as one JSON object (keys as docs/cli.md lists them).
  std::string to_json() const;
};

/// The pattern files of a world: the library `interrap run` loads. `planned`: the forklift hands its
/// orders to the PBC (plan.pob) instead of treating them with patterns alone (orders.pob).
std::vector<std::string> pattern_files(WorldKind world, bool planned = false);

/// Loads the embedded pattern library of a world and checks it; false with diagnostics on error.
/// `extra_files`: more pattern files (a user's), read from disk and checked with the library.
bool load_forklift_library(WorldKind world, reactor::PatternLibrary& library, kb::Diagnostics& diagnostics,
                           bool planned = false, std::span<const std::string> extra_files = {});

class Simulation {
 public:
  /// The scenario and library must outlive the simulation; the library must be checked against the
  /// world's primitives.
  Simulation(const Scenario& scenario, const reactor::PatternLibrary& library, RunOptions options);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// One world step: orders released and dispatched, every agent's BBC cycle (and in the synchronous
  /// step, the primitives and messages they kept), the world advanced.
  /// Returns false when the run is over (every order ended, the time or step limit, or a stop).
  bool step();
  /// Runs until the run is over and returns its summary.
  RunSummary run();
  RunSummary summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace interrap::domains
