// The FORKS plan library (domains/forks/plans/forks.hddl): every order of the shipped docks has a plan
// from every forklift's start, and the verifier accepts it.
#include <gtest/gtest.h>

#include <string>

#include "domains/embedded.h"
#include "domains/forks_problem.h"
#include "domains/scenario.h"
#include "planner/hddl_parser.h"
#include "planner/htn_planner.h"
#include "planner/ipc_plan.h"
#include "planner/plan_verifier.h"

namespace interrap::planner {
namespace {

constexpr const char* kDomainPath = "domains/forks/plans/forks.hddl";

Domain forks_domain() {
  kb::Diagnostics diagnostics;
  auto d = parse_domain(domains::embedded_file(kDomainPath), kDomainPath, diagnostics);
  EXPECT_TRUE(d.has_value()) << diagnostics.format();
  return d ? *d : Domain{};
}

domains::Scenario scenario(const std::string& name) {
  kb::Diagnostics diagnostics;
  auto s = domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/" + name,
                                  diagnostics);
  EXPECT_TRUE(s.has_value()) << diagnostics.format();
  return s ? *s : domains::Scenario{};
}

// The places an order's box goes between, as the dock's dispatcher picks them.
std::pair<std::string, std::string> route(const domains::Scenario& s, const domains::Order& o) {
  if (o.kind == domains::Order::Kind::unload) return {o.truck, o.shelf.value_or(s.shelves.front().id)};
  for (const auto& shelf : s.shelves) {
    if (std::find(shelf.goods.begin(), shelf.goods.end(), o.goods) != shelf.goods.end())
      return {shelf.id, o.truck};
  }
  return {"", ""};
}

TEST(ForksPlanLibrary, ParsesAndPlansTheHandWrittenTinyProblem) {
  const Domain domain = forks_domain();
  kb::Diagnostics diagnostics;
  const std::string path = std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/plans/tiny_o1.hddl";
  auto problem = load_problem(path, domain, diagnostics);
  ASSERT_TRUE(problem.has_value()) << diagnostics.format();
  const PlanResult result = solve(domain, *problem);
  ASSERT_TRUE(result) << result.status.name();
  EXPECT_TRUE(verify_plan(domain, *problem, result.plan, "tiny_o1.plan", diagnostics))
      << diagnostics.format();
  const std::string text = format_ipc_plan(result.plan);
  EXPECT_NE(text.find("move f1 l_1_1 l_2_2"), std::string::npos) << text;
  EXPECT_NE(text.find("grasp f1 apples s1 l_2_2"), std::string::npos) << text;
  EXPECT_NE(text.find("put f1 apples t1 l_6_2"), std::string::npos) << text;
}

// A park problem (the goal park(F, L) of a forklift without an order): the forklift drives from the bay's
// field of tiny.yaml to its home field with one move, the plan verifies, and the problem names the task.
TEST(ForksPlanLibrary, AParkProblemIsOneMoveToTheHomeField) {
  const Domain domain = forks_domain();
  const domains::Scenario s = scenario("tiny.yaml");
  domains::ForksQuery q;
  q.problem = "park_f1";
  q.forklift = "f1";
  q.position = {6, 2};
  q.park = domains::Cell{1, 1};
  const std::string text = domains::forks_problem(s, q);
  EXPECT_NE(text.find("(t1 (park f1 l_1_1))"), std::string::npos) << text;
  kb::Diagnostics diagnostics;
  auto problem = parse_problem(text, "park_f1.hddl", domain, diagnostics);
  ASSERT_TRUE(problem.has_value()) << diagnostics.format() << text;
  const PlanResult result = solve(domain, *problem);
  ASSERT_TRUE(result) << result.status.name();
  EXPECT_TRUE(verify_plan(domain, *problem, result.plan, "park_f1.plan", diagnostics))
      << diagnostics.format();
  const std::string plan = format_ipc_plan(result.plan);
  EXPECT_NE(plan.find("move f1 l_6_2 l_1_1"), std::string::npos) << plan;
  EXPECT_EQ(plan.find("grasp"), std::string::npos) << plan;
}

class EveryOrder : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryOrder, HasAVerifiedPlanFromEveryForkliftStart) {
  const Domain domain = forks_domain();
  const domains::Scenario s = scenario(GetParam());
  int plans = 0;
  for (const auto& order : s.orders) {
    const auto [from, to] = route(s, order);
    ASSERT_FALSE(from.empty()) << order.id;
    for (const auto& f : s.forklifts) {
      domains::ForksQuery q;
      q.problem = order.id + "_" + f.id;
      q.forklift = f.id;
      q.position = f.start;
      q.goods = order.goods;
      q.from = from;
      q.to = to;
      const std::string text = domains::forks_problem(s, q);
      kb::Diagnostics diagnostics;
      auto problem = parse_problem(text, q.problem + ".hddl", domain, diagnostics);
      ASSERT_TRUE(problem.has_value()) << diagnostics.format() << text;
      const PlanResult result = solve(domain, *problem);
      ASSERT_TRUE(result) << q.problem << ": " << result.status.name();
      EXPECT_TRUE(verify_plan(domain, *problem, result.plan, q.problem, diagnostics)) << diagnostics.format();
      ++plans;
    }
  }
  EXPECT_EQ(plans, static_cast<int>(s.orders.size() * s.forklifts.size()));
}

INSTANTIATE_TEST_SUITE_P(Docks, EveryOrder, ::testing::Values("tiny.yaml", "default.yaml", "crowded.yaml"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
}  // namespace interrap::planner
