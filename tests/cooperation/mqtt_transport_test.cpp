// MqttTransport against a real mosquitto 2.0 started by each test on a free loopback port from the
// shipped configuration (cooperation/mqtt/broker/) with a generated password file: message text both
// ways, refused credentials, the ACL (nobody publishes as or reads for another agent), untrusted input
// counted and dropped, messages over one payload in fragments, and no QoS-1 message lost when the
// broker is killed or restarted. Skips only where the broker binary cannot start, and never under
// CI=true.
#include <gtest/gtest.h>
#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <stdlib.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "cooperation/contract_net.h"
#include "cooperation/mqtt/broker_process.h"
#include "cooperation/mqtt/mqtt_transport.h"

namespace interrap::cooperation {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::map<std::string, std::string> kPasswords{{"alice", "alice-secret"},  {"bob", "bob-secret"},
                                                    {"carol", "carol-secret"},  {"mallory", "mallory-secret"},
                                                    {"dispatcher", "d-secret"}, {"f1", "f1-secret"},
                                                    {"f2", "f2-secret"},        {"f3", "f3-secret"}};

Message numbered(int n, std::string sender = "alice", std::vector<std::string> receivers = {"bob"}) {
  Message m;
  m.performative = Performative::inform;
  m.sender = std::move(sender);
  m.receivers = std::move(receivers);
  m.conversation_id = "c" + std::to_string(n);
  m.content = kb::Term::integer(n);
  return m;
}

// A bare libmosquitto client, to do what MqttTransport never does: publish on someone else's topic,
// publish raw bytes, subscribe to someone else's inbox.
class RawClient {
 public:
  RawClient(int port, const std::string& user, const std::string& password) {
    handle_ = mosquitto_new(nullptr, true, this);
    mosquitto_int_option(handle_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
    mosquitto_username_pw_set(handle_, user.c_str(), password.c_str());
    mosquitto_connect_v5_callback_set(
        handle_, [](mosquitto*, void* self, int rc, int, const mosquitto_property*) {
          static_cast<RawClient*>(self)->set([&](RawClient& c) { c.connack_ = rc; });
        });
    mosquitto_publish_v5_callback_set(
        handle_, [](mosquitto*, void* self, int mid, int rc, const mosquitto_property*) {
          static_cast<RawClient*>(self)->set([&](RawClient& c) { c.acks_[mid] = rc; });
        });
    mosquitto_subscribe_v5_callback_set(handle_, [](mosquitto*, void* self, int mid, int count,
                                                    const int* granted, const mosquitto_property*) {
      static_cast<RawClient*>(self)->set(
          [&](RawClient& c) { c.granted_[mid] = count > 0 ? granted[0] : -1; });
    });
    mosquitto_message_v5_callback_set(
        handle_, [](mosquitto*, void* self, const mosquitto_message* m, const mosquitto_property*) {
          static_cast<RawClient*>(self)->set([&](RawClient& c) {
            c.received_.push_back(
                std::string(m->topic) + " " +
                std::string(static_cast<const char*>(m->payload), static_cast<std::size_t>(m->payloadlen)));
          });
        });
    EXPECT_EQ(mosquitto_connect_bind_v5(handle_, "127.0.0.1", port, 10, nullptr, nullptr), MOSQ_ERR_SUCCESS);
    mosquitto_loop_start(handle_);
    wait([&] { return connack_ >= 0; });
  }
  ~RawClient() {
    mosquitto_disconnect(handle_);
    mosquitto_loop_stop(handle_, false);
    mosquitto_destroy(handle_);
  }

  int connack() {
    std::lock_guard lock(mutex_);
    return connack_;
  }

  /// Publishes with QoS 1 and returns the PUBACK's reason code (-1: none within 5 s).
  int publish(const std::string& topic, const std::string& payload,
              const std::vector<std::pair<std::string, std::string>>& user_properties = {}) {
    mosquitto_property* properties = nullptr;
    for (const auto& [k, v] : user_properties)
      mosquitto_property_add_string_pair(&properties, MQTT_PROP_USER_PROPERTY, k.c_str(), v.c_str());
    int mid = 0;
    const int rc = mosquitto_publish_v5(handle_, &mid, topic.c_str(), static_cast<int>(payload.size()),
                                        payload.data(), 1, false, properties);
    mosquitto_property_free_all(&properties);
    EXPECT_EQ(rc, MOSQ_ERR_SUCCESS);
    wait([&] { return acks_.count(mid) > 0; });
    std::lock_guard lock(mutex_);
    return acks_.count(mid) ? acks_[mid] : -1;
  }

  /// Subscribes with QoS 1 and returns the granted QoS or the SUBACK's reason code.
  int subscribe(const std::string& topic) {
    int mid = 0;
    EXPECT_EQ(mosquitto_subscribe_v5(handle_, &mid, topic.c_str(), 1, 0, nullptr), MOSQ_ERR_SUCCESS);
    wait([&] { return granted_.count(mid) > 0; });
    std::lock_guard lock(mutex_);
    return granted_.count(mid) ? granted_[mid] : -1;
  }

  /// Each message received as `topic payload`.
  std::vector<std::string> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }

