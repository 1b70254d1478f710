// The `interrap` command: one executable, one subcommand per job.
//
// Exit codes: 0 ok; 1 the job ran but its goal was not reached (a check found errors, no plan exists);
// 2 usage or input error.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "cli/commands.h"
#include "cli/parse.h"
#include "cli/version.h"

namespace {

const char* kOverview = R"(interrap: INTERRAP layered agents (world interface, behaviour-based, planning and
cooperation layers over a layered knowledge base), shown on forklift robots in a loading dock.

Usage: interrap [--help] [--version] [<command> [options]]

Without a command, interrap runs the built-in loading dock (the same as 'interrap run').

Commands:
  check FILE...     check pattern files (*.pob) and report every error with file:line:col
  run [SCENARIO]    run a loading-dock scenario (default: the built-in dock) with forklift agents
  plan D P          solve an HDDL problem (total order) and print the plan in IPC 2020 format
  compile D P       compile a plan into procedure patterns (*.pob)
  bench [NAMES...]  run the benchmark programs of bench/ and write a markdown and a JSON report
  tune [SCENARIO]   tune the degree-of-satisfaction priorities of pattern selection with NLopt
  mapf MAP SCEN     run a fleet of INTERRAP agents on a movingai map and scenario (--agents N)

Run 'interrap <command> --help' for the options of a command.

Examples:
  interrap run domains/forks/scenarios/tiny.yaml --svg dock.svg --html replay.html
  interrap check domains/forks/patterns/common.pob domains/forks/patterns/grid.pob
  interrap bench --list
)";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"interrap: INTERRAP layered agents for forklift robots in a loading dock", "interrap"};
  app.set_version_flag("--version", std::string("interrap ") + interrap::kVersion);
  app.require_subcommand(0, 1);
  int exit_code = 0;
  interrap::cli::add_check_command(app, exit_code);
  interrap::cli::add_run_command(app, exit_code);
  interrap::cli::add_world_command(app, exit_code);
  interrap::cli::add_agent_command(app, exit_code);
  interrap::cli::add_plan_command(app, exit_code);
  interrap::cli::add_compile_command(app, exit_code);
  interrap::cli::add_bench_command(app, exit_code);
  interrap::cli::add_tune_command(app, exit_code);
  interrap::cli::add_mapf_command(app, exit_code);

  // Without arguments, interrap runs its main job: the built-in loading dock.
  std::vector<std::string> arguments(argv + 1, argv + argc);
  const bool default_job = arguments.empty();
  if (default_job) arguments.push_back("run");
  const int code = interrap::cli::parse_and_run(app, std::move(arguments), exit_code, kOverview);
  if (default_job) std::cerr << "(interrap --help lists every command; this was 'interrap run')\n";
  return code;
}
