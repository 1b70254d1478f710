#pragma once
// One agent's stack as it runs, wherever it runs (section 3): its knowledge base, its WIF over the
// world's interface for its robot, its BBC and the upper layers (AgentLayers) the run's factory builds.
// The simulation hosts it in-process (LocalAgentHost) or talks to it in another process
// (domains/remote/); AgentHost is what the simulation sees of an agent either way.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "domains/simulation.h"
#include "kb/blackboard.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"
#include "reactor/world_interface.h"

namespace interrap::domains {

class ForksAbstraction;

/// The world's side of one agent's WIF: the robot's interface in the world, the messages waiting for
/// the agent's next cycle, and the post office its messages leave by. Owned by the simulation.
struct AgentPort {
  std::string id;
  std::size_t index = 0;
  reactor::WorldInterface* robot = nullptr;   ///< the world's interface for the agent's robot; not owned
  std::vector<kb::Term> inbox;                ///< read by the agent's next BBC cycle
  std::function<void(const kb::Term&)> post;  ///< routes a message the agent sent
  /// Where the agent's BBC writes its trace; null: RunOptions::trace. The synchronous step gives each
  /// agent its own, written to the run's trace in agent order after the cycles.
  reactor::TraceSink* trace = nullptr;
};

/// What the simulation sees of one agent, hosted in this process or in another.
class AgentHost {
 public:
  virtual ~AgentHost() = default;
  /// Runs one cycle of the agent at simulated time `now`: its BBC cycle, then its upper layers. False
  /// when the agent did not answer (its process died or missed its step deadline): a crashed robot.
  virtual bool run_cycle(double now) = 0;
  /// Reactors that ended in success so far (the reactive path).
  virtual std::uint64_t reactor_successes() const = 0;
  /// The pattern instance the last cycle selected, or empty.
  virtual std::string last_selected() const = 0;
  /// True when the agent has upper layers (a PBC, a CC).
  virtual bool has_layers() const = 0;
  /// The upper layers' counters (AgentLayers::counters).
  virtual std::vector<std::pair<std::string, double>> counters() const = 0;
  /// The upper layers' motion query wall times (AgentLayers::motion_query_seconds).
  virtual std::vector<double> motion_query_seconds() const = 0;
};

/// One agent's stack over a lower WIF: what an agent process runs, and what LocalAgentHost wraps.
class AgentRuntime {
 public:
  /// Agent `index` of the scenario over `lower`, the robot's interface (the world's, or a remote one).
  /// Its WIF reads messages from `inbox` (and empties it) and sends to `post`. The scenario, library,
  /// lower interface, inbox and trace (may be null) must outlive the runtime.
  AgentRuntime(const Scenario& scenario, const reactor::PatternLibrary& library, const RunOptions& options,
               std::size_t index, reactor::WorldInterface& lower, std::vector<kb::Term>& inbox,
               std::function<void(const kb::Term&)> post, reactor::TraceSink* trace);
  ~AgentRuntime();
  AgentRuntime(const AgentRuntime&) = delete;
  AgentRuntime& operator=(const AgentRuntime&) = delete;

  /// One BBC cycle, then the upper layers hear the messages it read and run after it.
  void cycle(double now);
  const std::string& id() const { return id_; }
  kb::Blackboard& blackboard() { return blackboard_; }
  reactor::BehaviourComponent& bbc() { return *bbc_; }
  const reactor::BehaviourComponent& bbc() const { return *bbc_; }
  /// The upper layers, or null for a behaviour-only agent.
  const AgentLayers* layers() const { return layers_.get(); }

 private:
  class Interface;
  void seed_knowledge(const Scenario& scenario);

  std::string id_;
  kb::Blackboard blackboard_;
  std::unique_ptr<Interface> wif_;
  std::unique_ptr<reactor::PatternLibrary> library_;  // the agent's own, when it has upper layers
  std::unique_ptr<ForksAbstraction> abstraction_;
  std::unique_ptr<reactor::BehaviourComponent> bbc_;
  std::unique_ptr<AgentContext> context_;
  std::unique_ptr<AgentLayers> layers_;
};

/// An agent in this process: its AgentRuntime over the port's robot interface and inbox.
class LocalAgentHost final : public AgentHost {
 public:
  /// The port, scenario and library must outlive the host; the trace is options.trace.
  LocalAgentHost(const Scenario& scenario, const reactor::PatternLibrary& library, const RunOptions& options,
                 AgentPort& port);
  bool run_cycle(double now) override;
  std::uint64_t reactor_successes() const override;
  std::string last_selected() const override;
  bool has_layers() const override;
  std::vector<std::pair<std::string, double>> counters() const override;
  std::vector<double> motion_query_seconds() const override;

 private:
  AgentRuntime runtime_;
};

}  // namespace interrap::domains