 private:
  template <typename F>
  void set(F&& f) {
    {
      std::lock_guard lock(mutex_);
      f(*this);
    }
    changed_.notify_all();
  }
  template <typename P>
  void wait(P&& done) {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, 5s, done);
  }

  mosquitto* handle_ = nullptr;
  std::mutex mutex_;
  std::condition_variable changed_;
  int connack_ = -1;
  std::map<int, int> acks_;
  std::map<int, int> granted_;
  std::vector<std::string> received_;
};

// No broker needed: options that cannot work are refused at construction, naming the field.
TEST(MqttOptionsTest, UnusableOptionsAreRefusedWithTheField) {
  auto message = [](MqttOptions o) {
    try {
      MqttTransport t(std::move(o));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  MqttOptions good;
  good.password = [](std::string_view) { return std::string("x"); };
  EXPECT_EQ(message(MqttOptions{}), "MqttOptions.password must give each agent's password");
  MqttOptions wildcard = good;
  wildcard.topic_prefix = "fleet/#";
  EXPECT_EQ(message(wildcard),
            "MqttOptions.topic_prefix must be non-empty, without wildcards and without a leading or trailing "
            "'/', got \"fleet/#\"");
  MqttOptions port = good;
  port.port = 70000;
  EXPECT_EQ(message(port), "MqttOptions.port must be in 1..65535, got 70000");
  EXPECT_EQ(message(good), "accepted");
}

// No broker needed: the reassembly of fragments (cooperation/mqtt/fragments.h) on its own.
TEST(FragmentAssemblerTest, JoinsFragmentsInOrderWhateverOrderTheyCome) {
  FragmentAssembler a(100, 1000);
  std::string whole, error;
  EXPECT_EQ(a.add("s", 12, FragmentHeader{3, 3, 10}, "ghi", whole, error),
            FragmentAssembler::Result::incomplete);
  EXPECT_EQ(a.add("s", 10, FragmentHeader{1, 3, 10}, "abc", whole, error),
            FragmentAssembler::Result::incomplete);
  EXPECT_EQ(a.buffered_bytes(), 6u);
  EXPECT_EQ(a.partial(), 1u);
  EXPECT_EQ(a.add("s", 11, FragmentHeader{2, 3, 10}, "def", whole, error),
            FragmentAssembler::Result::complete);
  EXPECT_EQ(whole, "abcdefghi");
  EXPECT_EQ(a.buffered_bytes(), 0u);
  EXPECT_EQ(a.partial(), 0u);
  const auto pieces = FragmentAssembler::split("abcdefg", 3);
  EXPECT_EQ(pieces, (std::vector<std::string_view>{"abc", "def", "g"}));
}

TEST(FragmentAssemblerTest, BadHeadersAndFragmentsAreRefusedWithAReason) {
  std::string error;
  EXPECT_EQ(parse_fragment_header("2/5/17", error), (FragmentHeader{2, 5, 17}));
  for (const char* bad : {"", "x", "1/1/5", "0/2/5", "3/2/5", "1/2/0", "1/2", "1/2/3/4", "-1/2/3", "1/2/ 3",
                          "1/99999999999/3", "1/2/18446744073709551615"}) {
    error.clear();
    EXPECT_FALSE(parse_fragment_header(bad, error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
  parse_fragment_header("x", error);
  EXPECT_EQ(error, "fragment header 'x' is not K/N/FIRST");

  FragmentAssembler a(10, 15);
  std::string whole;
  // A seq that does not fit its header, a count that changes, an empty fragment.
  EXPECT_EQ(a.add("s", 7, FragmentHeader{1, 2, 5}, "ab", whole, error), FragmentAssembler::Result::malformed);
  EXPECT_EQ(error, "fragment 1/2 has seq 7, not FIRST + K - 1 = 5");
  EXPECT_EQ(a.add("s", 5, FragmentHeader{1, 2, 5}, "ab", whole, error),
            FragmentAssembler::Result::incomplete);
  EXPECT_EQ(a.add("s", 6, FragmentHeader{2, 3, 5}, "cd", whole, error), FragmentAssembler::Result::malformed);
  EXPECT_EQ(error, "fragment 2/3 of a message of 2 fragments");
  EXPECT_EQ(a.partial(), 0u);  // the message's fragments so far went with it
  EXPECT_EQ(a.add("s", 1, FragmentHeader{1, 2, 1}, "", whole, error), FragmentAssembler::Result::malformed);
  EXPECT_EQ(error, "fragment 1/2 is empty");
  // Past the bound of one message, and past the bound of what all unfinished ones hold.
  EXPECT_EQ(a.add("s", 20, FragmentHeader{1, 3, 20}, "123456", whole, error),
            FragmentAssembler::Result::incomplete);
  EXPECT_EQ(a.add("s", 21, FragmentHeader{2, 3, 20}, "78901", whole, error),
            FragmentAssembler::Result::oversized);
  EXPECT_EQ(error, "fragment 2/3: the message grows past 10 bytes");
  EXPECT_EQ(a.buffered_bytes(), 0u);
  EXPECT_EQ(a.add("s", 30, FragmentHeader{1, 2, 30}, "12345678", whole, error),
            FragmentAssembler::Result::incomplete);
  EXPECT_EQ(a.add("t", 40, FragmentHeader{1, 2, 40}, "12345678", whole, error),
            FragmentAssembler::Result::oversized);
  EXPECT_EQ(error, "fragment 1/2: unfinished messages would hold more than 15 bytes");
  // The first message still completes.
  EXPECT_EQ(a.add("s", 31, FragmentHeader{2, 2, 30}, "9", whole, error), FragmentAssembler::Result::complete);
  EXPECT_EQ(whole, "123456789");
}

class MqttTransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/interrap-mqtt-XXXXXX";
    ASSERT_NE(::mkdtemp(pattern), nullptr);
    work_dir_ = pattern;
    BrokerProcessOptions options;
    options.config_template = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/mosquitto.conf";
    options.acl = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/acl";
    options.work_dir = work_dir_;
    options.users.assign(kPasswords.begin(), kPasswords.end());
    std::string why;
    try {
      broker_ = std::make_unique<BrokerProcess>(options);
      broker_->start();
    } catch (const BrokerError& e) {
      why = e.what();
    }
    if (!why.empty()) {
      const char* ci = std::getenv("CI");
      if (ci != nullptr && std::string(ci) == "true") FAIL() << "CI must run the MQTT tests: " << why;
      GTEST_SKIP() << "no MQTT broker could start, skipping: " << why;
    }
  }
  void TearDown() override {
    broker_.reset();
    std::error_code ec;
    fs::remove_all(work_dir_, ec);
  }

  MqttOptions options(std::map<std::string, std::string> passwords = kPasswords) const {
    MqttOptions o;
    o.port = broker_->port();
    o.password = [passwords](std::string_view agent) {
      auto it = passwords.find(std::string(agent));
      return it == passwords.end() ? std::string("unknown") : it->second;
    };
    return o;
  }

  // One transport per agent, as one process per agent would have.
  std::unique_ptr<MqttTransport> agent(const std::string& name) {
    auto t = std::make_unique<MqttTransport>(options());
    t->register_agent(name);
    return t;
  }

  // Waits until `t` holds `count` checked copies for `agent`.
  static bool await(MqttTransport& t, const std::string& agent, std::size_t count,
                    std::chrono::milliseconds timeout = 10s) {
    return t.wait_until([&] { return t.ready(agent) >= count; }, timeout);
  }
  // Waits until `count` copies arrived for `t` from the network, checked or not.
  static bool await_arrivals(MqttTransport& t, std::uint64_t count) {
    return t.wait_until([&] { return t.mqtt_counters().arrived >= count; }, 10s);
  }

  fs::path work_dir_;
  std::unique_ptr<BrokerProcess> broker_;
};

TEST_F(MqttTransportTest, MessageTextArrivesUnchangedWithSendTime) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  Message cfp;
  cfp.performative = Performative::cfp;
  cfp.sender = "alice";
  cfp.receivers = {"bob"};
  cfp.conversation_id = "o1#1";
  cfp.reply_with = "o1#1/cfp";
  cfp.reply_by = 13.5;
  cfp.content = kb::Term::compound(
      "task", {kb::Term::string("o1"), kb::Term::compound("order", {
                                                                       kb::Term::symbol("o1"),
                                                                       kb::Term::symbol("store_3"),
                                                                       kb::Term::symbol("bay_2"),
                                                                   })});
  alice->send(cfp, 12.5);
  ASSERT_TRUE(await(*bob, "bob", 1));
  const auto got = bob->receive("bob", 20.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(*got[0].message, cfp);
  EXPECT_EQ(to_string(*got[0].message),
            "(cfp :sender alice :receiver (set bob) :conversation-id \"o1#1\" :reply-with \"o1#1/cfp\" "
            ":reply-by 13.5 :content task(\"o1\", order(o1, store_3, bay_2)))");
  EXPECT_EQ(got[0].receiver(), "bob");
  EXPECT_DOUBLE_EQ(got[0].sent_at, 12.5);
  EXPECT_DOUBLE_EQ(got[0].delivered_at, 20.0);
  ASSERT_TRUE(alice->flush(5s));
  EXPECT_EQ(alice->counters().sends, 1u);
  EXPECT_EQ(alice->counters().sent, 1u);
  EXPECT_EQ(alice->mqtt_counters().acknowledged, 1u);
  EXPECT_EQ(alice->mqtt_counters().unacknowledged, 0u);
  EXPECT_EQ(bob->counters().delivered, 1u);
  EXPECT_EQ(bob->mqtt_counters().arrived, 1u);
}

TEST_F(MqttTransportTest, ManyMessagesArriveOnceInSendOrder) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  constexpr int kCount = 500;
  for (int i = 0; i < kCount; ++i)
    alice->send(numbered(i), 1.0);
  ASSERT_TRUE(await(*bob, "bob", kCount));
  const auto got = bob->receive("bob", 2.0);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kCount));
  for (int i = 0; i < kCount; ++i)
    EXPECT_EQ(got[static_cast<std::size_t>(i)]->content.as_integer(), i);
  EXPECT_EQ(bob->mqtt_counters().duplicates, 0u);
}

