// The HDDL reader, the total-order HTN planner, the IPC plan format and the plan verifier.
//
// Malformed HDDL is tested as data: every tests/hddl/bad/NAME.hddl must give exactly the diagnostics of
// NAME.expected. A file whose first line is `; domain: PATH` is a problem for the domain at
// tests/hddl/PATH; the others are domains. A new case is a new pair of files. The IPC 2020 data of
// INTERRAP_DATA_DIR/hddl is parsed whole and the first problems are solved; those tests skip when the
// folder is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "kb/diagnostic.h"
#include "planner/hddl_parser.h"
#include "planner/htn_planner.h"
#include "planner/ipc_plan.h"
#include "planner/plan_verifier.h"

namespace {

namespace fs = std::filesystem;
using interrap::kb::Diagnostics;
using namespace interrap::planner;

const fs::path kHddlDir = fs::path(INTERRAP_SOURCE_DIR) / "tests" / "hddl";
const fs::path kDataDir = fs::path(INTERRAP_DATA_DIR) / "hddl";

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> stems(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".hddl") out.push_back(entry.path().stem());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

Domain good_domain(const std::string& name) {
  Diagnostics d;
  auto domain = load_domain((kHddlDir / "good" / name).string(), d);
  EXPECT_TRUE(domain.has_value()) << d.format();
  EXPECT_TRUE(d.empty()) << d.format();
  return domain ? *domain : Domain{};
}

Problem good_problem(const std::string& name, const Domain& domain) {
  Diagnostics d;
  auto problem = load_problem((kHddlDir / "good" / name).string(), domain, d);
  EXPECT_TRUE(problem.has_value()) << d.format();
  EXPECT_TRUE(d.empty()) << d.format();
  return problem ? *problem : Problem{};
}

// The diagnostics of verifying `plan_text` (an IPC plan) for the problem.
std::string verify_text(const Domain& domain, const Problem& problem, const std::string& plan_text) {
  Diagnostics d;
  auto plan = parse_ipc_plan(plan_text, "plan", d);
  if (!plan) return d.format();
  verify_plan(domain, problem, *plan, "plan", d);
  return d.format();
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' is not in the plan:\n" << text;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Malformed HDDL, as data ---------------------------------------------------------------------------

class BadHddlFile : public ::testing::TestWithParam<std::string> {};

TEST_P(BadHddlFile, ReportsExactlyTheExpectedDiagnostics) {
  const std::string stem = GetParam();
  const fs::path file = kHddlDir / "bad" / (stem + ".hddl");
  const fs::path expected_path = kHddlDir / "bad" / (stem + ".expected");
  const std::string text = read_file(file);

  Diagnostics diagnostics;
  const std::string display = "bad/" + stem + ".hddl";
  const std::string marker = "; domain: ";
  if (text.rfind(marker, 0) == 0) {
    const std::string domain_file = text.substr(marker.size(), text.find('\n') - marker.size());
    Diagnostics domain_diagnostics;
    auto domain = load_domain((kHddlDir / domain_file).string(), domain_diagnostics);
    ASSERT_TRUE(domain.has_value()) << domain_diagnostics.format();
    EXPECT_FALSE(parse_problem(text, display, *domain, diagnostics).has_value());
  } else {
    EXPECT_FALSE(parse_domain(text, display, diagnostics).has_value());
  }
  const std::string actual = diagnostics.format();

  // INTERRAP_UPDATE_EXPECTED=1 rewrites the .expected file instead (review the diff before committing).
  if (const char* update = std::getenv("INTERRAP_UPDATE_EXPECTED");
      update != nullptr && std::string(update) == "1") {
    std::ofstream(expected_path, std::ios::binary) << actual;
    return;
  }
  ASSERT_TRUE(fs::exists(expected_path)) << display << " has no bad/" << stem << ".expected";
  EXPECT_EQ(read_file(expected_path), actual);
}

INSTANTIATE_TEST_SUITE_P(Hddl, BadHddlFile, ::testing::ValuesIn(stems(kHddlDir / "bad")), test_name);

TEST(BadHddlFiles, CoverAtLeastTwentyCases) {
  EXPECT_GE(stems(kHddlDir / "bad").size(), 20u);
}

TEST(HddlParser, UnreadableFileIsOneDiagnostic) {
  Diagnostics d;
  EXPECT_FALSE(load_domain("/nonexistent/domain.hddl", d).has_value());
  EXPECT_EQ(d.format(), "/nonexistent/domain.hddl: error: cannot read the file\n");
}

TEST(HddlParser, KeepsPositionsAndTheTotalOrder) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  const Method* carry = domain.find_method("deliver_carry");
  ASSERT_NE(carry, nullptr);
  std::vector<std::string> order;
  for (const auto& s : carry->subtasks)
    order.push_back(s.id);
  EXPECT_EQ(order, (std::vector<std::string>{"fetch", "lift", "bring", "carry"}));
  EXPECT_EQ(carry->position.line, 43u);
  EXPECT_EQ(carry->position.column, 3u);
  EXPECT_EQ(carry->subtasks[0].position.line, 48u);
  const Action* step = domain.find_action("step");
  ASSERT_NE(step, nullptr);
  EXPECT_EQ(step->precondition.children[1].kind, Condition::Kind::disjunction);
  EXPECT_EQ(step->effect.children[2].kind, Effect::Kind::conditional);
  ASSERT_EQ(domain.constants.size(), 1u);
  EXPECT_EQ(domain.constants[0].type, "dock");
}

TEST(HddlParser, NamesAreCaseInsensitive) {
  Diagnostics d;
  auto domain = parse_domain(
      "(DEFINE (DOMAIN Up) (:PREDICATES (P ?X)) (:ACTION Act :PARAMETERS (?X) :EFFECT (p ?x)))", "up", d);
  ASSERT_TRUE(domain.has_value()) << d.format();
  EXPECT_NE(domain->find_action("act"), nullptr);
}

// Random damage to good files: never a crash, an error always has a position, and whatever still
// parses is a problem the planner and the verifier handle.
TEST(HddlParser, DamagedFilesGiveDiagnosticsNotCrashes) {
  const std::string domain_text = read_file(kHddlDir / "good" / "parcel_domain.hddl");
  const std::string problem_text = read_file(kHddlDir / "good" / "parcel_p01.hddl");
  std::mt19937 random(7);
  const std::string inserts[] = {"(", ")", " ", "?", "-", ":", "and ", "(not ", "x", ";"};
  auto damage = [&](std::string text) {
    const int edits = 1 + static_cast<int>(random() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = random() % text.size();
      switch (random() % 3) {
        case 0:
          text.erase(at, 1 + random() % 8);
          break;
        case 1:
          text.insert(at, inserts[random() % std::size(inserts)]);
          break;
        default:
          text[at] = text[random() % text.size()];
      }
    }
    return text;
  };
  int rejected = 0;
  for (int i = 0; i < 400; ++i) {
    const bool damage_domain = i % 2 == 0;
    Diagnostics d;
    std::optional<Domain> parsed_domain =
        parse_domain(damage_domain ? damage(domain_text) : domain_text, "d", d);
    std::optional<Problem> problem;
    if (parsed_domain)
      problem = parse_problem(damage_domain ? problem_text : damage(problem_text), "p", *parsed_domain, d);
    if (!parsed_domain || !problem) {
      ++rejected;
      ASSERT_TRUE(d.has_errors());
      for (const auto& diagnostic : d.all())
        EXPECT_TRUE(diagnostic.position.known()) << diagnostic.format();
      continue;
    }
    const PlanResult result = solve(*parsed_domain, *problem, PlannerOptions{1.0, 5'000});
    if (result) {
      Diagnostics v;
      EXPECT_TRUE(verify_plan(*parsed_domain, *problem, result.plan, "plan", v)) << v.format();
    }
  }
  EXPECT_GT(rejected, 200);
}

// The shared IPC 2020 data --------------------------------------------------------------------------

class SharedData : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::is_directory(kDataDir)) GTEST_SKIP() << "no HDDL data at " << kDataDir << " (INTERRAP_DATA_DIR)";
  }

