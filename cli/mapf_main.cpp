// The `interrap` executable users call. It runs `interrap mapf` itself and hands every other command to
// `interrap-full` beside it (cli/main.cpp), as git hands `git foo` to git-foo.
//
// Why two: the full executable links what the loading dock's agents use (OMPL and Boost, FCL with
// octomap, Box2D, NLopt, mosquitto with OpenSSL, yaml-cpp), and the dynamic loader resolves their
// relocations at every start: 10 - 15 ms on the 2-core VM, a third of a 100-agent `interrap mapf`
// run, on one thread whatever --threads says. The warehouse fleet needs none of them; this executable
// links the warehouse application, the toolkit layers it uses and libstdc++ (docs/cli.md, "interrap
// and interrap-full").
//
// Exit codes as cli/main.cpp's; 2 when interrap-full cannot be started.

#include <CLI/CLI.hpp>
#include <cerrno>
#include <climits>
#include <cstring>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include "cli/commands.h"
#include "cli/parse.h"
#include "cli/version.h"

namespace {

constexpr const char* kFull = "interrap-full";

// The directory of this executable, from /proc/self/exe; empty when the link cannot be read.
std::string own_directory() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
  if (n <= 0) return {};
  const std::string self(path, static_cast<std::size_t>(n));
  const std::size_t slash = self.rfind('/');
  return slash == std::string::npos ? std::string(".") : self.substr(0, slash);
}

// Replaces this process with interrap-full and the same arguments; returns only when that failed.
int hand_over(char** argv) {
  const std::string directory = own_directory();
  if (directory.empty()) {
    std::cerr << "interrap: error: cannot find this executable (/proc/self/exe) to start " << kFull
              << " beside it\n";
    return interrap::cli::kExitUsage;
  }
  const std::string full = directory + "/" + kFull;
  argv[0] = const_cast<char*>(full.c_str());
  execv(full.c_str(), argv);
  std::cerr << "interrap: error: cannot start " << full << ": " << std::strerror(errno)
            << " (it runs every command but mapf; the build and the install put it beside interrap)\n";
  return interrap::cli::kExitUsage;
}

const char* kMapfOverview = "interrap mapf MAP SCEN --agents N (interrap mapf --help lists the options)\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string_view(argv[1]) != "mapf") return hand_over(argv);
  CLI::App app{"interrap: INTERRAP layered agents", "interrap"};
  app.set_version_flag("--version", std::string("interrap ") + interrap::kVersion);
  app.require_subcommand(1, 1);
  int exit_code = 0;
  interrap::cli::add_mapf_command(app, exit_code);
  return interrap::cli::parse_and_run(app, std::vector<std::string>(argv + 1, argv + argc), exit_code,
                                      kMapfOverview);
}
