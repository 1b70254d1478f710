// The pattern language tested as data. Every tests/patterns/bad/NAME.pob is loaded alone and checked
// against the grid primitives; its diagnostics must equal tests/patterns/bad/NAME.expected exactly. A
// new case is a new pair of files: the list is read from the directory, so no code changes. The good
// files load together without a diagnostic, print and parse back to the same patterns, and `interrap
// check` gives the exit codes and output its help promises.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "domains/primitives.h"
#include "kb/diagnostic.h"
#include "reactor/pattern_library.h"
#include "reactor/pattern_printer.h"
#include "tests/command_run.h"

namespace {

namespace fs = std::filesystem;
using interrap::kb::Diagnostics;
using interrap::reactor::PatternLibrary;

const fs::path kPatternsDir = fs::path(INTERRAP_SOURCE_DIR) / "tests" / "patterns";

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The stems of every *.pob in tests/patterns/DIR, sorted so that the order of the cases is stable.
std::vector<std::string> pattern_files(const std::string& dir) {
  std::vector<std::string> stems;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(kPatternsDir / dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".pob") stems.push_back(entry.path().stem());
  }
  std::sort(stems.begin(), stems.end());
  return stems;
}

// A test name may hold letters, digits and '_' only.
std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

// One bad file ------------------------------------------------------------------------------------

class BadPatternFile : public ::testing::TestWithParam<std::string> {};

TEST_P(BadPatternFile, ReportsExactlyTheExpectedDiagnostics) {
  const std::string stem = GetParam();
  const fs::path pob = kPatternsDir / "bad" / (stem + ".pob");
  const fs::path expected_path = kPatternsDir / "bad" / (stem + ".expected");

  Diagnostics diagnostics;
  PatternLibrary library;
  library.add_text(read_file(pob), "bad/" + stem + ".pob", diagnostics);
  library.check(interrap::domains::grid_primitives(), diagnostics);
  const std::string actual = diagnostics.format();

  // INTERRAP_UPDATE_EXPECTED=1 rewrites the .expected file instead (review the diff before committing).
  if (const char* update = std::getenv("INTERRAP_UPDATE_EXPECTED");
      update != nullptr && std::string(update) == "1") {
    std::ofstream(expected_path, std::ios::binary) << actual;
    return;
  }
  ASSERT_TRUE(fs::exists(expected_path)) << "bad/" << stem << ".pob has no bad/" << stem << ".expected";
  EXPECT_EQ(read_file(expected_path), actual)
      << "diagnostics of tests/patterns/bad/" << stem << ".pob differ from bad/" << stem << ".expected";
  // Every bad file is about a mistake: it reports at least one diagnostic, each with a position.
  EXPECT_FALSE(diagnostics.empty()) << "bad/" << stem << ".pob reports nothing";
  for (const auto& d : diagnostics.all())
    EXPECT_TRUE(d.position.known()) << "bad/" << stem << ".pob: no position in: " << d.format();
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadPatternFile, ::testing::ValuesIn(pattern_files("bad")), test_name);

TEST(PatternCorpus, HasBadFiles) {
  EXPECT_GE(pattern_files("bad").size(), 35u);
}

TEST(PatternCorpus, EveryExpectedFileHasItsPatternFile) {
  for (const auto& entry : fs::directory_iterator(kPatternsDir / "bad")) {
    if (entry.path().extension() != ".expected") continue;
    fs::path pob = entry.path();
    pob.replace_extension(".pob");
    EXPECT_TRUE(fs::exists(pob)) << entry.path().filename() << " has no .pob beside it";
  }
}

// The good files ----------------------------------------------------------------------------------

// Loads every good file into `library` under "good/NAME.pob" and checks it.
void load_good(PatternLibrary& library, Diagnostics& diagnostics) {
  for (const auto& stem : pattern_files("good"))
    library.add_text(read_file(kPatternsDir / "good" / (stem + ".pob")), "good/" + stem + ".pob",
                     diagnostics);
  library.check(interrap::domains::grid_primitives(), diagnostics);
}

TEST(PatternCorpus, GoodFilesLoadTogetherWithoutDiagnostics) {
  ASSERT_FALSE(pattern_files("good").empty());
  Diagnostics diagnostics;
  PatternLibrary library;
  load_good(library, diagnostics);
  EXPECT_TRUE(diagnostics.empty()) << diagnostics.format();
  EXPECT_TRUE(library.checked());
  EXPECT_GE(library.size(), pattern_files("good").size());
}

TEST(PatternCorpus, GoodFilesRoundTripThroughThePrinter) {
  Diagnostics diagnostics;
  PatternLibrary library;
  load_good(library, diagnostics);
  ASSERT_FALSE(diagnostics.has_errors()) << diagnostics.format();

  const std::string printed = interrap::reactor::format_patterns(library.patterns());
  Diagnostics reparse_diagnostics;
  PatternLibrary reparsed;
  reparsed.add_text(printed, "printed.pob", reparse_diagnostics);
  reparsed.check(interrap::domains::grid_primitives(), reparse_diagnostics);
  ASSERT_FALSE(reparse_diagnostics.has_errors()) << reparse_diagnostics.format() << "in:\n" << printed;

  ASSERT_EQ(reparsed.size(), library.size()) << printed;
  for (std::size_t i = 0; i < library.size(); ++i) {
    EXPECT_TRUE(interrap::reactor::same_pattern(library.pattern(i), reparsed.pattern(i)))
        << "pattern " << library.pattern(i).signature() << " changed in the round trip:\n"
        << interrap::reactor::to_string(library.pattern(i)) << "became\n"
        << interrap::reactor::to_string(reparsed.pattern(i));
  }
  EXPECT_EQ(interrap::reactor::format_patterns(reparsed.patterns()), printed);
}

// interrap check ----------------------------------------------------------------------------------

using interrap::tests::CliRun;

// Runs `interrap ARGS` in tests/patterns (so files are named as in the .expected files), capturing
// stdout and stderr separately.
CliRun run_cli(const std::string& args) {
  return interrap::tests::run_command("cd '" + kPatternsDir.string() + "' && '" + std::string(INTERRAP_CLI) +
                                      "' " + args);
}

TEST(PatternCheckCommand, BadFileExitsOneWithTheDiagnosticsOnStderr) {
  const CliRun r = run_cli("check bad/multi_three_frames.pob");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::string expected = read_file(kPatternsDir / "bad" / "multi_three_frames.expected");
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(r.err.substr(0, expected.size()), expected) << r.err;
  EXPECT_EQ(r.err.substr(expected.size()), "3 errors in 1 file\n") << r.err;
}

TEST(PatternCheckCommand, WarningsAloneExitZero) {
  const CliRun r = run_cli("check bad/warn_reactor_no_activation.pob");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, read_file(kPatternsDir / "bad" / "warn_reactor_no_activation.expected"));
}

TEST(PatternCheckCommand, GoodFilesExitZero) {
  std::string files;
  for (const auto& stem : pattern_files("good"))
    files += " good/" + stem + ".pob";
  const CliRun r = run_cli("check" + files);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("no errors"), std::string::npos) << r.out;
}

TEST(PatternCheckCommand, MissingFileExitsTwo) {
  const CliRun r = run_cli("check bad/no_such_file.pob");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "bad/no_such_file.pob: error: cannot read the file\n");
}

}  // namespace
