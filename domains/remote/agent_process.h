#pragma once
// The agent process's side of the fleet in processes (docs/distribution.md): one agent's whole stack
// (its KB, BBC and upper layers: AgentRuntime) over a WIF whose robot is in the world process. The
// agent reads its scenario (a robot knows its map), never the simulator's state: all it learns of the
// world comes in its step requests, and all it does goes out through its WIF.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/agent_runtime.h"
#include "domains/remote/mailbox.h"
#include "domains/remote/protocol.h"

namespace interrap::domains::remote {

struct AgentProcessOptions {
  /// How long the agent waits for the world (its start, its next step request, the status of a
  /// primitive) before it gives up.
  std::chrono::milliseconds world_timeout{60000};
  /// How long a broker outage may hold the world timeout (Mailbox).
  OutagePolicy outage;
  /// How often the agent says ready until the world starts it.
  std::chrono::milliseconds ready_interval{500};
  /// Called with the number of cycles run after each cycle, before the agent answers: where a test's
  /// process faults (a kill, a stall) come in. Empty: nothing.
  std::function<void(std::uint64_t cycles)> after_cycle;
  /// Called before each primitive is sent to the world, with the number of the cycle it belongs to
  /// (1, 2, ...): where a test's slow agent comes in. Empty: nothing.
  std::function<void(std::uint64_t cycle)> before_execute;
};

/// How an agent process ended.
enum class AgentProcessEnd : std::uint8_t { finished, world_silent };

/// Runs agent `index` of the scenario against the world process, over a transport on which it is
/// registered under its id. Not thread-safe.
class AgentProcess {
 public:
  /// The scenario, library, options and transport must outlive the process.
  AgentProcess(const Scenario& scenario, const reactor::PatternLibrary& library, const RunOptions& options,
               std::size_t index, cooperation::MqttTransport& transport, AgentProcessOptions process = {});
  ~AgentProcess();
  AgentProcess(const AgentProcess&) = delete;
  AgentProcess& operator=(const AgentProcess&) = delete;

  /// Serves the world's step requests until it says finish or is silent for world_timeout.
  AgentProcessEnd run();
  /// Cycles run so far.
  std::uint64_t cycles() const { return cycles_; }
  /// Messages from the world dropped as malformed or out of turn.
  std::uint64_t dropped() const { return dropped_; }
  /// Why the last message was dropped, empty when none was.
  const std::string& last_rejection() const { return last_rejection_; }

 private:
  class RemoteInterface;
  class CollectingTrace;
  /// Moves `deadline` by the broker outages meanwhile (Mailbox::next).
  std::optional<ProtocolMessage> next(std::chrono::steady_clock::time_point& deadline);
  void send(const ProtocolMessage& message);
  reactor::ActionStatus execute(const kb::Term& primitive);
  void cycle(StepRequest request);

  const Scenario& scenario_;
  const reactor::PatternLibrary& library_;
  const RunOptions& options_;
  std::size_t index_;
  std::string id_;
  cooperation::MqttTransport& transport_;
  Mailbox mailbox_;
  AgentProcessOptions process_;
  std::unique_ptr<RemoteInterface> wif_;
  std::unique_ptr<CollectingTrace> trace_;
  std::vector<kb::Term> inbox_;
  std::vector<kb::Term> sent_;
  std::unique_ptr<AgentRuntime> runtime_;
  std::uint64_t step_ = 0;
  std::uint64_t executed_ = 0;  // primitives of this cycle
  std::uint64_t cycles_ = 0;
  std::size_t motion_reported_ = 0;
  std::uint64_t dropped_ = 0;
  std::string last_rejection_;
  bool world_silent_ = false;
  bool finished_ = false;  // the world said finish in the middle of a cycle
};

}  // namespace interrap::domains::remote
