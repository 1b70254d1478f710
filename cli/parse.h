#pragma once
// The command line's parse, shared by the two executables (cli/main.cpp, cli/mapf_main.cpp): CLI11's
// help, version and errors, each bad command line one line that names the flag, what it wants and
// what it found.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace interrap::cli {

/// Parses `arguments` (argv without the program) into `app`, which runs the command's callback.
/// Returns the exit code: `exit_code` as the command left it; 0 after a help page or the version;
/// kExitUsage after one line on stderr for a bad command line. `overview` is the page of
/// `interrap --help` (a command's --help is CLI11's page for it).
int parse_and_run(CLI::App& app, std::vector<std::string> arguments, const int& exit_code,
                  const char* overview);

}  // namespace interrap::cli
