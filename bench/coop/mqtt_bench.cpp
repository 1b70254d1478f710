// MqttTransport through a real mosquitto 2.0 on loopback (docs/distribution.md): messages per second
// one way, and the round-trip latency of a request and its reply, median and 99th percentile.
//
//   build/release/bench/coop/mqtt_bench --benchmark_min_time=2
//
// The program starts its own broker from the shipped configuration (cooperation/mqtt/broker/) on a free
// loopback port, so the figures include the password check, the ACL check on every publish and the
// persistence of the sessions. Two agents, each with its own transport and connection (as one process
// each would have), live in this one process; every copy goes through the broker.
//
// BM_Throughput/batch:N sends N messages from alice to bob with QoS 1 and waits until bob's transport
// has parsed and checked all N: items_per_second is messages per second end to end.
// BM_RoundTrip: alice sends a cfp, bob's thread receives it and replies with a propose, alice waits
// for the reply; counters `median_us` and `p99_us` are over every round trip of the run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include <stdlib.h>

#include "cooperation/mqtt/broker_process.h"
#include "cooperation/mqtt/mqtt_transport.h"

namespace {

using namespace interrap::cooperation;
using namespace std::chrono_literals;
namespace kb = interrap::kb;

BrokerProcess* broker = nullptr;

std::unique_ptr<MqttTransport> agent(const std::string& name) {
  MqttOptions options;
  options.port = broker->port();
  options.password = [](std::string_view a) { return std::string(a) + "-bench"; };
  auto t = std::make_unique<MqttTransport>(options);
  t->register_agent(name);
  return t;
}

// A call for proposals as the FORKS dock sends it, about 150 bytes of text.
Message cfp(int n) {
  Message m;
  m.performative = Performative::cfp;
  m.sender = "alice";
  m.receivers = {"bob"};
  m.conversation_id = "o" + std::to_string(n) + "#1";
  m.reply_with = m.conversation_id + "/cfp";
  m.reply_by = 12.5;
  m.content = kb::Term::compound(
      "task", {kb::Term::string("o" + std::to_string(n)),
               kb::Term::compound("order", {kb::Term::integer(n), kb::Term::symbol("shelf_3"),
                                            kb::Term::symbol("dock_2")})});
  return m;
}

void BM_Throughput(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  auto alice = agent("alice");
  auto bob = agent("bob");
  std::vector<Message> messages;
  for (int i = 0; i < batch; ++i)
    messages.push_back(cfp(i));
  std::vector<Delivery> out;
  for (auto _ : state) {
    for (const Message& m : messages)
      alice->send(m, 1.0);
    if (!bob->wait_until([&] { return bob->ready("bob") >= static_cast<std::size_t>(batch); }, 30s)) {
      state.SkipWithError("messages did not arrive within 30 s");
      break;
    }
    out.clear();
    bob->receive_into("bob", 1.0, out);
    benchmark::DoNotOptimize(out.data());
  }
  alice->flush(10s);
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["duplicates"] = static_cast<double>(bob->mqtt_counters().duplicates);
  state.counters["refused"] = static_cast<double>(alice->mqtt_counters().refused);
}
BENCHMARK(BM_Throughput)->ArgName("batch")->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RoundTrip(benchmark::State& state) {
  auto alice = agent("alice");
  auto bob = agent("bob");
  // bob answers in his own thread, as his own process would.
  std::atomic<bool> stop{false};
  std::thread responder([&] {
    std::vector<Delivery> in;
    while (!stop.load()) {
      if (!bob->wait_until([&] { return bob->ready("bob") > 0 || stop.load(); }, 100ms)) continue;
      in.clear();
      bob->receive_into("bob", 1.0, in);
      for (const Delivery& d : in)
        bob->send(make_reply(*d, Performative::propose, "bob", kb::Term::real(17.5)), 1.0);
    }
  });
  std::vector<double> microseconds;
  std::vector<Delivery> replies;
  int n = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    alice->send(cfp(n++), 1.0);
    if (!alice->wait_until([&] { return alice->ready("alice") > 0; }, 10s)) {
      state.SkipWithError("no reply within 10 s");
      break;
    }
    replies.clear();
    alice->receive_into("alice", 1.0, replies);
    microseconds.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count());
  }
  stop = true;
  responder.join();
  if (microseconds.empty()) return;
  std::sort(microseconds.begin(), microseconds.end());
  state.counters["median_us"] = microseconds[microseconds.size() / 2];
  state.counters["p99_us"] = microseconds[std::min(microseconds.size() - 1, microseconds.size() * 99 / 100)];
  state.counters["round_trips"] = static_cast<double>(microseconds.size());
}
BENCHMARK(BM_RoundTrip)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  char pattern[] = "/tmp/interrap-mqtt-bench-XXXXXX";
  if (::mkdtemp(pattern) == nullptr) return 1;
  const std::filesystem::path source(INTERRAP_SOURCE_DIR);
  BrokerProcessOptions options;
  options.config_template = source / "cooperation/mqtt/broker/mosquitto.conf";
  options.acl = source / "cooperation/mqtt/broker/acl";
  options.work_dir = pattern;
  options.users = {{"alice", "alice-bench"}, {"bob", "bob-bench"}};
  int status = 0;
  try {
    BrokerProcess process(options);
    process.start();
    broker = &process;
    benchmark::RunSpecifiedBenchmarks();
    broker = nullptr;
  } catch (const BrokerError& e) {
    std::fprintf(stderr, "mqtt_bench: %s\n", e.what());
    status = 1;
  }
  std::error_code ec;
  std::filesystem::remove_all(pattern, ec);
  benchmark::Shutdown();
  return status;
}
