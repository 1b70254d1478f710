// The fleet in processes (docs/distribution.md): `interrap run --processes` starts a real mosquitto, the
// world process and one agent process per forklift (the interrap binary), in lockstep. The runs give the
// summary and the trace of the run in one process; an agent process killed with SIGKILL, or one that
// stops answering past its step deadline, is the paper's crashed robot: the run is the one in one
// process with a crash fault at that time. A broker restart in the middle of a lockstep run changes
// nothing of it. A free-running world keeps the wall clock and counts the steps agents miss. Bad flags
// are diagnostics with exit 2. Skips only where no mosquitto is installed, and never under CI=true.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>

#include "cooperation/mqtt/broker_process.h"
#include "cooperation/mqtt/mqtt_transport.h"
#include "domains/remote/mailbox.h"
#include "domains/remote/protocol.h"
#include "tests/command_run.h"

namespace interrap::tests {
namespace {

namespace fs = std::filesystem;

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

// The broker stopped at the start of world step 20 and started again 3 s later, longer than the 2 s
// step deadline: every process reconnects to its persistent session, the copies queued meanwhile
// arrive, and the steps wait for the broker instead of crashing the agents. The run is the run in one
// process, summary and trace.
TEST_F(ProcessesTest, ABrokerRestartInTheMiddleOfALockstepRunLosesNothing) {
  const Run one = run("--seed 7", false, "restart_one");
  const auto started = std::chrono::steady_clock::now();
  const Run many = run("--seed 7 --step-deadline 2 --process-fault broker:restart@20", true, "restart_many");
  ASSERT_FALSE(many.summary.empty()) << many.cli.err;
  EXPECT_GE(std::chrono::steady_clock::now() - started, std::chrono::seconds(3));  // the broker was away
  EXPECT_NE(
      many.cli.err.find("interrap world: the broker connection was away 1 time; the steps waited for it"),
      std::string::npos)
      << many.cli.err;
  EXPECT_NE(many.summary.find("\"crashed\":[]"), std::string::npos) << many.summary;
  EXPECT_EQ(many.cli.exit_code, one.cli.exit_code) << many.cli.err;
  EXPECT_EQ(without_wall_times(many.summary), without_wall_times(one.summary));
  EXPECT_TRUE(many.trace == one.trace)
      << "the traces differ (" << many.trace.size() << " and " << one.trace.size() << " bytes)";
}

// A counter of the summary JSON ("missed_steps"), or -1.
double summary_counter(const std::string& summary, const std::string& name) {
  const std::regex counter("\"" + name + "\":([0-9.e+-]+)");
  std::smatch m;
  return std::regex_search(summary, m, counter) ? std::stod(m[1].str()) : -1.0;
}

// Free-running: `interrap world --free-running` with its own broker and four `interrap agent`s: f3
// stalls after its 10th cycle, f2 sends its first primitive after cycle 5 300 ms late. The world keeps
// the wall clock (40 steps of 0.2 s take at least 8 s); f2's late primitive fails without being
// executed and f2 misses two steps but goes on; f3 misses its steps and after 4 in a row is a crashed
// robot; the summary counts the missed steps and dropped actions. Timing decides the rest of the run,
// so only that much is asserted.
TEST_F(ProcessesTest, FreeRunningWorldStepsOnTheWallClockAndAStalledAgentMissesSteps) {
  const fs::path dir = test_temp_path("free");
  cooperation::BrokerProcessOptions options;
  options.config_template = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/mosquitto.conf";
  options.acl = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/acl";
  options.work_dir = dir / "broker";
  const std::vector<std::string> names{"world", "f1", "f2", "f3", "f4"};
  for (const std::string& n : names)
    options.users.emplace_back(n, n + "-password");
  cooperation::BrokerProcess broker(options);
  broker.start();
  const std::string url = "mqtt://127.0.0.1:" + std::to_string(broker.port());
  const std::string summary = (dir / "summary.json").string();
  std::string command;
  for (const std::string& n : names) {
    if (n == "world") continue;
    command += "INTERRAP_BROKER_PASSWORD=" + n + "-password " + kCli + " agent --id " + n + " --broker " +
               url + " --world-timeout 30" + (n == "f3" ? " --stall-after 10" : "") +
               (n == "f2" ? " --slow-primitive 5:300" : "") + " 2>'" + (dir / n).string() + ".err' & " +
               (n == "f3" ? "stalled=$!; " : "");
  }
  command += "INTERRAP_BROKER_PASSWORD=world-password " + kCli + " world --broker " + url +
             " --free-running --step-period 0.2 --missed-steps 4 --steps 40 --summary-json '" + summary +
             "'; code=$?; kill -9 $stalled; wait; exit $code";
  const auto started = std::chrono::steady_clock::now();
  const CliRun r = run_command("(" + command + ")");
  EXPECT_GE(std::chrono::steady_clock::now() - started, std::chrono::seconds(8));
  const std::string json = read_file(summary);
  ASSERT_FALSE(json.empty()) << r.err;
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << r.err;
  EXPECT_NE(json.find("\"steps\":40"), std::string::npos) << json;
  EXPECT_NE(json.find("\"crashed\":[\"f3\"]"), std::string::npos) << json;
  // f3 never answers its 10th cycle: it misses steps 10 to 13 at least, and crashes in step 13 (at 12 s)
  // or later.
  static const std::regex crash("crash:f3@([0-9]+)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, crash)) << json;
  EXPECT_GE(std::stoi(m[1].str()), 12);
  EXPECT_GE(summary_counter(json, "missed_steps"), 6.0) << json;
  EXPECT_GE(summary_counter(json, "dropped_actions"), 1.0) << json;
  EXPECT_NE(r.out.find("missed_steps"), std::string::npos) << r.out;
  static const std::regex said(
      "interrap world: free-running: missed steps ([0-9]+), dropped actions ([0-9]+), "
      "crashed agents 1\n");
  ASSERT_TRUE(std::regex_search(r.err, m, said)) << r.err;
  EXPECT_EQ(std::stod(m[1].str()), summary_counter(json, "missed_steps"));
  EXPECT_EQ(std::stod(m[2].str()), summary_counter(json, "dropped_actions"));
  broker.stop();
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}

// run --processes keeps its broker's configuration, passwords and database in a fresh directory of
// $TMPDIR and removes it at the end; a $TMPDIR it cannot write is a diagnostic, exit 2.
TEST_F(ProcessesTest, TheBrokerDirectoryIsMadeInTmpdirAndRemoved) {
  const fs::path tmp = test_temp_path("tmpdir");
  fs::create_directories(tmp);
  const CliRun r =
      run_command("TMPDIR='" + tmp.string() + "' " + kCli + " run --processes --steps 3 --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.err;  // 3 steps do no order
  EXPECT_TRUE(fs::is_empty(tmp)) << fs::directory_iterator(tmp)->path();
  const CliRun bad =
      run_command("TMPDIR='" + (tmp / "none").string() + "' " + kCli + " run --processes --steps 3");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("interrap run: error: --processes: cannot make a directory '" +
                         (tmp / "none").string() + "/interrap-processes-XXXXXX': No such file or directory"),
            std::string::npos)
      << bad.err;
  fs::remove_all(tmp);
}

// The wait under every deadline of the fleet (domains/remote/mailbox.h): while the broker is away the
// deadline does not run, and once the connection is back the others get the grace to reconnect; but
// one outage holds it at most the outage limit.
TEST_F(ProcessesTest, AMailboxDeadlineWaitsForTheBrokerUpToTheOutageLimit) {
  const fs::path dir = test_temp_path("mailbox");
  cooperation::BrokerProcessOptions options;
  options.config_template = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/mosquitto.conf";
  options.acl = fs::path(INTERRAP_SOURCE_DIR) / "cooperation/mqtt/broker/acl";
  options.work_dir = dir;
  options.users = {{"world", "w-secret"}, {"f1", "f1-secret"}};
  cooperation::BrokerProcess broker(options);
  broker.start();
  cooperation::MqttOptions mqtt;
  mqtt.port = broker.port();
  mqtt.password = [](std::string_view agent) {
    return std::string(agent == "world" ? "w-secret" : "f1-secret");
  };
  cooperation::MqttTransport world(mqtt), f1(mqtt);
  world.register_agent("world");
  f1.register_agent("f1");
  using Clock = std::chrono::steady_clock;
  {
    domains::remote::Mailbox mailbox(world, "world",
                                     {std::chrono::milliseconds(1500), std::chrono::seconds(30)});
    broker.stop();
    // Sent while the broker is away: f1's client keeps it and sends it when it is back.
    f1.send(domains::remote::envelope(domains::remote::Ready{}, "f1", "world"), 0.0);
    std::thread restart([&] {
      std::this_thread::sleep_for(std::chrono::seconds(2));
      broker.start();
    });
    const auto started = Clock::now();
    auto deadline = started + std::chrono::milliseconds(500);
    const std::optional<cooperation::Delivery> got = mailbox.next(deadline);
    const auto waited = Clock::now() - started;
    restart.join();
    ASSERT_TRUE(got.has_value()) << "the deadline ran while the broker was away";
    EXPECT_EQ((*got)->sender, "f1");
    EXPECT_GE(waited, std::chrono::seconds(2));
    EXPECT_GT(deadline, started + std::chrono::seconds(2));  // moved by the outage
    EXPECT_EQ(mailbox.outages(), 1u);
    EXPECT_GE(mailbox.outage_time(), std::chrono::milliseconds(1500));
  }
  {
    domains::remote::Mailbox mailbox(world, "world",
                                     {std::chrono::milliseconds(500), std::chrono::seconds(1)});
    ASSERT_TRUE(world.wait_until([&] { return world.connected("world"); }, std::chrono::seconds(10)));
    broker.stop();
    const auto started = Clock::now();
    auto deadline = started + std::chrono::milliseconds(200);
    EXPECT_FALSE(mailbox.next(deadline).has_value());
    const auto waited = Clock::now() - started;
    EXPECT_GE(waited, std::chrono::seconds(1));          // held by the outage...
    EXPECT_LT(waited, std::chrono::milliseconds(2500));  // ... for its limit only
    EXPECT_EQ(mailbox.outages(), 0u);                    // it had not ended
  }
  std::error_code ignored;
  fs::remove_all(dir, ignored);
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
      {kCli + " run --processes --process-fault f1:explode@3", "expected F:kill@N, F:stall@N (N cycles)"},
      {kCli + " run --processes --process-fault broker:kill@3", "or broker:restart@N (N a world step)"},
      {password + " world --broker 127.0.0.1:1 --step-period 0.5", "--step-period requires --free-running"},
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
