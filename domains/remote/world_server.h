#pragma once
// The world process's side of the fleet in processes (docs/distribution.md): each agent's WIF served
// over the broker. The simulation runs as in one process, but each agent's cycle is a call to its agent
// process (RemoteAgentHost): the step request carries what its WIF would give the BBC (perception
// changes, statuses, inbox), primitives are executed here when the agent's BBC calls them, and the
// reply carries the messages the agent sent and its trace lines.
//
// Lockstep (the default): agents are served one after another in scenario order within a step, as in
// one process, so the run is the same. A broker outage holds the step deadline (Mailbox): the world
// waits for its connection to come back rather than crash every agent.
//
// Free-running (WorldServerOptions::step_period): the world steps on the wall clock. At a step's start
// every live agent that is not still busy with an earlier step gets its request, all at once, with what
// its robot perceives then; their primitives are executed in the order they arrive; at the step's end
// an agent that has not said done has missed the step: a primitive it asks for that cycle afterwards
// fails without being executed (a dropped action), and it gets no new request until it is done. An
// agent that misses missed_steps_limit steps in a row is the paper's crashed robot. The run depends on
// timing: it is not the run in one process, nor the same twice.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/agent_runtime.h"
#include "domains/remote/mailbox.h"
#include "domains/remote/protocol.h"
#include "reactor/trace.h"

namespace interrap::domains::remote {

struct WorldServerOptions {
  /// How long an agent may take over one cycle (from its step request to its done) before it is
  /// treated as crashed, as the paper's robot that stops answering.
  std::chrono::milliseconds step_deadline{10000};
  /// Where the agents' trace lines go, in cycle order; not owned, may be null.
  reactor::TraceSink* trace = nullptr;
  /// How long a broker outage may hold a step (Mailbox).
  OutagePolicy outage;
  /// Free-running: the wall-clock time of one world step. Empty: lockstep.
  std::optional<std::chrono::milliseconds> step_period;
  /// Free-running: this many missed steps in a row make an agent a crashed robot.
  std::uint32_t missed_steps_limit = 3;
  /// Called at the start of each world step (1, 2, ...), before any agent's turn: where a test's broker
  /// fault comes in. Empty: nothing.
  std::function<void(std::uint64_t step)> before_step;
};

/// What the world server dropped, by reason (every message from the network is untrusted).
struct WorldServerCounters {
  std::uint64_t malformed = 0;        ///< content that is not a protocol term, or of the wrong direction
  std::uint64_t unexpected = 0;       ///< from an agent whose turn it is not, or for another step
  std::uint64_t crashed = 0;          ///< agents that did not answer in time
  std::uint64_t missed_steps = 0;     ///< free-running: steps an agent had not answered by their end
  std::uint64_t dropped_actions = 0;  ///< free-running: primitives asked for after their step's end
  std::uint64_t outages = 0;          ///< broker outages the world's connection went through
};

/// Serves the agents' WIFs over an MQTT transport on which `world` (kWorldName) is registered.
class WorldServer {
 public:
  /// The transport must outlive the server, and the server the simulation that uses hosts().
  WorldServer(cooperation::MqttTransport& transport, WorldServerOptions options);
  ~WorldServer();
  WorldServer(const WorldServer&) = delete;
  WorldServer& operator=(const WorldServer&) = delete;

  /// The factory for RunOptions::hosts: each agent as a RemoteAgentHost of this server.
  AgentHostFactory hosts();
  /// Waits until every agent of the simulation's hosts said ready, at most `timeout`, and starts them.
  /// Returns the agents that did not come: they are treated as crashed at their first cycle.
  std::vector<std::string> start(std::chrono::milliseconds timeout);
  /// Tells every agent that the run is over, and waits until the broker has the messages.
  void finish();
  const WorldServerCounters& counters() const { return counters_; }
  bool free_running() const { return options_.step_period.has_value(); }
  /// Why the last message was dropped, empty when none was.
  const std::string& last_rejection() const { return last_rejection_; }

 private:
  class RemoteAgentHost;
  friend class RemoteAgentHost;
  /// The next protocol message to the world by `deadline`, with its sender; nullopt on timeout.
  /// Moves `deadline` by the broker outages meanwhile (Mailbox::next).
  std::optional<std::pair<std::string, ProtocolMessage>> next(
      std::chrono::steady_clock::time_point& deadline);
  /// A simulation step begins at `now` when the first live agent's cycle is asked for: counts it, calls
  /// before_step, and in free-running mode serves the whole step.
  void begin_step(double now);
  void serve_free_step();
  void send(const ProtocolMessage& message, const std::string& agent);
  RemoteAgentHost* host_of(std::string_view agent);
  void reject(std::uint64_t WorldServerCounters::*counter, std::string why);

  cooperation::MqttTransport& transport_;
  Mailbox mailbox_;
  WorldServerOptions options_;
  std::vector<RemoteAgentHost*> hosts_;  // owned by the simulation
  WorldServerCounters counters_;
  std::string last_rejection_;
  std::optional<double> step_now_;                  // the simulated time of the current step
  std::uint64_t steps_ = 0;                         // world steps begun
  std::chrono::steady_clock::time_point step_end_;  // free-running: the wall-clock end of the step
};

}  // namespace interrap::domains::remote
