#include "cooperation/mqtt/mqtt_transport.h"

#include <mosquitto.h>
#include <mqtt_protocol.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>

#include "kb/diagnostic.h"

namespace interrap::cooperation {
namespace {

constexpr const char* kEpochProperty = "interrap-epoch";
constexpr const char* kSequenceProperty = "interrap-seq";
constexpr const char* kSentAtProperty = "interrap-sent-at";

// How many copies from one sender may arrive ahead of a missing one before the missing one is given up
// (the broker lost it in a crash, or it went to an earlier session of this agent) and the seen
// sequence numbers compacted: bounds the memory of duplicate detection per sender. QoS 1 from one
// sender on one topic arrives in order but for the copies sent again after a reconnection, at most
// the client's in-flight window (20 in libmosquitto) ahead, so 1,024 is far above any reordering.
constexpr std::size_t kDuplicateWindow = 1024;

// Room for the topic, the properties and the fixed header on top of the payload, in the maximum packet
// size this client announces to the broker (the broker then drops larger packets for it).
constexpr std::size_t kPacketOverhead = 1024;

void init_library() {
  static const int once = [] {
    mosquitto_lib_init();
    return 0;
  }();
  (void)once;
}

std::string random_epoch() {
  std::random_device device;
  const std::uint64_t value = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  char text[17];
  auto [end, ec] = std::to_chars(text, text + 16, value, 16);
  (void)ec;
  return std::string(text, end);
}

std::string reason_text(int reason) {
  return std::string(mosquitto_reason_string(reason)) + " (reason code " + std::to_string(reason) + ")";
}

std::uint64_t parse_unsigned(std::string_view text, bool& ok) {
  std::uint64_t value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  ok = ec == std::errc() && end == text.data() + text.size() && !text.empty();
  return value;
}

}  // namespace

/// One local agent's connection. Lives in a unique_ptr, so its address (the callbacks' user data) stays.
struct MqttTransport::Client {
  MqttTransport* owner = nullptr;
  std::string name;
  mosquitto* handle = nullptr;
  detail::NameMap<std::uint64_t> next_sequence;  // by receiver
  // Under owner->mutex_:
  bool connected = false;
  int connect_reason = -1;  // the last CONNACK's reason code, -1 before the first
  bool subscribed = false;  // the broker answered the inbox subscription
  bool subscription_refused = false;
};

/// What a network thread hands to the caller's thread.
struct MqttTransport::Event {
  enum class Kind : std::uint8_t { arrival, acknowledgement, connected, disconnected };
  Kind kind = Kind::arrival;
  Client* client = nullptr;
  int message_id = 0;
  int reason = 0;
  std::string topic;
  std::string payload;
  std::string epoch;
  std::string sequence;
  std::string sent_at;
  std::string fragment;  // the fragment header, empty for a whole message