  static std::vector<fs::path> problems(const std::string& domain) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(kDataDir / domain)) {
      if (e.path().extension() == ".hddl" && e.path().filename() != "domain.hddl") out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  // Solves the first `count` problems of `name` and verifies every plan.
  static void solve_first(const std::string& name, std::size_t count) {
    Diagnostics d;
    auto domain = load_domain((kDataDir / name / "domain.hddl").string(), d);
    ASSERT_TRUE(domain.has_value()) << d.format();
    auto files = problems(name);
    files.resize(std::min(files.size(), count));
    for (const auto& f : files) {
      auto problem = load_problem(f.string(), *domain, d);
      ASSERT_TRUE(problem.has_value()) << d.format();
      const PlanResult result = solve(*domain, *problem, PlannerOptions{10.0, kDefaultNodeLimit});
      ASSERT_EQ(result.status, PlanStatus::solved) << f << ": " << result.status.name();
      EXPECT_FALSE(result.plan.actions.empty());
      Diagnostics v;
      EXPECT_TRUE(verify_plan(*domain, *problem, result.plan, f.filename().string(), v)) << f << "\n"
                                                                                         << v.format();
      Diagnostics r;
      auto back = parse_ipc_plan(format_ipc_plan(result.plan), "plan", r);
      ASSERT_TRUE(back.has_value()) << r.format();
      EXPECT_EQ(*back, result.plan);
    }
  }
};

TEST_F(SharedData, ParsesEveryDomainAndProblemWithoutADiagnostic) {
  std::size_t parsed = 0;
  for (const std::string name : {"Transport", "Depots"}) {
    Diagnostics d;
    auto domain = load_domain((kDataDir / name / "domain.hddl").string(), d);
    ASSERT_TRUE(domain.has_value()) << d.format();
    for (const auto& f : problems(name)) {
      EXPECT_TRUE(load_problem(f.string(), *domain, d).has_value()) << f;
      ++parsed;
    }
    EXPECT_TRUE(d.empty()) << d.format();
  }
  EXPECT_EQ(parsed, 70u);
}

// Every (domain, problem) pair of every folder: one domain.hddl, or pfileNN-domain.hddl beside pfileNN.hddl.
std::vector<std::pair<fs::path, fs::path>> suite_pairs() {
  std::vector<std::pair<fs::path, fs::path>> out;
  std::vector<fs::path> folders;
  for (const auto& e : fs::directory_iterator(kDataDir)) {
    if (e.is_directory()) folders.push_back(e.path());
  }
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(folder)) {
      if (e.path().extension() == ".hddl") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    const bool shared = fs::exists(folder / "domain.hddl");
    for (const auto& f : files) {
      const std::string name = f.filename().string();
      if (name == "domain.hddl" || name.ends_with("-domain.hddl")) continue;
      const fs::path domain = shared ? folder / "domain.hddl" : folder / (f.stem().string() + "-domain.hddl");
      if (fs::exists(domain)) out.emplace_back(domain, f);
    }
  }
  return out;
}

