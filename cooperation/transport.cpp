#include "cooperation/transport.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace interrap::cooperation {
namespace {

// A uniform double in [0, 1) from the top 53 bits of one draw. std::uniform_real_distribution is
// implementation-defined, so it would make a seed's deliveries depend on the standard library.
double unit(std::mt19937_64& random) {
  return static_cast<double>(random() >> 11) * 0x1.0p-53;
}

void check_time(double value, const char* field) {
  if (!std::isfinite(value) || value < 0.0) {
    throw std::invalid_argument(std::string("InProcessOptions.") + field +
                                " must be a finite number of seconds >= 0, got " + std::to_string(value));
  }
}

void check_probability(double value, const char* field) {
  if (!(value >= 0.0 && value <= 1.0)) {
    throw std::invalid_argument(std::string("InProcessOptions.") + field +
                                " must be a probability in [0, 1], got " + std::to_string(value));
  }
}

// The heap order: the earliest due copy, ties by send order, on top.
bool later(const auto& a, const auto& b) {
  if (a.delivery.delivered_at != b.delivery.delivered_at)
    return a.delivery.delivered_at > b.delivery.delivered_at;
  return a.sequence > b.sequence;
}

}  // namespace

InProcessTransport::InProcessTransport(InProcessOptions options) : options_(options), random_(options.seed) {
  check_time(options.latency, "latency");
  check_time(options.jitter, "jitter");
  check_time(options.reorder_delay, "reorder_delay");
  check_probability(options.drop_probability, "drop_probability");
  check_probability(options.reorder_probability, "reorder_probability");
}

void InProcessTransport::register_agent(std::string_view agent) {
  if (mailboxes_.find(agent) == mailboxes_.end()) mailboxes_.emplace(std::string(agent), Mailbox{});
}

bool InProcessTransport::is_registered(std::string_view agent) const {
  return mailboxes_.find(agent) != mailboxes_.end();
}

void InProcessTransport::unregister_agent(std::string_view agent) {
  auto it = mailboxes_.find(agent);
  if (it == mailboxes_.end()) return;
  std::vector<Pending> left = std::move(it->second.heap);
  mailboxes_.erase(it);
  std::sort(left.begin(), left.end(), [](const Pending& a, const Pending& b) { return later(b, a); });
  for (auto& p : left)
    mark_undeliverable(std::move(p.delivery));
}

void InProcessTransport::mark_undeliverable(Delivery delivery) {
  ++counters_.undeliverable;
  undeliverable_.push_back(std::move(delivery));
}

void InProcessTransport::send(Message message, double now) {
  ++counters_.sends;
  auto shared = std::make_shared<const Message>(std::move(message));
  if (shared->receivers.empty()) {
    ++counters_.sent;
    mark_undeliverable(Delivery{shared, now, now, Delivery::kNoReceiver});
    return;
  }
  for (std::size_t i = 0; i < shared->receivers.size(); ++i) {
    const std::string& receiver = shared->receivers[i];
    ++counters_.sent;
    // The draws happen for every copy, whether or not its receiver exists, so that registering one
    // more agent does not shift the random stream of everybody else's messages.
    const bool drop = options_.drop_probability > 0.0 && unit(random_) < options_.drop_probability;
    double delay = options_.latency;
    if (options_.jitter > 0.0) delay += unit(random_) * options_.jitter;
    if (options_.reorder_probability > 0.0 && unit(random_) < options_.reorder_probability)
      delay += options_.reorder_delay;
    Delivery delivery{shared, now, now + delay, static_cast<std::uint32_t>(i)};
    auto box = mailboxes_.find(receiver);
    if (box == mailboxes_.end()) {
      mark_undeliverable(std::move(delivery));
      continue;
    }
    if (drop) {
      ++counters_.dropped;
      continue;
    }
    auto& heap = box->second.heap;
    heap.push_back(Pending{std::move(delivery), sequence_++});
    std::push_heap(heap.begin(), heap.end(), [](const Pending& a, const Pending& b) { return later(a, b); });
  }
}

std::size_t InProcessTransport::receive_into(std::string_view agent, double now, std::vector<Delivery>& out) {
  auto box = mailboxes_.find(agent);
  if (box == mailboxes_.end()) return 0;
  auto& heap = box->second.heap;
  std::size_t count = 0;
  while (!heap.empty() && heap.front().delivery.delivered_at <= now) {
    std::pop_heap(heap.begin(), heap.end(), [](const Pending& a, const Pending& b) { return later(a, b); });
    out.push_back(std::move(heap.back().delivery));
    heap.pop_back();
    ++count;
  }
  counters_.delivered += count;
  return count;
}

std::size_t InProcessTransport::pending(std::string_view agent) const {
  auto box = mailboxes_.find(agent);
  return box == mailboxes_.end() ? 0 : box->second.heap.size();
}

MailboxTransport::MailboxTransport(std::string agent, Sender sender)
    : agent_(std::move(agent)), sender_(std::move(sender)) {}

void MailboxTransport::send(Message message, double now) {
  ++counters_.sends;
  counters_.sent += message.receivers.size();
  counters_.delivered += message.receivers.size();
  sender_(message, now);
}

void MailboxTransport::post(Message message, double now) {
  Delivery d;
  d.sent_at = now;
  d.delivered_at = now;
  for (std::size_t i = 0; i < message.receivers.size(); ++i) {
    if (message.receivers[i] == agent_) d.receiver_index = static_cast<std::uint32_t>(i);
  }
  d.message = std::make_shared<const Message>(std::move(message));
  inbox_.push_back(std::move(d));
}

std::size_t MailboxTransport::receive_into(std::string_view agent, double now, std::vector<Delivery>& out) {
  (void)now;
  if (agent != agent_) return 0;
  const std::size_t n = inbox_.size();
  for (Delivery& d : inbox_)
    out.push_back(std::move(d));
  inbox_.clear();
  return n;
}

}  // namespace interrap::cooperation
