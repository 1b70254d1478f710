// InProcessTransport: delivery order, latency, jitter, reordering and loss by statistics over fixed
// seeds, undeliverable copies, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "cooperation/transport.h"

namespace interrap::cooperation {
namespace {

Message numbered(int n, std::vector<std::string> receivers = {"b"}) {
  Message m;
  m.performative = Performative::inform;
  m.sender = "a";
  m.receivers = std::move(receivers);
  m.conversation_id = std::to_string(n);
  m.content = kb::Term::integer(n);
  return m;
}

int number(const Delivery& d) {
  return static_cast<int>(d->content.as_integer());
}

TEST(TransportTest, ZeroLatencyDeliversAtOnceInSendOrder) {
  InProcessTransport t;
  t.register_agent("a");
  t.register_agent("b");
  for (int i = 0; i < 5; ++i)
    t.send(numbered(i), 1.0);
  EXPECT_TRUE(t.receive("b", 0.5).empty());  // not sent yet at 0.5: due at 1.0
  auto got = t.receive("b", 1.0);
  ASSERT_EQ(got.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(number(got[static_cast<std::size_t>(i)]), i);
    EXPECT_EQ(got[static_cast<std::size_t>(i)].receiver(), "b");
    EXPECT_EQ(got[static_cast<std::size_t>(i)].sent_at, 1.0);
  }
  EXPECT_TRUE(t.receive("b", 2.0).empty());
  EXPECT_TRUE(t.receive("a", 2.0).empty());
  const TransportCounters c = t.counters();
  EXPECT_EQ(c.sends, 5u);
  EXPECT_EQ(c.sent, 5u);
  EXPECT_EQ(c.delivered, 5u);
  EXPECT_EQ(c.in_flight(), 0u);
}

TEST(TransportTest, LatencyHoldsMessagesUntilDue) {
  InProcessTransport t({.latency = 0.5});
  t.register_agent("b");
  t.send(numbered(1), 0.0);
  t.send(numbered(2), 0.25);
  EXPECT_TRUE(t.receive("b", 0.49).empty());
  EXPECT_EQ(t.pending("b"), 2u);
  auto first = t.receive("b", 0.5);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(number(first[0]), 1);
  EXPECT_DOUBLE_EQ(first[0].delivered_at, 0.5);
  auto second = t.receive("b", 10.0);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_DOUBLE_EQ(second[0].delivered_at, 0.75);
  EXPECT_EQ(t.counters().in_flight(), 0u);
}

TEST(TransportTest, BroadcastSharesOneMessageAmongItsCopies) {
  InProcessTransport t;
  for (const char* n : {"b", "c", "d"})
    t.register_agent(n);
  t.send(numbered(7, {"b", "c", "d"}), 0.0);
  auto b = t.receive("b", 0.0);
  auto c = t.receive("c", 0.0);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(b[0].message.get(), c[0].message.get());
  EXPECT_EQ(t.counters().sends, 1u);
  EXPECT_EQ(t.counters().sent, 3u);
  EXPECT_EQ(t.counters().delivered, 2u);
  EXPECT_EQ(t.counters().in_flight(), 1u);
}

TEST(TransportTest, UnknownReceiversAreCountedAndKeptNeverLost) {
  InProcessTransport t;
  t.register_agent("b");
  t.send(numbered(1, {"b", "ghost"}), 2.0);
  t.send(numbered(2, {}), 3.0);
  EXPECT_EQ(t.counters().sent, 3u);
  EXPECT_EQ(t.counters().undeliverable, 2u);
  ASSERT_EQ(t.undeliverable().size(), 2u);
  EXPECT_EQ(t.undeliverable()[0].receiver(), "ghost");
  EXPECT_EQ(number(t.undeliverable()[0]), 1);
  EXPECT_EQ(t.undeliverable()[1].receiver(), "");
  EXPECT_EQ(t.undeliverable()[1].sent_at, 3.0);
  EXPECT_EQ(t.receive("b", 2.0).size(), 1u);
  EXPECT_TRUE(t.receive("ghost", 2.0).empty());
}

TEST(TransportTest, UnregisteringTurnsInFlightCopiesUndeliverable) {
  InProcessTransport t({.latency = 1.0});
  t.register_agent("b");
  t.send(numbered(1), 0.0);
  t.send(numbered(2), 0.5);
  t.unregister_agent("b");
  EXPECT_FALSE(t.is_registered("b"));
  EXPECT_EQ(t.counters().undeliverable, 2u);
  EXPECT_EQ(number(t.undeliverable()[0]), 1);
  EXPECT_EQ(number(t.undeliverable()[1]), 2);
  t.send(numbered(3), 1.0);
  EXPECT_EQ(t.counters().undeliverable, 3u);
  EXPECT_EQ(t.counters().in_flight(), 0u);
}

TEST(TransportTest, RejectsOptionsOutOfRangeNamingTheField) {
  const auto message = [](InProcessOptions o) {
    try {
      InProcessTransport t(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message({.latency = -1.0}),
            "InProcessOptions.latency must be a finite number of seconds >= 0, got -1.000000");
  EXPECT_EQ(message({.jitter = NAN}).rfind("InProcessOptions.jitter must be", 0), 0u);
  EXPECT_EQ(message({.drop_probability = 1.5}),
            "InProcessOptions.drop_probability must be a probability in [0, 1], got 1.500000");
  EXPECT_EQ(message({.reorder_probability = -0.1}).rfind("InProcessOptions.reorder_probability", 0), 0u);
  EXPECT_EQ(message({.reorder_delay = INFINITY}).rfind("InProcessOptions.reorder_delay", 0), 0u);
  EXPECT_EQ(message({}), "");
}

// Sends n numbered messages one per 0.01 s and reads them all at the end.
std::vector<Delivery> send_stream(InProcessTransport& t, int n) {
  t.register_agent("b");
  for (int i = 0; i < n; ++i)
    t.send(numbered(i), 0.01 * i);
  return t.receive("b", 1e9);
}

TEST(TransportTest, DropRateMatchesItsProbability) {
  InProcessTransport t({.drop_probability = 0.1, .seed = 42});
  const auto got = send_stream(t, 20000);
  const double rate = static_cast<double>(t.counters().dropped) / 20000.0;
  EXPECT_NEAR(rate, 0.1, 0.01);
  EXPECT_EQ(got.size() + t.counters().dropped, 20000u);
  EXPECT_EQ(t.counters().in_flight(), 0u);
  // Without reordering the survivors keep their order.
  for (std::size_t i = 1; i < got.size(); ++i)
    ASSERT_LT(number(got[i - 1]), number(got[i]));
}

TEST(TransportTest, JitterSpreadsLatencyUniformly) {
  InProcessTransport t({.latency = 0.2, .jitter = 0.1, .seed = 7});
  const auto got = send_stream(t, 20000);
  ASSERT_EQ(got.size(), 20000u);
  double sum = 0, lo = 1e9, hi = -1e9;
  for (const auto& d : got) {
    const double delay = d.delivered_at - d.sent_at;
    sum += delay;
    lo = std::min(lo, delay);
    hi = std::max(hi, delay);
  }
  EXPECT_NEAR(sum / 20000.0, 0.25, 0.002);
  EXPECT_GE(lo, 0.2);
  EXPECT_LT(hi, 0.3 + 1e-12);
  // Delivery follows the due time, so jitter larger than the send interval reorders.
  std::size_t inversions = 0;
  for (std::size_t i = 1; i < got.size(); ++i) {
    ASSERT_LE(got[i - 1].delivered_at, got[i].delivered_at);
    if (number(got[i - 1]) > number(got[i])) ++inversions;
  }
  EXPECT_GT(inversions, 1000u);
}

TEST(TransportTest, ReorderingHoldsBackTheGivenShare) {
  InProcessTransport t({.reorder_probability = 0.2, .reorder_delay = 0.05, .seed = 3});
  const auto got = send_stream(t, 20000);
  ASSERT_EQ(got.size(), 20000u);
  std::size_t held = 0, inversions = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (got[i].delivered_at - got[i].sent_at > 0.04) ++held;
    if (i > 0 && number(got[i - 1]) > number(got[i])) ++inversions;
  }
  EXPECT_NEAR(static_cast<double>(held) / 20000.0, 0.2, 0.015);
  // A held-back copy is overtaken by the 5 sent after it: each held copy makes one descent in the order.
  EXPECT_GT(inversions, 2000u);
  EXPECT_LE(inversions, held);
}

TEST(TransportTest, SameSeedSameDeliveriesOtherSeedOthers) {
  const InProcessOptions options{
      .latency = 0.1, .jitter = 0.3, .drop_probability = 0.1, .reorder_probability = 0.1, .seed = 99};
  const auto run = [&](std::uint64_t seed) {
    InProcessOptions o = options;
    o.seed = seed;
    InProcessTransport t(o);
    std::vector<std::pair<int, double>> out;
    for (const auto& d : send_stream(t, 2000))
      out.emplace_back(number(d), d.delivered_at);
    return out;
  };
  EXPECT_EQ(run(99), run(99));
  EXPECT_NE(run(99), run(100));
}

TEST(TransportTest, CountersBalanceUnderLoss) {
  InProcessTransport t({.latency = 0.5, .drop_probability = 0.3, .seed = 5});
  t.register_agent("b");
  t.register_agent("c");
  for (int i = 0; i < 1000; ++i)
    t.send(numbered(i, {"b", "c", "nobody"}), 0.001 * i);
  std::vector<Delivery> sink;
  t.receive_into("b", 0.6, sink);
  const TransportCounters c = t.counters();
  EXPECT_EQ(c.sent, 3000u);
  EXPECT_EQ(c.undeliverable, 1000u);
  EXPECT_EQ(c.delivered, sink.size());
  EXPECT_EQ(c.sent, c.delivered + c.dropped + c.undeliverable + c.in_flight());
  EXPECT_EQ(c.in_flight(), t.pending("b") + t.pending("c"));
}

// One agent's end of a channel of its own (its WIF): what it sends goes to the channel at once, what
// is posted for it is due at once, and only its owner receives.
TEST(MailboxTransportTest, SendsThroughTheChannelAndReceivesWhatWasPosted) {
  std::vector<std::pair<std::string, double>> out;
  MailboxTransport t("f1", [&](const Message& m, double now) { out.emplace_back(to_string(m), now); });
  EXPECT_TRUE(t.is_registered("f1"));
  EXPECT_FALSE(t.is_registered("dock"));
  Message m = numbered(7, {"dock", "f2"});
  m.sender = "f1";
  t.send(m, 2.5);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].first, to_string(m));
  EXPECT_EQ(out[0].second, 2.5);
  EXPECT_EQ(t.counters().sends, 1u);
  EXPECT_EQ(t.counters().sent, 2u);
  EXPECT_EQ(t.counters().in_flight(), 0u);
  t.post(numbered(1, {"f1"}), 3.0);
  t.post(numbered(2, {"f1"}), 3.0);
  EXPECT_TRUE(t.receive("f2", 3.0).empty());
  const std::vector<Delivery> got = t.receive("f1", 3.0);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(number(got[0]), 1);
  EXPECT_EQ(number(got[1]), 2);
  EXPECT_EQ(got[0].receiver(), "f1");
  EXPECT_TRUE(t.receive("f1", 4.0).empty());
}

}  // namespace
}  // namespace interrap::cooperation
