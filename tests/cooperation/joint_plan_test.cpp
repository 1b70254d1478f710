// Joint plans between the forklifts' CCs (domains/forks/forks_contractor.h): the commitments of a joint
// plan in both agents' social models, and a golden trace of the two-agent aisle deadlock
// (tests/scenarios/aisle.yaml) resolved by a joint plan, as `interrap run --trace` writes it.
//
// The golden trace is tests/cooperation/golden/aisle_joint_plan.jsonl. When a change to the agents is
// meant to change it, rewrite it and read the diff:
//   INTERRAP_UPDATE_GOLDEN=1 build/release/tests/joint_plan_test --gtest_filter='JointPlanGolden.*'
//   git diff tests/cooperation/golden/
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/blackboard.h"
#include "kb/printer.h"
#include "tests/command_run.h"
#include "tests/cooperation/aisle_dock.h"

namespace interrap::cooperation {
namespace {

std::string source(const std::string& relative) {
  return std::string(INTERRAP_SOURCE_DIR) + "/" + relative;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

double counter(const domains::RunSummary& s, const std::string& name) {
  for (const auto& [n, v] : s.counters) {
    if (n == name) return v;
  }
  return -1;
}

// The committed(...) facts of an agent's social model, as text, sorted.
std::vector<std::string> commitments(const kb::Blackboard& board) {
  std::vector<std::string> out;
  for (const kb::Term& fact : board.layer(kb::Layer::social).facts()) {
    if (fact.is_compound() && fact.functor().name() == "committed") out.push_back(kb::to_string(fact));
  }
  return out;
}

// When a joint plan is agreed, both agents' social models hold their commitment, and it is retracted
// when the joint plan ends: committed(Self, yield(cell(X, Y)), Partner, Conversation) for the yielder
// (its yield field), committed(Self, pass(cell(X, Y)), Partner, Conversation) for the passer (the field
// the yielder leaves). The head-on deadlock is f1's joint:f1#1 (f1, the smaller name, found the cycle);
// a later conflict has its own joint plan, which starts after joint:f1#1 ended.
TEST(JointPlanCommitments, BothSocialModelsHoldTheCommitmentWhileTheJointPlanRuns) {
  const AisleDock dock;
  ASSERT_TRUE(dock.loaded()) << dock.diagnostics.format();

  std::vector<domains::AgentContext*> contexts;
  const domains::AgentLayersFactory planning = domains::forks_cooperative_layers(*dock.plans);
  domains::RunOptions options;
  options.layers = [&](domains::AgentContext& context) {
    contexts.push_back(&context);
    return planning(context);
  };
  options.allocation = domains::contract_net_allocation();
  // Per step: the two agents' commitments.
  struct Seen {
    double time = 0.0;
    std::vector<std::string> f1, f2;
  };
  std::vector<Seen> seen;
  options.observer = [&](const domains::StepSnapshot& s) {
    ASSERT_EQ(contexts.size(), 2u);
    seen.push_back(Seen{s.time, commitments(contexts[0]->blackboard), commitments(contexts[1]->blackboard)});
  };
  domains::Simulation simulation(*dock.scenario, dock.library, options);
  const domains::RunSummary summary = simulation.run();
  EXPECT_EQ(summary.orders_done, 2u) << summary.to_json();
  // Every joint plan freed its forklifts: one per deadlock, none given up.
  EXPECT_EQ(counter(summary, "joint_plans"), counter(summary, "deadlocks"));
  EXPECT_EQ(counter(summary, "joint_plans_failed"), 0.0);
  EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0);

  const std::vector<std::string> passer{R"(committed(f1, pass(cell(8, 2)), f2, "joint:f1#1"))"};
  const std::vector<std::string> yielder{R"(committed(f2, yield(cell(9, 1)), f1, "joint:f1#1"))"};
  const auto of_first = [](const std::vector<std::string>& c) {
    return !c.empty() && c[0].find("\"joint:f1#1\"") != std::string::npos;
  };
  std::optional<double> first_both, last_first, first_other, last_any;
  for (const Seen& step : seen) {
    // At most one commitment each, and joint#1's are exactly these.
    EXPECT_LE(step.f1.size(), 1u) << step.time << ": " << ::testing::PrintToString(step.f1);
    EXPECT_LE(step.f2.size(), 1u) << step.time << ": " << ::testing::PrintToString(step.f2);
    if (of_first(step.f1)) {
      EXPECT_EQ(step.f1, passer) << step.time;
    }
    if (of_first(step.f2)) {
      EXPECT_EQ(step.f2, yielder) << step.time;
    }
    if (!first_both && step.f1 == passer && step.f2 == yielder) first_both = step.time;
    if (of_first(step.f1) || of_first(step.f2)) last_first = step.time;
    if (!first_other &&
        ((!step.f1.empty() && !of_first(step.f1)) || (!step.f2.empty() && !of_first(step.f2))))
      first_other = step.time;
    if (!step.f1.empty() || !step.f2.empty()) last_any = step.time;
  }
  ASSERT_TRUE(first_both) << "the two commitments were never held together";
  ASSERT_TRUE(last_first);
  ASSERT_TRUE(last_any);
  // Held while the joint plan runs, retracted when it ends (both forklifts left their fields) and
  // before any later joint plan; every commitment is gone long before the run ends.
  EXPECT_GT(*last_first, *first_both);
  if (first_other) {
    EXPECT_GT(*first_other, *last_first);
  }
  EXPECT_LT(*last_any, summary.sim_seconds - 10.0);
  EXPECT_TRUE(commitments(contexts[0]->blackboard).empty());
  EXPECT_TRUE(commitments(contexts[1]->blackboard).empty());
}

// crowded.yaml (twelve forklifts, one-cell aisles) with cooperative agents: deadlocks happen, and the
// CCs leave none unresolved, in either world. A member of a deadlock does not lose its order while the
// joint plans work on it (its CC holds its PBC's goals), and the yield moves are driven. The seeds are
// ones on which KHEPERA robots used to leave several deadlocks unresolved (members gave their orders up
// while blocked, yielders that never left their fields).
struct CrowdedCase {
  domains::WorldKind world;
  std::uint64_t seed;
};

class CrowdedDock : public ::testing::TestWithParam<CrowdedCase> {};

TEST_P(CrowdedDock, CooperativeAgentsLeaveNoDeadlockUnresolved) {
  kb::Diagnostics d;
  const auto scenario = domains::load_scenario(source("domains/forks/scenarios/crowded.yaml"), d);
  ASSERT_TRUE(scenario) << d.format();
  reactor::PatternLibrary library;
  ASSERT_TRUE(domains::load_forklift_library(GetParam().world, library, d, /*planned=*/true)) << d.format();
  const auto plans = domains::ForksPlanLibrary::load(d);
  ASSERT_TRUE(plans) << d.format();
  domains::RunOptions options;
  options.world = GetParam().world;
  options.seed = GetParam().seed;
  options.layers = domains::forks_cooperative_layers(*plans);
  options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(*scenario, library, options);
  const domains::RunSummary summary = simulation.run();
  EXPECT_GT(counter(summary, "deadlocks"), 0.0);
  EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0) << summary.to_json();
  // Every deadlock the agents found got a joint plan; the observer saw deadlocks too.
  EXPECT_GE(counter(summary, "joint_plans"), counter(summary, "deadlocks")) << summary.to_json();
  EXPECT_GT(counter(summary, "deadlocks_observed"), 0.0);
  EXPECT_GT(counter(summary, "joint_plans_carried_out"), 0.0);
  EXPECT_GT(summary.orders_done, summary.orders_total / 2);
}

INSTANTIATE_TEST_SUITE_P(BothWorlds, CrowdedDock,
                         ::testing::Values(CrowdedCase{domains::WorldKind::grid, 11},
                                           CrowdedCase{domains::WorldKind::khepera, 5},
                                           CrowdedCase{domains::WorldKind::khepera, 9},
                                           CrowdedCase{domains::WorldKind::khepera, 10}),
                         [](const auto& info) {
                           return std::string(domains::to_string(info.param.world)) + "_seed_" +
                                  std::to_string(info.param.seed);
                         });

// Issue 15: on KHEPERA seeds 7, 11 and 15 idle forklifts used to stand where their last orders ended,
// round the trucks' bays, and the last orders' forklifts were blocked behind them to the end of the run
// (one deadlock left unresolved on each; seed 7 did 26 orders). Idle forklifts near a bay park on
// their home fields now (docs/planning.md, Parking): every order is done and none is left unresolved.
class CrowdedBays : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(CrowdedBays, IdleForkliftsParkAndLeaveNoDeadlockUnresolved) {
  kb::Diagnostics d;
  const auto scenario = domains::load_scenario(source("domains/forks/scenarios/crowded.yaml"), d);
  ASSERT_TRUE(scenario) << d.format();
  reactor::PatternLibrary library;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::khepera, library, d, /*planned=*/true))
      << d.format();
  const auto plans = domains::ForksPlanLibrary::load(d);
  ASSERT_TRUE(plans) << d.format();
  domains::RunOptions options;
  options.world = domains::WorldKind::khepera;
  options.seed = GetParam();
  options.layers = domains::forks_cooperative_layers(*plans);
  options.allocation = domains::contract_net_allocation();
  domains::Simulation simulation(*scenario, library, options);
  const domains::RunSummary summary = simulation.run();
  EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0) << summary.to_json();
  EXPECT_EQ(summary.orders_done, 28u) << summary.to_json();
}

