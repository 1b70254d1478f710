// interrap bench [NAMES...] [--out DIR] [--min-time S] [--filter REGEX] [--arg ARG]... [--list]

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cli/bench_programs.h"
#include "cli/bench_report.h"
#include "cli/checks.h"
#include "cli/commands.h"
#include "cli/version.h"

namespace interrap::cli {
namespace {

/// kDefaultMinTime: seconds Google Benchmark spends on each benchmark by default here; its own default
/// (0.5 s) makes the full set take many minutes on a small machine.
constexpr double kDefaultMinTime = 0.05;

struct BenchOptions {
  std::vector<std::string> names;
  std::string out = "bench-report";
  double min_time = kDefaultMinTime;
  std::string filter;
  std::vector<std::string> args;
  bool list = false;
};

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

const BenchProgram* find_program(const std::string& name) {
  for (const BenchProgram& p : kBenchPrograms)
    if (name == p.name) return &p;
  return nullptr;
}

std::string known_names() {
  std::string names;
  for (const BenchProgram& p : kBenchPrograms)
    names += (names.empty() ? "" : ", ") + std::string(p.name);
  return names;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

// Runs one program, its stdout captured (the JSON), its stderr left to the user's.
BenchRun run_program(const BenchProgram& program, const BenchOptions& options) {
  BenchRun run;
  run.name = program.name;
  run.folder = program.folder;
  char min_time[64];
  std::snprintf(min_time, sizeof min_time, "%g", options.min_time);
  run.command = shell_quote(program.path) + " --benchmark_format=json --benchmark_min_time=" + min_time;
  if (!options.filter.empty()) run.command += " --benchmark_filter=" + shell_quote(options.filter);
  for (const std::string& a : options.args)
    run.command += " " + shell_quote(a);
  const auto start = std::chrono::steady_clock::now();
  FILE* pipe = popen(run.command.c_str(), "r");
  if (pipe == nullptr) {
    run.exit_code = -1;
    run.error = "cannot start " + std::string(program.path);
    return run;
  }
  std::array<char, 4096> buffer{};
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    run.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.exit_code =
      WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (run.exit_code != 0)
    run.error = std::string(program.name) + " exited with " + std::to_string(run.exit_code);
  return run;
}

int run_bench(const BenchOptions& options) {
  if (!kBenchmarksConfigured) {
    std::cerr << "interrap: error: the benchmarks are not part of this build (configured with "
                 "INTERRAP_BUILD_BENCHMARKS=OFF); reconfigure with -DINTERRAP_BUILD_BENCHMARKS=ON\n";
    return kExitUsage;
  }
  if (options.list) {
    std::size_t width = 0;
    for (const BenchProgram& p : kBenchPrograms)
      width = std::max(width, std::string_view(p.name).size());
    for (const BenchProgram& p : kBenchPrograms)
      std::cout << p.name << std::string(width + 2 - std::string_view(p.name).size(), ' ') << p.folder
                << "\n";
    return kExitOk;
  }
  std::vector<const BenchProgram*> chosen;
  if (options.names.empty()) {
    for (const BenchProgram& p : kBenchPrograms)
      chosen.push_back(&p);
  }
  for (const std::string& name : options.names) {
    const BenchProgram* p = find_program(name);
    if (p == nullptr) {
      std::cerr << "interrap: error: no benchmark program '" << name << "' (known: " << known_names()
                << ")\n";
      return kExitUsage;
    }
    chosen.push_back(p);
  }
  for (const BenchProgram* p : chosen) {
    if (access(p->path, X_OK) != 0) {
      std::cerr << "interrap: error: " << p->name << " is not built (" << p->path
                << "); build it with cmake --build <build dir> --target " << p->name << "\n";
      return kExitUsage;
    }
  }
  std::error_code error;
  std::filesystem::create_directories(options.out, error);
  const std::string md_path = (std::filesystem::path(options.out) / "bench_report.md").string();
  const std::string json_path = (std::filesystem::path(options.out) / "bench_report.json").string();
  if (error || access(options.out.c_str(), W_OK) != 0) {
    std::cerr << "interrap: error: --out: cannot write to the directory '" << options.out << "'"
              << (error ? ": " + error.message() : std::string()) << "\n";
    return kExitUsage;
  }
  const std::string date = utc_now();
  const MachineInfo machine = read_machine_info();
  std::vector<BenchRun> runs;
  bool all_ok = true;
  for (const BenchProgram* p : chosen) {
    std::cerr << "running " << p->name << " (" << p->folder << ") ..." << std::endl;
    BenchRun r = run_program(*p, options);
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.1f", r.wall_seconds);
    std::cerr << p->name << ": " << (r.error.empty() ? "done" : r.error) << " in " << wall << " s"
              << std::endl;
    all_ok = all_ok && r.exit_code == 0;
    runs.push_back(std::move(r));
  }
  std::ofstream md(md_path, std::ios::binary);
  std::ofstream json(json_path, std::ios::binary);
  if (!md || !json) {
    std::cerr << "interrap: error: --out: cannot write '" << (!md ? md_path : json_path) << "'\n";
    return kExitUsage;
  }
  md << bench_report_markdown(machine, runs, kVersion, date);
  json << bench_report_json(machine, runs, kVersion, date);
  std::cout << "wrote " << md_path << " and " << json_path << "\n";
  return all_ok ? kExitOk : kExitGoalNotReached;
}

}  // namespace

void add_bench_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* bench = app.add_subcommand("bench", "Run the benchmark programs of bench/ and write a report");
  bench->footer(
      "Runs each program (all without NAMES) with --benchmark_format=json and writes bench_report.md and\n"
      "bench_report.json into --out, with the machine they ran on. Exit 0 when every program succeeded,\n"
      "1 when one failed, 2 for usage errors or when the benchmarks are not built.\n\n"
      "Examples:\n  interrap bench --list\n  interrap bench kb_bench bbc_bench --out report\n"
      "  interrap bench sim_bench --filter 'BM_GridWorld' --min-time 0.5");
  bench->add_option("names", options->names, "Benchmark programs to run (see --list); default: all");
  bench->add_flag("--list", options->list, "List the benchmark programs and exit");
  bench->add_option("--out", options->out, "Directory for bench_report.md and bench_report.json")
      ->capture_default_str();
  bench->add_option("--min-time", options->min_time, "Seconds per benchmark (--benchmark_min_time)")
      ->check(number_above_zero())
      ->capture_default_str();
  bench->add_option("--filter", options->filter,
                    "Run only benchmarks matching this regex (--benchmark_filter)");
  bench
      ->add_option("--arg", options->args,
                   "Pass an argument to every program (repeatable; --arg=--benchmark_repetitions=3)")
      ->allow_extra_args(false);
  bench->callback([options, &exit_code] { exit_code = run_bench(*options); });
}

}  // namespace interrap::cli
