#include "domains/remote/mailbox.h"

#include <algorithm>

namespace interrap::domains::remote {

using std::chrono::milliseconds;

namespace {
// How often a wait looks at the connection: an outage is noticed within this, and a deadline moved.
constexpr milliseconds kWatchInterval{100};
}  // namespace

void Mailbox::watch_connection(Clock::time_point& deadline) {
  const Clock::time_point now = Clock::now();
  // The flag first, then the events: the connection event that set the flag is then counted below.
  const bool connected = transport_.connected(agent_);
  transport_.poll();
  if (!connected) {
    if (!away_since_) away_since_ = now;
    // While away the deadline does not run, up to the limit.
    const milliseconds away = std::chrono::duration_cast<milliseconds>(now - *away_since_);
    if (away < policy_.outage_limit) deadline = std::max(deadline, now + kWatchInterval);
    return;
  }
  // Back (or reconnected between two looks, too fast to be seen away): the others get the grace to
  // reconnect as well.
  const std::uint64_t connections = transport_.mqtt_counters().connections;
  const bool reconnected = connections > connections_seen_ && connections_seen_ > 0;
  connections_seen_ = connections;
  if (!away_since_ && !reconnected) return;
  const milliseconds away =
      away_since_ ? std::chrono::duration_cast<milliseconds>(now - *away_since_) : milliseconds(0);
  away_since_.reset();
  ++outages_;
  outage_time_ += away;
  const milliseconds grace = std::min(policy_.grace, std::max(policy_.outage_limit - away, milliseconds(0)));
  deadline = std::max(deadline, now + grace);
}

std::optional<cooperation::Delivery> Mailbox::next(Clock::time_point& deadline) {
  if (connections_seen_ == 0) connections_seen_ = transport_.mqtt_counters().connections;
  while (next_ == arrived_.size()) {
    arrived_.clear();
    next_ = 0;
    watch_connection(deadline);
    const Clock::time_point now = Clock::now();
    if (now >= deadline) {
      transport_.receive_into(agent_, 0.0, arrived_);
      if (arrived_.empty()) return std::nullopt;
      break;
    }
    const milliseconds slice =
        std::min(kWatchInterval, std::chrono::duration_cast<milliseconds>(deadline - now) + milliseconds(1));
    transport_.wait_until([this] { return transport_.ready(agent_) > 0; }, slice);
    transport_.receive_into(agent_, 0.0, arrived_);
  }
  // What came may have come with the connection back: the outage ends now, not at the next wait.
  if (away_since_) watch_connection(deadline);
  return arrived_[next_++];
}

}  // namespace interrap::domains::remote
