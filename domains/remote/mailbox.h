#pragma once
// The copies that arrive for one local agent of an MqttTransport, taken one at a time with a deadline:
// how the world process and an agent process wait for each other.

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cooperation/mqtt/mqtt_transport.h"

namespace interrap::domains::remote {

/// One local agent's arrivals, in arrival order. Not thread-safe, as the transport.
class Mailbox {
 public:
  /// `agent` must be registered on the transport, which must outlive the mailbox.
  Mailbox(cooperation::MqttTransport& transport, std::string agent)
      : transport_(transport), agent_(std::move(agent)) {}
  /// The next copy that passed the transport's checks, waiting until `deadline`; nullopt when none came.
  std::optional<cooperation::Delivery> next(std::chrono::steady_clock::time_point deadline);

 private:
  cooperation::MqttTransport& transport_;
  std::string agent_;
  std::vector<cooperation::Delivery> arrived_;
  std::size_t next_ = 0;
};

}  // namespace interrap::domains::remote
