#pragma once
// How messages travel between agents. The protocols (contract_net.h) see only the abstract Transport, so
// a network implementation (DESIGN.md: an existing messaging engine such as ZeroMQ) can replace the
// in-process one without touching them.
//
// A message to several receivers travels as one copy per receiver; every counter counts copies. A copy
// ends in exactly one of: delivered (handed out by receive), dropped (lost by the simulated network) or
// undeliverable (no agent of that name), or it is still in flight:
//
//   sent == delivered + dropped + undeliverable + in_flight

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "cooperation/message.h"

namespace interrap::cooperation {

namespace detail {
/// A transparent string hash, so maps keyed by agent names are searched with a string_view. FNV-1a
/// with a final mix: agent names are short, and for them this is about three times as fast as
/// std::hash, which a broadcast to 1,000 agents calls 1,000 times.
struct NameHash {
  using is_transparent = void;
  std::size_t operator()(std::string_view s) const noexcept {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (char c : s)
      h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
    h ^= h >> 32;
    return static_cast<std::size_t>(h);
  }
};
template <typename Value>
using NameMap = std::unordered_map<std::string, Value, NameHash, std::equal_to<>>;
}  // namespace detail

/// One copy of a message as delivered to one receiver. The message is shared, read-only, between the
/// copies of a broadcast, so a call for proposals to 1,000 agents is stored once.
struct Delivery {
  std::shared_ptr<const Message> message;
  double sent_at = 0.0;                        ///< simulated seconds
  double delivered_at = 0.0;                   ///< when it became due (sent_at plus the latency drawn for it)
  std::uint32_t receiver_index = kNoReceiver;  ///< which of message->receivers this copy is for

  static constexpr std::uint32_t kNoReceiver = 0xffffffff;

  /// The receiver of this copy; empty for a message sent to no receiver.
  std::string_view receiver() const {
    return receiver_index == kNoReceiver ? std::string_view()
                                         : std::string_view(message->receivers[receiver_index]);
  }
  const Message& operator*() const { return *message; }
  const Message* operator->() const { return message.get(); }
};

/// What a transport did so far; copies, not send calls (see the header comment).
struct TransportCounters {
  std::uint64_t sends = 0;          ///< calls of send
  std::uint64_t sent = 0;           ///< copies, one per receiver of each message sent
  std::uint64_t delivered = 0;      ///< copies handed out by receive
  std::uint64_t dropped = 0;        ///< copies lost by the (simulated) network
  std::uint64_t undeliverable = 0;  ///< copies to a name no agent registered (or to no receiver at all)

  /// Copies sent but not yet delivered, dropped or found undeliverable.
  std::uint64_t in_flight() const { return sent - delivered - dropped - undeliverable; }
  friend bool operator==(const TransportCounters&, const TransportCounters&) = default;
};

/// The interface the protocols send and receive through. Not thread-safe: one simulation thread drives
/// it, as it drives the agents.
class Transport {
 public:
  virtual ~Transport() = default;

  /// Makes `agent` reachable. Registering a name twice is harmless.
  virtual void register_agent(std::string_view agent) = 0;
  /// True when `agent` is registered.
  virtual bool is_registered(std::string_view agent) const = 0;

  /// Sends `message` at simulated time `now` to each of its receivers. A copy to an unregistered name,
  /// or a message with no receivers, is counted as undeliverable and kept (undeliverable()), never
  /// silently lost.
  virtual void send(Message message, double now) = 0;

  /// Appends to `out` the copies due for `agent` by `now`, in delivery order, and forgets them. Returns
  /// how many were appended. `out` is not cleared, so a caller can reuse its buffer.
  virtual std::size_t receive_into(std::string_view agent, double now, std::vector<Delivery>& out) = 0;

  /// The counters so far.
  virtual TransportCounters counters() const = 0;

  /// The copies found undeliverable so far, oldest first.
  virtual const std::vector<Delivery>& undeliverable() const = 0;