INSTANTIATE_TEST_SUITE_P(Khepera, CrowdedBays, ::testing::Values(7, 11, 15),
                         [](const auto& info) { return "seed_" + std::to_string(info.param); });

// Issue 18, KHEPERA robots on crowded.yaml (docs/behaviour.md, "free(D)", "stretch_blocked",
// "centre_when_idle"). Reactive, seed 1: f11 turned aside 41 mm before its field's centre and drove
// into the partition's corner four times (free(south) saw only the field); it causes no static
// contact now. The other two are what the way test alone brought, which the rest of the change ended.
// Local, seed 28: a robot with a box stepped aside and back into another's box, 138 contacts (each
// failed move's first cycle drove the box on; 52 now, 6 before the change). Cooperative, seed 1: f7
// stood idle 37 mm off its field's centre, into the cross aisle, and f8 waited behind it to the end
// (one deadlock unresolved).
struct KheperaCase {
  const char* agents;
  std::uint64_t seed;
};

class CrowdedKhepera : public ::testing::TestWithParam<KheperaCase> {};

TEST_P(CrowdedKhepera, RobotsKeepClearOfWhatTheirMapAndSensorsShow) {
  kb::Diagnostics d;
  const auto scenario = domains::load_scenario(source("domains/forks/scenarios/crowded.yaml"), d);
  ASSERT_TRUE(scenario) << d.format();
  const std::string agents = GetParam().agents;
  reactor::PatternLibrary library;
  ASSERT_TRUE(domains::load_forklift_library(domains::WorldKind::khepera, library, d,
                                             /*planned=*/agents != "reactive"))
      << d.format();
  const auto plans = domains::ForksPlanLibrary::load(d);
  ASSERT_TRUE(plans) << d.format();
  domains::RunOptions options;
  options.world = domains::WorldKind::khepera;
  options.seed = GetParam().seed;
  if (agents == "local") options.layers = domains::forks_planning_layers(*plans);
  if (agents == "cooperative") {
    options.layers = domains::forks_cooperative_layers(*plans);
    options.allocation = domains::contract_net_allocation();
  }
  domains::Simulation simulation(*scenario, library, options);
  const domains::RunSummary summary = simulation.run();
  if (agents == "reactive") {
    const auto f11 = std::find_if(summary.robot_collisions.begin(), summary.robot_collisions.end(),
                                  [](const domains::RobotCollisionRecord& r) { return r.id == "f11"; });
    ASSERT_NE(f11, summary.robot_collisions.end());
    EXPECT_EQ(f11->caused_static, 0u) << summary.to_json();
    EXPECT_LE(summary.collisions, 5u) << summary.to_json();
    EXPECT_GE(summary.orders_done, 8u) << summary.to_json();
  } else if (agents == "local") {
    EXPECT_LE(summary.collisions, 60u) << summary.to_json();
  } else {
    EXPECT_EQ(counter(summary, "deadlocks_unresolved"), 0.0) << summary.to_json();
    EXPECT_EQ(summary.orders_done, 28u) << summary.to_json();
  }
}

