#pragma once
// The copies that arrive for one local agent of an MqttTransport, taken one at a time with a deadline:
// how the world process and an agent process wait for each other.
//
// A deadline here is a deadline of the other side's work, not of the broker's: while this agent's own
// connection to the broker is away (a broker restart, a network cut), nobody can answer, so the
// deadline moves on by the time it was away, plus a grace for the other side to reconnect too (its
// client retries with the same back-off). An outage counts at most `outage_limit`: past that the
// deadline runs again, and the other side counts as silent.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cooperation/mqtt/mqtt_transport.h"

namespace interrap::domains::remote {

/// How long a broker outage may hold a deadline.
struct OutagePolicy {
  /// After this agent's connection is back, the other side's may still be down for up to its client's
  /// longest reconnection delay (MqttOptions::reconnect_delay_max, 4 s): the deadline moves this much
  /// more.
  std::chrono::milliseconds grace{5000};
  /// The most one outage moves a deadline, grace included.
  std::chrono::milliseconds outage_limit{60000};
};

/// One local agent's arrivals, in arrival order. Not thread-safe, as the transport.
class Mailbox {
 public:
  using Clock = std::chrono::steady_clock;
  /// `agent` must be registered on the transport, which must outlive the mailbox.
  Mailbox(cooperation::MqttTransport& transport, std::string agent, OutagePolicy policy = {})
      : transport_(transport), agent_(std::move(agent)), policy_(policy) {}
  /// The next copy that passed the transport's checks, waiting until `deadline`; nullopt when none came.
  /// Moves `deadline` later by the broker outages seen meanwhile (see the header comment).
  std::optional<cooperation::Delivery> next(Clock::time_point& deadline);
  /// Broker outages this agent's connection went through, and their total time (as seen here).
  std::uint64_t outages() const { return outages_; }
  std::chrono::milliseconds outage_time() const { return outage_time_; }

 private:
  // Looks at the connection; moves `deadline` when an outage ended.
  void watch_connection(Clock::time_point& deadline);

  cooperation::MqttTransport& transport_;
  std::string agent_;
  OutagePolicy policy_;
  std::vector<cooperation::Delivery> arrived_;
  std::size_t next_ = 0;
  std::optional<Clock::time_point> away_since_;  // this agent's connection was seen down since then
  std::uint64_t connections_seen_ = 0;           // the transport's connections when last looked at
  std::uint64_t outages_ = 0;
  std::chrono::milliseconds outage_time_{0};
};

}  // namespace interrap::domains::remote
