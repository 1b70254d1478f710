#pragma once
// A Transport over an MQTT 5 broker (mosquitto 2.0), for agents in other processes or on other hosts
// (docs/distribution.md). Built on libmosquitto, the broker project's own client library.
//
// Topics: one tree per agent. A copy from S to R is published by S, with QoS 1, on
//
//   <prefix>/S/to/R
//
// and R subscribes to `<prefix>/+/to/R`. The broker's ACL (cooperation/mqtt/broker/acl) lets the user S
// write only below `<prefix>/S/` and read only topics ending in `/to/S`, so the topic a copy arrives on
// names its true sender; a copy whose text claims another :sender is counted as forged and dropped.
// The payload is the message's text form (cooperation/message.h), read back by parse_message. Three
// MQTT 5 user properties ride along: `interrap-epoch` (random per sending transport), `interrap-seq`
// (1, 2, ... per sender and receiver) and `interrap-sent-at` (the sender's simulated time). QoS 1 is
// at-least-once; the receiver drops a second copy of the same (epoch, seq) as a duplicate, so the
// protocols see each message once.
//
// Every copy from the network is untrusted: one larger than max_message_bytes, one that does not parse,
// one whose sender or receivers do not match its topic, is counted (MqttCounters) and dropped.
//
// Sessions are persistent (clean start off, a session expiry interval, the agent's name as client id):
// when the broker restarts, each client reconnects by itself, the broker still holds the subscriptions
// and the copies queued for it, and libmosquitto sends again the copies the broker had not acknowledged.
//
// Threads: each local agent's client runs libmosquitto's network thread (mosquitto_loop_start); it only
// queues events. The messages are parsed, and every counter changes, in the thread that calls this
// transport, which is not thread-safe, like every Transport.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "cooperation/mqtt/fragments.h"
#include "cooperation/transport.h"

struct mosquitto;

namespace interrap::cooperation {

/// Connecting to the broker failed: refused credentials, no broker, no answer in time. The message says
/// which agent and why ("agent f1: the broker refused the connection: not authorized").
class MqttError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where the broker is and how this process's agents log in.
struct MqttOptions {
  std::string host = "127.0.0.1";
  int port = 1883;
  /// The first topic level(s); must match the broker's ACL. No wildcards, no leading or trailing '/'.
  std::string topic_prefix = "interrap";
  /// The password of each local agent; the MQTT user name is the agent's name. Required.
  std::function<std::string(std::string_view agent)> password;
  /// Seconds between keep-alive pings; the broker drops a client silent for 1.5 times this.
  int keepalive_seconds = 10;
  /// How long the broker keeps an agent's session (subscription and queued copies) while it is offline.
  std::uint32_t session_expiry_seconds = 24 * 3600;
  /// The largest payload accepted from the network, and sent: 64 KiB is 100 times the longest message
  /// the FORKS protocols send (a joint plan's proposal, about 600 bytes).
  std::size_t max_message_bytes = 64 * 1024;
  /// A longer message travels as numbered fragments of max_message_bytes (cooperation/mqtt/fragments.h)
  /// up to this many bytes in all; a longer one is not sent (MqttCounters::too_big). It is also the most
  /// the fragments of unfinished messages may hold in a receiving transport.
  std::size_t max_fragmented_bytes = 16 * 1024 * 1024;
  /// How long register_agent waits for the broker's answer to the first connection.
  std::chrono::milliseconds connect_timeout{5000};
  /// Shortest and longest wait between reconnection attempts, seconds (doubling in between).
  unsigned reconnect_delay_min = 1;
  unsigned reconnect_delay_max = 4;
};

/// What the MQTT transport saw, beyond the TransportCounters every transport keeps.
struct MqttCounters {
  std::uint64_t arrived = 0;         ///< copies that came from the broker, before any check
  std::uint64_t oversized = 0;       ///< dropped: payload over max_message_bytes
  std::uint64_t malformed = 0;       ///< dropped: the payload is not one message (parse_message failed)
  std::uint64_t forged = 0;          ///< dropped: its :sender is not the sender its topic names
  std::uint64_t misaddressed = 0;    ///< dropped: the receiver its topic names is not among its receivers
  std::uint64_t duplicates = 0;      ///< dropped: a second copy of the same (epoch, seq), from QoS 1
  std::uint64_t acknowledged = 0;    ///< copies sent and acknowledged by the broker (PUBACK success)
  std::uint64_t refused = 0;         ///< copies sent and refused by the broker (PUBACK >= 0x80, e.g. ACL)
  std::uint64_t connections = 0;     ///< successful connections, first ones and reconnections
  std::uint64_t disconnections = 0;  ///< connections lost without this transport asking
  std::uint64_t unacknowledged = 0;  ///< publishes sent and not yet acknowledged or refused
  std::uint64_t fragments_sent = 0;  ///< publishes that were fragments of a longer message
  std::uint64_t reassembled = 0;     ///< messages that arrived in fragments and were joined
  std::uint64_t too_big = 0;         ///< messages not sent: over max_fragmented_bytes (undeliverable)

