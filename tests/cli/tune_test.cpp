// `interrap tune`: the parameter file (written, read back, its errors with positions), a tiny tuning
// run on tiny.yaml with every parameter within its range, and deterministic evaluations.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "reactor/selection.h"
#include "tests/command_run.h"

namespace {

using interrap::tests::CliRun;
using interrap::tests::read_file;

std::string temp_path(const std::string& name) {
  return interrap::tests::test_temp_path(name);
}

// Runs `interrap ARGS`, capturing stdout and stderr separately.
CliRun run_cli(const std::string& args) {
  return interrap::tests::run_command(std::string(INTERRAP_CLI) + " " + args);
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The `name: value` lines under `parameters:` of a written YAML parameter file.
std::map<std::string, double> parameters_of(const std::string& yaml) {
  std::map<std::string, double> values;
  std::istringstream in(yaml);
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == "parameters:") {
      inside = true;
      continue;
    }
    if (!inside || line.rfind("  ", 0) != 0) continue;
    const auto colon = line.find(':');
    values[line.substr(2, colon - 2)] = std::stod(line.substr(colon + 1));
  }
  return values;
}

const std::string kTiny = std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/tiny.yaml";
// Two training and two test seeds of tiny.yaml with message drops, so that the seeds matter.
const std::string kTinyRun = kTiny + " --fault drop:0.2 --train-seeds 1..2 --test-seeds 11..12 --quiet";