TEST_F(MqttTransportTest, OneCopyPerReceiverAndLocalAgentsShareATransport) {
  // Two agents in one process (one transport, two connections) and one elsewhere.
  MqttTransport here(options());
  here.register_agent("bob");
  here.register_agent("carol");
  auto alice = agent("alice");
  alice->send(numbered(7, "alice", {"bob", "carol"}), 3.0);
  ASSERT_TRUE(here.wait_until([&] { return here.ready("bob") == 1 && here.ready("carol") == 1; }, 10s));
  const auto to_bob = here.receive("bob", 3.0);
  const auto to_carol = here.receive("carol", 3.0);
  ASSERT_EQ(to_bob.size(), 1u);
  ASSERT_EQ(to_carol.size(), 1u);
  EXPECT_EQ(to_bob[0].receiver(), "bob");
  EXPECT_EQ(to_carol[0].receiver(), "carol");
  EXPECT_EQ(to_bob[0]->content.as_integer(), 7);
  EXPECT_EQ(alice->counters().sends, 1u);
  EXPECT_EQ(alice->counters().sent, 2u);
  // bob answers carol inside the same process: it still goes through the broker.
  here.send(numbered(8, "bob", {"carol"}), 4.0);
  ASSERT_TRUE(await(here, "carol", 1));
  EXPECT_EQ(here.receive("carol", 4.0)[0]->sender, "bob");
}

