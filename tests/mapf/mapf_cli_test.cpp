// `interrap mapf` as a user meets it: diagnostics with file:line:col and exit 2 for bad files and flags,
// the summary table, the LaCAM3 result file that the validator accepts, the JSON summary.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/command_run.h"
#include "warehouse/lacam_result.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace {

const std::string kTestsDir = std::string(INTERRAP_SOURCE_DIR) + "/tests/mapf";
const std::string kWarehouseDir = std::string(INTERRAP_DATA_DIR) + "/mapf";

using interrap::tests::CliRun;

std::string temp_file(const std::string& what) {
  return interrap::tests::test_temp_path(what);
}

std::string slurp(const std::string& path) {
  return interrap::tests::read_file(path);
}

// Runs `interrap mapf ARGS` in tests/mapf, so that diagnostics name the files as given.
CliRun mapf(const std::string& args) {
  return interrap::tests::run_command("cd '" + kTestsDir + "' && '" + std::string(INTERRAP_CLI) + "' mapf " +
                                      args);
}

TEST(MapfCli, UnknownCellIsAPositionedErrorAndExit2) {
  const CliRun r = mapf("bad_cell.map good.scen --agents 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, slurp(kTestsDir + "/bad_cell.map.expected"));
  EXPECT_EQ(r.out, "");
}

TEST(MapfCli, RowsOutsideTheMapAndWrongRowLengthsAreErrors) {
  const CliRun rows = mapf("bad_rows.map good.scen --agents 1");
  EXPECT_EQ(rows.exit_code, 2);
  EXPECT_EQ(rows.err, slurp(kTestsDir + "/bad_rows.map.expected"));
  const CliRun extra = mapf("extra_rows.map good.scen --agents 1");
  EXPECT_EQ(extra.exit_code, 2);
  EXPECT_EQ(extra.err, slurp(kTestsDir + "/extra_rows.map.expected"));
}

TEST(MapfCli, StartOnAnObstacleAndGoalOutsideTheMapAreErrors) {
  const CliRun r = mapf("good.map bad_agents.scen --agents 5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, slurp(kTestsDir + "/bad_agents.scen.expected"));
}

TEST(MapfCli, MoreAgentsThanTheFileHasIsAnError) {
  const CliRun r = mapf("good.map good.scen --agents 4");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "good.scen:1:1: error: expected at most 3 agents (the rows of the file), asked for 4\n");
}

TEST(MapfCli, MissingFileIsOneDiagnostic) {
  const CliRun r = mapf("nothing_here.map good.scen --agents 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nothing_here.map"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
}

TEST(MapfCli, BadFlagsSayWhatTheyWant) {
  const CliRun zero = mapf("good.map good.scen --agents 0");
  EXPECT_EQ(zero.exit_code, 2);
  EXPECT_EQ(zero.err,
            "interrap: error: --agents: expected a whole number from 1 to 18446744073709551615, got '0' "
            "(interrap mapf --help lists the options)\n");
  const CliRun word = mapf("good.map good.scen --agents many");
  EXPECT_EQ(word.exit_code, 2);
  EXPECT_NE(word.err.find("--agents: expected a whole number from 1"), std::string::npos) << word.err;
  const CliRun threads = mapf("good.map good.scen --agents 1 --threads 0");
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_NE(threads.err.find("--threads"), std::string::npos) << threads.err;
  const CliRun missing = mapf("good.map good.scen");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("--agents is required"), std::string::npos) << missing.err;
}

TEST(MapfCli, SolvesGoodScenarioWritesResultAndSummary) {
  const std::string out = temp_file("result.txt");
  const std::string json = temp_file("summary.json");
  const CliRun r = mapf("good.map good.scen --agents 3 --out " + out + " --summary-json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| solved | yes |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| conflicts (validator) | 0 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| fallback (configuration search) | not needed |"), std::string::npos) << r.out;
  interrap::kb::Diagnostics d;
  auto result = interrap::warehouse::load_lacam_result(out, d);
  ASSERT_TRUE(result) << d.format();
  EXPECT_EQ(result->agents, 3);
  EXPECT_EQ(result->map_file, "good.map");
  EXPECT_TRUE(result->solved);
  // The fleet's figures on good.map (tests/domains/movingai_test.cpp draws it): agent 1 steps aside into
  // (3, 3) and back to let agent 0 pass, two steps over its shortest path.
  EXPECT_EQ(result->soc_lb, 19);
  EXPECT_EQ(result->soc, 21);
  auto map = interrap::warehouse::load_map(kTestsDir + "/good.map", d);
  ASSERT_TRUE(map);
  const auto v = interrap::warehouse::validate(*map, result->starts, result->goals, result->solution);
  EXPECT_TRUE(v.valid());
  EXPECT_EQ(v.sum_of_costs, result->soc);
  const std::string summary = slurp(json);
  EXPECT_NE(summary.find("\"solved\": true"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"conflicts\": 0"), std::string::npos) << summary;
}