  static Event make(Kind kind, Client* client, int message_id = 0, int reason = 0) {
    Event e;
    e.kind = kind;
    e.client = client;
    e.message_id = message_id;
    e.reason = reason;
    return e;
  }
};

MqttTransport::MqttTransport(MqttOptions options) : options_(std::move(options)), epoch_(random_epoch()) {
  if (!options_.password) throw std::invalid_argument("MqttOptions.password must give each agent's password");
  const std::string& prefix = options_.topic_prefix;
  if (prefix.empty() || prefix.front() == '/' || prefix.back() == '/' ||
      prefix.find_first_of("+#") != std::string::npos) {
    throw std::invalid_argument(
        "MqttOptions.topic_prefix must be non-empty, without wildcards and without a "
        "leading or trailing '/', got \"" +
        prefix + "\"");
  }
  if (options_.port <= 0 || options_.port > 65535)
    throw std::invalid_argument("MqttOptions.port must be in 1..65535, got " + std::to_string(options_.port));
  if (options_.max_message_bytes == 0)
    throw std::invalid_argument("MqttOptions.max_message_bytes must be at least 1");
  assembler_ =
      std::make_unique<FragmentAssembler>(options_.max_fragmented_bytes, options_.max_fragmented_bytes);
  init_library();
}

MqttTransport::~MqttTransport() {
  for (auto& [name, client] : clients_) {
    mosquitto_disconnect_v5(client->handle, MQTT_RC_NORMAL_DISCONNECTION, nullptr);
    mosquitto_loop_stop(client->handle, false);
    mosquitto_destroy(client->handle);
  }
}

bool MqttTransport::valid_agent_name(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string MqttTransport::topic(std::string_view sender, std::string_view receiver) const {
  std::string t = options_.topic_prefix;
  t += '/';
  t += sender;
  t += "/to/";
  t += receiver;
  return t;
}

void MqttTransport::queue(Event event) {
  {
    std::lock_guard lock(mutex_);
    if (event.kind == Event::Kind::connected) {
      event.client->connect_reason = event.reason;
      event.client->connected = event.reason == 0;
    } else if (event.kind == Event::Kind::disconnected) {
      event.client->connected = false;
    }
    events_.push_back(std::move(event));
  }
  changed_.notify_all();
}

void MqttTransport::register_agent(std::string_view agent) {
  if (clients_.find(agent) != clients_.end()) return;
  if (!valid_agent_name(agent)) {
    throw std::invalid_argument("agent name \"" + std::string(agent) +
                                "\" cannot be an MQTT topic level: use 1 to 64 of [A-Za-z0-9_-]");
  }
  auto client = std::make_unique<Client>();
  client->owner = this;
  client->name = std::string(agent);
  // clean_session false: a persistent session under the agent's name.
  client->handle = mosquitto_new(client->name.c_str(), false, client.get());
  if (client->handle == nullptr) throw MqttError("agent " + client->name + ": cannot create an MQTT client");
  mosquitto* h = client->handle;
  mosquitto_int_option(h, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
  // Without it Nagle's algorithm holds a small publish until the previous one is acknowledged: a
  // request and its reply took 90 ms instead of well under one (bench/coop/mqtt_bench).
  mosquitto_int_option(h, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_reconnect_delay_set(h, options_.reconnect_delay_min, options_.reconnect_delay_max, true);
  const std::string password = options_.password(agent);
  mosquitto_username_pw_set(h, client->name.c_str(), password.c_str());

  mosquitto_connect_v5_callback_set(
      h, [](mosquitto* handle, void* data, int reason, int, const mosquitto_property*) {
        auto* c = static_cast<Client*>(data);
        if (reason == 0) {
          // Subscribing again on every connection is harmless, and covers a session the broker lost.
          const std::string inbox = c->owner->options_.topic_prefix + "/+/to/" + c->name;
          mosquitto_subscribe_v5(handle, nullptr, inbox.c_str(), 1, MQTT_SUB_OPT_NO_LOCAL, nullptr);
        }
        c->owner->queue(Event::make(Event::Kind::connected, c, 0, reason));
      });
  mosquitto_disconnect_v5_callback_set(h, [](mosquitto*, void* data, int reason, const mosquitto_property*) {
    auto* c = static_cast<Client*>(data);
    c->owner->queue(Event::make(Event::Kind::disconnected, c, 0, reason));
  });
  mosquitto_subscribe_v5_callback_set(
      h, [](mosquitto*, void* data, int, int count, const int* granted, const mosquitto_property*) {
        auto* c = static_cast<Client*>(data);
        {
          std::lock_guard lock(c->owner->mutex_);
          c->subscribed = true;
          for (int i = 0; i < count; ++i)
            if (granted[i] >= 0x80) c->subscription_refused = true;
        }
        c->owner->changed_.notify_all();
      });
  mosquitto_publish_v5_callback_set(
      h, [](mosquitto*, void* data, int mid, int reason, const mosquitto_property*) {
        auto* c = static_cast<Client*>(data);
        c->owner->queue(Event::make(Event::Kind::acknowledgement, c, mid, reason));
      });
  mosquitto_message_v5_callback_set(h, [](mosquitto*, void* data, const mosquitto_message* message,
                                          const mosquitto_property* properties) {
    auto* c = static_cast<Client*>(data);
    Event e = Event::make(Event::Kind::arrival, c);
    e.topic = message->topic != nullptr ? message->topic : "";
    const std::size_t length = message->payloadlen > 0 ? static_cast<std::size_t>(message->payloadlen) : 0;
    // An oversized payload is not copied: only its size is passed on, as a payload of one marker byte.
    if (length > c->owner->options_.max_message_bytes) {
      e.message_id = -1;
    } else {
      e.payload.assign(static_cast<const char*>(message->payload), length);
    }
    for (const mosquitto_property* p = properties; p != nullptr; p = mosquitto_property_next(p)) {
      if (mosquitto_property_identifier(p) != MQTT_PROP_USER_PROPERTY) continue;
      char* key = nullptr;
      char* value = nullptr;
      if (mosquitto_property_read_string_pair(p, MQTT_PROP_USER_PROPERTY, &key, &value, false) == nullptr)
        continue;
      const std::string_view k(key);
      if (k == kEpochProperty)
        e.epoch = value;
      else if (k == kSequenceProperty)
        e.sequence = value;
      else if (k == kSentAtProperty)
        e.sent_at = value;
      else if (k == kFragmentProperty)
        e.fragment = value;
      std::free(key);
      std::free(value);
    }
    c->owner->queue(std::move(e));
  });

  mosquitto_property* connect_properties = nullptr;
  mosquitto_property_add_int32(&connect_properties, MQTT_PROP_SESSION_EXPIRY_INTERVAL,
                               options_.session_expiry_seconds);
  mosquitto_property_add_int32(&connect_properties, MQTT_PROP_MAXIMUM_PACKET_SIZE,
                               static_cast<std::uint32_t>(options_.max_message_bytes + kPacketOverhead));
  const int rc = mosquitto_connect_bind_v5(h, options_.host.c_str(), options_.port,
                                           options_.keepalive_seconds, nullptr, connect_properties);
  mosquitto_property_free_all(&connect_properties);
  const std::string where = options_.host + ":" + std::to_string(options_.port);
  if (rc != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(h);
    throw MqttError("agent " + client->name + ": cannot connect to the broker at " + where + ": " +
                    (rc == MOSQ_ERR_ERRNO ? std::string(std::strerror(errno)) : mosquitto_strerror(rc)));
  }
  if (mosquitto_loop_start(h) != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(h);
    throw MqttError("agent " + client->name + ": cannot start the MQTT network thread");
  }
  Client* raw = client.get();
  int reason = -1;
  bool refused_inbox = false;
  {
    std::unique_lock lock(mutex_);
    // Connected and subscribed, so that a copy sent to this agent right after finds its inbox.
    changed_.wait_for(lock, options_.connect_timeout, [&] {
      return raw->connect_reason > 0 || (raw->connect_reason == 0 && raw->subscribed);
    });
    reason = raw->connect_reason;
    if (reason == 0 && !raw->subscribed) reason = -1;
    refused_inbox = reason == 0 && raw->subscription_refused;
  }
  if (reason != 0 || refused_inbox) {
    mosquitto_disconnect(h);
    mosquitto_loop_stop(h, true);
    // Events of this client still queued would point at it once it is gone.
    {
      std::lock_guard lock(mutex_);
      std::erase_if(events_, [&](const Event& e) { return e.client == raw; });
    }
    mosquitto_destroy(h);
    if (refused_inbox)
      throw MqttError("agent " + client->name + ": the broker at " + where + " refused the subscription to " +
                      options_.topic_prefix + "/+/to/" + client->name + ": check the ACL");
    if (reason < 0)
      throw MqttError("agent " + client->name + ": no answer from the broker at " + where + " within " +
                      std::to_string(options_.connect_timeout.count()) + " ms");
    throw MqttError("agent " + client->name + ": the broker at " + where +
                    " refused the connection: " + reason_text(reason));
  }
  clients_.emplace(client->name, std::move(client));
  ready_.try_emplace(std::string(agent));
  poll();
}

bool MqttTransport::is_registered(std::string_view agent) const {
  return clients_.find(agent) != clients_.end();
}

bool MqttTransport::connected(std::string_view agent) const {
  auto it = clients_.find(agent);
  if (it == clients_.end()) return false;
  std::lock_guard lock(mutex_);
  return it->second->connected;
}

std::size_t MqttTransport::ready(std::string_view agent) const {
  auto it = ready_.find(agent);
  return it == ready_.end() ? 0 : it->second.size();
}

void MqttTransport::mark_undeliverable(Delivery delivery) {
  ++counters_.undeliverable;
  undeliverable_.push_back(std::move(delivery));
}

void MqttTransport::send(Message message, double now) {
  poll();
  ++counters_.sends;
  auto shared = std::make_shared<const Message>(std::move(message));
  if (shared->receivers.empty()) {
    ++counters_.sent;
    mark_undeliverable(Delivery{shared, now, now, Delivery::kNoReceiver});
    return;
  }
  auto sender = clients_.find(shared->sender);
  const std::string text = to_string(*shared);
  char sent_at[32];
  auto [end, ec] = std::to_chars(sent_at, sent_at + sizeof sent_at, now);
  *(ec == std::errc() ? end : sent_at) = '\0';
  // A text over one payload goes in fragments; one over the bound not at all, and says so.
  const bool too_big = text.size() > options_.max_fragmented_bytes;
  if (too_big) {
    ++mqtt_.too_big;
    last_send_error_ = text.substr(0, 60) + "... of " + std::to_string(text.size()) + " bytes, over the " +
                       std::to_string(options_.max_fragmented_bytes) + " a message may have: not sent";
  }
  const std::vector<std::string_view> pieces = FragmentAssembler::split(text, options_.max_message_bytes);
  for (std::size_t i = 0; i < shared->receivers.size(); ++i) {
    const std::string& receiver = shared->receivers[i];
    ++counters_.sent;
    Delivery delivery{shared, now, now, static_cast<std::uint32_t>(i)};
    if (sender == clients_.end() || !valid_agent_name(receiver) || too_big || pieces.empty()) {
      mark_undeliverable(std::move(delivery));
      continue;
    }
    Client& client = *sender->second;
    std::uint64_t& next_sequence = client.next_sequence[receiver];
    const std::uint64_t first = next_sequence + 1;
    const std::string t = topic(client.name, receiver);
    bool failed = false;
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      const std::uint64_t sequence = ++next_sequence;
      const std::string sequence_text = std::to_string(sequence);
      mosquitto_property* properties = nullptr;
      mosquitto_property_add_string_pair(&properties, MQTT_PROP_USER_PROPERTY, kEpochProperty,
                                         epoch_.c_str());
      mosquitto_property_add_string_pair(&properties, MQTT_PROP_USER_PROPERTY, kSequenceProperty,
                                         sequence_text.c_str());
      mosquitto_property_add_string_pair(&properties, MQTT_PROP_USER_PROPERTY, kSentAtProperty, sent_at);
      if (pieces.size() > 1) {
        const std::string header = to_string(FragmentHeader{
            static_cast<std::uint32_t>(k + 1), static_cast<std::uint32_t>(pieces.size()), first});
        mosquitto_property_add_string_pair(&properties, MQTT_PROP_USER_PROPERTY, kFragmentProperty,
                                           header.c_str());
        ++mqtt_.fragments_sent;
      }
      int mid = 0;
      const int rc = mosquitto_publish_v5(client.handle, &mid, t.c_str(), static_cast<int>(pieces[k].size()),
                                          pieces[k].data(), 1, false, properties);
      mosquitto_property_free_all(&properties);
      // MOSQ_ERR_NO_CONN for QoS 1: libmosquitto keeps the message and sends it when it reconnects.
      if (rc == MOSQ_ERR_SUCCESS || rc == MOSQ_ERR_NO_CONN) {
        unacknowledged_.insert_or_assign(
            {&client, mid}, k == 0 ? std::optional<Delivery>(delivery) : std::optional<Delivery>());
        ++mqtt_.unacknowledged;
      } else {
        failed = true;
      }
    }
    if (failed) ++counters_.dropped;
  }
}

void MqttTransport::poll() {
  std::deque<Event> events;
  {
    std::lock_guard lock(mutex_);
    events.swap(events_);
  }
  for (Event& e : events) {
    switch (e.kind) {
      case Event::Kind::connected:
        if (e.reason == 0) ++mqtt_.connections;
        break;
      case Event::Kind::disconnected:
        if (e.reason != 0) ++mqtt_.disconnections;
        break;
      case Event::Kind::acknowledgement: {
        auto it = unacknowledged_.find({e.client, e.message_id});
        if (it == unacknowledged_.end()) break;
        --mqtt_.unacknowledged;
        if (e.reason >= 0x80) {
          ++mqtt_.refused;
          if (it->second) ++counters_.dropped;
        } else if (e.reason == MQTT_RC_NO_MATCHING_SUBSCRIBERS) {
          ++mqtt_.acknowledged;
          if (it->second) mark_undeliverable(std::move(*it->second));
        } else {
          ++mqtt_.acknowledged;
        }
        unacknowledged_.erase(it);
        break;
      }
      case Event::Kind::arrival:
        handle_arrival(e);
        break;
    }
  }
}

void MqttTransport::reject(std::uint64_t MqttCounters::*counter, std::string reason) {
  ++(mqtt_.*counter);
  last_rejection_ = std::move(reason);
}

bool MqttTransport::seen_before(const std::string& stream, std::uint64_t sequence) {
  SeenCopies& seen = seen_[stream];
  if (sequence <= seen.contiguous || !seen.above.insert(sequence).second) return true;
  while (seen.above.size() > kDuplicateWindow) {
    seen.contiguous = *seen.above.begin();
    seen.above.erase(seen.above.begin());
  }
  while (!seen.above.empty() && *seen.above.begin() == seen.contiguous + 1) {
    seen.above.erase(seen.above.begin());
    ++seen.contiguous;
  }
  return false;
}

void MqttTransport::handle_arrival(Event& e) {
  ++mqtt_.arrived;
  const std::string& receiver = e.client->name;
  if (e.message_id == -1) {
    reject(&MqttCounters::oversized,
           "oversized: more than " + std::to_string(options_.max_message_bytes) + " bytes on " + e.topic);
    return;
  }
  // <prefix>/<sender>/to/<receiver>; the broker only routes topics matching our subscription, but the
  // topic is checked all the same.
  std::string_view rest(e.topic);
  const std::string& prefix = options_.topic_prefix;
  std::string_view topic_sender;
  if (rest.size() > prefix.size() + 1 && rest.substr(0, prefix.size()) == prefix &&
      rest[prefix.size()] == '/') {
    rest.remove_prefix(prefix.size() + 1);
    const auto slash = rest.find('/');
    if (slash != std::string_view::npos && rest.substr(slash) == "/to/" + receiver)
      topic_sender = rest.substr(0, slash);
  }
  if (topic_sender.empty()) {
    reject(&MqttCounters::misaddressed, "misaddressed: topic " + e.topic + " is not an inbox of " + receiver);
    return;
  }
  bool numbered = false;
  const std::uint64_t sequence = parse_unsigned(e.sequence, numbered);
  std::string stream = receiver;
  stream += '\n';
  stream += topic_sender;
  stream += '\n';
  stream += e.epoch;
  bool checked_for_duplicates = false;
  if (!e.fragment.empty()) {
    // A fragment: each has its own seq, so a second copy of one is dropped before it is kept.
    std::string error;
    const std::optional<FragmentHeader> header = parse_fragment_header(e.fragment, error);
    if (!header || !numbered || sequence == 0 || e.epoch.empty()) {
      reject(&MqttCounters::malformed,
             "malformed: " + (header ? std::string("a fragment without epoch and seq") : error) + " on " +
                 e.topic);
      return;
    }
    if (seen_before(stream, sequence)) {
      reject(&MqttCounters::duplicates, "duplicate: seq " + e.sequence + " on " + e.topic);
      return;
    }
    std::string whole;
    switch (assembler_->add(stream, sequence, *header, e.payload, whole, error)) {
      case FragmentAssembler::Result::incomplete:
        return;
      case FragmentAssembler::Result::malformed:
        reject(&MqttCounters::malformed, "malformed: " + error + " on " + e.topic);
        return;
      case FragmentAssembler::Result::oversized:
        reject(&MqttCounters::oversized, "oversized: " + error + " on " + e.topic);
        return;
      case FragmentAssembler::Result::complete:
        ++mqtt_.reassembled;
        e.payload = std::move(whole);
        checked_for_duplicates = true;
        break;
    }
  }
  kb::Diagnostics diagnostics;
  std::optional<Message> message = parse_message(e.payload, diagnostics, e.topic);
  if (!message) {
    const std::string first =
        diagnostics.all().empty() ? std::string("no message") : diagnostics.all().front().format();
    reject(&MqttCounters::malformed, "malformed: " + first);
    return;
  }
  if (message->sender != topic_sender) {
    reject(&MqttCounters::forged,
           "forged: topic sender " + std::string(topic_sender) + ", :sender " + message->sender);
    return;
  }
  std::uint32_t index = Delivery::kNoReceiver;
  for (std::size_t i = 0; i < message->receivers.size(); ++i) {
    if (message->receivers[i] == receiver) {
      index = static_cast<std::uint32_t>(i);
      break;
    }
  }
  if (index == Delivery::kNoReceiver) {
    reject(&MqttCounters::misaddressed,
           "misaddressed: " + receiver + " is not among the receivers on " + e.topic);
    return;
  }
  // Duplicates of QoS 1: the same (epoch, seq) from the same sender to the same receiver.
  if (!checked_for_duplicates && numbered && sequence > 0 && !e.epoch.empty() &&
      seen_before(stream, sequence)) {
    reject(&MqttCounters::duplicates, "duplicate: seq " + e.sequence + " on " + e.topic);
    return;
  }
  double sent_at = 0.0;
  if (!e.sent_at.empty()) {
    auto [end, ec] = std::from_chars(e.sent_at.data(), e.sent_at.data() + e.sent_at.size(), sent_at);
    if (ec != std::errc() || !std::isfinite(sent_at)) sent_at = 0.0;
  }
  ready_[receiver].push_back(
      Delivery{std::make_shared<const Message>(std::move(*message)), sent_at, sent_at, index});
}

std::size_t MqttTransport::receive_into(std::string_view agent, double now, std::vector<Delivery>& out) {
  poll();
  auto it = ready_.find(agent);
  if (it == ready_.end()) return 0;
  std::size_t count = 0;
  for (Delivery& d : it->second) {
    d.delivered_at = now;
    out.push_back(std::move(d));
    ++count;
  }
  it->second.clear();
  counters_.delivered += count;
  return count;
}

bool MqttTransport::wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    poll();
    if (done()) return true;
    std::unique_lock lock(mutex_);
    if (events_.empty() && changed_.wait_until(lock, deadline) == std::cv_status::timeout &&
        events_.empty()) {
      lock.unlock();
      poll();
      return done();
    }
  }
}

bool MqttTransport::flush(std::chrono::milliseconds timeout) {
  return wait_until([this] { return unacknowledged_.empty(); }, timeout);
}

}  // namespace interrap::cooperation
