// The soak run (issue 8; docs/reliability.md, "Soak run"): 10,000 simulated seconds of crowded.yaml in
// each world with faults on (a forklift crashes at 200 s, 10% of the messages are lost; KHEPERA also a
// dead and a noisy IR sensor), with a stream of orders that keeps the fleet busy until 7,000 s; then it
// idles. Checks the invariants of fault_invariants_test and that memory stays flat: the heap in use
// (mallinfo2) and the resident set (VmRSS) at the end against after a warm-up of kWarmUpSeconds, the
// heap while idle, and that nothing is interned while idle. It reports what is left of growth with
// work: per order in the second half of the stream.
//
// The agents step on two threads (the synchronous step, RunOptions::agent_threads).
//
// Not in the default run: ctest label `soak` (ctest -L soak; the default invocations use -LE soak).
#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "domains/faults.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/term.h"
#include "tests/address_sanitizer.h"
#include "tests/reliability/box_count.h"

#if INTERRAP_UNDER_ASAN
// The sanitizer runtime's count of the bytes its allocator has handed out and not taken back (GCC
// ships no header for it; sanitizer/allocator_interface.h declares the same function for clang).
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
#endif

namespace interrap {
namespace {

constexpr double kSoakSeconds = 10000.0;
/// Memory is first measured here: the fleet has planned, compiled and run patterns, the contract net
/// has had its first rounds, every buffer has reached its working size.
constexpr double kWarmUpSeconds = 1000.0;
/// An order every this many seconds until kLastOrderSeconds (see soak_scenario): as many as the fleet
/// with its faults gets through, so that orders do not pile up. (At one every 20 s, they did: most of
/// the 350 were still waiting at the end, and the fleet never idled.)
constexpr double kOrderInterval = 60.0;
/// No order is released after this: every order has ended (done, or failed after its contracts) by
/// kIdleSeconds but those whose goods never come back, and from there to the end the fleet idles with
/// its faults on, so what memory does then shows growth with time apart from growth with work.
constexpr double kLastOrderSeconds = 7000.0;
constexpr double kIdleSeconds = 9000.0;
/// The largest growth of the heap in use from the warm-up to the end that counts as flat.
constexpr double kMaxHeapGrowthBytes = 4.0 * 1024 * 1024;
/// The same for the resident set (which also holds freed pages malloc has not returned).
constexpr double kMaxRssGrowthBytes = 8.0 * 1024 * 1024;
/// Memory is measured a second time half way, to tell growth that goes on from a late plateau.
constexpr double kMidSeconds = 5500.0;
/// The most the heap may grow while the fleet idles (kIdleSeconds to the end): none, but for malloc's
/// bookkeeping.
constexpr double kMaxIdleHeapGrowthBytes = 64.0 * 1024;
/// The most it may grow from kMidSeconds to the end, while the fleet does the second half of the
/// orders: by then every buffer has reached its size, and what is made and dropped with each order
/// (compound terms, task records) is collected or forgotten, so this is growth with work.
constexpr double kMaxSecondHalfHeapGrowthBytes = 128.0 * 1024;
/// The compound terms held from kMidSeconds to the end, each counted right after a collection: what the
/// agents hold then (their plans, messages, facts) is no more than what they held half way, and a
/// leaked reference (kb/term.h) would add up with the orders. At commit time the counts fell (grid
/// 2,097 -> 2,072 uncollected, KHEPERA 1,964 -> 1,439); the margin is what a busier moment holds.
constexpr std::size_t kMaxSecondHalfHeldGrowth = 256;
/// What the interned tables may grow by from kMidSeconds to the end: freed slots and argument storage
/// are reused, so only new high-water marks add (+8.9 KiB in the grid, +9.1 KiB on KHEPERA at commit
/// time, 0.4 KiB per order).
constexpr double kMaxSecondHalfTableGrowthBytes = 32.0 * 1024;
/// The threads the agents' cycles run on.
constexpr unsigned kSteppingThreads = 2;
/// Invariant bounds, as in fault_invariants_test.
constexpr double kMaxGridPushingSeconds = 6.0;
constexpr double kMaxKheperaPushingSeconds = 15.0;

const domains::ForksPlanLibrary& plans() {
  static const domains::ForksPlanLibrary library = [] {
    kb::Diagnostics d;
    auto p = domains::ForksPlanLibrary::load(d);
    EXPECT_TRUE(p) << d.format();
    return std::move(*p);
  }();
  return library;
}

// crowded.yaml for 10,000 s: t2 does not leave, and its orders are replaced by round trips that keep
// the stock where it was: an order every kOrderInterval seconds, each box taken from a truck brought
// back to it by a later order and each box loaded onto t2 unloaded again.
domains::Scenario soak_scenario() {
  kb::Diagnostics d;
  auto s =
      domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml", d);
  EXPECT_TRUE(s) << d.format();
  if (!s) return {};
  s->name = "crowded dock, soak";
  s->time_limit = kSoakSeconds;
  for (auto& t : s->trucks)
    t.leaves_at.reset();
  using Kind = domains::Order::Kind;
  struct Trip {
    const char* truck;
    const char* goods;
    Kind first;
  };
  static const Trip trips[] = {{"t1", "pears", Kind::unload}, {"t3", "flour", Kind::unload},
                               {"t2", "apples", Kind::load},  {"t1", "plums", Kind::unload},
                               {"t3", "sugar", Kind::unload}, {"t2", "rice", Kind::load}};
  s->orders.clear();
  int n = 0;
  for (double t = 0.0; t + 2 * kOrderInterval <= kLastOrderSeconds; t += 2 * kOrderInterval) {
    const Trip& trip = trips[static_cast<std::size_t>(n / 2) % std::size(trips)];
    for (int half = 0; half < 2; ++half) {
      domains::Order o;
      o.id = "o" + std::to_string(++n);
      o.kind = half == 0 ? trip.first : (trip.first == Kind::load ? Kind::unload : Kind::load);
      o.truck = trip.truck;
      o.goods = trip.goods;
      o.release = t + half * kOrderInterval;
      s->orders.push_back(o);
    }
  }
  return *s;
}

struct Memory {
  double heap = 0;  // bytes malloc has handed out and not got back
  double rss = 0;   // resident set, bytes
};

Memory memory_now() {
  Memory m;
#if INTERRAP_UNDER_ASAN
  // AddressSanitizer's allocator replaces malloc's, so mallinfo2 reads 0: ask it for the bytes in use.
  m.heap = static_cast<double>(__sanitizer_get_current_allocated_bytes());
#else
  const struct mallinfo2 info = mallinfo2();
  m.heap = static_cast<double>(info.uordblks + info.hblkhd);
#endif
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss = std::stod(line.substr(6)) * 1024.0;
  }
  return m;
}

struct SoakResult {
  domains::RunSummary summary;
  domains::StepSnapshot last;
  Memory warm, mid, idle, end;
  kb::InternedCounts interned_warm, interned_mid, interned_idle, interned_end;
  std::size_t held_mid = 0, held_end = 0;  // compound terms alive right after a collection
  double wall_seconds = 0;
  std::size_t patterns_warm = 0, patterns_mid = 0,
              patterns_end = 0;  // pattern slots in the agents' own libraries, summed
  bool mid_taken = false, idle_taken = false;
  std::string grown;      // the functors of the compound terms interned after the warm-up, most first
  std::string new_texts;  // the texts interned after kMidSeconds, the first ones
};

// The first `n` texts interned after the first `from`, quoted.
std::string texts_since(std::size_t from, std::size_t n) {
  std::string out;
  const std::vector<std::string_view> texts = kb::interned_texts(from);
  for (std::size_t i = 0; i < texts.size() && i < n; ++i)
    out += (i ? ", \"" : "\"") + std::string(texts[i]) + "\"";
  return out;
}

// "name/arity count, ..." of the compound terms interned after the first `from`, the six most common.
std::string grown_functors(std::size_t from) {
  std::map<std::string, std::size_t> count;
  for (const kb::Term& t : kb::interned_compounds(from))
    ++count[kb::to_string(kb::PredicateKey{t.functor(), t.arity()})];
  std::vector<std::pair<std::size_t, std::string>> most;
  for (const auto& [name, n] : count)
    most.emplace_back(n, name);
  std::sort(most.begin(), most.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out;
  for (std::size_t i = 0; i < most.size() && i < 6; ++i)
    out += (i ? ", " : "") + most[i].second + " " + std::to_string(most[i].first);
  return out;
}

std::size_t library_patterns(const std::vector<domains::AgentContext*>& agents) {
  std::size_t n = 0;
  for (const domains::AgentContext* a : agents)
    n += a->library.size();
  return n;
}

SoakResult soak(domains::WorldKind world, const std::vector<std::string>& fault_specs) {
  const domains::Scenario s = soak_scenario();
  kb::Diagnostics d;
  reactor::PatternLibrary library;
  EXPECT_TRUE(domains::load_forklift_library(world, library, d, true)) << d.format();
  domains::RunOptions options;
  options.world = world;
  options.seed = 1;
  // The dock stays open to the end: the fleet idles once the orders have ended (the orders no fleet
  // could do are refused at their release and no longer keep the run going).
  options.until_time_limit = true;
  // The agents step on two threads (the synchronous step, RunOptions::agent_threads): what a fleet on a
  // multi-core host runs, and what must stay flat with terms made and dropped on several threads.
  options.agent_threads = kSteppingThreads;
  for (const auto& spec : fault_specs) {
    std::string error;
    auto f = domains::parse_fault_option(spec, s, error);
    EXPECT_TRUE(f) << error;
    if (f) options.faults.push_back(*f);
  }
  // The agents' contexts, to count the patterns their PBCs add to their libraries.
  std::vector<domains::AgentContext*> agents;
  options.layers = [&agents,
                    planning = domains::forks_cooperative_layers(plans())](domains::AgentContext& c) {
    agents.push_back(&c);
    return planning(c);
  };
  options.allocation = domains::contract_net_allocation();
  SoakResult r;
  bool warm = false;
  options.observer = [&r, &warm, &agents](const domains::StepSnapshot& snapshot) {
    if (!warm && snapshot.time >= kWarmUpSeconds) {
      warm = true;
      r.warm = memory_now();
      r.interned_warm = kb::interned_counts();
      r.patterns_warm = library_patterns(agents);
    }
    if (!r.mid_taken && snapshot.time >= kMidSeconds) {
      r.mid_taken = true;
      r.mid = memory_now();
      r.interned_mid = kb::interned_counts();
      kb::collect_compounds();  // changes nothing the agents do (collect_run_test)
      r.held_mid = kb::interned_counts().compounds;
      r.patterns_mid = library_patterns(agents);
    }
    if (!r.idle_taken && snapshot.time >= kIdleSeconds) {
      r.idle_taken = true;
      r.idle = memory_now();
      r.interned_idle = kb::interned_counts();
    }
    if (snapshot.time + 1e-9 >= kSoakSeconds - 1.0) r.last = snapshot;
  };
  const auto started = std::chrono::steady_clock::now();
  domains::Simulation simulation(s, library, options);
  while (simulation.step()) {
  }
  r.end = memory_now();
  r.interned_end = kb::interned_counts();
  kb::collect_compounds();
  r.held_end = kb::interned_counts().compounds;
  r.grown = grown_functors(r.interned_warm.made);
  r.new_texts = texts_since(r.interned_mid.texts, 40);
  r.patterns_end = library_patterns(agents);
  r.summary = simulation.summary();
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return r;
}

void check(const SoakResult& r, double max_pushing, const std::string& label) {
  const domains::RunSummary& summary = r.summary;
  EXPECT_GE(summary.sim_seconds, kSoakSeconds - 1.0) << label;
  EXPECT_EQ(summary.orders_done + summary.orders_failed, summary.orders_total) << label;
  for (const auto& o : summary.orders) {
    if (o.state == domains::OrderState::failed) {
      EXPECT_FALSE(o.reason.empty()) << label << ": " << o.id;
    }
    if (o.state == domains::OrderState::done && o.finished > 200.0) {
      EXPECT_NE(o.forklift, "f3") << label;
    }
  }
  EXPECT_EQ(summary.crashed, std::vector<std::string>{"f3"}) << label;
  const domains::Scenario scenario = soak_scenario();
  EXPECT_EQ(testing::boxes_in(r.last), testing::initial_boxes(scenario))
      << label << ": a box was lost or made twice";
  for (const auto& robot : summary.robot_collisions)
    EXPECT_LE(robot.max_pushing_seconds, max_pushing) << label << ": " << robot.id;

  const double heap_growth = r.end.heap - r.warm.heap;
  const double rss_growth = r.end.rss - r.warm.rss;
  const double idle_growth = r.end.heap - r.idle.heap;
  std::size_t later_orders = 0;  // released after the warm-up
  std::size_t second_half = 0;   // released from kMidSeconds
  for (const auto& o : scenario.orders) {
    later_orders += o.release >= kWarmUpSeconds ? 1 : 0;
    second_half += o.release >= kMidSeconds ? 1 : 0;
  }
  const double per_second_half_order = 1.0 / static_cast<double>(std::max<std::size_t>(second_half, 1));
  std::printf(
      "%s: %.0f s simulated in %.1f s wall; %zu of %zu orders done; heap in use %.1f MiB after %.0f s, "
      "%.1f MiB after %.0f s, %.1f MiB after %.0f s (idle from there), %.1f MiB at the end (%+.2f MiB; "
      "%.1f KiB per order released after the warm-up; %+.1f KiB while idle); RSS %.1f, %.1f, %.1f MiB "
      "(%+.2f MiB)\n",
      label.c_str(), summary.sim_seconds, r.wall_seconds, summary.orders_done, summary.orders_total,
      r.warm.heap / 1048576.0, kWarmUpSeconds, r.mid.heap / 1048576.0, kMidSeconds, r.idle.heap / 1048576.0,
      kIdleSeconds, r.end.heap / 1048576.0, heap_growth / 1048576.0,
      (r.idle.heap - r.warm.heap) / 1024.0 / static_cast<double>(std::max<std::size_t>(later_orders, 1)),
      idle_growth / 1024.0, r.warm.rss / 1048576.0, r.mid.rss / 1048576.0, r.end.rss / 1048576.0,
      rss_growth / 1048576.0);
  // The patterns of ended plans are retired and their slots reused (PatternLibrary::retire): the
  // libraries hold the plans that run at once, a few more slots at a busier moment at most.
  std::printf(
      "%s: pattern slots in the agents' libraries: %zu after the warm-up, %zu after %.0f s, %zu at the end\n",
      label.c_str(), r.patterns_warm, r.patterns_mid, kMidSeconds, r.patterns_end);
  // Texts live as long as the process; compound terms until a collection finds nothing holds them.
  std::printf(
      "%s: interned texts %zu -> %zu; compound terms alive %zu -> %zu -> %zu (after %.0f s, %.0f s, at the "
      "end), %llu made after the warm-up; the tables take %.1f -> %.1f -> %.1f KiB; %llu collections freed "
      "%llu terms in %.1f ms\n",
      label.c_str(), r.interned_warm.texts, r.interned_end.texts, r.interned_warm.compounds,
      r.interned_mid.compounds, r.interned_end.compounds, kWarmUpSeconds, kMidSeconds,
      static_cast<unsigned long long>(r.interned_end.made - r.interned_warm.made),
      static_cast<double>(r.interned_warm.bytes) / 1024.0, static_cast<double>(r.interned_mid.bytes) / 1024.0,
      static_cast<double>(r.interned_end.bytes) / 1024.0,
      static_cast<unsigned long long>(summary.term_collections),
      static_cast<unsigned long long>(summary.terms_freed), summary.term_collection_seconds * 1000.0);
  // The second half of the order stream, when the buffers have long reached their working size: the
  // growth per order then is the growth with work that is left.
  std::printf(
      "%s: from %.0f s to %.0f s, per order released: heap %+.2f KiB, %.1f compound terms made and %+.1f "
      "alive, %.1f texts made, the interned tables %+.2f KiB\n",
      label.c_str(), kMidSeconds, kIdleSeconds, (r.idle.heap - r.mid.heap) / 1024.0 * per_second_half_order,
      static_cast<double>(r.interned_idle.made - r.interned_mid.made) * per_second_half_order,
      (static_cast<double>(r.interned_idle.compounds) - static_cast<double>(r.interned_mid.compounds)) *
          per_second_half_order,
      static_cast<double>(r.interned_idle.texts - r.interned_mid.texts) * per_second_half_order,
      (static_cast<double>(r.interned_idle.bytes) - static_cast<double>(r.interned_mid.bytes)) / 1024.0 *
          per_second_half_order);
  std::printf("%s: new compound terms by functor: %s\n", label.c_str(), r.grown.c_str());
  std::printf("%s: texts interned after %.0f s, the first: %s\n", label.c_str(), kMidSeconds,
              r.new_texts.c_str());
  // The slots grow to what the busiest moment needs (several plans of an agent at once), then stay.
  EXPECT_LT(r.patterns_end, r.patterns_mid + r.patterns_mid / 8) << label << ": the libraries grew";
  EXPECT_LT(heap_growth, kMaxHeapGrowthBytes) << label << ": the heap grew after the warm-up";
  EXPECT_LT(idle_growth, kMaxIdleHeapGrowthBytes) << label << ": the heap grew while the fleet idled";
  EXPECT_LT(r.end.heap - r.mid.heap, kMaxSecondHalfHeapGrowthBytes)
      << label << ": the heap grew with the orders of the second half";
  // Flat from kMidSeconds to the end: the terms held and what the tables take.
  std::printf("%s: compound terms held right after a collection: %zu after %.0f s, %zu at the end\n",
              label.c_str(), r.held_mid, kMidSeconds, r.held_end);
  EXPECT_LE(r.held_end, r.held_mid + kMaxSecondHalfHeldGrowth) << label << ": more compound terms held";
  EXPECT_LT(static_cast<double>(r.interned_end.bytes) - static_cast<double>(r.interned_mid.bytes),
            kMaxSecondHalfTableGrowthBytes)
      << label << ": the interned tables grew in the second half";
  // Idle, nothing new is made: no term, no name.
  EXPECT_EQ(r.interned_end.made, r.interned_idle.made)
      << label << ": compound terms interned while the fleet idled: " << grown_functors(r.interned_idle.made);
  EXPECT_EQ(r.interned_end.texts, r.interned_idle.texts) << label << ": texts interned while the fleet idled";
  // Every order has ended before the fleet idles, but those still waiting for their goods at the end.
  for (const auto& o : summary.orders) {
    if (o.finished >= kIdleSeconds && o.finished < summary.sim_seconds - 1.0) {
      ADD_FAILURE() << label << ": " << o.id << " ended at " << o.finished
                    << " s, while the fleet should idle";
    }
  }
  // Under AddressSanitizer freed blocks wait in its quarantine (256 MiB by default) and stay resident,
  // so only the heap in use says whether memory is flat.
  if (!INTERRAP_UNDER_ASAN) {
    EXPECT_LT(rss_growth, kMaxRssGrowthBytes) << label << ": the resident set grew after the warm-up";
  }
}

TEST(Soak, CrowdedGridTenThousandSecondsWithFaults) {
  const SoakResult r = soak(domains::WorldKind::grid, {"crash:f3@200", "drop:0.1"});
  check(r, kMaxGridPushingSeconds, "grid");
}

TEST(Soak, CrowdedKheperaTenThousandSecondsWithFaults) {
  const SoakResult r = soak(domains::WorldKind::khepera,
                            {"crash:f3@200", "drop:0.1", "sensor-dead:f5:2@0", "sensor-noise:f6:0:300@10"});
  check(r, kMaxKheperaPushingSeconds, "khepera");
}

}  // namespace
}  // namespace interrap