TEST(MapfCli, SvgReplayHasTheMapAndOneAnimatedDotPerAgent) {
  const std::string svg = temp_file("replay.svg");
  const CliRun r = mapf("good.map good.scen --agents 3 --svg " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = slurp(svg);
  EXPECT_TRUE(text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"48\" height=\"32\""))
      << text.substr(0, 200);
  std::size_t dots = 0;
  for (std::size_t at = text.find("<circle"); at != std::string::npos; at = text.find("<circle", at + 1))
    ++dots;
  EXPECT_EQ(dots, 3u);
  // Agent 0 goes from (0, 0) down to (0, 2), then east to (5, 2): x centres 4, 12, ... at 8 pixels a cell.
  EXPECT_NE(text.find("<circle id=\"a0\" cx=\"4\" cy=\"4\""), std::string::npos) << text;
  EXPECT_NE(text.find("attributeName=\"cx\" dur=\"1.1s\" values=\"4;4;4;12;20;28;36;44;44;44;44\""),
            std::string::npos)
      << text;
  // good.map's blocked cells: the run (1, 1)-(2, 1) is one rectangle.
  EXPECT_NE(text.find("<rect x=\"8\" y=\"8\" width=\"16\" height=\"8\"/>"), std::string::npos) << text;
}

TEST(MapfCli, LifelongFlagsWithoutTheirModeOrStepsAreErrors) {
  const CliRun r = mapf("good.map good.scen --agents 1 --lifelong");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "interrap mapf: error: --lifelong needs --steps S, the time steps to run\n");
  EXPECT_EQ(r.out, "");
  // The lifelong mode's options mean nothing without it: an error, not a silent ignore.
  const CliRun steps = mapf("good.map good.scen --agents 1 --steps 10");
  EXPECT_EQ(steps.exit_code, 2);
  EXPECT_EQ(steps.err,
            "interrap: error: --steps requires --lifelong (interrap mapf --help lists the options)\n");
  const CliRun seed = mapf("good.map good.scen --agents 1 --seed 3");
  EXPECT_EQ(seed.exit_code, 2);
  EXPECT_EQ(seed.err,
            "interrap: error: --seed requires --lifelong (interrap mapf --help lists the options)\n");
  const CliRun zero = mapf("good.map good.scen --agents 1 --lifelong --steps 0");
  EXPECT_EQ(zero.exit_code, 2);
  EXPECT_NE(zero.err.find("--steps: expected a whole number from 1"), std::string::npos) << zero.err;
  // More agents than the map has room for, in lifelong mode (where rows beyond the file are drawn).
  const CliRun crowd = mapf("good.map good.scen --agents 30 --lifelong --steps 5");
  EXPECT_EQ(crowd.exit_code, 2);
  EXPECT_EQ(crowd.err,
            "good.map:1:1: error: expected room for 30 agents, the largest region of the map has 20 free "
            "cells\n");
}