TEST_F(MqttTransportTest, WrongPasswordIsRefused) {
  auto wrong = kPasswords;
  wrong["alice"] = "guessed";
  MqttTransport t(options(wrong));
  try {
    t.register_agent("alice");
    FAIL() << "a wrong password was accepted";
  } catch (const MqttError& e) {
    EXPECT_EQ(std::string(e.what()),
              "agent alice: the broker at 127.0.0.1:" + std::to_string(broker_->port()) +
                  " refused the connection: Not authorized (reason code 135)");
  }
  EXPECT_FALSE(t.is_registered("alice"));
  EXPECT_FALSE(t.connected("alice"));
}

TEST_F(MqttTransportTest, UnknownUserIsRefused) {
  MqttTransport t(options());
  EXPECT_THROW(t.register_agent("eve"), MqttError);
  RawClient anonymous(broker_->port(), "", "");
  EXPECT_EQ(anonymous.connack(), MQTT_RC_NOT_AUTHORIZED);
}

TEST_F(MqttTransportTest, AnAgentCannotPublishAsAnother) {
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  ASSERT_EQ(mallory.connack(), 0);
  // On alice's topic: the broker's ACL refuses it.
  EXPECT_EQ(mallory.publish("interrap/alice/to/bob", to_string(numbered(1))), MQTT_RC_NOT_AUTHORIZED);
  // On her own topic, claiming to be alice: the transport sees the lie and drops it.
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", to_string(numbered(2))), 0);
  // A message of her own goes through.
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", to_string(numbered(3, "mallory"))), 0);
  ASSERT_TRUE(await_arrivals(*bob, 2));
  const auto got = bob->receive("bob", 1.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->sender, "mallory");
  EXPECT_EQ(got[0]->content.as_integer(), 3);
  EXPECT_EQ(bob->mqtt_counters().arrived, 2u);
  EXPECT_EQ(bob->mqtt_counters().forged, 1u);
  // Her own message (3) came last and was accepted, so the rejection reported is that of message 2.
  EXPECT_EQ(bob->last_rejection(), "forged: topic sender mallory, :sender alice");
}

// mosquitto grants any subscription and applies the read ACL to each delivery: subscribed to the whole
// tree, mallory still receives only what is addressed to her.
TEST_F(MqttTransportTest, AnAgentCannotReadAnothersInbox) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  ASSERT_EQ(mallory.subscribe("interrap/#"), 1);
  alice->send(numbered(1, "alice", {"bob"}), 1.0);
  alice->send(numbered(2, "alice", {"mallory"}), 1.0);
  ASSERT_TRUE(await(*bob, "bob", 1));
  ASSERT_TRUE(alice->flush(5s));
  std::this_thread::sleep_for(300ms);
  const auto seen = mallory.received();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], "interrap/alice/to/mallory " + to_string(numbered(2, "alice", {"mallory"})));
}

