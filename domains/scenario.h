#pragma once
// A loading-dock scenario (section 5, the FORKS system): the dock, its shelves, trucks and guiding
// lines, the forklifts, the orders, and the run's seed and limits. Both worlds — the FORKS grid and the
// KHEPERA robots on Box2D — are built from the same scenario. The file format is YAML, documented in
// docs/scenario.md.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "domains/faults.h"
#include "kb/diagnostic.h"
#include "planner/floor.h"

namespace interrap::domains {

/// A cell of the dock grid; x grows to the east, y to the north, (0, 0) is the south-west corner.
using Cell = planner::Cell;

enum class Heading : std::uint8_t { north, east, south, west };
std::string_view to_string(Heading h);
/// The heading in radians, counter-clockwise from east: east 0, north pi/2, west pi,
/// south -pi/2.
double heading_angle(Heading h);
std::optional<Heading> parse_heading(std::string_view text);
/// The cell one step from `c` in direction `h`. Inline: perception asks it for every neighbour.
constexpr Cell step(Cell c, Heading h) {
  switch (h) {
    case Heading::north:
      return {c.x, c.y + 1};
    case Heading::east:
      return {c.x + 1, c.y};
    case Heading::south:
      return {c.x, c.y - 1};
    case Heading::west:
      return {c.x - 1, c.y};
  }
  return c;
}
// The enumerators run clockwise, so a right turn is the next one and a left turn the previous one.
constexpr Heading turned_right(Heading h) {
  return static_cast<Heading>((static_cast<int>(h) + 1) % 4);
}
constexpr Heading turned_left(Heading h) {
  return static_cast<Heading>((static_cast<int>(h) + 3) % 4);
}

/// A shelf: one cell holding up to `capacity` boxes, each of a named type of goods.
struct Shelf {
  std::string id;
  Cell cell;
  std::vector<std::string> goods;
  int capacity = 4;
  kb::SourcePosition position;
};

/// A truck standing at a bay: a cell on the dock's edge that forklifts reach from the floor in front.
struct Truck {
  std::string id;
  Cell bay;
  std::vector<std::string> goods;  ///< what it carries at the start
  int capacity = 8;
  std::optional<double> leaves_at;  ///< seconds of simulated time; absent: stays
  kb::SourcePosition position;
};

/// A straight guiding line on the floor between two cell centres (same row or same column), which the
/// KHEPERA floor sensors follow.
struct GuidingLine {
  Cell from;
  Cell to;
  kb::SourcePosition position;
};

struct Forklift {
  std::string id;
  Cell start;
  Heading heading = Heading::east;
  kb::SourcePosition position;
};

/// An order: load `goods` onto truck `truck` (from any shelf holding them), or unload `goods` from the
/// truck into shelf `shelf` (any shelf with room when absent).
struct Order {
  enum class Kind : std::uint8_t { load, unload };
  std::string id;
  Kind kind = Kind::load;
  std::string truck;
  std::string goods;
  std::optional<std::string> shelf;
  double release = 0.0;  ///< seconds of simulated time when the order becomes known
  kb::SourcePosition position;
};

struct Scenario {
  std::string name;         ///< `name:`; the file's name without directory and extension when absent
  std::string file;         ///< the file name diagnostics give
  int width = 0;            ///< cells
  int height = 0;           ///< cells
  double cell_size = 0.1;   ///< metres per cell
  std::vector<Cell> walls;  ///< every wall cell once; parse_scenario lists them sorted
  std::vector<Shelf> shelves;
  std::vector<Truck> trucks;
  std::vector<GuidingLine> lines;
  std::vector<Forklift> forklifts;
  std::vector<Order> orders;
  std::uint64_t seed = 1;
  double time_limit = 600.0;  ///< seconds of simulated time
  int perception_range = 2;   ///< cells a forklift perceives around itself in the grid world
  std::vector<Fault> faults;  ///< `faults:`, in file order (domains/faults.h)

  /// True when `c` is a wall cell. Like shelf_at and truck_at, linear in the number of walls: a world
  /// that asks every step builds its own grid.
  bool is_wall(Cell c) const;
  bool inside(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height; }
  /// True when a forklift may stand on `c`: inside, and no wall, shelf or truck. Linear too.
  bool is_floor(Cell c) const;
  /// The shelf on `c`, or null.
  const Shelf* shelf_at(Cell c) const;
  /// The truck whose bay is `c`, or null.
  const Truck* truck_at(Cell c) const;
};

/// kMaxCells: a dock has at most this many cells (4,096 x 4,096); larger is refused with an error, so a
/// typo cannot make the simulator allocate gigabytes.
inline constexpr std::int64_t kMaxCells = 4096LL * 4096LL;
/// kMaxForklifts: a scenario holds at most this many forklifts; the benchmarks go to 1,000.
inline constexpr std::size_t kMaxForklifts = 10000;

/// Parses and validates a scenario (docs/scenario.md). Every error is reported as
/// `file:line:col: error: ...`, in file order; returns nothing when there was any.
std::optional<Scenario> parse_scenario(std::string_view text, const std::string& file,
                                       kb::Diagnostics& diagnostics);
/// Reads and parses a scenario file.
std::optional<Scenario> load_scenario(const std::string& path, kb::Diagnostics& diagnostics);
/// The text of the scenario `interrap run` uses without arguments (domains/forks/scenarios/default.yaml,
/// embedded at build time).
std::string_view default_scenario_text();

}  // namespace interrap::domains
