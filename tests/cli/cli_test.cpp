// The `interrap` executable as a user meets it: exit codes, where output goes, what it says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include "tests/command_run.h"

namespace {

using interrap::tests::CliRun;
using interrap::tests::read_file;

// Runs the CLI with arguments (already shell-quoted), capturing stdout and stderr separately; `raw`: the
// whole command line is given.
CliRun run_cli(const std::string& args, bool raw = false) {
  return interrap::tests::run_command(raw ? args : std::string(INTERRAP_CLI) + " " + args);
}

// A file name in the test's temporary directory, unique per process and test.
std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + std::to_string(getpid()) + "_" +
         ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size()))
    ++n;
  return n;
}

const std::string kTiny = std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/tiny.yaml";

// crowded.yaml with a time limit of 100,000 s and behaviour-only agents, which leave orders undone: a
// run that lasts well over a minute of wall time, whatever the machine, for the tests that interrupt
// it. (The shipped dock's planning agents may finish it within the interrupt's delay.)
std::string long_run_args() {
  static const std::string path = [] {
    std::string text = read_file(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml");
    const auto at = text.find("time_limit: 1800");
    if (at != std::string::npos) text.replace(at, 16, "time_limit: 100000");
    const std::string p = ::testing::TempDir() + "long_crowded_" + std::to_string(getpid()) + ".yaml";
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }();
  return " run " + path + " --world khepera --agents reactive";
}

TEST(Cli, HelpGoesToStdoutAndExitsZero) {
  CliRun r = run_cli("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: interrap"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

// Every file a user hands the CLI goes through one bounded reader (kb/input_file.h): an endless input
// is refused at once with the file's name, exit 2, whatever the command.
TEST(Cli, AnEndlessInputIsRefusedAtOnceWithItsName) {
  const std::string message =
      "/dev/zero:1:1: error: the file is larger than 16777216 bytes, the most an input file may have\n";
  const CliRun check = run_cli("check /dev/zero");
  EXPECT_EQ(check.exit_code, 2);
  EXPECT_EQ(check.err, message);
  const CliRun scenario = run_cli("run /dev/zero --quiet");
  EXPECT_EQ(scenario.exit_code, 2);
  EXPECT_EQ(scenario.err,
            "/dev/zero:1:1: error: the file is larger than 8388608 bytes, the most a scenario may have\n");
}

TEST(Cli, VersionPrintsTheProjectVersion) {
  CliRun r = run_cli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("interrap 0.", 0), 0u) << r.out;
}

// interrap runs mapf itself and hands every other command to interrap-full beside it (cli/mapf_main.cpp).
// Copied alone into a directory, it still runs mapf, and says what is missing for the rest.
TEST(Cli, InterrapAloneRunsMapfAndNamesTheMissingInterrapFull) {
  const std::string dir = temp_path("alone");
  ASSERT_EQ(run_cli("mkdir -p " + dir + " && cp " + std::string(INTERRAP_CLI) + " " + dir + "/interrap", true)
                .exit_code,
            0);
  CliRun mapf = run_cli(dir + "/interrap mapf --help", true);
  EXPECT_EQ(mapf.exit_code, 0) << mapf.err;
  EXPECT_NE(mapf.out.find("Usage: interrap mapf"), std::string::npos) << mapf.out;
  CliRun run = run_cli(dir + "/interrap --version", true);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(
      run.err.find("interrap: error: cannot start " + dir + "/interrap-full: No such file or directory"),
      std::string::npos)
      << run.err;
  EXPECT_EQ(run.out, "");
  run_cli("rm -rf " + dir, true);
}

TEST(Cli, NoArgumentsRunsTheBuiltInDock) {
  CliRun r = run_cli("");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code;  // 1: some order not done
  EXPECT_NE(r.out.find("| scenario        | default dock (grid world)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| orders          | 12 total"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("interrap --help lists every command"), std::string::npos) << r.err;
}

TEST(Cli, HelpListsTheCommands) {
  CliRun r = run_cli("--help");
  EXPECT_NE(r.out.find("check FILE..."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("run [SCENARIO]"), std::string::npos) << r.out;
}

TEST(Cli, RunTinyInBothWorldsDoesEveryOrderAndWritesTheSummary) {
  for (const char* world : {"grid", "khepera"}) {
    const std::string summary =
        ::testing::TempDir() + "summary_" + world + "_" + std::to_string(getpid()) + ".json";
    CliRun r = run_cli(std::string("run ") + INTERRAP_SOURCE_DIR +
                       "/domains/forks/scenarios/tiny.yaml --world " + world + " --summary-json " + summary);
    EXPECT_EQ(r.exit_code, 0) << world << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("| orders          | 2 total, 2 done, 0 failed "), std::string::npos) << r.out;
    std::FILE* f = std::fopen(summary.c_str(), "r");
    ASSERT_NE(f, nullptr);
    std::string json(4096, '\0');
    json.resize(std::fread(json.data(), 1, json.size(), f));
    std::fclose(f);
    for (const char* key : {"\"orders_total\":2", "\"orders_done\":2", "\"orders_failed\":0",
                            "\"collisions\":", "\"sim_seconds\":", "\"wall_seconds\":", "\"bbc_cycles\":"}) {
      EXPECT_NE(json.find(key), std::string::npos) << key << " in " << json;
    }
  }
}

TEST(Cli, RunReportsABadScenarioWithItsPosition) {
  const std::string path = ::testing::TempDir() + "bad_scenario_" + std::to_string(getpid()) + ".yaml";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("name: x\ndock:\n  size: [4, 4]\nforklifts:\n  - {id: f1, at: [9, 9]}\n", f);
  std::fclose(f);
  CliRun r = run_cli("run " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path + ":5:"), std::string::npos) << r.err;
}

TEST(Cli, CtrlCStopsARunAndStillPrintsTheSummary) {
  // A long KHEPERA run; SIGINT comes once its first cycle is in the trace (a fixed 0.3 s was at times
  // before the handler was in place under ASan on a loaded machine, and the signal killed the process).
  const std::string trace = temp_path("interrupted.jsonl");
  CliRun r = run_cli("sh -c '" + std::string(INTERRAP_CLI) + long_run_args() + " --trace " + trace +
                         " & p=$!; i=0; while [ ! -s " + trace +
                         " ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i+1)); done; kill -INT $p; wait $p'",
                     /*raw=*/true);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;  // orders were left undone
  EXPECT_NE(r.out.find("| scenario        | crowded dock (khepera world), interrupted "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("the run was interrupted"), std::string::npos) << r.out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(Cli, RunAddsAUsersPatternsAndReportsTheirErrors) {
  const std::string good = temp_path("wait.pob");
  write_text(good,
             "(PoB wait_in_aisle\n  :type reactor\n  :activation object_in_front and in_corridor\n"
             "  :exec_body activate([stand_still]))\n");
  const std::string trace = temp_path("trace.jsonl");
  CliRun r = run_cli("run " + kTiny + " --patterns " + good + " --quiet --trace " + trace);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string bad = temp_path("bad.pob");
  write_text(bad, "(PoB bad\n  :type reactor\n  :activation object_in_front\n  :exec_body ex(fly))\n");
  r = run_cli("run " + kTiny + " --patterns " + bad);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad + ":4:14: error: unknown primitive 'fly'"), std::string::npos) << r.err;
}

// --max-trace-bytes: the trace stops at the limit with a notice line, the run goes on and warns.
TEST(Cli, RunTruncatesTheTraceAtMaxTraceBytesWithANoticeAndAWarning) {
  const std::string trace = temp_path("limited.jsonl");
  CliRun r = run_cli("run " + kTiny + " --quiet --trace " + trace + " --max-trace-bytes 5000");
  EXPECT_EQ(r.exit_code, 0) << r.err;  // every order done: a truncated trace is no failure
  std::ifstream in(trace, std::ios::binary);
  std::vector<std::string> lines;
  std::size_t bytes = 0;
  for (std::string line; std::getline(in, line);) {
    bytes += line.size() + 1;
    lines.push_back(line);
  }
  EXPECT_LE(bytes, 5000u);
  ASSERT_GE(lines.size(), 2u);
  const std::string records = std::to_string(lines.size() - 1);
  EXPECT_EQ(lines.back(),
            "{\"truncated\":\"the trace reached --max-trace-bytes; later records are not written\","
            "\"max_trace_bytes\":5000,\"records\":" +
                records + "}");
  EXPECT_EQ(lines.front().rfind("{\"cycle\":", 0), 0u) << lines.front();
  EXPECT_NE(r.err.find("interrap: warning: the trace '" + trace +
                       "' reached --max-trace-bytes (5000 bytes) after " + records + " records; "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(" later records were not written, and its last line says so\n"), std::string::npos)
      << r.err;
  // The whole trace of the same run is longer, and has no notice.
  const std::string full = temp_path("full.jsonl");
  r = run_cli("run " + kTiny + " --quiet --trace " + full);
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  std::ifstream whole(full, std::ios::binary);
  std::size_t whole_lines = 0;
  std::string last;
  for (std::string line; std::getline(whole, line); ++whole_lines)
    last = line;
  EXPECT_GT(whole_lines, lines.size());
  EXPECT_EQ(last.find("truncated"), std::string::npos);
  // A limit below the smallest is a usage error.
  r = run_cli("run " + kTiny + " --quiet --trace " + full + " --max-trace-bytes 100");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--max-trace-bytes: Value 100 not in range 1024"), std::string::npos) << r.err;
}

// --collect-terms-after: how often the term collector runs does not change the run; 0 turns it off, and
// the summary says what it did. A bad count is a usage error that names the option and the value.
TEST(Cli, CollectTermsAfterChangesNothingButTheCollectorsRow) {
  const std::string often = temp_path("often.jsonl"), never = temp_path("never.jsonl");
  CliRun r = run_cli("run " + kTiny + " --collect-terms-after 50 --trace " + often);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| term collector  | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" collections freed "), std::string::npos) << r.out;
  r = run_cli("run " + kTiny + " --collect-terms-after 0 --trace " + never);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("term collector"), std::string::npos) << r.out;
  EXPECT_EQ(read_file(often), read_file(never));
  for (const char* bad : {"-3", "many", "1.5", ""}) {
    r = run_cli("run " + kTiny + " --quiet --collect-terms-after '" + bad + "'");
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(
        r.err.find(std::string("interrap: error: --collect-terms-after: expected a whole number from 0 to "
                               "18446744073709551615, got '") +
                   bad + "'"),
        std::string::npos)
        << r.err;
  }
  r = run_cli("run " + kTiny + " --steps 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--steps: expected a whole number from 1 to 18446744073709551615, got '0'"),
            std::string::npos)
      << r.err;
}