TEST_F(MqttTransportTest, MalformedMessagesAreCountedAndDropped) {
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  const std::vector<std::string> bad{
      "",
      "(inform :sender mallory",
      "(inform :receiver (set bob))",  // no :sender
      "(shout :sender mallory :receiver (set bob))",
      std::string("\0\xff(\x80", 4),
      std::string(5000, '('),
      "(inform :sender mallory :receiver (set bob)) (inform :sender mallory :receiver (set bob))",
      "(inform :sender mallory :receiver (set bob) :reply-by 1e999)",
  };
  for (const auto& payload : bad)
    EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", payload), 0);
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", to_string(numbered(9, "mallory"))), 0);
  ASSERT_TRUE(await_arrivals(*bob, bad.size() + 1));
  const auto got = bob->receive("bob", 1.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->content.as_integer(), 9);
  EXPECT_EQ(bob->mqtt_counters().malformed, bad.size());
  EXPECT_EQ(bob->counters().delivered, 1u);
}

TEST_F(MqttTransportTest, MalformedReportNamesTopicAndPosition) {
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", "(shout :sender mallory)"), 0);
  ASSERT_TRUE(await_arrivals(*bob, 1));
  EXPECT_EQ(bob->mqtt_counters().malformed, 1u);
  EXPECT_EQ(bob->last_rejection().rfind("malformed: interrap/mallory/to/bob:1:2: error: ", 0), 0u)
      << bob->last_rejection();
}

TEST_F(MqttTransportTest, OversizedMessagesAreCountedAndDropped) {
  MqttOptions o = options();
  o.max_message_bytes = 1024;
  MqttTransport bob(o);
  bob.register_agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  Message big = numbered(1, "mallory");
  big.content = kb::Term::string(std::string(1500, 'x'));
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", to_string(big)), 0);
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", to_string(numbered(2, "mallory"))), 0);
  ASSERT_TRUE(await_arrivals(bob, 2));
  const auto got = bob.receive("bob", 1.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->content.as_integer(), 2);
  EXPECT_EQ(bob.mqtt_counters().oversized, 1u);
  EXPECT_EQ(bob.last_rejection(), "oversized: more than 1024 bytes on interrap/mallory/to/bob");
  // Nor does the transport send one.
  bob.send(big, 1.0);
  EXPECT_EQ(bob.counters().undeliverable, 1u);
}

TEST_F(MqttTransportTest, AMessageOverOnePayloadArrivesWholeFromFragments) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  Message big = numbered(1);
  big.content = kb::Term::string(std::string(200000, 'x') + "end");
  const std::string text = to_string(big);
  alice->send(big, 2.5);
  alice->send(numbered(2), 2.5);
  ASSERT_TRUE(await(*bob, "bob", 2));
  const auto got = bob->receive("bob", 3.0);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(to_string(*got[0]) == text) << to_string(*got[0]).size() << " bytes, sent " << text.size();
  EXPECT_EQ(got[0].sent_at, 2.5);
  EXPECT_EQ(got[1]->content.as_integer(), 2);
  // 200,0xx bytes in payloads of 64 KiB: four fragments.
  EXPECT_EQ(alice->mqtt_counters().fragments_sent, 4u);
  EXPECT_TRUE(alice->flush(10s));
  EXPECT_EQ(alice->mqtt_counters().acknowledged, 5u);
  EXPECT_EQ(alice->counters().undeliverable, 0u);
  EXPECT_EQ(bob->mqtt_counters().arrived, 5u);
  EXPECT_EQ(bob->mqtt_counters().reassembled, 1u);
  EXPECT_EQ(bob->mqtt_counters().malformed + bob->mqtt_counters().oversized, 0u);
}

TEST_F(MqttTransportTest, AMessageOverTheFragmentBoundIsNotSentAndSaysSo) {
  MqttOptions o = options();
  o.max_fragmented_bytes = 100000;
  MqttTransport alice(o);
  alice.register_agent("alice");
  auto bob = agent("bob");
  Message big = numbered(1);
  big.content = kb::Term::string(std::string(150000, 'x'));
  const std::size_t size = to_string(big).size();
  alice.send(big, 1.0);
  EXPECT_EQ(alice.mqtt_counters().too_big, 1u);
  EXPECT_EQ(alice.counters().undeliverable, 1u);
  EXPECT_EQ(alice.mqtt_counters().fragments_sent, 0u);
  EXPECT_EQ(alice.last_send_error(), to_string(big).substr(0, 60) + "... of " + std::to_string(size) +
                                         " bytes, over the 100000 a message may have: not sent");
  EXPECT_EQ(alice.last_send_error().substr(0, 30), "(inform :sender alice :receive");
  alice.send(numbered(2), 1.0);
  ASSERT_TRUE(await(*bob, "bob", 1));
  EXPECT_EQ(bob->receive("bob", 1.0)[0]->content.as_integer(), 2);
}

