// interrap plan DOMAIN.hddl PROBLEM.hddl [--timeout SECONDS] [--node-limit N] [--memory-limit SIZE]
//                                       [--verify]

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <limits>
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

// The time limit counts from here: the process's static initialisation, before the files are read.
const std::chrono::steady_clock::time_point kProcessStart = std::chrono::steady_clock::now();

// kAnswerReserve: the search stops this long before the limit, so that freeing its tables (hundreds of
// megabytes after 10^7 nodes) and verifying and printing a plan found at the last moment still end
// within the limit plus half a second on a busy machine.
constexpr double kAnswerReserve = 0.4;
// On a loaded 2-core machine freeing a search's tables took up to 0.85 s of wall time after a 10 s
// search: the reserve grows to 8 % of the limit, at most a second.
double answer_reserve(double timeout) {
  return std::min(1.0, std::max(kAnswerReserve, 0.08 * timeout));
}

// kVerifyGrace: --verify may run this far past the limit before it gives up (the answer is then a
// timeout); unwinding a verifier of 10^6 decompositions takes a few tenths more.
constexpr double kVerifyGrace = 0.1;

/// The default memory limit, as at IPC 2020.
constexpr std::uint64_t kDefaultMemoryLimit = std::uint64_t{8} << 30;

// "8G", "512M", "100K" (binary units) or a number of bytes; nothing when the text is not one.
std::optional<std::uint64_t> parse_size(const std::string& text) {
  std::uint64_t value = 0;
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto [stop, error] = std::from_chars(begin, end, value);
  if (text.empty() || error != std::errc() || stop == begin) return std::nullopt;
  std::string unit(stop, end);
  for (auto& ch : unit)
    ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  int shift = 0;
  if (unit.empty() || unit == "B") {
    shift = 0;
  } else if (unit == "K" || unit == "KB" || unit == "KIB") {
    shift = 10;
  } else if (unit == "M" || unit == "MB" || unit == "MIB") {
    shift = 20;
  } else if (unit == "G" || unit == "GB" || unit == "GIB") {
    shift = 30;
  } else if (unit == "T" || unit == "TB" || unit == "TIB") {
    shift = 40;
  } else {
    return std::nullopt;
  }
  if (value == 0 || value > (std::numeric_limits<std::uint64_t>::max() >> shift)) return std::nullopt;
  return value << shift;
}

std::string size_text(std::uint64_t bytes) {
  std::ostringstream out;
  if (bytes % (std::uint64_t{1} << 30) == 0) {
    out << (bytes >> 30) << " GiB";
  } else if (bytes % (std::uint64_t{1} << 20) == 0) {
    out << (bytes >> 20) << " MiB";
  } else {
    out << bytes << " bytes";
  }
  return out.str();
}

struct PlanOptions {
  std::string domain;
  std::string problem;
  double timeout = planner::kDefaultTimeLimitSeconds;
  std::uint64_t node_limit = planner::kDefaultNodeLimit;
  std::string memory_limit = "8G";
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
  limits.start = kProcessStart;
  limits.time_limit_seconds =
      std::max(options.timeout - answer_reserve(options.timeout), options.timeout * 0.5);
  limits.node_limit = options.node_limit;
  limits.memory_limit_bytes = parse_size(options.memory_limit).value_or(kDefaultMemoryLimit);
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
      case planner::PlanStatus::memory_limit:
        std::cerr << ": the search would use more than " << size_text(limits.memory_limit_bytes) << " ("
                  << searched << "); raise --memory-limit";
        break;
      case planner::PlanStatus::solved:
        break;
    }
    std::cerr << "\n";
    return kExitGoalNotReached;
  }
  if (options.verify) {
    kb::Diagnostics verification;
    const auto deadline = kProcessStart + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(options.timeout + kVerifyGrace));
    const std::optional<bool> valid =
        planner::verify_plan_until(*domain, *problem, result.plan, "<plan>", verification, deadline);
    if (!valid) {
      std::cerr << "interrap plan: timeout: a plan of " << result.plan.actions.size()
                << " actions was found (" << searched << "), but verifying it did not end within "
                << options.timeout << " s; raise --timeout\n";
      return kExitGoalNotReached;
    }
    if (!*valid) {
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
      "Exit 0 with a plan; 1 when no plan exists, the time, node or memory limit is reached, or --verify\n"
      "fails;\n"
      "2 when a file cannot be read or has errors (printed as file:line:col: error: message).\n\n"
      "Example:\n  interrap plan Transport/domain.hddl Transport/pfile01.hddl --timeout 10 --verify");
  plan->add_option("domain", options->domain, "The HDDL domain file")->required();
  plan->add_option("problem", options->problem, "The HDDL problem file")->required();
  plan->add_option("--timeout", options->timeout,
                   "Wall-clock limit in seconds, from the start of the process to the answer")
      ->check(CLI::Range(0.001, 1e7))
      ->capture_default_str();
  plan->add_option("--node-limit", options->node_limit, "Limit of search nodes")
      ->check(whole_number_at_least(1))
      ->capture_default_str();
  plan->add_option("--memory-limit", options->memory_limit,
                   "Memory limit of the search: bytes, or a number with K, M, G or T (binary units)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return parse_size(text) ? std::string()
                                    : "expected a size such as 8G, 512M or 1000000, got '" + text + "'";
          },
          "SIZE"))
      ->capture_default_str();
  plan->add_flag("--verify", options->verify,
                 "Check the plan with the independent verifier before printing it");
  plan->callback([options, &exit_code] { exit_code = run_plan(*options); });
}

}  // namespace interrap::cli