TEST_F(SharedData, ReadsEveryFileOfTheSuite) {
  std::size_t parsed = 0;
  for (const auto& [domain_file, problem_file] : suite_pairs()) {
    Diagnostics d;
    auto domain = load_domain(domain_file.string(), d);
    ASSERT_TRUE(domain.has_value()) << d.format();
    EXPECT_TRUE(load_problem(problem_file.string(), *domain, d).has_value()) << problem_file;
    EXPECT_FALSE(d.has_errors()) << d.format();
    ++parsed;
  }
  EXPECT_GE(parsed, 493u);
}

// "No plan exists" only where the search space is exhausted: no problem of the suite gets that answer
// within a small budget, except the two Towers problems that lack facts (next test).
TEST_F(SharedData, NoProblemOfTheSuiteIsSaidToHaveNoPlan) {
  for (const auto& [domain_file, problem_file] : suite_pairs()) {
    Diagnostics d;
    auto domain = load_domain(domain_file.string(), d);
    ASSERT_TRUE(domain.has_value()) << d.format();
    auto problem = load_problem(problem_file.string(), *domain, d);
    ASSERT_TRUE(problem.has_value()) << d.format();
    const std::string folder = problem_file.parent_path().filename().string();
    const std::string name = problem_file.filename().string();
    if (folder == "Towers" && (name == "pfile_19.hddl" || name == "pfile_20.hddl")) continue;
    PlannerOptions options;
    options.time_limit_seconds = 0.3;
    options.node_limit = 20'000;
    const PlanResult result = solve(*domain, *problem, options);
    EXPECT_NE(result.status, PlanStatus::no_plan_exists) << folder << "/" << name;
    if (result) {
      Diagnostics v;
      EXPECT_TRUE(verify_plan(*domain, *problem, result.plan, name, v)) << folder << "/" << name << "\n"
                                                                        << v.format();
    }
  }
}

// Towers pfile_19 and pfile_20 lack (smallerThan r3 r18), (smallerThan r12 r18) and (smallerThan r15
// r18). The domain only allows the recursive Hanoi plan, whose move 65540 puts r3 on r18: no plan exists,
// and the search proves it after 65539 moves.
TEST_F(SharedData, TowersNineteenAndTwentyHaveNoPlan) {
  Diagnostics d;
  auto domain = load_domain((kDataDir / "Towers" / "domain.hddl").string(), d);
  ASSERT_TRUE(domain.has_value()) << d.format();
  for (const std::string name : {"pfile_19.hddl", "pfile_20.hddl"}) {
    auto problem = load_problem((kDataDir / "Towers" / name).string(), *domain, d);
    ASSERT_TRUE(problem.has_value()) << d.format();
    const bool lacks = std::none_of(problem->init.begin(), problem->init.end(), [](const GroundAtom& a) {
      return a.predicate == "smallerthan" && a.arguments.size() == 2 && a.arguments[0].name == "r3" &&
             a.arguments[1].name == "r18";
    });
    EXPECT_TRUE(lacks) << name;
    PlannerOptions options;
    options.time_limit_seconds = 30.0;
    EXPECT_EQ(solve(*domain, *problem, options).status, PlanStatus::no_plan_exists) << name;
  }
}

TEST_F(SharedData, TheVerifierGivesUpAtItsDeadline) {
  Diagnostics d;
  auto domain = load_domain((kDataDir / "Towers" / "domain.hddl").string(), d);
  ASSERT_TRUE(domain.has_value()) << d.format();
  auto problem = load_problem((kDataDir / "Towers" / "pfile_12.hddl").string(), *domain, d);
  ASSERT_TRUE(problem.has_value()) << d.format();
  const PlanResult result = solve(*domain, *problem);
  ASSERT_TRUE(result) << result.status.name();
  ASSERT_EQ(result.plan.actions.size(), 4095u);
  const auto now = std::chrono::steady_clock::now();
  Diagnostics late;
  EXPECT_EQ(verify_plan_until(*domain, *problem, result.plan, "plan", late, now), std::nullopt);
  EXPECT_TRUE(late.empty()) << late.format();
  Diagnostics in_time;
  EXPECT_EQ(verify_plan_until(*domain, *problem, result.plan, "plan", in_time, now + std::chrono::minutes(1)),
            std::optional<bool>(true));
}

TEST_F(SharedData, SolvesAndVerifiesTheFirstTransportProblems) {
  solve_first("Transport", 6);
}

TEST_F(SharedData, SolvesAndVerifiesTheFirstDepotsProblems) {
  solve_first("Depots", 4);
}

// The planner on hand-written domains ---------------------------------------------------------------

TEST(HtnPlanner, SolvesTheWarehouseAndTheVerifierAccepts) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  const Problem problem = good_problem("warehouse_p01.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  EXPECT_EQ(result.plan.root.size(), 4u);
  EXPECT_EQ(result.plan.actions.back().name, "check_counted");
  Diagnostics d;
  EXPECT_TRUE(verify_plan(domain, problem, result.plan, "plan", d)) << d.format();
}

TEST(HtnPlanner, BacktracksFromTheGoalIntoTheHtnParameters) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  const Problem problem = good_problem("warehouse_goal.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  ASSERT_FALSE(result.plan.decompositions.empty());
  const auto root = std::find_if(result.plan.decompositions.begin(), result.plan.decompositions.end(),
                                 [&](const PlanDecomposition& d) { return d.id == result.plan.root[0]; });
  ASSERT_NE(root, result.plan.decompositions.end());
  EXPECT_EQ(root->arguments, (std::vector<std::string>{"c1", "s2"}));
  Diagnostics d;
  EXPECT_TRUE(verify_plan(domain, problem, result.plan, "plan", d)) << d.format();
}

