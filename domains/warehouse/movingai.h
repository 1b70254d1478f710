#pragma once
// Readers of the movingai.com MAPF benchmark files: the grid map (`.map`, octile format) and the
// scenario (`.scen`, one agent a row). Every error of a file is a `file:line:col: error:` diagnostic;
// nothing here throws on bad input. Coordinates as movingai: x is the column, y the row from the top.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"

namespace interrap::warehouse {

/// The largest map side accepted (the biggest movingai maps are 1,024 x 1,024 and some game maps 8,192).
inline constexpr int kMaxMapSide = 16384;

/// A movingai grid: `.` and `G` free; `@`, `O`, `T`, `S`, `W` blocked.
struct GridMap {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> blocked;  ///< height rows of width cells, row-major, 1 for blocked

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  /// True for a free cell inside the map.
  bool free(int x, int y) const {
    return inside(x, y) && blocked[static_cast<std::size_t>(y) * width + x] == 0;
  }
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
};

/// A map from its text; nothing, with every error in `diagnostics`, when the text is not a valid map.
std::optional<GridMap> parse_map(std::string_view text, const std::string& file,
                                 kb::Diagnostics& diagnostics);
/// The map in the file at `path` (read with kb::read_input_file).
std::optional<GridMap> load_map(const std::string& path, kb::Diagnostics& diagnostics);

/// The fields of a scenario row, in file order.
enum class ScenField : std::uint8_t {
  bucket,
  map,
  width,
  height,
  start_x,
  start_y,
  goal_x,
  goal_y,
  optimal_length
};
inline constexpr std::size_t kScenFields = 9;

/// One row of a scenario: one agent.
struct ScenarioAgent {
  int bucket = 0;
  std::string map;
  int map_width = 0;
  int map_height = 0;
  int start_x = 0;
  int start_y = 0;
  int goal_x = 0;
  int goal_y = 0;
  /// The scenario's optimal length, on the 8-connected (octile) grid: not a bound of a 4-connected plan.
  double optimal = 0;
  kb::SourcePosition position;                           ///< the row's first character
  std::array<kb::SourcePosition, kScenFields> fields{};  ///< each field's first character

  kb::SourcePosition field(ScenField f) const { return fields[static_cast<std::size_t>(f)]; }
};

struct Scenario {
  std::string file;
  int version = 0;  ///< 0 when the file has no `version` line
  std::vector<ScenarioAgent> agents;
};

/// A scenario from its text; nothing, with every error in `diagnostics`, when a row is malformed.
std::optional<Scenario> parse_scen(std::string_view text, const std::string& file,
                                   kb::Diagnostics& diagnostics);
std::optional<Scenario> load_scen(const std::string& path, kb::Diagnostics& diagnostics);

/// The first `n` agents of `scenario`, checked against `map`: the row's map size is the map's, starts and
/// goals are free cells inside it, no two agents share a start or a goal. Nothing, with every error,
/// otherwise (and when `n` is larger than the rows of the file or not positive).
std::optional<std::vector<ScenarioAgent>> select_agents(const Scenario& scenario, const GridMap& map, int n,
                                                        kb::Diagnostics& diagnostics);

}  // namespace interrap::warehouse