  /// The copies due for `agent` by `now`, in delivery order.
  std::vector<Delivery> receive(std::string_view agent, double now) {
    std::vector<Delivery> out;
    receive_into(agent, now, out);
    return out;
  }
};

/// How the simulated network of an InProcessTransport behaves. Every random draw comes from one
/// std::mt19937_64 seeded with `seed`, in the order of the send calls, so the same seed and the same
/// calls give the same deliveries in the same order.
struct InProcessOptions {
  double latency = 0.0;  ///< seconds from send to delivery, for every copy
  double jitter = 0.0;   ///< extra delay drawn uniformly from [0, jitter) per copy; jitter reorders too
  double drop_probability = 0.0;     ///< chance that a copy is lost, independently per copy
  double reorder_probability = 0.0;  ///< chance that a copy is held back by reorder_delay
  double reorder_delay = 1.0;        ///< seconds a held-back copy waits, so later copies overtake it
  std::uint64_t seed = 1;
};

/// A deterministic transport inside one process, stepped with the simulation's clock: a copy sent at
/// `t` is due at `t + latency + jitter draw (+ reorder_delay)`; receive(agent, now) hands out the due
/// copies ordered by due time, ties by send order.
class InProcessTransport final : public Transport {
 public:
  /// Throws std::invalid_argument with a message naming the field when an option is out of range
  /// (negative or non-finite times, probabilities outside [0, 1]).
  explicit InProcessTransport(InProcessOptions options = {});

  void register_agent(std::string_view agent) override;
  bool is_registered(std::string_view agent) const override;
  /// Unregisters `agent`: the copies still in flight to it become undeliverable, and so do later ones.
  void unregister_agent(std::string_view agent);

  void send(Message message, double now) override;
  std::size_t receive_into(std::string_view agent, double now, std::vector<Delivery>& out) override;
  TransportCounters counters() const override { return counters_; }
  const std::vector<Delivery>& undeliverable() const override { return undeliverable_; }

  const InProcessOptions& options() const { return options_; }
  /// Copies in flight to `agent` (0 for an unknown name).
  std::size_t pending(std::string_view agent) const;

 private:
  struct Pending {
    Delivery delivery;
    std::uint64_t sequence = 0;  // send order, the tie-break among copies due at the same time
  };
  struct Mailbox {
    std::vector<Pending> heap;  // a min-heap on (delivered_at, sequence)
  };

  void mark_undeliverable(Delivery delivery);

  InProcessOptions options_;
  std::mt19937_64 random_;
  detail::NameMap<Mailbox> mailboxes_;
  std::vector<Delivery> undeliverable_;
  TransportCounters counters_;
  std::uint64_t sequence_ = 0;
};

/// One agent's end of a channel that carries its messages by other means (an agent's WIF, whose
/// messages the simulation or a network delivers): send hands each message to the sender function;
/// post puts a message that arrived into the agent's mailbox, due at once. The protocols run over it as
/// over any transport. Every copy sent counts as delivered by the channel (its losses are the
/// channel's, which this end cannot see).
class MailboxTransport final : public Transport {
 public:
  /// Passes every message the agent sends, at `now`, on to the channel.
  using Sender = std::function<void(const Message& message, double now)>;
  MailboxTransport(std::string agent, Sender sender);

  /// Only the owner is reachable here; other names are the channel's to know.
  void register_agent(std::string_view agent) override { (void)agent; }
  bool is_registered(std::string_view agent) const override { return agent == agent_; }
  void send(Message message, double now) override;
  /// The copies posted for the owner (every one posted is due); nothing for another name.
  std::size_t receive_into(std::string_view agent, double now, std::vector<Delivery>& out) override;
  TransportCounters counters() const override { return counters_; }
  const std::vector<Delivery>& undeliverable() const override { return undeliverable_; }
  /// A message that arrived for the owner at `now`.
  void post(Message message, double now);

 private:
  std::string agent_;
  Sender sender_;
  std::vector<Delivery> inbox_;
  std::vector<Delivery> undeliverable_;  // always empty: the channel decides
  TransportCounters counters_;
};

}  // namespace interrap::cooperation
