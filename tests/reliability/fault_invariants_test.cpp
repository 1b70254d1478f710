// The invariants of a faulty run (issue 8): on crowded.yaml with a forklift crashing in the middle of
// the run and 10% of the messages lost, over 20 seeds, every order ends done or failed with a reason,
// no box is lost or made twice (every box is on a shelf, a truck or a fork at the end), the orders of
// the crashed forklift are given to others, and same seed, same run. And, with the worlds' collision
// attribution (domains/collisions.h): no robot keeps pushing into a wall or another robot for longer
// than a bound, and the robot with a dead IR sensor causes at most a bounded number of collisions.
// The bounds are measured (docs/reliability.md, "Pushing and collisions: the bounds").
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "domains/faults.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "tests/reliability/box_count.h"

namespace interrap {
namespace {

/// The longest a grid forklift may push into a wall or another forklift without a break
/// (domains::kPushBreakSeconds): measured at most 3 s over the 20 seeds (two blocked moves with one
/// step between them, or three in a row, before the pattern or the PBC does something else).
constexpr double kMaxGridPushingSeconds = 6.0;
/// The same for a KHEPERA robot: measured at most 7.7 s over seeds 1 to 12 (walk_ahead gives up after
/// KheperaWorld::kStallSeconds of stalled motors, 2 s; a robot may try twice or three times).
constexpr double kMaxKheperaPushingSeconds = 15.0;
/// Collisions the robot with a dead IR sensor (f5, sensor 2, from 0 s) may cause in a KHEPERA run of
/// crowded.yaml: measured at most 27 over seeds 1 to 12, where the most any other robot caused in a run
/// was 41. The guards the patterns test are computed with FCL, not from the IR readings, so the bound
/// is that of a healthy robot.
constexpr std::uint64_t kMaxCollisionsCausedWithADeadSensor = 40;

domains::Scenario crowded() {
  kb::Diagnostics d;
  auto s =
      domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml", d);
  EXPECT_TRUE(s) << d.format();
  return s ? *s : domains::Scenario{};
}

const domains::ForksPlanLibrary& plans() {
  static const domains::ForksPlanLibrary library = [] {
    kb::Diagnostics d;
    auto p = domains::ForksPlanLibrary::load(d);
    EXPECT_TRUE(p) << d.format();
    return std::move(*p);
  }();
  return library;
}

struct FaultyRun {
  domains::RunSummary summary;
  std::optional<domains::StepSnapshot> last;
  std::uint64_t collisions_begun = 0;   // StepSnapshot::collisions_begun over the run
  std::uint64_t collisions_caused = 0;  // of those, with a robot that caused it
};

FaultyRun run(const domains::Scenario& s, domains::WorldKind world, std::uint64_t seed,
              const std::vector<std::string>& faults) {
  kb::Diagnostics d;
  reactor::PatternLibrary library;
  EXPECT_TRUE(domains::load_forklift_library(world, library, d, true)) << d.format();
  domains::RunOptions options;
  options.world = world;
  options.seed = seed;
  for (const auto& spec : faults) {
    std::string error;
    auto f = domains::parse_fault_option(spec, s, error);
    EXPECT_TRUE(f) << error;
    if (f) options.faults.push_back(*f);
  }
  options.layers = domains::forks_cooperative_layers(plans());
  options.allocation = domains::contract_net_allocation();
  FaultyRun r;
  options.observer = [&r](const domains::StepSnapshot& snapshot) {
    r.last = snapshot;
    for (const auto& c : snapshot.collisions_begun) {
      ++r.collisions_begun;
      if (c.robot_caused || c.other_caused) ++r.collisions_caused;
    }
  };
  domains::Simulation simulation(s, library, options);
  r.summary = simulation.run();
  return r;
}

void expect_invariants(const domains::Scenario& s, const FaultyRun& r, const std::string& crashed,
                       double crash_time, const std::string& label) {
  const domains::RunSummary& summary = r.summary;
  EXPECT_EQ(summary.orders_done + summary.orders_failed, summary.orders_total) << label;
  for (const auto& o : summary.orders) {
    EXPECT_TRUE(o.state == domains::OrderState::done || o.state == domains::OrderState::failed)
        << label << ": order " << o.id << " is " << to_string(o.state);
    if (o.state == domains::OrderState::failed) {
      EXPECT_FALSE(o.reason.empty()) << label << ": " << o.id;
    }
    // After the crash, an order the crashed forklift had was given to another, or failed with its reason.
    if (o.state == domains::OrderState::done && o.finished > crash_time) {
      EXPECT_NE(o.forklift, crashed) << label << ": " << o.id << " done at " << o.finished;
    }
  }
  ASSERT_TRUE(r.last) << label;
  EXPECT_EQ(testing::boxes_in(*r.last), testing::initial_boxes(s))
      << label << ": a box was lost or made twice";
  ASSERT_EQ(summary.crashed, std::vector<std::string>{crashed}) << label;

  // Collision attribution: every collision of the summary was seen as it began, and the robots' counts
  // add up. In the grid each blocked move has one cause, the mover; a KHEPERA contact has one or two
  // (head-on) causes, or none.
  EXPECT_EQ(r.collisions_begun, summary.collisions) << label;
  ASSERT_EQ(summary.robot_collisions.size(), s.forklifts.size()) << label;
  std::uint64_t caused = 0;
  for (const auto& robot : summary.robot_collisions)
    caused += robot.caused;
  EXPECT_EQ(r.collisions_caused + summary.uncaused_collisions, summary.collisions) << label;
  EXPECT_GE(caused, r.collisions_caused) << label;
  EXPECT_LE(caused, 2 * r.collisions_caused) << label;
  if (summary.world == domains::WorldKind::grid) {
    EXPECT_EQ(caused, summary.collisions) << label;
    EXPECT_EQ(summary.uncaused_collisions, 0u) << label;
  }
}

// No robot keeps pushing into a wall or another robot for longer than `bound`; returns the longest push.
double expect_bounded_pushing(const domains::RunSummary& summary, double bound, const std::string& label) {
  double longest = 0.0;
  for (const auto& robot : summary.robot_collisions) {
    EXPECT_LE(robot.max_pushing_seconds, bound)
        << label << ": " << robot.id << " pushed into an obstacle for " << robot.max_pushing_seconds << " s";
    longest = std::max(longest, robot.max_pushing_seconds);
  }
  return longest;
}

TEST(FaultInvariants, CrowdedGridWithACrashAndLostMessagesOverTwentySeeds) {
  const domains::Scenario s = crowded();
  std::size_t done = 0, reallocated = 0;
  double longest = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const std::string label = "seed " + std::to_string(seed);
    const FaultyRun r = run(s, domains::WorldKind::grid, seed, {"crash:f3@200", "drop:0.1"});
    expect_invariants(s, r, "f3", 200.0, label);
    longest = std::max(longest, expect_bounded_pushing(r.summary, kMaxGridPushingSeconds, label));
    EXPECT_GT(r.summary.dropped_messages, 0u) << label;
    done += r.summary.orders_done;
    // Issue 15's bar, of the orders a fleet could still do after the crash (f3 dies on the only field
    // serving truck t1 on some seeds, or with a box on its forks): at least 26 of 28, and at most two
    // failed by the agents.
    const std::size_t lost = r.summary.orders_lost_to_faults;
    EXPECT_GE(r.summary.orders_done + lost, 26u) << label;
    EXPECT_LE(r.summary.orders_failed - r.summary.orders_impossible - lost, 2u) << label;
    for (const auto& o : r.summary.orders) {
      if (o.holders.size() > 1 && o.holders[o.holders.size() - 2] == "f3") ++reallocated;
    }
  }
  EXPECT_GT(reallocated, 0u) << "no order of the crashed forklift was given to another in 20 runs";
  EXPECT_GE(done, 20u * 25u) << "fewer than 25 of 28 orders done per run on average";
  std::cout << "longest push in the grid over 20 seeds: " << longest << " s\n";
}

TEST(FaultInvariants, CrowdedKheperaWithACrashASensorAndAWheelFault) {
  const domains::Scenario s = crowded();
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    const std::string label = "seed " + std::to_string(seed);
    const FaultyRun r = run(s, domains::WorldKind::khepera, seed,
                            {"crash:f3@200", "drop:0.1", "sensor-dead:f5:2@0", "sensor-noise:f6:0:300@10"});
    expect_invariants(s, r, "f3", 200.0, label);
    EXPECT_EQ(r.summary.faults.size(), 3u) << label;  // the drop fault is not timed
    const double longest = expect_bounded_pushing(r.summary, kMaxKheperaPushingSeconds, label);
    const auto& f5 = r.summary.robot_collisions[4];
    ASSERT_EQ(f5.id, "f5");
    EXPECT_LE(f5.caused, kMaxCollisionsCausedWithADeadSensor) << label << ": f5, with a dead IR sensor";
    std::cout << label << ": longest push " << longest << " s, f5 (dead sensor) caused " << f5.caused
              << " collisions, " << r.summary.collisions << " in all\n";
  }
}

// The summary without what the wall clock measures.
std::string without_wall_clock(domains::RunSummary s) {
  s.wall_seconds = 0;
  for (auto& [name, value] : s.counters) {
    if (name == "planning_seconds") value = 0;
  }
  std::string json = s.to_json();
  const auto at = json.find("\"cycles_per_second\":");
  return json.erase(at, json.find(',', at) - at);
}

TEST(FaultInvariants, AFaultyRunIsDeterministic) {
  const domains::Scenario s = crowded();
  const FaultyRun a = run(s, domains::WorldKind::grid, 5, {"crash:f3@200", "drop:0.1"});
  const FaultyRun b = run(s, domains::WorldKind::grid, 5, {"crash:f3@200", "drop:0.1"});
  EXPECT_EQ(without_wall_clock(a.summary), without_wall_clock(b.summary));
}

}  // namespace
}  // namespace interrap