TEST(Cli, RunSelectsWithTheParametersTuneWrote) {
  const std::string params = temp_path("params.yaml");
  CliRun t = run_cli("tune " + kTiny + " --budget 2 --seeds 1..1 --holdout 2..2 --quiet -o " + params);
  ASSERT_TRUE(t.exit_code == 0 || t.exit_code == 1) << t.err;
  CliRun r =
      run_cli("run " + kTiny + " --params " + params + " --quiet --summary-json " + temp_path("s.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  write_text(params, "selection: dynamic\nparameters:\n  no_such_weight: 1\n");
  r = run_cli("run " + kTiny + " --params " + params);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(params + ":3:3: error:"), std::string::npos) << r.err;
}

// The file shipped beside a scenario for a world (SCENARIO.WORLD.params.yaml) sets dynamic selection by
// default for the agent types it lists under `agents:`; others select statically unless told.
TEST(Cli, TheParametersBesideAScenarioAreTheDefaultForTheAgentsTheyWereTunedFor) {
  const std::string dir = temp_path("beside");
  std::filesystem::create_directories(dir);
  const std::string scenario = dir + "/dock.yaml";
  write_text(scenario, read_file(kTiny));
  write_text(
      dir + "/dock.khepera.params.yaml",
      "selection: dynamic\nagents: [local]\nparameters:\n  dos_weight: 0.2\n  resource_weight: -0.3\n");
  const std::string summary = temp_path("beside.json");
  std::string err;  // the last run's stderr
  auto selection = [&](const std::string& flags) {
    const CliRun r =
        run_cli("run " + scenario + " --steps 5 --quiet --summary-json " + summary + " " + flags);
    EXPECT_NE(r.exit_code, 2) << flags << "\n" << r.err;
    err = r.err;
    const std::string json = read_file(summary);
    const auto at = json.find("\"selection\":\"");
    return at == std::string::npos ? json : json.substr(at + 13, json.find('"', at + 13) - at - 13);
  };
  const std::string beside = "dynamic (" + dir + "/dock.khepera.params.yaml)";
  EXPECT_EQ(selection("--world khepera --agents local"), beside);
  EXPECT_EQ(selection("--world khepera --agents cooperative"),
            "static (" + dir + "/dock.khepera.params.yaml is for local agents)");
  EXPECT_EQ(err, "");
  EXPECT_EQ(selection("--world khepera --agents cooperative --selection dynamic"), beside);
  EXPECT_EQ(err,
            "warning: " + dir + "/dock.khepera.params.yaml was tuned for local agents, not cooperative\n");
  EXPECT_EQ(selection("--world khepera --agents local --selection static"), "static");
  EXPECT_EQ(selection("--world grid --agents local"), "static");  // no dock.grid.params.yaml
  // The shipped crowded dock's file: tuned for cooperative KHEPERA robots.
  const std::string crowded = std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml";
  CliRun r = run_cli("run " + crowded + " --world khepera --steps 5 --quiet --summary-json " + summary);
  EXPECT_NE(read_file(summary).find("\"selection\":\"dynamic (" + std::string(INTERRAP_SOURCE_DIR) +
                                    "/domains/forks/scenarios/crowded.khepera.params.yaml)\""),
            std::string::npos)
      << r.err;
  r = run_cli("run " + crowded + " --world khepera --agents reactive --steps 5 --quiet --summary-json " +
              summary);
  EXPECT_NE(read_file(summary).find("\"selection\":\"static (" + std::string(INTERRAP_SOURCE_DIR) +
                                    "/domains/forks/scenarios/crowded.khepera.params.yaml is for "
                                    "cooperative, local agents)\""),
            std::string::npos)
      << read_file(summary).substr(0, 400);
}

TEST(Cli, SvgMarksTheEventsOfTheRunWhereTheyHappened) {
  const std::string svg = temp_path("aisle.svg");
  const std::string summary = temp_path("aisle.json");
  CliRun r = run_cli("run " + std::string(INTERRAP_SOURCE_DIR) +
                     "/tests/scenarios/aisle.yaml --quiet --svg " + svg + " --summary-json " + summary);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string text = read_file(svg);
  // One mark per joint plan a yielder carried out (the head-on deadlock's, and any later one).
  const std::string json = read_file(summary);
  const auto at = json.find("\"joint_plans_carried_out\":");
  ASSERT_NE(at, std::string::npos) << json;
  const double carried_out =
      std::strtod(json.c_str() + at + std::strlen("\"joint_plans_carried_out\":"), nullptr);
  EXPECT_GE(carried_out, 1.0);
  EXPECT_EQ(static_cast<double>(count(text, "class=\"event joint_plan\"")), carried_out)
      << text.substr(0, 400);
  EXPECT_GE(count(text, "class=\"event replan\""), 2u);
  EXPECT_GE(count(text, "class=\"event blocked\""), 1u);
  EXPECT_NE(text.find("<title>f"), std::string::npos);
}

TEST(Cli, RunRejectsAnUnknownWorld) {
  CliRun r = run_cli("run --world mars");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("mars"), std::string::npos) << r.err;
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  CliRun r = run_cli("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(interrap --help lists the options)"), std::string::npos) << r.err;
}

