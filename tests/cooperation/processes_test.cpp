// The fleet in processes (docs/distribution.md): `interrap run --processes` starts a real mosquitto, the
// world process and one agent process per forklift (the interrap binary), in lockstep. The runs give the
// summary and the trace of the run in one process; an agent process killed with SIGKILL, or one that
// stops answering past its step deadline, is the paper's crashed robot: the run is the one in one
// process with a crash fault at that time. Bad flags are diagnostics with exit 2. Skips only where no
// mosquitto is installed, and never under CI=true.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <regex>
#include <string>

#include "cooperation/mqtt/broker_process.h"
#include "tests/command_run.h"

namespace interrap::tests {
namespace {

const std::string kCli = INTERRAP_CLI;
const std::string kScenarios = std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/";

// The summary without what is wall time (the run's, the planner's and the motion queries').
std::string without_wall_times(const std::string& json) {
  static const std::regex wall(
      "\"(wall_seconds|cycles_per_second|median_ms|p95_ms|planning_seconds)\":[0-9.e+-]+");
  return std::regex_replace(json, wall, "\"$1\":-");
}

std::string printed_without_wall_times(const std::string& table) {
  static const std::regex rows("\\| (wall time|BBC cycles|term collector) +\\|[^\n]*\n");
  static const std::regex seconds("seconds [0-9.]+");
  static const std::regex padding("( |-)+\\|");  // the columns' widths follow the longest row
  return std::regex_replace(std::regex_replace(std::regex_replace(table, rows, ""), seconds, "seconds -"),
                            padding, "$1|");
}

class ProcessesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!cooperation::BrokerProcess::find_broker().empty()) return;
    const char* ci = std::getenv("CI");
    if (ci != nullptr && std::string(ci) == "true") FAIL() << "CI must run the process tests: no mosquitto";
    GTEST_SKIP() << "no mosquitto broker found (apt-get install mosquitto), skipping";
  }

  // `interrap run ARGS` with its summary JSON and trace; in processes when `processes`.
  struct Run {
    CliRun cli;
    std::string summary;
    std::string trace;
  };
  Run run(const std::string& args, bool processes, const std::string& name) {
    const std::string summary = test_temp_path(name + ".json"), trace = test_temp_path(name + ".jsonl");
    Run r;
    r.cli = run_command(kCli + " run " + args + (processes ? " --processes" : "") + " --summary-json '" +
                        summary + "' --trace '" + trace + "'");
    r.summary = read_file(summary);
    r.trace = read_file(trace);
    return r;
  }

  void expect_same_run(const std::string& args, const std::string& name) {
    const Run one = run(args, false, name + "_one");
    const Run many = run(args, true, name + "_many");
    ASSERT_FALSE(one.summary.empty()) << one.cli.err;
    ASSERT_FALSE(many.summary.empty()) << many.cli.err;
    EXPECT_EQ(many.cli.exit_code, one.cli.exit_code) << many.cli.err;
    EXPECT_EQ(without_wall_times(many.summary), without_wall_times(one.summary));
    EXPECT_GT(one.trace.size(), 1000u);
    EXPECT_TRUE(many.trace == one.trace)
        << "the traces differ (" << many.trace.size() << " and " << one.trace.size() << " bytes)";
    // The printed summary too, but for the wall times (and the term collector's row, which depends on
    // what else the process did).
    EXPECT_EQ(printed_without_wall_times(many.cli.out), printed_without_wall_times(one.cli.out));
    EXPECT_NE(many.cli.out.find("| orders"), std::string::npos) << many.cli.out;
  }
};

TEST_F(ProcessesTest, DefaultDockGivesTheSummaryAndTraceOfOneProcess) {
  expect_same_run("--seed 7", "default");
}

TEST_F(ProcessesTest, BehaviourOnlyAgentsGiveTheSummaryAndTraceOfOneProcess) {
  expect_same_run("--agents reactive", "reactive");
}

TEST_F(ProcessesTest, CrowdedGridGivesTheSummaryAndTraceOfOneProcess) {
  expect_same_run("'" + kScenarios + "crowded.yaml'", "crowded");
}

// The fault a process fault became in the summary ("crash:f2@39"), or empty.
std::string crash_fault(const std::string& summary) {
  static const std::regex fault("\"faults\":\\[\"(crash:[^\"]+)\"\\]");
  std::smatch m;
  return std::regex_search(summary, m, fault) ? m[1].str() : std::string();
}

