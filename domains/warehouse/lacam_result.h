#pragma once
// The result file of LaCAM3 (Kei18/lacam3), which mapf-visualizer replays: `key=value` lines (agents,
// map_file, solver, solved, soc, soc_lb, makespan, makespan_lb, comp_time in ms, ...), then `solution=`
// and one line per time step `t:(x,y),(x,y),...,` with a comma after every cell.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kb/diagnostic.h"
#include "warehouse/validator.h"

namespace interrap::warehouse {

struct LacamResult {
  int agents = 0;
  std::string map_file;  ///< the map's file name, without its directory (as LaCAM3 writes it)
  std::string solver;
  bool solved = false;
  long soc = 0;
  long soc_lb = 0;
  long makespan = 0;
  long makespan_lb = 0;
  double comp_time_ms = 0;
  std::vector<Cell> starts;  ///< `starts=` (optional on reading)
  std::vector<Cell> goals;   ///< `goals=` (optional on reading)
  Plan solution;
  /// Other `key=value` lines of a file read (sum_of_loss, seed, ...), in file order; written back as well.
  std::vector<std::pair<std::string, std::string>> extra;
};

/// A result for `plan` with its figures from `validation` (soc and makespan as the validator counts them).
LacamResult make_lacam_result(const std::string& map_path, const std::string& solver,
                              const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                              const Plan& plan, const Validation& validation, double comp_time_ms);

/// The text of the result file.
std::string format_lacam_result(const LacamResult& result);

/// A result file from its text; nothing, with every error, when it is malformed. Lines that are not
/// `key=value` before `solution=` (LaCAM3 writes a free-form planner message there) are skipped.
std::optional<LacamResult> parse_lacam_result(std::string_view text, const std::string& file,
                                              kb::Diagnostics& diagnostics);
std::optional<LacamResult> load_lacam_result(const std::string& path, kb::Diagnostics& diagnostics);

}  // namespace interrap::warehouse
