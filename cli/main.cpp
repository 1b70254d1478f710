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
#include "cli/version.h"

namespace {

using interrap::cli::kExitUsage;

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

// What a kind of option wants, in words, from CLI11's type name.
std::string wanted(const std::string& type) {
  if (type == "UINT") return "a whole number from 0 to 18446744073709551615";
  if (type == "INT") return "a whole number";
  if (type == "FLOAT") return "a number";
  return "a value of the kind " + type;
}

// One line for a bad command line: what is wrong, with the flag, what it wants and what it found where
// CLI11 only says "Could not convert", and where the options are listed. No page of help: the error
// would scroll away under it.
std::string usage_error(const CLI::ParseError& e, CLI::App& app) {
  CLI::App* command = &app;
  for (CLI::App* sub : app.get_subcommands({})) {
    if (sub->parsed()) command = sub;
  }
  std::string message = e.what();
  constexpr std::string_view kConversion = "Could not convert: ";
  if (message.starts_with(kConversion)) {
    const std::size_t equals = message.find(" = ", kConversion.size());
    if (equals != std::string::npos) {
      const std::string name = message.substr(kConversion.size(), equals - kConversion.size());
      const std::string value = message.substr(equals + 3);
      const CLI::Option* option = command->get_option_no_throw(name);
      const std::string type = option != nullptr ? option->get_type_name() : std::string();
      message = name + ": expected " + (type.empty() ? std::string("another value") : wanted(type)) +
                ", got '" + value + "'";
    }
  }
  const std::string help =
      command == &app ? "interrap --help" : "interrap " + command->get_name() + " --help";
  return "interrap: error: " + message + " (" + help + " lists the options)";
}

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
  std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them last first
  try {
    app.parse(arguments);
  } catch (const CLI::CallForHelp& e) {
    // A command's --help is CLI11's page for it; interrap --help is the overview of every command.
    for (CLI::App* command : app.get_subcommands({})) {
      if (command->parsed()) return app.exit(e);
    }
    std::cout << kOverview;
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    std::cout << e.what() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << usage_error(e, app) << "\n";
    return kExitUsage;
  }

  if (default_job) std::cerr << "(interrap --help lists every command; this was 'interrap run')\n";
  return exit_code;
}