  friend bool operator==(const MqttCounters&, const MqttCounters&) = default;
};

/// A Transport whose local agents talk through an MQTT broker (see the header comment).
///
/// The Transport counters are this process's: `sent` counts copies sent by local agents, `delivered`
/// copies handed out to local agents (so in_flight() is meaningful only when every agent is local),
/// `dropped` copies the broker refused, `undeliverable` copies that could not be sent (no receivers, a
/// receiver name not valid as a topic level, a sender not hosted here, a text over max_message_bytes)
/// or that reached no subscriber (PUBACK 0x10: no agent of that name ever subscribed).
class MqttTransport final : public Transport {
 public:
  /// Throws std::invalid_argument when the options are unusable (no password function, a prefix with
  /// wildcards). Connects nothing yet: register_agent does.
  explicit MqttTransport(MqttOptions options);
  /// Disconnects every local agent; its session stays on the broker for session_expiry_seconds.
  ~MqttTransport() override;
  MqttTransport(const MqttTransport&) = delete;
  MqttTransport& operator=(const MqttTransport&) = delete;

  /// Connects `agent` as a local agent (user name and client id = `agent`) and subscribes to its
  /// inbox; waits for the broker's answer. Throws std::invalid_argument for a name that cannot be an
  /// MQTT topic level and user name (valid_agent_name), MqttError when the broker refuses or does not
  /// answer. Registering a name twice is harmless.
  void register_agent(std::string_view agent) override;
  /// True when `agent` is a local agent of this transport.
  bool is_registered(std::string_view agent) const override;

  /// Publishes one copy per receiver from the local agent message.sender. `now` travels as the copy's
  /// sent_at. A copy published while the broker is away is queued by libmosquitto and sent on
  /// reconnection.
  void send(Message message, double now) override;
  /// Hands out the copies that arrived for `agent` and passed every check, in arrival order, with
  /// delivered_at = now.
  std::size_t receive_into(std::string_view agent, double now, std::vector<Delivery>& out) override;
  /// The counters as of the last call that processed the network's events (send, receive_into, poll,
  /// wait_until).
  TransportCounters counters() const override { return counters_; }
  const std::vector<Delivery>& undeliverable() const override { return undeliverable_; }

  /// Processes what the network threads queued (arrivals, acknowledgements, connection changes).
  void poll();
  /// Polls until `done()` is true or `timeout` has passed; true when done() became true.
  bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);
  /// Waits until every copy sent is acknowledged or refused by the broker; false on timeout.
  bool flush(std::chrono::milliseconds timeout);

  /// The MQTT counters as of the last poll.
  const MqttCounters& mqtt_counters() const { return mqtt_; }
  /// Copies that arrived for `agent`, passed every check and wait for receive_into.
  std::size_t ready(std::string_view agent) const;
  /// True while `agent`'s client is connected to the broker.
  bool connected(std::string_view agent) const;
  /// Why the last copy from the network was dropped ("forged: topic sender mallory, :sender alice"),
  /// empty when none was.
  const std::string& last_rejection() const { return last_rejection_; }
  /// Why the last message could not be sent, naming it and its size ("(inform :sender f1 ... of
  /// 20000000 bytes, over the 16777216 a message may have: not sent"), empty when none failed.
  const std::string& last_send_error() const { return last_send_error_; }

  /// The topic a copy from `sender` to `receiver` is published on.
  std::string topic(std::string_view sender, std::string_view receiver) const;
  /// True when `name` can be an agent here: 1 to 64 characters of [A-Za-z0-9_-]. That keeps it one
  /// topic level without wildcards, a valid user name for mosquitto's password file and ACL patterns.
  static bool valid_agent_name(std::string_view name);

  const MqttOptions& options() const { return options_; }

 private:
  struct Client;
  struct Event;
  struct SeenCopies {
    std::uint64_t contiguous = 0;  // every seq <= this arrived
    std::set<std::uint64_t> above;
  };

  void queue(Event event);
  void handle_arrival(Event& event);
  void reject(std::uint64_t MqttCounters::*counter, std::string reason);
  /// True when (epoch, seq) of this stream (receiver '\n' sender '\n' epoch) arrived before; else
  /// remembers it.
  bool seen_before(const std::string& stream, std::uint64_t sequence);
  void mark_undeliverable(Delivery delivery);

  MqttOptions options_;
  std::string epoch_;
  detail::NameMap<std::unique_ptr<Client>> clients_;

  // Shared with the network threads, under mutex_.
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Event> events_;

  // Only this transport's caller's thread.
  // By (client, message id); a fragment after the first holds no delivery (its message counts once).
  std::map<std::pair<const Client*, int>, std::optional<Delivery>> unacknowledged_;
  detail::NameMap<std::deque<Delivery>> ready_;
  std::map<std::string, SeenCopies, std::less<>> seen_;  // by receiver '\n' sender '\n' epoch
  std::vector<Delivery> undeliverable_;
  TransportCounters counters_;
  MqttCounters mqtt_;
  std::string last_rejection_;
  std::string last_send_error_;
  std::unique_ptr<FragmentAssembler> assembler_;
};

}  // namespace interrap::cooperation