INSTANTIATE_TEST_SUITE_P(Issue18, CrowdedKhepera,
                         ::testing::Values(KheperaCase{"reactive", 1}, KheperaCase{"local", 28},
                                           KheperaCase{"cooperative", 1}),
                         [](const auto& info) {
                           return std::string(info.param.agents) + "_seed_" + std::to_string(info.param.seed);
                         });

// `interrap ARGS`, its stdout and stderr together.
using tests::CliRun;

CliRun run_cli(const std::string& args) {
  return tests::run_command(std::string(INTERRAP_CLI) + " " + args, /*merge_stderr=*/true);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++n;
  return n;
}

// The two-agent aisle deadlock, resolved by a joint plan: the trace of `interrap run --trace` in the
// grid world, byte for byte against the golden file (see the top of this file to rewrite it).
TEST(JointPlanGolden, TheAisleDeadlockTraceMatchesTheGoldenFile) {
  const std::string stem = ::testing::TempDir() + "aisle_" + std::to_string(getpid());
  const std::string trace_file = stem + ".jsonl", summary_file = stem + ".json";
  const CliRun run =
      run_cli("run " + source("tests/scenarios/aisle.yaml") + " --world grid --quiet --trace " + trace_file +
              " --summary-json " + summary_file);
  EXPECT_EQ(run.exit_code, 0) << run.out;  // every order done
  const std::string trace = read_file(trace_file);
  const std::string summary = read_file(summary_file);
  ASSERT_FALSE(trace.empty()) << run.out;

  // Both orders done; every deadlock resolved by its first joint plan, nothing left unresolved.
  const auto number = [&summary](const std::string& key) {
    const auto at = summary.find("\"" + key + "\":");
    return at == std::string::npos ? -1.0 : std::strtod(summary.c_str() + at + key.size() + 3, nullptr);
  };
  EXPECT_EQ(number("orders_done"), 2.0) << summary;
  EXPECT_GE(number("deadlocks"), 1.0) << summary;
  EXPECT_EQ(number("joint_plans"), number("deadlocks")) << summary;
  EXPECT_EQ(number("deadlocks"), 2.0) << summary;
  EXPECT_EQ(number("joint_plans_failed"), 0.0) << summary;
  EXPECT_EQ(number("deadlocks_unresolved"), 0.0) << summary;
  EXPECT_EQ(number("cooperative_planning"), number("deadlocks")) << summary;
  // The joint plans in the trace: the yielder's BBC starts the yield move (make_way) that its PBC
  // requested when its CC agreed, once per plan: f2 to field 22, (9, 1), for the head-on deadlock; f1,
  // idle, to field 24, (11, 1), out of f2's way to the bay.
  EXPECT_EQ(count(trace, "\"agent\":\"f1\",\"active\":"), count(trace, "\"agent\":\"f2\",\"active\":"));
  std::vector<std::string> yield_moves;
  std::istringstream lines(trace);
  for (std::string line; std::getline(lines, line);) {
    const auto from = line.find("\"activated\":[");
    ASSERT_NE(from, std::string::npos) << line;
    const std::string activated = line.substr(from, line.find(']', from) - from);
    const auto at = activated.find("\"make_way(");
    if (at == std::string::npos) continue;
    const std::string agent = line.find("\"agent\":\"f1\"") != std::string::npos ? "f1" : "f2";
    yield_moves.push_back(agent + " " + activated.substr(at + 1, activated.find('#', at) - at - 1));
  }
  EXPECT_EQ(yield_moves, (std::vector<std::string>{"f2 make_way(9, 1)", "f1 make_way(11, 1)"}));

  const std::string golden_path = source("tests/cooperation/golden/aisle_joint_plan.jsonl");
  if (const char* update = std::getenv("INTERRAP_UPDATE_GOLDEN"); update != nullptr && *update == '1')
    std::ofstream(golden_path, std::ios::binary) << trace;
  const std::string golden = read_file(golden_path);
  ASSERT_FALSE(golden.empty()) << "no golden trace " << golden_path
                               << ": write it with INTERRAP_UPDATE_GOLDEN=1";
  EXPECT_TRUE(trace == golden) << "the trace differs from " << golden_path
                               << "; if the change is meant, rewrite it with INTERRAP_UPDATE_GOLDEN=1 and "
                                  "read the diff";
  // Same seed, same trace.
  const CliRun again =
      run_cli("run " + source("tests/scenarios/aisle.yaml") + " --world grid --quiet --trace " + trace_file);
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_TRUE(read_file(trace_file) == trace);
  std::remove(trace_file.c_str());
  std::remove(summary_file.c_str());
}

}  // namespace
}  // namespace interrap::cooperation