// A bad flag is one line that names the flag, what it wants and what it got, and points to --help.
TEST(Cli, ABadFlagValueIsOneLineThatNamesTheFlag) {
  CliRun r = run_cli("run --seed abc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err,
            "interrap: error: --seed: expected a whole number from 0 to 18446744073709551615, got 'abc' "
            "(interrap run --help lists the options)\n");
  r = run_cli("plan --timeout soon a.hddl b.hddl");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("--timeout"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("soon"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(interrap plan --help lists the options)"), std::string::npos) << r.err;
}

TEST(Cli, UnknownFlagIsAUsageError) {
  CliRun r = run_cli("--no-such-flag");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--no-such-flag"), std::string::npos) << r.err;
}

TEST(Cli, RunSummaryIsAnAlignedTableWithTheMeanOrderTime) {
  CliRun r = run_cli("run " + kTiny);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  // Every row has the same width, the figure column padded to its widest name.
  std::istringstream lines(r.out);
  std::string line;
  std::size_t width = 0, rows = 0;
  while (std::getline(lines, line)) {
    ASSERT_TRUE(line.front() == '|' && line.back() == '|') << line;
    if (width == 0) width = line.size();
    EXPECT_EQ(line.size(), width) << line;
    ++rows;
  }
  EXPECT_GE(rows, 10u) << r.out;
  EXPECT_EQ(r.out.rfind("| figure          | value ", 0), 0u) << r.out;
  for (const char* row :
       {"| mean order time | ", "| collisions      | 0 (blocked moves)", "| sim time        | ",
        "| wall time       | ", "| BBC cycles      | ", "over 2 done orders)",
        // The layers' counters, a row per group (docs/cli.md).
        "| paths           | reactive 0, local planning 0, cooperative planning 0 ",
        "| deadlocks       | found 0, observed 0, unresolved 0, given up 0, probes 0, forklifts presumed "
        "crashed 0 ",
        "| joint plans     | made 0, carried out 0, refused 0, failed 0 ",
        "| contract net    | awards 2, bids ",
        "| planning        | plans 2, replans 0, goals failed 0, seconds "}) {
    EXPECT_NE(r.out.find(row), std::string::npos) << row << "\n" << r.out;
  }
  EXPECT_EQ(r.out.find("| counters"), std::string::npos) << r.out;  // every counter has its group
}

TEST(Cli, RunWritesTheSameSvgAndHtmlForTheSameRun) {
  const std::string svg = temp_path("dock.svg"), html = temp_path("replay.html");
  CliRun r = run_cli("run " + kTiny + " --quiet --svg " + svg + " --html " + html);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::string first_svg = read_file(svg), first_html = read_file(html);
  EXPECT_EQ(first_svg.rfind("<?xml", 0), 0u);
  for (const char* id :
       {"id=\"shelf-s1\"", "id=\"shelf-s2\"", "id=\"truck-t1\"", "id=\"robot-f1\"", "id=\"path-f1\""}) {
    EXPECT_EQ(count(first_svg, id), 1u) << id;
  }
  EXPECT_NE(first_svg.find("tiny dock: t = "), std::string::npos);
  EXPECT_NE(first_svg.find("orders 2/2 done, 0 failed"), std::string::npos);
  EXPECT_NE(
      first_html.find("<script type=\"application/json\" id=\"replay-data\">{\"scenario\":\"tiny dock\""),
      std::string::npos);
  EXPECT_EQ(first_html.find("src=\"http"), std::string::npos) << "the page must not fetch anything";
  r = run_cli("run " + kTiny + " --quiet --svg " + svg + " --html " + html);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(read_file(svg) == first_svg) << "the SVG differs between two runs";
  EXPECT_TRUE(read_file(html) == first_html) << "the HTML differs between two runs";
}

TEST(Cli, RecordEveryThinsTheReplayFrames) {
  const std::string every1 = temp_path("1.html"), every10 = temp_path("10.html");
  ASSERT_EQ(run_cli("run " + kTiny + " --quiet --html " + every1 + " --record-every 1").exit_code, 0);
  ASSERT_EQ(run_cli("run " + kTiny + " --quiet --html " + every10 + " --record-every 10").exit_code, 0);
  const std::size_t all = count(read_file(every1), "\"step\":");
  const std::size_t thinned = count(read_file(every10), "\"step\":");
  EXPECT_GT(all, 50u);
  EXPECT_EQ(thinned, all / 10 + (all % 10 != 0 ? 1 : 0));  // every 10th step and the last
  EXPECT_NE(read_file(every10).find("\"record_every\":10"), std::string::npos);
}

TEST(Cli, SvgOrHtmlToAnUnwritablePathIsAnInputError) {
  for (const char* flag : {"--svg", "--html"}) {
    const std::string path = "/nonexistent-directory/picture.out";
    CliRun r = run_cli("run " + kTiny + " " + flag + " " + path);
    EXPECT_EQ(r.exit_code, 2) << flag;
    EXPECT_NE(r.err.find(std::string("interrap: error: ") + flag + ": cannot write '" + path + "'"),
              std::string::npos)
        << r.err;
    EXPECT_TRUE(r.out.empty()) << "the run must not start: " << r.out;
  }
}

TEST(Cli, NoProgressBarWhenStderrIsNotATerminal) {
  // 3 s of a long KHEPERA run: long enough for the bar, but stderr is a file here. (A SIGINT while the
  // run still loads, as under a sanitizer on a busy machine, stops it before its first step: exit 1 too.)
  CliRun r = run_cli("sh -c 'exec timeout --preserve-status --signal=INT 3 " + std::string(INTERRAP_CLI) +
                         long_run_args() + "'",
                     /*raw=*/true);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("interrupted"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("cycles/s"), std::string::npos) << r.err;
}

TEST(Cli, ProgressBarOnATerminalIsRedrawnInPlaceAndCleared) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no 'script' to make a terminal";
  // script(1) gives the run a pseudo-terminal; everything it writes comes back on stdout.
  const std::string inner =
      "timeout --preserve-status --signal=INT 2.5 " + std::string(INTERRAP_CLI) + long_run_args();
  CliRun r = run_cli("script -qec \"" + inner + "\" /dev/null", /*raw=*/true);
  EXPECT_NE(r.out.find("cycles/s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/100000.0 s  orders "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\r["), std::string::npos) << r.out;
  // The bar is erased before the summary: blanks, then a carriage return, then the table.
  EXPECT_NE(r.out.find(" \r| figure "), std::string::npos) << r.out;
  // --quiet: no bar and no summary.
  CliRun quiet = run_cli("script -qec \"" + inner + " --quiet\" /dev/null", /*raw=*/true);
  EXPECT_EQ(quiet.out.find("cycles/s"), std::string::npos) << quiet.out;
  EXPECT_EQ(quiet.out.find("| figure"), std::string::npos) << quiet.out;
}

TEST(Cli, BenchListListsTheKnownNames) {
  CliRun r = run_cli("bench --list");
  if (!INTERRAP_BENCHMARKS) {
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("INTERRAP_BUILD_BENCHMARKS=OFF"), std::string::npos) << r.err;
    return;
  }
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* line :
       {"bbc_bench      bench/bbc\n", "compile_bench  bench/planner\n", "coop_bench     bench/coop\n",
        "kb_bench       bench/kb\n", "motion_bench   bench/planner\n", "planner_bench  bench/planner\n",
        "sim_bench      bench/sim\n"}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << " in\n" << r.out;
  }
}

TEST(Cli, BenchRejectsAnUnknownName) {
  CliRun r = run_cli("bench kb_bench no_such_bench");
  EXPECT_EQ(r.exit_code, 2);
  if (INTERRAP_BENCHMARKS) {
    EXPECT_NE(r.err.find("no benchmark program 'no_such_bench' (known: bbc_bench, "), std::string::npos)
        << r.err;
  }
}

TEST(Cli, BenchRunsAProgramAndWritesBothReports) {
  if (!INTERRAP_BENCHMARKS) GTEST_SKIP() << "configured with INTERRAP_BUILD_BENCHMARKS=OFF";
  if (access(INTERRAP_KB_BENCH, X_OK) != 0) GTEST_SKIP() << INTERRAP_KB_BENCH << " is not built";
  const std::string out = temp_path("bench");
  CliRun r = run_cli("bench kb_bench --filter BM_Retract --min-time 0.01 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + out + "/bench_report.md and " + out + "/bench_report.json"),
            std::string::npos)
      << r.out;
  const std::string md = read_file(out + "/bench_report.md");
  const std::string json = read_file(out + "/bench_report.json");
  EXPECT_EQ(md.rfind("# interrap benchmark report\n", 0), 0u) << md;
  for (const char* text : {"| CPU | ", "| cores | ", "| memory | ", "| OS | ", "## kb_bench",
                           "--benchmark_format=json --benchmark_min_time=0.01", "| BM_Retract/"}) {
    EXPECT_NE(md.find(text), std::string::npos) << text << " in\n" << md;
  }
  EXPECT_EQ(md.find("BM_Assert"), std::string::npos) << "the filter was not passed on";
  for (const char* text : {"\"machine\": {", "\"cpu_model\": ", "\"name\": \"kb_bench\"", "\"exit_code\": 0",
                           "\"run_name\": \"BM_Retract/"}) {
    EXPECT_NE(json.find(text), std::string::npos) << text << " in\n" << json;
  }
}

TEST(Cli, EverySubcommandsHelpHasAnExample) {
  for (const char* command : {"check", "run", "plan", "compile", "bench"}) {
    CliRun r = run_cli(std::string(command) + " --help");
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find("Example"), std::string::npos) << command << ":\n" << r.out;
    EXPECT_NE(r.out.find(std::string("  interrap ") + command + " "), std::string::npos) << command << ":\n"
                                                                                         << r.out;
  }
}

}  // namespace