TEST(HtnPlanner, ProvesThatNoPlanExistsWhenTheSearchSpaceIsFinite) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  const PlanResult result = solve(domain, good_problem("warehouse_unsolvable.hddl", domain));
  EXPECT_EQ(result.status, PlanStatus::no_plan_exists);
  EXPECT_EQ(result.status.name(), "no plan exists");
  EXPECT_FALSE(result);
  EXPECT_TRUE(result.plan.actions.empty());
}

TEST(HtnPlanner, SolvesLeftRecursion) {
  const Domain domain = good_domain("route_domain.hddl");
  const Problem problem = good_problem("route_p01.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  EXPECT_EQ(result.statistics.recursion_bound, 0u);
  Diagnostics d;
  EXPECT_TRUE(verify_plan(domain, problem, result.plan, "plan", d)) << d.format();
}

TEST(HtnPlanner, ProvesThatNoPlanExistsThroughHarmlessRecursionPrunes) {
  const Domain domain = good_domain("route_domain.hddl");
  const PlanResult result = solve(domain, good_problem("route_unreachable.hddl", domain));
  EXPECT_EQ(result.status, PlanStatus::no_plan_exists);
  EXPECT_GT(result.statistics.recursion_prunes, 0u);
  EXPECT_EQ(result.statistics.unresolved_prunes, 0u);
  EXPECT_EQ(result.statistics.recursion_bound, 0u);
}

TEST(HtnPlanner, UnresolvedLeftRecursionEndsAtTheNodeLimitNotWithAFalseProof) {
  const Domain domain = good_domain("route_domain.hddl");
  const Problem problem = good_problem("route_dead_end.hddl", domain);
  const PlanResult result = solve(domain, problem, PlannerOptions{60.0, 20'000});
  EXPECT_EQ(result.status, PlanStatus::node_limit);
  EXPECT_EQ(result.status.name(), "node limit");
  EXPECT_EQ(result.statistics.nodes, 20'000u);
  EXPECT_GT(result.statistics.recursion_bound, 0u);
}

TEST(HtnPlanner, EndsAtTheTimeLimit) {
  const Domain domain = good_domain("route_domain.hddl");
  const Problem problem = good_problem("route_dead_end.hddl", domain);
  HtnPlanner planner(domain, problem);
  const PlanResult result = planner.solve(0.05);
  EXPECT_EQ(result.status, PlanStatus::timeout);
  EXPECT_EQ(result.status.name(), "timeout");
  EXPECT_LT(result.statistics.seconds, 1.0);
}

TEST(HtnPlanner, StatusNames) {
  EXPECT_EQ(PlanStatus(PlanStatus::solved).name(), "solved");
  EXPECT_TRUE(static_cast<bool>(PlanStatus(PlanStatus::solved)));
  EXPECT_FALSE(static_cast<bool>(PlanStatus(PlanStatus::timeout)));
  EXPECT_EQ(PlanStatus(PlanStatus::too_large).name(), "too large");
  EXPECT_EQ(PlanStatus(PlanStatus::memory_limit).name(), "memory limit");
}

// :constraints, a method's and the :htn's ---------------------------------------------------------

TEST(HddlConstraints, AMethodsConstraintsKeepItsParametersApart) {
  const Domain domain = good_domain("pairs_domain.hddl");
  ASSERT_EQ(domain.methods.size(), 2u);
  const Condition& constraints = domain.methods[0].constraints;
  ASSERT_EQ(constraints.kind, Condition::Kind::conjunction);
  ASSERT_EQ(constraints.children.size(), 1u);
  EXPECT_EQ(constraints.children[0].kind, Condition::Kind::negation);
  EXPECT_EQ(constraints.children[0].children[0].kind, Condition::Kind::equality);
  EXPECT_TRUE(is_empty(domain.methods[1].constraints));

  const Problem problem = good_problem("pairs_p01.hddl", domain);
  EXPECT_TRUE(is_empty(problem.htn_constraints));
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  ASSERT_EQ(result.plan.actions.size(), 2u);
  EXPECT_EQ(result.plan.actions[0].name, "start");
  EXPECT_EQ(result.plan.actions[1].name, "do_link");
  // Without the constraint the first binding, (i1 i1), would be taken.
  EXPECT_EQ(result.plan.actions[1].arguments, (std::vector<std::string>{"i1", "i2"}));
  Diagnostics d;
  EXPECT_TRUE(verify_plan(domain, problem, result.plan, "plan", d)) << d.format();
}

TEST(HddlConstraints, PullUpDoesNotTakeAChangedAtomWithoutArgumentsForRigid) {
  // (ready) holds only after (start); pulled up into m_link_two it made the problem look unsolvable.
  const Domain domain = good_domain("pairs_domain.hddl");
  const Problem problem = good_problem("pairs_p01.hddl", domain);
  for (bool pull_up : {true, false}) {
    PlannerOptions options;
    options.pull_up = pull_up;
    EXPECT_EQ(solve(domain, problem, options).status, PlanStatus::solved) << "pull_up " << pull_up;
  }
}

TEST(HddlConstraints, TheHtnsConstraintsBindItsParameters) {
  const Domain domain = good_domain("pairs_domain.hddl");
  const Problem problem = good_problem("pairs_htn.hddl", domain);
  ASSERT_EQ(problem.htn_constraints.children.size(), 3u);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  ASSERT_EQ(result.plan.actions.size(), 2u);
  const auto& args = result.plan.actions[1].arguments;
  ASSERT_EQ(args.size(), 2u);
  EXPECT_NE(args[0], args[1]);
  EXPECT_NE(args[0], "i1");
  EXPECT_NE(args[1], "i3");
  Diagnostics d;
  EXPECT_TRUE(verify_plan(domain, problem, result.plan, "plan", d)) << d.format();
}

TEST(HddlConstraints, TheVerifierNamesBrokenConstraints) {
  const Domain domain = good_domain("pairs_domain.hddl");
  const Problem problem = good_problem("pairs_p01.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  std::string text = format_ipc_plan(result.plan);
  for (auto at = text.find("i1 i2"); at != std::string::npos; at = text.find("i1 i2"))
    text.replace(at, 5, "i1 i1");
  const std::string found = verify_text(domain, problem, text);
  EXPECT_NE(found.find("the constraints of method 'm_link_two' do not hold: (not (= i1 i1)) is false"),
            std::string::npos)
      << found;
}

TEST(HddlConstraints, TheVerifierChecksTheHtnsConstraints) {
  const Domain domain = good_domain("pairs_domain.hddl");
  const Problem problem = good_problem("pairs_htn.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result) << result.status.name();
  const std::string x = result.plan.actions[1].arguments[0];
  const std::string y = result.plan.actions[1].arguments[1];
  // Link (x x): every method is still followed, only the :htn's (not (= ?x ?y)) is broken.
  std::string text = format_ipc_plan(result.plan);
  for (auto at = text.find(x + " " + y); at != std::string::npos; at = text.find(x + " " + y))
    text.replace(at, x.size() + 1 + y.size(), x + " " + x);
  const std::string found = verify_text(domain, problem, text);
  EXPECT_NE(found.find("the :constraints of the :htn do not hold for the root tasks: (not (= " + x + " " + x +
                       ")) is false"),
            std::string::npos)
      << found;
}

// Limits -------------------------------------------------------------------------------------------

// One method with six free parameters over 40 objects whose precondition is a disjunction, decided only
// when all six are bound (it mentions two): 4 * 10^9 bindings in one search node.
Domain explosive_domain() {
  Diagnostics d;
  auto domain = parse_domain(R"(
    (define (domain explosive)
      (:requirements :typing :hierarchy :disjunctive-preconditions :method-preconditions)
      (:types thing)
      (:predicates (never) (q ?a ?f - thing))
      (:task go :parameters ())
      (:method m :parameters (?a ?b ?c ?d ?e ?f - thing) :task (go)
        :precondition (or (never) (q ?a ?f))
        :ordered-subtasks (step))
      (:action step :parameters ()))
  )",
                             "explosive", d);
  EXPECT_TRUE(domain.has_value()) << d.format();
  return domain ? *domain : Domain{};
}

Problem explosive_problem(const Domain& domain) {
  std::string text = "(define (problem p) (:domain explosive) (:objects";
  for (int i = 0; i < 40; ++i)
    text += " o" + std::to_string(i);
  text += " - thing) (:htn :ordered-subtasks (go)) (:init))";
  Diagnostics d;
  auto problem = parse_problem(text, "p", domain, d);
  EXPECT_TRUE(problem.has_value()) << d.format();
  return problem ? *problem : Problem{};
}

TEST(HtnPlanner, KeepsTheTimeLimitInsideOneLongNode) {
  const Domain domain = explosive_domain();
  const Problem problem = explosive_problem(domain);
  PlannerOptions options;
  options.time_limit_seconds = 0.2;
  const PlanResult result = solve(domain, problem, options);
  EXPECT_EQ(result.status, PlanStatus::timeout);
  EXPECT_LE(result.statistics.nodes, 2u);
  EXPECT_LT(result.statistics.seconds, 0.5);
}

TEST(HtnPlanner, CountsTheTimeLimitFromTheGivenStart) {
  const Domain domain = good_domain("route_domain.hddl");
  const Problem problem = good_problem("route_p01.hddl", domain);
  PlannerOptions options;
  options.time_limit_seconds = 1.0;
  options.start = std::chrono::steady_clock::now() - std::chrono::seconds(2);  // spent reading, say
  const PlanResult result = solve(domain, problem, options);
  EXPECT_EQ(result.status, PlanStatus::timeout);
}

TEST(HtnPlanner, EndsAtTheMemoryLimitWithAStatusNotAnAbort) {
  const Domain domain = good_domain("route_domain.hddl");
  const Problem problem = good_problem("route_dead_end.hddl", domain);
  PlannerOptions options;
  options.memory_limit_bytes = 1;  // less than any process has: the first reading ends the search
  const PlanResult result = solve(domain, problem, options);
  EXPECT_EQ(result.status, PlanStatus::memory_limit);
  EXPECT_EQ(result.status.name(), "memory limit");
  EXPECT_TRUE(result.plan.actions.empty());
}

TEST(HtnPlanner, SolvesAnEmptyNetworkWithTheEmptyPlan) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  Diagnostics d;
  auto problem = parse_problem(
      "(define (problem e) (:domain warehouse) (:objects r1 - robot) (:htn :parameters () :ordered-subtasks "
      "())"
      " (:init (at r1 home)))",
      "e", domain, d);
  ASSERT_TRUE(problem.has_value()) << d.format();
  const PlanResult result = solve(domain, *problem);
  ASSERT_TRUE(result);
  EXPECT_EQ(format_ipc_plan(result.plan), "==>\nroot\n<==\n");
}

// A random warehouse problem: a few places with random one-way links, robots, crates and tasks.
std::string random_warehouse(std::mt19937& random) {
  auto pick = [&](int n) { return static_cast<int>(random() % static_cast<unsigned>(n)); };
  const int shelves = 2 + pick(3);
  const int robots = 1 + pick(2);
  const int crates = 1 + pick(3);
  auto place = [&](int i) { return i == 0 ? std::string("home") : "s" + std::to_string(i); };
  std::string text = "(define (problem random) (:domain warehouse) (:objects";
  for (int r = 1; r <= robots; ++r)
    text += " r" + std::to_string(r);
  text += " - robot";
  for (int c = 1; c <= crates; ++c)
    text += " c" + std::to_string(c);
  text += " - crate";
  for (int i = 1; i <= shelves; ++i)
    text += " " + place(i);
  text += " - shelf) (:htn :parameters () :ordered-subtasks (and";
  const int tasks = 1 + pick(3);
  for (int t = 0; t < tasks; ++t) {
    if (pick(3) == 0) {
      text += " (go r" + std::to_string(1 + pick(robots)) + " " + place(pick(shelves + 1)) + ")";
    } else {
      text += " (deliver c" + std::to_string(1 + pick(crates)) + " " + place(pick(shelves + 1)) + ")";
    }
  }
  text += ")) (:init";
  for (int r = 1; r <= robots; ++r)
    text +=
        " (at r" + std::to_string(r) + " " + place(pick(shelves + 1)) + ") (free r" + std::to_string(r) + ")";
  for (int c = 1; c <= crates; ++c)
    text += " (on c" + std::to_string(c) + " " + place(pick(shelves + 1)) + ")";
  for (int a = 0; a <= shelves; ++a) {
    for (int b = 0; b <= shelves; ++b) {
      if (a != b && pick(5) < 2) text += " (link " + place(a) + " " + place(b) + ")";
    }
  }
  text += ")";
  if (pick(3) == 0) text += " (:goal (on c1 " + place(pick(shelves + 1)) + "))";
  return text + ")";
}

// Pull-up and failure learning only prune: on small problems whose search spaces both configurations
// exhaust, they give the same answer, and every plan verifies.
TEST(HtnPlanner, PruningNeverChangesTheAnswerOnRandomWarehouses) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  std::mt19937 random(20260101);
  int solvable = 0;
  int unsolvable = 0;
  for (int i = 0; i < 300; ++i) {
    const std::string text = random_warehouse(random);
    Diagnostics d;
    auto problem = parse_problem(text, "random", domain, d);
    ASSERT_TRUE(problem.has_value()) << d.format() << text;
    PlannerOptions full{5.0, 200'000};
    PlannerOptions plain = full;
    plain.pull_up = false;
    plain.learn_failures = false;
    const PlanResult a = solve(domain, *problem, full);
    const PlanResult b = solve(domain, *problem, plain);
    ASSERT_TRUE(a.status == PlanStatus::solved || a.status == PlanStatus::no_plan_exists) << text;
    ASSERT_TRUE(b.status == PlanStatus::solved || b.status == PlanStatus::no_plan_exists) << text;
    EXPECT_EQ(a.status, b.status) << text;
    for (const PlanResult* r : {&a, &b}) {
      if (!*r) continue;
      Diagnostics v;
      EXPECT_TRUE(verify_plan(domain, *problem, r->plan, "plan", v)) << text << "\n" << v.format();
    }
    (a ? solvable : unsolvable) += 1;
  }
  // Both answers are common, so the comparison means something.
  EXPECT_GT(solvable, 50);
  EXPECT_GT(unsolvable, 50);
}

// A random parcel problem: places on random one-way roads, vans with one to two places of room,
// parcels (some fragile) to deliver.
std::string random_parcel(std::mt19937& random) {
  auto pick = [&](int n) { return static_cast<int>(random() % static_cast<unsigned>(n)); };
  const int places = 3 + pick(3);
  const int vans = 1 + pick(2);
  const int parcels = 1 + pick(3);
  auto place = [](int i) { return "p" + std::to_string(i); };
  std::string text = "(define (problem random) (:domain parcel) (:objects";
  for (int x = 1; x <= parcels; ++x)
    text += " x" + std::to_string(x);
  text += " - parcel";
  for (int v = 1; v <= vans; ++v)
    text += " v" + std::to_string(v);
  text += " - van";
  for (int i = 0; i < places; ++i)
    text += " " + place(i);
  text += " - place l0 l1 l2 - level) (:htn :parameters () :ordered-subtasks (and";
  for (int x = 1; x <= parcels; ++x) {
    if (pick(4) != 0) text += " (deliver x" + std::to_string(x) + " " + place(pick(places)) + ")";
  }
  text += ")) (:init (next l0 l1) (next l1 l2)";
  for (int x = 1; x <= parcels; ++x) {
    text += " (at x" + std::to_string(x) + " " + place(pick(places)) + ")";
    if (pick(3) == 0) text += " (fragile x" + std::to_string(x) + ")";
  }
  for (int v = 1; v <= vans; ++v) {
    const std::string van = "v" + std::to_string(v);
    text += " (at " + van + " " + place(pick(places)) + ") (room " + van + (pick(2) ? " l1)" : " l2)");
    if (pick(2) == 0) text += " (padded " + van + ")";
  }
  for (int a = 0; a < places; ++a) {
    for (int b = 0; b < places; ++b) {
      if (a != b && pick(3) == 0) text += " (road " + place(a) + " " + place(b) + ")";
    }
  }
  return text + "))";
}

// With left recursion only the pruned search can prove that no plan exists (the plain one raises its
// recursion bound until the node limit), so the pruned one must solve whatever the plain one solves,
// and must not call a problem unsolvable that the plain one solves.
TEST(HtnPlanner, PruningNeverLosesAPlanOnRandomParcels) {
  const Domain domain = good_domain("parcel_domain.hddl");
  std::mt19937 random(20260102);
  int solved = 0;
  int proven = 0;
  for (int i = 0; i < 150; ++i) {
    const std::string text = random_parcel(random);
    Diagnostics d;
    auto problem = parse_problem(text, "random", domain, d);
    ASSERT_TRUE(problem.has_value()) << d.format() << text;
    PlannerOptions full{5.0, 50'000};
    PlannerOptions plain = full;
    plain.pull_up = false;
    plain.learn_failures = false;
    const PlanResult a = solve(domain, *problem, full);
    const PlanResult b = solve(domain, *problem, plain);
    if (b) {
      EXPECT_TRUE(a) << text;
    }
    if (a) {
      Diagnostics v;
      EXPECT_TRUE(verify_plan(domain, *problem, a.plan, "plan", v)) << text << "\n" << v.format();
      ++solved;
    } else if (a.status == PlanStatus::no_plan_exists) {
      EXPECT_FALSE(b) << text;
      ++proven;
    }
  }
  EXPECT_GT(solved, 30);
  EXPECT_GT(proven, 30);
}

// The verifier rejects corrupted plans --------------------------------------------------------------

class CorruptedPlan : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = good_domain("route_domain.hddl");
    problem_ = good_problem("route_p01.hddl", domain_);
    const PlanResult result = solve(domain_, problem_);
    ASSERT_TRUE(result);
    text_ = format_ipc_plan(result.plan);
    // The plan these tests corrupt; a change in the search order shows up here first.
    ASSERT_EQ(text_,
              "==>\n"
              "0 drive truck a d\n"
              "1 drive truck d e\n"
              "2 drive truck e f\n"
              "3 drive truck f a\n"
              "4 drive truck a b\n"
              "5 drive truck b a\n"
              "root 6 12\n"
              "6 tour truck d b -> tour_two 7 8\n"
              "7 get_to truck d -> drive_there 0\n"
              "8 get_to truck b -> drive_via 9 4\n"
              "9 get_to truck a -> drive_via 10 3\n"
              "10 get_to truck f -> drive_via 11 2\n"
              "11 get_to truck e -> drive_there 1\n"
              "12 get_to truck a -> drive_there 5\n"
              "<==\n");
  }
  Domain domain_;
  Problem problem_;
  std::string text_;
};

TEST_F(CorruptedPlan, TheOriginalIsValid) {
  EXPECT_EQ(verify_text(domain_, problem_, text_), "");
}

TEST_F(CorruptedPlan, AnUnknownActionIsRejected) {
  EXPECT_EQ(verify_text(domain_, problem_, replace_once(text_, "1 drive truck d e", "1 fly truck d e")),
            "plan:3:1: error: action 1 'fly truck d e': unknown action 'fly'\n"
            "plan:14:1: error: task 11 'get_to truck e': subtask 1 of method 'drive_there' is 'drive truck "
            "?from e', "
            "but the line lists action 1 'fly truck d e'\n");
}

TEST_F(CorruptedPlan, AWrongActionArgumentBreaksTheDecomposition) {
  EXPECT_EQ(verify_text(domain_, problem_, replace_once(text_, "2 drive truck e f", "2 drive truck e a")),
            "plan:13:1: error: task 10 'get_to truck f': subtask 2 of method 'drive_via' is 'drive truck e "
            "f', but the "
            "line lists action 2 'drive truck e a'\n");
}

TEST_F(CorruptedPlan, AnInapplicableActionIsRejected) {
  // Without the chord a-d the first drive has no road; the plan is otherwise well formed.
  Problem no_chord = problem_;
  no_chord.init.erase(std::remove_if(no_chord.init.begin(), no_chord.init.end(),
                                     [](const GroundAtom& a) {
                                       return a.predicate == "road" && a.arguments[0].name == "a" &&
                                              a.arguments[1].name == "d";
                                     }),
                      no_chord.init.end());
  EXPECT_EQ(
      verify_text(domain_, no_chord, text_),
      "plan:2:1: error: action 0 'drive truck a d' (step 1) is not applicable: (road a d) does not hold\n");
}

TEST_F(CorruptedPlan, AMethodOfAnotherTaskIsRejected) {
  EXPECT_EQ(
      verify_text(domain_, problem_, replace_once(text_, "-> drive_there 0", "-> tour_two 0")),
      "plan:10:1: error: task 7 'get_to truck d' cannot be decomposed by method 'tour_two', which decomposes "
      "'tour'\n");
}

TEST_F(CorruptedPlan, AMethodWithOtherSubtasksIsRejected) {
  EXPECT_EQ(
      verify_text(domain_, problem_, replace_once(text_, "-> drive_there 0", "-> drive_via 0")),
      "plan:10:1: error: task 7 'get_to truck d': method 'drive_via' has 2 subtasks, the line lists 1\n");
}

TEST_F(CorruptedPlan, AnIllTypedTaskIsRejected) {
  EXPECT_EQ(
      verify_text(domain_, problem_, replace_once(text_, "7 get_to truck d", "7 get_to d d")),
      "plan:9:1: error: task 6 'tour truck d b': subtask 1 of method 'tour_two' is 'get_to truck d', but the "
      "line lists task 7 'get_to d d'\n"
      "plan:10:1: error: task 7 'get_to d d': argument 1 must be a 'vehicle', found 'd' of type 'place'\n");
}

TEST_F(CorruptedPlan, SubtasksOutOfTheMethodsOrderAreRejected) {
  EXPECT_EQ(verify_text(domain_, problem_, replace_once(text_, "drive_via 9 4", "drive_via 4 9")),
            "plan:11:1: error: task 8 'get_to truck b': subtask 1 of method 'drive_via' is 'get_to truck "
            "?via', but "
            "the line lists action 4 'drive truck a b'\n");
}

TEST_F(CorruptedPlan, ActionsOutOfTheTreeOrderAreRejected) {
  std::string swapped =
      replace_once(text_, "0 drive truck a d\n1 drive truck d e\n", "1 drive truck d e\n0 drive truck a d\n");
  EXPECT_EQ(verify_text(domain_, problem_, swapped),
            "plan:2:1: error: action 1 is executed as step 1, but the decompositions put action 0 there\n");
}

TEST_F(CorruptedPlan, AMissingRootTaskIsRejected) {
  EXPECT_EQ(verify_text(domain_, problem_, replace_once(text_, "root 6 12", "root 6")),
            "plan:8:1: error: the root line lists 1 task, but the problem's :htn has 2\n"
            "plan:7:1: error: action 5 is not reachable from the root tasks\n"
            "plan:15:1: error: task 12 is not reachable from the root tasks\n");
}

TEST_F(CorruptedPlan, AWrongRootTaskIsRejected) {
  EXPECT_EQ(
      verify_text(domain_, problem_, replace_once(text_, "root 6 12", "root 12 6")),
      "plan:8:1: error: root task 1 is task 12 'get_to truck a', but the problem's :htn has 'tour truck d b' "
      "there\n"
      "plan:8:1: error: root task 2 is task 6 'tour truck d b', but the problem's :htn has 'get_to truck a' "
      "there\n");
}

TEST_F(CorruptedPlan, AnUnmetGoalIsRejected) {
  Diagnostics d;
  Problem with_goal = problem_;
  auto goal = parse_problem(
      "(define (problem g) (:domain route) (:objects truck - vehicle a b c d e f - place)"
      " (:htn :parameters () :ordered-subtasks ()) (:init) (:goal (and (visited d) (visited c))))",
      "g", domain_, d);
  ASSERT_TRUE(goal.has_value()) << d.format();
  with_goal.goal = goal->goal;
  EXPECT_EQ(verify_text(domain_, with_goal, text_),
            "plan:8:1: error: the goal does not hold after the last action: (visited c) is false\n");
}

// The IPC plan format -------------------------------------------------------------------------------

TEST(IpcPlan, RoundTripsThroughTheReader) {
  const Domain domain = good_domain("warehouse_domain.hddl");
  const Problem problem = good_problem("warehouse_p01.hddl", domain);
  const PlanResult result = solve(domain, problem);
  ASSERT_TRUE(result);
  const std::string text = format_ipc_plan(result.plan);
  Diagnostics d;
  auto back = parse_ipc_plan("planner log line\n" + text + "trailing log\n", "plan", d);
  ASSERT_TRUE(back.has_value()) << d.format();
  EXPECT_EQ(*back, result.plan);
  EXPECT_EQ(format_ipc_plan(*back), text);
  EXPECT_EQ(back->actions[0].position.line, 3u);
}

TEST(IpcPlan, ReadsCommentsAndUpperCase) {
  Diagnostics d;
  auto plan = parse_ipc_plan("==>\n0 Noop T A ; a comment\nroot 1\n1 GET_TO t a -> Arrived 0\n<==\n", "p", d);
  ASSERT_TRUE(plan.has_value()) << d.format();
  EXPECT_EQ(plan->actions[0].name, "noop");
  EXPECT_EQ(plan->actions[0].arguments, (std::vector<std::string>{"t", "a"}));
  EXPECT_EQ(plan->decompositions[0].method, "arrived");
}

struct BadPlanCase {
  const char* name;
  const char* text;
  const char* diagnostics;
};

class BadIpcPlan : public ::testing::TestWithParam<BadPlanCase> {};

TEST_P(BadIpcPlan, ReportsFileLineColumn) {
  Diagnostics d;
  EXPECT_FALSE(parse_ipc_plan(GetParam().text, "p.plan", d).has_value());
  EXPECT_EQ(d.format(), GetParam().diagnostics);
}

INSTANTIATE_TEST_SUITE_P(
    IpcPlan, BadIpcPlan,
    ::testing::Values(
        BadPlanCase{"no_start", "0 noop t a\n",
                    "p.plan:2:1: error: expected '==>' to start the plan, found end of input\n"},
        BadPlanCase{"no_end", "==>\n0 noop t a\nroot 0\n",
                    "p.plan:4:1: error: expected '<==' to end the plan, found end of input\n"},
        BadPlanCase{"no_root", "==>\n0 noop t a\n<==\n", "p.plan:1:1: error: the plan has no 'root' line\n"},
        BadPlanCase{"bad_id", "==>\nx noop t a\nroot 0\n<==\n",
                    "p.plan:2:1: error: expected an action id or 'root', found 'x'\n"},
        BadPlanCase{"bad_subtask_id", "==>\nroot 0\n0 t -> m 1 two\n<==\n",
                    "p.plan:3:12: error: expected a subtask id, found 'two'\n"},
        BadPlanCase{
            "no_arrow", "==>\nroot 0\n0 noop t a\n<==\n",
            "p.plan:3:11: error: expected '->' and a method name, found end of line (an action after the "
            "'root' line?)\n"},
        BadPlanCase{"no_method", "==>\nroot 0\n0 t a ->\n<==\n",
                    "p.plan:3:9: error: expected a method name after '->', found end of line\n"},
        BadPlanCase{"decomposition_first", "==>\n0 t a -> m\nroot 0\n<==\n",
                    "p.plan:2:7: error: a decomposition before the 'root' line\n"},
        BadPlanCase{"two_roots", "==>\nroot 0\nroot 1\n<==\n",
                    "p.plan:3:1: error: a second 'root' line (the first is at 2:1)\n"}),
    [](const ::testing::TestParamInfo<BadPlanCase>& info) { return std::string(info.param.name); });

}  // namespace