// A process fault of `agent` (kill or stall) is the paper's crashed robot: the run is the one in one
// process with a crash fault at the same time, so its orders went to others as there, none lost, none
// done twice, and the others went on.
void expect_crashed_robot(const std::string& summary, const std::string& agent) {
  EXPECT_NE(summary.find("\"crashed\":[\"" + agent + "\"]"), std::string::npos) << summary;
  static const std::regex order("\\{\"id\":\"([^\"]+)\",\"state\":\"(\\w+)\"");
  int orders = 0;
  for (auto it = std::sregex_iterator(summary.begin(), summary.end(), order); it != std::sregex_iterator();
       ++it) {
    ++orders;
    const std::string state = (*it)[2];
    EXPECT_TRUE(state == "done" || state == "failed") << (*it)[1] << " is " << state;
  }
  EXPECT_EQ(orders, 12);
}

TEST_F(ProcessesTest, AKilledAgentIsACrashedRobotAndTheOthersGoOn) {
  const Run killed = run("--process-fault f2:kill@40 --step-deadline 5", true, "kill");
  ASSERT_FALSE(killed.summary.empty()) << killed.cli.err;
  expect_crashed_robot(killed.summary, "f2");
  // Killed after its 40th cycle, before it answered: it crashed in step 40, at 39 s.
  const std::string fault = crash_fault(killed.summary);
  EXPECT_EQ(fault, "crash:f2@39");
  const Run one = run("--fault " + fault, false, "kill_one");
  EXPECT_EQ(without_wall_times(killed.summary), without_wall_times(one.summary));
  EXPECT_EQ(killed.cli.exit_code, one.cli.exit_code);
  // The order f2 held goes to another forklift when its contract runs out, and is done.
  EXPECT_NE(killed.cli.out.find("12 done, 0 failed"), std::string::npos) << killed.cli.out;
}

TEST_F(ProcessesTest, ASlowAgentMissesItsDeadlineAndIsACrashedRobot) {
  const auto started = std::chrono::steady_clock::now();
  const Run slow = run("--process-fault f3:stall@25 --step-deadline 5", true, "stall");
  ASSERT_FALSE(slow.summary.empty()) << slow.cli.err;
  EXPECT_GE(std::chrono::steady_clock::now() - started, std::chrono::seconds(5));  // the deadline passed
  expect_crashed_robot(slow.summary, "f3");
  const std::string fault = crash_fault(slow.summary);
  EXPECT_EQ(fault, "crash:f3@24");
  const Run one = run("--fault " + fault, false, "stall_one");
  EXPECT_EQ(without_wall_times(slow.summary), without_wall_times(one.summary));
}

TEST(ProcessesCli, BadFlagsAreDiagnosticsWithExitTwo) {
  const std::string password = "INTERRAP_BROKER_PASSWORD=x " + kCli;
  const struct {
    std::string command;
    std::string diagnostic;
  } cases[] = {
      {"env -u INTERRAP_BROKER_PASSWORD " + kCli + " world --broker mqtt://127.0.0.1:1883",
       "the password of MQTT user world must be in the environment variable INTERRAP_BROKER_PASSWORD"},
      {password + " agent --id f1 --broker nowhere",
       "--broker: expected mqtt://HOST:PORT or HOST:PORT with a port 1..65535, found 'nowhere'"},
      {password + " agent --id f9 --broker 127.0.0.1:1",
       "--id: the scenario has no forklift 'f9' (it has f1, f2, f3, f4)"},
      {kCli + " run --processes --process-fault f9:kill@3",
       "--process-fault: the scenario has no forklift 'f9'"},
      {kCli + " run --processes --process-fault f1:explode@3", "expected F:kill@N or F:stall@N"},
      // No broker there: the agent says who it is and why it stops.
      {password + " agent --id f1 --broker 127.0.0.1:1 --world-timeout 1",
       "interrap agent: error: agent f1: cannot connect to the broker at 127.0.0.1:1: Connection refused"},
  };
  for (const auto& c : cases) {
    const CliRun r = run_command(c.command);
    EXPECT_EQ(r.exit_code, 2) << c.command;
    EXPECT_NE(r.err.find(c.diagnostic), std::string::npos) << c.command << "\n" << r.err;
  }
}

}  // namespace
}  // namespace interrap::tests
