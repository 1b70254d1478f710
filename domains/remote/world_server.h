#pragma once
// The world process's side of the fleet in processes (docs/distribution.md): each agent's WIF served
// over the broker. The simulation runs as in one process, but each agent's cycle is a call to its agent
// process (RemoteAgentHost): the step request carries what its WIF would give the BBC (perception
// changes, statuses, inbox), primitives are executed here when the agent's BBC calls them, and the
// reply carries the messages the agent sent and its trace lines. Agents are served one after another
// in scenario order within a step, as in one process, so the run is the same (lockstep).

#include <chrono>
#include <cstdint>
#include <deque>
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
};

/// What the world server dropped, by reason (every message from the network is untrusted).
struct WorldServerCounters {
  std::uint64_t malformed = 0;   ///< content that is not a protocol term, or of the wrong direction
  std::uint64_t unexpected = 0;  ///< from an agent whose turn it is not, or for another step
  std::uint64_t crashed = 0;     ///< agents that did not answer in time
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
  /// Why the last message was dropped, empty when none was.
  const std::string& last_rejection() const { return last_rejection_; }

 private:
  class RemoteAgentHost;
  friend class RemoteAgentHost;
  /// The next protocol message to the world by `deadline`, with its sender; nullopt on timeout.
  std::optional<std::pair<std::string, ProtocolMessage>> next(std::chrono::steady_clock::time_point deadline);
  void send(const ProtocolMessage& message, const std::string& agent);
  RemoteAgentHost* host_of(std::string_view agent);
  void reject(std::uint64_t WorldServerCounters::*counter, std::string why);

  cooperation::MqttTransport& transport_;
  Mailbox mailbox_;
  WorldServerOptions options_;
  std::vector<RemoteAgentHost*> hosts_;  // owned by the simulation
  WorldServerCounters counters_;
  std::string last_rejection_;
};

}  // namespace interrap::domains::remote