TEST(Tune, TinyBudgetWritesEveryParameterWithinItsRange) {
  const std::string out = temp_path("tuned.yaml");
  const CliRun r = run_cli("tune " + kTinyRun + " --budget 5 -o " + out);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.err;
  EXPECT_NE(r.out.find("training seeds 1..2: 5 evaluations of GN_DIRECT_L"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("held-out seeds 11..12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| 11   |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| mean |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tuned parameters written to " + out), std::string::npos) << r.out;
  const std::string yaml = read_file(out);
  EXPECT_NE(yaml.find("selection: dynamic\nagents: cooperative\nparameters:\n"), std::string::npos) << yaml;
  const std::map<std::string, double> tuned = parameters_of(yaml);
  const auto ranges = interrap::reactor::DynamicPrioritySelection().parameters();
  ASSERT_EQ(tuned.size(), ranges.size()) << yaml;
  for (const auto& p : ranges) {
    ASSERT_EQ(tuned.count(p.name), 1u) << p.name << "\n" << yaml;
    EXPECT_GE(tuned.at(p.name), p.lower) << p.name;
    EXPECT_LE(tuned.at(p.name), p.upper) << p.name;
  }
}

TEST(Tune, ParameterFileRoundTrips) {
  // Budget 1 evaluates the starting point only: the tuned parameters are the ones read.
  const std::string start = temp_path("start.yaml");
  write_file(start,
             "# a start\nselection: dynamic\nparameters:\n  class_weight.physical: 4.25\n  dos_weight: -1.5\n"
             "  waiting_weight: 0.1\n");
  const std::string first = temp_path("first.yaml");
  CliRun r = run_cli("tune " + kTinyRun + " --budget 1 --params " + start + " -o " + first);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.err;
  const std::map<std::string, double> read = parameters_of(read_file(first));
  EXPECT_EQ(read.at("class_weight.physical"), 4.25);
  EXPECT_EQ(read.at("class_weight.task"), 2.0);  // not in the file: the default
  EXPECT_EQ(read.at("class_weight.social"), 1.0);
  EXPECT_EQ(read.at("class_weight.optimisation"), 0.0);
  EXPECT_EQ(read.at("dos_weight"), -1.5);
  EXPECT_EQ(read.at("waiting_weight"), 0.1);
  EXPECT_NE(r.out.find("| class_weight.physical     | 3       | 4.25  | 4.2500  | [0, 10] |"),
            std::string::npos)
      << r.out;
  // The written file reads back to the same values, in YAML and in JSON.
  const std::string second = temp_path("second.json");
  r = run_cli("tune " + kTinyRun + " --budget 1 --params " + first + " -o " + second);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.err;
  const std::string json = read_file(second);
  EXPECT_NE(json.find("\"selection\": \"dynamic\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"class_weight.physical\": 4.25,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"waiting_weight\": 0.1\n"), std::string::npos) << json;
  const std::string third = temp_path("third.yaml");
  r = run_cli("tune " + kTinyRun + " --budget 1 --params " + second + " -o " + third);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.err;
  EXPECT_EQ(parameters_of(read_file(third)), read);
}

struct BadParams {
  const char* text;
  const char* message;  // the expected stderr, after the file name
};

TEST(Tune, BadParameterFilesNameTheirPosition) {
  const BadParams cases[] = {
      {"selection: dynamic\nparameters:\n  dos_weight: 1\n  speed: 2\n",
       ":4:3: error: unknown parameter 'speed' (the parameters: class_weight.physical, class_weight.task, "
       "class_weight.social, class_weight.optimisation, dos_weight, resource_weight, waiting_weight)\n"},
      {"parameters:\n  dos_weight: [1\n", ":3:1: error: malformed YAML: end of sequence flow not found\n"},
      {"parameters:\n  dos_weight: fast\n",
       ":2:15: error: parameter 'dos_weight': expected a number, not 'fast'\n"},
      {"parameters:\n  waiting_weight: 7\n",
       ":2:19: error: parameter 'waiting_weight': 7 is outside its range [0, 5]\n"},
      {"parameters:\n  dos_weight: 1\n  dos_weight: 2\n",
       ":3:3: error: parameter 'dos_weight' given twice\n"},
      {"selection: static\nparameters: {}\n",
       ":1:12: error: selection: only 'dynamic' (DynamicPrioritySelection) has parameters\n"},
      {"selection: dynamic\nweights:\n  dos_weight: 1\n",
       ":2:1: error: unknown key 'weights' (a parameter file has 'selection', 'agents' and 'parameters')\n"},
      {"agents: [cooperative, robots]\nparameters:\n  dos_weight: 1\n",
       ":1:23: error: agents: unknown agent type 'robots' (reactive, local or cooperative)\n"},
      {"agents: {cooperative: 1}\nparameters:\n  dos_weight: 1\n",
       ":1:9: error: agents: expected reactive, local or cooperative, or a list of them\n"},
      {"- 1\n- 2\n",
       ":1:1: error: a parameter file is a mapping with 'selection: dynamic' and 'parameters:'\n"},
  };
  int i = 0;
  for (const BadParams& c : cases) {
    const std::string path = temp_path("bad" + std::to_string(i++) + ".yaml");
    write_file(path, c.text);
    const CliRun r =
        run_cli("tune " + kTinyRun + " --budget 1 --params " + path + " -o " + temp_path("out.yaml"));
    EXPECT_EQ(r.exit_code, 2) << c.text;
    EXPECT_EQ(r.err, path + c.message) << c.text;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  const CliRun missing = run_cli("tune " + kTinyRun + " --params /nonexistent/p.yaml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(missing.err, "/nonexistent/p.yaml: error: cannot read the file\n");
}

TEST(Tune, BadFlagsExitTwoWithAMessage) {
  const std::pair<const char*, const char*> cases[] = {
      {"--train-seeds 5..3",
       "interrap tune: error: --train-seeds: '5..3' is empty: the first seed is larger than the last\n"},
      {"--train-seeds x..3",
       "interrap tune: error: --train-seeds: 'x..3' is not a seed range: write A..B (for example 1..4) or "
       "one "
       "seed\n"},
      {"--test-seeds 1..",
       "interrap tune: error: --test-seeds: '1..' is not a seed range: write A..B (for "
       "example 1..4) or one seed\n"},
      {"--train-seeds 1..4 --test-seeds 4..8",
       "interrap tune: error: --test-seeds 4..8 overlaps --train-seeds 1..4: the test seeds must be held "
       "out\n"},
      {"--budget 0", "interrap tune: error: --budget: at least 1 evaluation, not 0\n"},
      {"--budget -3", "interrap tune: error: --budget: at least 1 evaluation, not -3\n"},
      {"--algorithm LD_LBFGS",
       "interrap tune: error: --algorithm: 'LD_LBFGS' is not one of the derivative-free NLopt algorithms "
       "with "
       "bounds: GN_DIRECT_L, GN_DIRECT, GN_DIRECT_L_RAND, GN_CRS2_LM, GN_ISRES, GN_ESCH, LN_BOBYQA, "
       "LN_COBYLA, "
       "LN_SBPLX, LN_NEWUOA_BOUND, LN_NELDERMEAD, LN_PRAXIS\n"},
  };
  for (const auto& [flags, message] : cases) {
    const CliRun r = run_cli("tune " + kTiny + " " + flags + " -o " + temp_path("out.yaml"));
    EXPECT_EQ(r.exit_code, 2) << flags;
    EXPECT_EQ(r.err, message) << flags;
  }
}

// The table rows of the held-out seeds: everything from "held-out seeds" to "tuned parameters".
std::string held_out_table(const std::string& out) {
  const auto from = out.find("held-out seeds");
  const auto to = out.find("tuned parameters written");
  return from == std::string::npos || to == std::string::npos ? std::string() : out.substr(from, to - from);
}

TEST(Tune, EvaluationIsDeterministic) {
  // The same flags twice, once with two simulations at a time: the same numbers, the same file.
  const std::string a = temp_path("a.yaml"), b = temp_path("b.yaml");
  const CliRun first = run_cli("tune " + kTinyRun + " --budget 4 --jobs 1 -o " + a);
  const CliRun second = run_cli("tune " + kTinyRun + " --budget 4 --jobs 2 -o " + b);
  ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 1) << first.err;
  EXPECT_EQ(second.exit_code, first.exit_code);
  const std::string table = held_out_table(first.out);
  ASSERT_FALSE(table.empty()) << first.out;
  EXPECT_NE(table.find("held-out seeds 11..12 (orders done of 2, collisions, mean order time)"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| seed | static: done | collisions | time (s) | defaults: done |"), std::string::npos)
      << table;
  // The verdict is against static selection, which a run without a parameter file uses.
  // Exit 1 exactly when the paired comparison finds tuned significantly worse.
  const bool beats = first.out.find(
                         "tuned beats static selection on the held-out seeds (per seed, 95% "
                         "interval): ") != std::string::npos;
  const bool unclear = first.out.find(
                           "tuned does not differ significantly from static selection on the "
                           "held-out seeds (per seed, 95% interval): ") != std::string::npos;
  const bool worse = first.out.find(
                         "tuned is worse than static selection on the held-out seeds (per "
                         "seed, 95% interval): ") != std::string::npos;
  const bool tie = first.out.find(
                       "tuned ties with static selection on the held-out seeds (per seed, 95% "
                       "interval): ") != std::string::npos;
  EXPECT_EQ(int(beats) + int(unclear) + int(worse) + int(tie), 1) << first.out;
  EXPECT_EQ(first.exit_code, worse ? 1 : 0) << first.out;
  EXPECT_EQ(held_out_table(second.out), table);
  EXPECT_EQ(parameters_of(read_file(a)), parameters_of(read_file(b)));
  // The message drops make the two seeds differ, so the comparison is not trivially one run.
  EXPECT_NE(table.find("| 11   |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 12   |"), std::string::npos) << table;
}

}  // namespace