TEST_F(MqttTransportTest, MalformedAndOversizedFragmentsAreCountedAndDropped) {
  MqttOptions o = options();
  o.max_fragmented_bytes = 3000;
  MqttTransport bob(o);
  bob.register_agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  const std::string topic = "interrap/mallory/to/bob";
  auto fragment = [](const std::string& header, const std::string& seq) {
    return std::vector<std::pair<std::string, std::string>>{
        {"interrap-epoch", "e1"}, {"interrap-seq", seq}, {"interrap-fragment", header}};
  };
  const std::string chunk(1000, 'y');
  struct Case {
    std::string header, seq, rejection;
  };
  const Case malformed[] = {
      {"x", "1", "malformed: fragment header 'x' is not K/N/FIRST on " + topic},
      {"3/2/2", "2", "malformed: fragment header '3/2/2': need 1 <= K <= N, N >= 2, FIRST >= 1 on " + topic},
      {"2/2/3", "9", "malformed: fragment 2/2 has seq 9, not FIRST + K - 1 = 4 on " + topic},
      {"1/2/5", "", "malformed: a fragment without epoch and seq on " + topic},
  };
  std::uint64_t arrived = 0;
  for (const Case& c : malformed) {
    EXPECT_EQ(mallory.publish(topic, chunk, fragment(c.header, c.seq)), 0);
    ASSERT_TRUE(await_arrivals(bob, ++arrived));
    EXPECT_EQ(bob.last_rejection(), c.rejection);
  }
  EXPECT_EQ(bob.mqtt_counters().malformed, 4u);
  // Four fragments of 1,000 bytes: past the 3,000 a message may have at the fourth.
  for (int k = 1; k <= 4; ++k)
    EXPECT_EQ(mallory.publish(topic, chunk, fragment(std::to_string(k) + "/4/10", std::to_string(9 + k))), 0);
  arrived += 4;
  ASSERT_TRUE(await_arrivals(bob, arrived));
  EXPECT_EQ(bob.mqtt_counters().oversized, 1u);
  EXPECT_EQ(bob.last_rejection(), "oversized: fragment 4/4: the message grows past 3000 bytes on " + topic);
  // A message in two fragments that parses: it arrives, once, though its first fragment came twice.
  const std::string text = to_string(numbered(7, "mallory"));
  const std::string half1 = text.substr(0, text.size() / 2), half2 = text.substr(text.size() / 2);
  EXPECT_EQ(mallory.publish(topic, half1, fragment("1/2/20", "20")), 0);
  EXPECT_EQ(mallory.publish(topic, half1, fragment("1/2/20", "20")), 0);
  EXPECT_EQ(mallory.publish(topic, half2, fragment("2/2/20", "21")), 0);
  ASSERT_TRUE(await(bob, "bob", 1));
  const auto got = bob.receive("bob", 1.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->content.as_integer(), 7);
  EXPECT_EQ(bob.mqtt_counters().reassembled, 1u);
  EXPECT_EQ(bob.mqtt_counters().duplicates, 1u);
  // Fragments that join into no message are malformed as a whole message would be.
  EXPECT_EQ(mallory.publish(topic, "(inform :sen", fragment("1/2/30", "30")), 0);
  EXPECT_EQ(mallory.publish(topic, "der", fragment("2/2/30", "31")), 0);
  arrived += 5;
  ASSERT_TRUE(await_arrivals(bob, arrived));
  EXPECT_EQ(bob.mqtt_counters().malformed, 5u);
  EXPECT_EQ(bob.mqtt_counters().reassembled, 2u);
}

TEST_F(MqttTransportTest, ADuplicateCopyIsDroppedOnce) {
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  const std::vector<std::pair<std::string, std::string>> first{{"interrap-epoch", "e1"},
                                                               {"interrap-seq", "1"}};
  const std::vector<std::pair<std::string, std::string>> second{{"interrap-epoch", "e1"},
                                                                {"interrap-seq", "2"}};
  const std::string text = to_string(numbered(1, "mallory"));
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", text, second), 0);
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", text, first), 0);
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", text, second), 0);
  EXPECT_EQ(mallory.publish("interrap/mallory/to/bob", text, first), 0);
  ASSERT_TRUE(await_arrivals(*bob, 4));
  EXPECT_EQ(bob->receive("bob", 1.0).size(), 2u);
  EXPECT_EQ(bob->mqtt_counters().duplicates, 2u);
  EXPECT_EQ(bob->last_rejection(), "duplicate: seq 1 on interrap/mallory/to/bob");
}