TEST(MapfCli, LifelongRunPrintsThroughputAndWritesSummaryAndResult) {
  const std::string json = temp_file("lifelong.json");
  const std::string out = temp_file("lifelong.txt");
  const CliRun r = mapf("good.map good.scen --agents 3 --lifelong --steps 300 --seed 2 --summary-json " +
                        json + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| steps | 300 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| collisions (world) | 0 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" tasks per 1,000 steps |"), std::string::npos) << r.out;
  const std::string summary = slurp(json);
  EXPECT_NE(summary.find("\"mode\": \"lifelong\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"steps\": 300"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"tasks_finished\": 0,"), std::string::npos) << summary;
  // The result file in LaCAM3's shape: 301 steps of 3 cells, the figures as extra keys.
  interrap::kb::Diagnostics d;
  auto result = interrap::warehouse::load_lacam_result(out, d);
  ASSERT_TRUE(result) << d.format();
  EXPECT_EQ(result->agents, 3);
  EXPECT_EQ(result->solver, "interrap-fleet-lifelong");
  ASSERT_EQ(result->solution.size(), 301u);
  EXPECT_EQ(result->solution.front(), result->starts);
  bool has_throughput = false;
  for (const auto& [key, value] : result->extra)
    has_throughput = has_throughput || key == "throughput";
  EXPECT_TRUE(has_throughput);
}

// The frames of a replay page: the lines between "frames":[ and ]}; each [c,c,...] with one cell per agent.
std::vector<std::string> replay_frames(const std::string& page) {
  std::vector<std::string> frames;
  const std::size_t begin = page.find("\"frames\":[\n");
  const std::size_t end = page.find("]};", begin);
  if (begin == std::string::npos || end == std::string::npos) return frames;
  std::istringstream in(page.substr(begin + 11, end - begin - 11));
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) frames.push_back(line);
  return frames;
}

TEST(MapfCli, HtmlReplayHasControlsAndOneFramePerStepWithEveryAgent) {
  const std::string html = temp_file("replay.html");
  const std::string out = temp_file("replay_result.txt");
  const CliRun r = mapf("good.map good.scen --agents 3 --html " + html + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string page = slurp(html);
  EXPECT_TRUE(page.starts_with("<!DOCTYPE html>")) << page.substr(0, 100);
  EXPECT_NE(page.find("<button id=\"play\""), std::string::npos);
  EXPECT_NE(page.find("<input id=\"step\" type=\"range\""), std::string::npos);
  EXPECT_NE(page.find("<select id=\"speed\">"), std::string::npos);
  // Self-contained: nothing fetched.
  EXPECT_EQ(page.find("src="), std::string::npos);
  EXPECT_EQ(page.find("http"), std::string::npos);
  interrap::kb::Diagnostics d;
  auto result = interrap::warehouse::load_lacam_result(out, d);
  ASSERT_TRUE(result) << d.format();
  const std::size_t steps = result->solution.size();
  EXPECT_NE(page.find("\"agents\":3,\"steps\":" + std::to_string(steps) + ","), std::string::npos);
  const std::vector<std::string> frames = replay_frames(page);
  ASSERT_EQ(frames.size(), steps);
  // Step 0: agents at (0, 0), (5, 0), (3, 2): cells 0, 5 and 2 * 6 + 3.
  EXPECT_EQ(frames.front(), "[0,5,15],");
  // The last step: the goals (5, 2), (0, 3), (1, 0).
  EXPECT_EQ(frames.back(), "[17,18,1]");
  const CliRun lifelong = mapf("good.map good.scen --agents 2 --lifelong --steps 40 --html " + html);
  ASSERT_EQ(lifelong.exit_code, 0) << lifelong.err;
  const std::string lifelong_page = slurp(html);
  EXPECT_NE(lifelong_page.find("\"agents\":2,\"steps\":41,"), std::string::npos);
  EXPECT_EQ(replay_frames(lifelong_page).size(), 41u);
}

TEST(MapfCli, WarehouseResultFileIsByteIdenticalForOneAndTwoThreads) {
  const std::string map = kWarehouseDir + "/warehouse-10-20-10-2-1.map";
  if (!std::filesystem::exists(map)) GTEST_SKIP() << "no movingai data at " << kWarehouseDir;
  // 200 agents: prioritised planning; 400 of even-3: over its budget, then the guided configuration
  // search.
  for (const auto& [scen_name, agents] : {std::pair{"even-5", 200}, std::pair{"even-3", 400}}) {
    const std::string scen = kWarehouseDir + "/warehouse-10-20-10-2-1-" + scen_name + ".scen";
    const std::string one = temp_file("one.txt");
    const std::string two = temp_file("two.txt");
    const std::string args = map + " " + scen + " --agents " + std::to_string(agents);
    ASSERT_EQ(mapf(args + " --threads 1 --out " + one).exit_code, 0);
    ASSERT_EQ(mapf(args + " --threads 2 --out " + two).exit_code, 0);
    // comp_time is the wall time; every other line must be the same.
    auto without_time = [](const std::string& text) {
      std::istringstream in(text);
      std::string line, kept;
      while (std::getline(in, line)) {
        if (!line.starts_with("comp_time=")) kept += line + "\n";
      }
      return kept;
    };
    const std::string a = without_time(slurp(one));
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a, without_time(slurp(two))) << scen_name;
  }
}

