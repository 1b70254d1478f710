// interrap plan DOMAIN.hddl PROBLEM.hddl [--timeout SECONDS] [--node-limit N] [--verify]

#include <cstdint>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli/checks.h"
#include "cli/commands.h"
#include "planner/hddl_parser.h"
#include "planner/htn_planner.h"
#include "planner/ipc_plan.h"
#include "planner/plan_verifier.h"

namespace interrap::cli {
namespace {

struct PlanOptions {
  std::string domain;
  std::string problem;
  double timeout = planner::kDefaultTimeLimitSeconds;
  std::uint64_t node_limit = planner::kDefaultNodeLimit;
  bool verify = false;
};

int run_plan(const PlanOptions& options) {
  kb::Diagnostics diagnostics;
  std::optional<planner::Domain> domain = planner::load_domain(options.domain, diagnostics);
  std::optional<planner::Problem> problem;
  if (domain) problem = planner::load_problem(options.problem, *domain, diagnostics);
  if (!domain || !problem) {
    std::cerr << diagnostics.format();
    return kExitUsage;
  }
  std::cerr << diagnostics.format();  // warnings

  planner::PlannerOptions limits;
  limits.time_limit_seconds = options.timeout;
  limits.node_limit = options.node_limit;
  const planner::PlanResult result = planner::solve(*domain, *problem, limits);
  const auto& s = result.statistics;
  std::ostringstream searched_text;
  searched_text << s.nodes << " search nodes in " << std::fixed << std::setprecision(3) << s.seconds << " s";
  const std::string searched = searched_text.str();
  if (!result) {
    std::cerr << "interrap plan: " << result.status.name();
    switch (result.status.code()) {
      case planner::PlanStatus::no_plan_exists:
        std::cerr << ": the search space is exhausted (" << searched << ")";
        break;
      case planner::PlanStatus::timeout:
        std::cerr << ": no plan within " << options.timeout << " s (" << searched << "); raise --timeout";
        break;
      case planner::PlanStatus::node_limit:
        std::cerr << ": no plan within " << options.node_limit << " search nodes; raise --node-limit";
        break;
      case planner::PlanStatus::too_large:
        std::cerr << ": the problem has more than " << planner::kMaxGroundAtoms << " ground atoms";
        break;
      case planner::PlanStatus::solved:
        break;
    }
    std::cerr << "\n";
    return kExitGoalNotReached;
  }
  if (options.verify) {
    kb::Diagnostics verification;
    if (!planner::verify_plan(*domain, *problem, result.plan, "<plan>", verification)) {
      std::cerr << verification.format() << "interrap plan: the plan failed verification\n";
      return kExitGoalNotReached;
    }
  }
  std::cout << planner::format_ipc_plan(result.plan);
  std::cerr << "interrap plan: solved, " << result.plan.actions.size() << " actions, " << searched
            << (options.verify ? ", verified" : "") << "\n";
  return kExitOk;
}

}  // namespace

void add_plan_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<PlanOptions>();
  CLI::App* plan =
      app.add_subcommand("plan", "Solve a total-order HDDL problem; print the plan in IPC 2020 format");
  plan->footer(
      "Prints the plan to stdout ('==>' ... '<=='), and a one-line summary to stderr.\n"
      "Exit 0 with a plan; 1 when no plan exists, the time or node limit is reached, or --verify fails;\n"
      "2 when a file cannot be read or has errors (printed as file:line:col: error: message).\n\n"
      "Example:\n  interrap plan Transport/domain.hddl Transport/pfile01.hddl --timeout 10 --verify");
  plan->add_option("domain", options->domain, "The HDDL domain file")->required();
  plan->add_option("problem", options->problem, "The HDDL problem file")->required();
  plan->add_option("--timeout", options->timeout, "Wall-clock limit of the search in seconds")
      ->check(CLI::Range(0.001, 1e7))
      ->capture_default_str();
  plan->add_option("--node-limit", options->node_limit, "Limit of search nodes")
      ->check(whole_number_at_least(1))
      ->capture_default_str();
  plan->add_flag("--verify", options->verify,
                 "Check the plan with the independent verifier before printing it");
  plan->callback([options, &exit_code] { exit_code = run_plan(*options); });
}

}  // namespace interrap::cli