TEST_F(MqttTransportTest, NamesThatAreNoTopicLevelAreRefused) {
  MqttTransport t(options());
  try {
    t.register_agent("a/b");
    FAIL() << "a name with '/' was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "agent name \"a/b\" cannot be an MQTT topic level: use 1 to 64 of [A-Za-z0-9_-]");
  }
  EXPECT_FALSE(MqttTransport::valid_agent_name("f+"));
  EXPECT_FALSE(MqttTransport::valid_agent_name("#"));
  EXPECT_FALSE(MqttTransport::valid_agent_name(""));
  EXPECT_TRUE(MqttTransport::valid_agent_name("f_12-b"));
  t.register_agent("alice");
  t.send(numbered(1, "alice", {"b+", "bob"}), 1.0);  // bob has no session on this broker: PUBACK 0x10
  t.send(numbered(2, "carol", {"bob"}), 1.0);        // carol is not hosted here
  t.send(numbered(3, "alice", {}), 1.0);
  ASSERT_TRUE(t.flush(5s));
  EXPECT_EQ(t.counters().sent, 4u);
  EXPECT_EQ(t.counters().undeliverable, 4u);
  std::multiset<std::string> copies;
  for (const Delivery& d : t.undeliverable())
    copies.insert(d->sender + "->" + std::string(d.receiver()));
  EXPECT_EQ(copies, (std::multiset<std::string>{"alice->", "alice->b+", "alice->bob", "carol->bob"}));
}

TEST_F(MqttTransportTest, ACopyToNobodyIsUndeliverable) {
  auto alice = agent("alice");
  alice->send(numbered(1, "alice", {"f3"}), 1.0);  // f3 has a password but never subscribed
  ASSERT_TRUE(alice->flush(5s));
  EXPECT_EQ(alice->counters().undeliverable, 1u);
  ASSERT_EQ(alice->undeliverable().size(), 1u);
  EXPECT_EQ(alice->undeliverable()[0].receiver(), "f3");
}

TEST_F(MqttTransportTest, AnOfflineAgentGetsItsMessagesWhenItComesBack) {
  agent("bob").reset();  // bob's session and subscription stay on the broker
  auto alice = agent("alice");
  for (int i = 0; i < 20; ++i)
    alice->send(numbered(i), 1.0);
  ASSERT_TRUE(alice->flush(5s));
  EXPECT_EQ(alice->counters().undeliverable, 0u);
  auto bob = agent("bob");
  ASSERT_TRUE(await(*bob, "bob", 20));
  const auto got = bob->receive("bob", 2.0);
  ASSERT_EQ(got.size(), 20u);
  for (int i = 0; i < 20; ++i)
    EXPECT_EQ(got[static_cast<std::size_t>(i)]->content.as_integer(), i);
}

// What was queued for an offline agent survives a clean restart of the broker (saved on SIGTERM).
TEST_F(MqttTransportTest, QueuedMessagesSurviveABrokerRestart) {
  agent("bob").reset();
  auto alice = agent("alice");
  for (int i = 0; i < 20; ++i)
    alice->send(numbered(i), 1.0);
  ASSERT_TRUE(alice->flush(5s));
  broker_->stop();
  broker_->start();
  ASSERT_TRUE(alice->wait_until([&] { return alice->connected("alice"); }, 10s));
  auto bob = agent("bob");
  ASSERT_TRUE(await(*bob, "bob", 20));
  const auto got = bob->receive("bob", 2.0);
  ASSERT_EQ(got.size(), 20u);
  for (int i = 0; i < 20; ++i)
    EXPECT_EQ(got[static_cast<std::size_t>(i)]->content.as_integer(), i);
  EXPECT_EQ(alice->mqtt_counters().disconnections, 1u);
  EXPECT_EQ(alice->mqtt_counters().connections, 2u);
}

// ... and a kill -9 once the broker has saved its database (as its one-second autosave does).
TEST_F(MqttTransportTest, QueuedMessagesSurviveABrokerKilledAfterAutosave) {
  agent("bob").reset();
  auto alice = agent("alice");
  for (int i = 0; i < 20; ++i)
    alice->send(numbered(i), 1.0);
  ASSERT_TRUE(alice->flush(5s));
  ASSERT_TRUE(broker_->save_database());  // what the autosave does within a second, now
  broker_->kill();
  broker_->start();
  auto bob = agent("bob");
  ASSERT_TRUE(await(*bob, "bob", 20));
  EXPECT_EQ(bob->receive("bob", 2.0).size(), 20u);
}

// Both agents online; the broker is killed and the sender goes on sending while it is away. Nothing
// sent is lost and nothing arrives twice: libmosquitto keeps what the broker did not acknowledge and
// sends it again on reconnection, and both persistent sessions are found again.
TEST_F(MqttTransportTest, NoMessageLostWhenTheBrokerIsKilledWhileSending) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  for (int i = 0; i < 50; ++i)
    alice->send(numbered(i), 1.0);
  ASSERT_TRUE(await(*bob, "bob", 50));
  ASSERT_TRUE(broker_->save_database());  // bob's subscription is in the broker's database
  broker_->kill();
  ASSERT_TRUE(alice->wait_until([&] { return !alice->connected("alice") && !bob->connected("bob"); }, 10s));
  for (int i = 50; i < 100; ++i)
    alice->send(numbered(i), 2.0);
  EXPECT_EQ(alice->mqtt_counters().unacknowledged, 50u);
  broker_->start();
  ASSERT_TRUE(await(*bob, "bob", 100, 20s)) << bob->ready("bob") << " of 100";
  ASSERT_TRUE(alice->flush(5s));
  const auto got = bob->receive("bob", 3.0);
  ASSERT_EQ(got.size(), 100u);
  std::set<std::int64_t> numbers;
  for (const auto& d : got)
    numbers.insert(d->content.as_integer());
  EXPECT_EQ(numbers.size(), 100u);
  EXPECT_EQ(*numbers.begin(), 0);
  EXPECT_EQ(*numbers.rbegin(), 99);
  EXPECT_EQ(alice->mqtt_counters().acknowledged, 100u);
  EXPECT_EQ(alice->counters().dropped, 0u);
  EXPECT_EQ(alice->counters().undeliverable, 0u);
  EXPECT_GE(bob->mqtt_counters().connections, 2u);
}

