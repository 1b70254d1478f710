// interrap compile DOMAIN.hddl PROBLEM.hddl [-o OUT.pob] [--bindings FILE] [--plan FILE] [--prefix P]
//                  [--timeout SECONDS]

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli/commands.h"
#include "kb/input_file.h"
#include "planner/hddl_parser.h"
#include "planner/htn_planner.h"
#include "planner/ipc_plan.h"
#include "planner/plan_compiler.h"
#include "planner/plan_verifier.h"
#include "reactor/pattern_printer.h"

namespace interrap::cli {
namespace {

struct CompileCommandOptions {
  std::string domain;
  std::string problem;
  std::string output;
  std::string bindings;
  std::string plan;
  std::string prefix;
  double timeout = planner::kDefaultTimeLimitSeconds;
};

// Reads, parses and verifies a plan file; nullopt (diagnostics printed) when it is not a valid plan.
std::optional<planner::Plan> read_plan(const std::string& path, const planner::Domain& domain,
                                       const planner::Problem& problem, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  if (!text) return std::nullopt;
  std::optional<planner::Plan> plan = planner::parse_ipc_plan(*text, path, diagnostics);
  if (plan && !planner::verify_plan(domain, problem, *plan, path, diagnostics)) return std::nullopt;
  return plan;
}

int run_compile(const CompileCommandOptions& options) {
  kb::Diagnostics diagnostics;
  auto fail = [&](int code) {
    std::cerr << diagnostics.format();
    return code;
  };
  std::optional<planner::Domain> domain = planner::load_domain(options.domain, diagnostics);
  std::optional<planner::Problem> problem;
  if (domain) problem = planner::load_problem(options.problem, *domain, diagnostics);
  if (!domain || !problem) return fail(kExitUsage);

  planner::BindingTable bindings;
  if (!options.bindings.empty()) {
    std::optional<planner::BindingTable> table = planner::load_binding_table(options.bindings, diagnostics);
    if (!table || !planner::resolve_bindings(*domain, *table, diagnostics)) return fail(kExitUsage);
    bindings = std::move(*table);
  }

  planner::Plan plan;
  std::string plan_file = "<plan>";
  if (!options.plan.empty()) {
    std::optional<planner::Plan> read = read_plan(options.plan, *domain, *problem, diagnostics);
    if (!read) {
      std::cerr << diagnostics.format() << "interrap compile: " << options.plan << " is not a valid plan for "
                << options.problem << "\n";
      return kExitUsage;
    }
    plan = std::move(*read);
    plan_file = options.plan;
  } else {
    planner::PlannerOptions limits;
    limits.time_limit_seconds = options.timeout;
    const planner::PlanResult result = planner::solve(*domain, *problem, limits);
    if (!result) {
      std::cerr << diagnostics.format() << "interrap compile: no plan to compile: the search ended with '"
                << result.status.name() << "'"
                << (result.status.code() == planner::PlanStatus::timeout ? "; raise --timeout" : "") << "\n";
      return kExitGoalNotReached;
    }
    plan = result.plan;
  }

  planner::CompileOptions compile;
  compile.plan_file = plan_file;
  compile.pattern_file = options.output.empty() ? "<stdout>" : options.output;
  compile.name_prefix = options.prefix;
  std::optional<planner::CompiledPlan> compiled =
      planner::compile_plan(*domain, *problem, plan, bindings, diagnostics, compile);
  if (!compiled) return fail(kExitUsage);
  std::cerr << diagnostics.format();  // warnings

  const std::string text = reactor::format_patterns(compiled->patterns);
  if (options.output.empty()) {
    std::cout << text;
  } else {
    std::ofstream out(options.output, std::ios::binary);
    out << text;
    out.close();
    if (!out) {
      std::cerr << "interrap compile: cannot write " << options.output << "\n";
      return kExitUsage;
    }
  }
  std::cerr << "interrap compile: " << compiled->patterns.size() << " patterns from " << compiled->actions
            << " actions and " << compiled->decompositions << " decompositions; request '"
            << compiled->root.name() << "' to run the plan";
  if (!compiled->primitives.empty()) {
    std::cerr << "; primitives:";
    for (const auto& p : compiled->primitives)
      std::cerr << " " << p.name << "/" << p.arity;
  }
  if (!compiled->external_patterns.empty()) {
    std::cerr << "; patterns defined elsewhere:";
    for (const auto& p : compiled->external_patterns)
      std::cerr << " " << p;
  }
  std::cerr << "\n";
  return kExitOk;
}

}  // namespace

void add_compile_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<CompileCommandOptions>();
  CLI::App* compile = app.add_subcommand(
      "compile", "Solve an HDDL problem and compile the plan into procedure patterns (*.pob)");
  compile->footer(
      "Writes one procedure pattern per node of the plan's decomposition tree, and a root pattern\n"
      "plan_<problem> that runs them (docs/hddl.md). Actions the binding table does not name assert and\n"
      "retract their effects themselves (the simulation binding), so the output checks without a world.\n"
      "Exit 0 with patterns; 1 when no plan is found; 2 when a file cannot be read or has errors\n"
      "(printed as file:line:col: error: message), or the --plan file is not a valid plan.\n\n"
      "Example:\n"
      "  interrap compile Transport/domain.hddl Transport/pfile01.hddl -o pfile01.pob\n"
      "  interrap check pfile01.pob");
  compile->add_option("domain", options->domain, "The HDDL domain file")->required();
  compile->add_option("problem", options->problem, "The HDDL problem file")->required();
  compile->add_option("-o,--output", options->output, "Write the patterns to this file instead of stdout");
  compile->add_option("--bindings", options->bindings,
                      "Binding table: HDDL actions to WIF primitives or patterns (docs/hddl.md)");
  compile->add_option("--plan", options->plan,
                      "Compile this plan (IPC 2020 format, as 'interrap plan' prints it) instead of solving; "
                      "it is verified first");
  compile
      ->add_option("--prefix", options->prefix,
                   "Put this before the name of every node pattern, so that several compiled plans can be "
                   "loaded together")
      ->check([](const std::string& prefix) -> std::string {
        const bool ok = !prefix.empty() && std::islower(static_cast<unsigned char>(prefix[0])) &&
                        std::all_of(prefix.begin(), prefix.end(), [](char c) {
                          return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
                        });
        return ok ? std::string()
                  : "a pattern name starts with a lower-case letter, then letters, digits and '_'";
      });
  compile->add_option("--timeout", options->timeout, "Wall-clock limit of the search in seconds")
      ->check(CLI::Range(0.001, 1e7))
      ->capture_default_str();
  compile->callback([options, &exit_code] { exit_code = run_compile(*options); });
}

}  // namespace interrap::cli
