#pragma once
// The subcommands of `interrap`. Each adds itself to the app and, when chosen, stores its exit code.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "kb/diagnostic.h"
#include "reactor/selection.h"

namespace interrap::cli {

/// The agent types of `--agents` (docs/planning.md), in order of their layers.
inline const std::vector<std::string> kAgentTypes{"reactive", "local", "cooperative"};

/// Exit codes of every command (docs/cli.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitGoalNotReached = 1;
inline constexpr int kExitUsage = 2;

/// `interrap check FILE...`: parse and check pattern files.
void add_check_command(CLI::App& app, int& exit_code);

/// `interrap run [SCENARIO]`: run a loading-dock scenario.
void add_run_command(CLI::App& app, int& exit_code);

/// `interrap world`: the world process of a fleet in processes (cli/world_command.cpp).
void add_world_command(CLI::App& app, int& exit_code);

/// `interrap agent`: one agent process of a fleet in processes (cli/agent_command.cpp).
void add_agent_command(CLI::App& app, int& exit_code);

/// `interrap plan DOMAIN PROBLEM`: solve a total-order HDDL problem, print the plan in IPC 2020 format.
void add_plan_command(CLI::App& app, int& exit_code);

/// `interrap compile DOMAIN PROBLEM`: solve an HDDL problem and compile the plan into procedure patterns.
void add_compile_command(CLI::App& app, int& exit_code);

/// `interrap bench [NAMES...]`: run the benchmark programs of bench/ and write a report.
void add_bench_command(CLI::App& app, int& exit_code);

/// `interrap mapf MAP SCEN --agents N`: a fleet of INTERRAP agents on a movingai grid.
void add_mapf_command(CLI::App& app, int& exit_code);

/// `interrap tune [SCENARIO]`: tune the dynamic selection priorities with NLopt.
void add_tune_command(CLI::App& app, int& exit_code);

/// Reads a parameter file written by `interrap tune -o` (YAML or JSON, docs/cli.md) into `selection`;
/// errors go to `diagnostics` with file:line:col. Used by `interrap run --params`. When `agents` is
/// given it receives the file's `agents:` list (the agent types it was tuned for; empty: not said).
bool read_selection_params(const std::string& path, reactor::DynamicPrioritySelection& selection,
                           kb::Diagnostics& diagnostics, std::vector<std::string>* agents = nullptr);

}  // namespace interrap::cli