// An agent shut down while the broker is away does not hang: libmosquitto's reconnecting thread ends.
TEST_F(MqttTransportTest, ShutsDownWhileTheBrokerIsAway) {
  auto alice = agent("alice");
  broker_->kill();
  ASSERT_TRUE(alice->wait_until([&] { return !alice->connected("alice"); }, 10s));
  alice->send(numbered(1), 1.0);
  const auto start = std::chrono::steady_clock::now();
  alice.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
}

// Copies ahead of one that never comes (here seq 1) are all delivered, and the memory of what was seen
// stays bounded: past the window of 1,024 the gap is given up, and old numbers count as duplicates.
TEST_F(MqttTransportTest, AGapInSequenceNumbersIsGivenUpAfterTheWindow) {
  auto bob = agent("bob");
  RawClient mallory(broker_->port(), "mallory", kPasswords.at("mallory"));
  const std::string text = to_string(numbered(1, "mallory"));
  constexpr int kAhead = 1100;
  for (int seq = 2; seq <= kAhead + 1; ++seq)
    ASSERT_EQ(mallory.publish("interrap/mallory/to/bob", text,
                              {{"interrap-epoch", "e1"}, {"interrap-seq", std::to_string(seq)}}),
              0);
  ASSERT_TRUE(await(*bob, "bob", kAhead));
  EXPECT_EQ(
      mallory.publish("interrap/mallory/to/bob", text, {{"interrap-epoch", "e1"}, {"interrap-seq", "1"}}), 0);
  ASSERT_TRUE(await_arrivals(*bob, kAhead + 1));
  EXPECT_EQ(bob->receive("bob", 1.0).size(), static_cast<std::size_t>(kAhead));
  EXPECT_EQ(bob->mqtt_counters().duplicates, 1u);
}

// The contract net over the broker, one transport per agent as in one process per agent: the order is
// awarded to the cheapest bidder and reported done.
TEST_F(MqttTransportTest, ContractNetAllocatesAnOrderOverTheBroker) {
  auto manager_transport = agent("dispatcher");
  ContractNetManager manager("dispatcher", *manager_transport, ManagerPolicy{.bidding_time = 1.0});
  std::vector<std::unique_ptr<MqttTransport>> transports;
  std::vector<std::unique_ptr<ContractNetContractor>> contractors;
  const std::map<std::string, double> costs{{"f1", 30.0}, {"f2", 10.0}, {"f3", 20.0}};
  for (const auto& [name, bid] : costs) {
    transports.push_back(agent(name));
    const double cost = bid;  // clang before 16 does not capture structured bindings
    contractors.push_back(std::make_unique<ContractNetContractor>(
        name, *transports.back(), [cost](const CallForProposals&) -> std::optional<double> { return cost; }));
    manager.add_contractor(name);
  }
  double now = 0.0;
  ASSERT_TRUE(manager.announce("o1", kb::Term::symbol("order_1"), now));
  // Step everyone with a small clock until the award is out, waiting for the broker between steps.
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  const TaskRecord* task = manager.task("o1");
  while (task->state != TaskState::awarded && std::chrono::steady_clock::now() < deadline) {
    now += 0.1;
    std::this_thread::sleep_for(20ms);
    for (auto& c : contractors)
      c->update(now);
    manager.update(now);
  }
  ASSERT_EQ(task->state, TaskState::awarded);
  ASSERT_NE(task->current_award(), nullptr);
  EXPECT_EQ(task->current_award()->contractor, "f2");
  ContractNetContractor& f2 = *contractors[1];
  ASSERT_TRUE(transports[1]->wait_until([&] { return transports[1]->ready("f2") > 0; }, 10s));
  f2.update(now);
  ASSERT_TRUE(f2.holds("o1"));
  ASSERT_TRUE(f2.report_done("o1", now));
  while (task->state != TaskState::done && std::chrono::steady_clock::now() < deadline) {
    now += 0.1;
    std::this_thread::sleep_for(20ms);
    manager.update(now);
  }
  EXPECT_EQ(task->state, TaskState::done);
  EXPECT_EQ(manager_transport->mqtt_counters().malformed, 0u);
}

}  // namespace
}  // namespace interrap::cooperation