TEST(MapfCli, RandomInstanceDrawsTheAgentsFromTheSeed) {
  const std::string summary = temp_file("random.json");
  const CliRun r = mapf("good.map good.scen --agents 5 --random-instance 3 --summary-json " + summary);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| solved | yes |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| agents | 5 on 6 x 4, 1 thread |"), std::string::npos) << r.out;
  // More agents than the scenario's 3 rows: drawn, not read.
  const std::string json = slurp(summary);
  EXPECT_NE(json.find("\"agents\": 5"), std::string::npos) << json;
  EXPECT_NE(json.find("\"conflicts\": 0"), std::string::npos) << json;
  // Another seed, another fleet: the same seed, the same one.
  const CliRun again = mapf("good.map good.scen --agents 5 --random-instance 3");
  const CliRun other = mapf("good.map good.scen --agents 5 --random-instance 4");
  auto soc_line = [](const std::string& out) { return out.substr(out.find("| sum of costs |"), 40); };
  EXPECT_EQ(soc_line(again.out), soc_line(r.out));
  EXPECT_EQ(other.exit_code, 0) << other.err;
  // No room for so many, and no lifelong mode with it.
  const CliRun crowd = mapf("good.map good.scen --agents 30 --random-instance 1");
  EXPECT_EQ(crowd.exit_code, 2);
  EXPECT_EQ(
      crowd.err,
      "good.map:1:1: error: expected room for 30 agents, the largest region of the map has 20 free cells\n");
  // The scenario's rows are still checked against the map, and the seed must be a whole number.
  const CliRun bad_rows = mapf("good.map bad_agents.scen --agents 2 --random-instance 1");
  EXPECT_EQ(bad_rows.exit_code, 2);
  EXPECT_NE(bad_rows.err.find("bad_agents.scen:"), std::string::npos) << bad_rows.err;
  EXPECT_EQ(bad_rows.out, "");
  const CliRun negative = mapf("good.map good.scen --agents 2 --random-instance -1");
  EXPECT_EQ(negative.exit_code, 2);
  EXPECT_NE(negative.err.find("--random-instance: expected a whole number from 0"), std::string::npos)
      << negative.err;
  const CliRun lifelong = mapf("good.map good.scen --agents 2 --random-instance 1 --lifelong --steps 5");
  EXPECT_EQ(lifelong.exit_code, 2);
  EXPECT_EQ(
      lifelong.err,
      "interrap: error: --lifelong excludes --random-instance (interrap mapf --help lists the options)\n");
}

}  // namespace
