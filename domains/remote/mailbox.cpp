#include "domains/remote/mailbox.h"

#include <algorithm>

namespace interrap::domains::remote {

std::optional<cooperation::Delivery> Mailbox::next(std::chrono::steady_clock::time_point deadline) {
  if (next_ == arrived_.size()) {
    arrived_.clear();
    next_ = 0;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    transport_.wait_until([this] { return transport_.ready(agent_) > 0; },
                          std::max(left, std::chrono::milliseconds(0)));
    transport_.receive_into(agent_, 0.0, arrived_);
    if (arrived_.empty()) return std::nullopt;
  }
  return arrived_[next_++];
}

}  // namespace interrap::domains::remote
