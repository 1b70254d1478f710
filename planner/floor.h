#pragma once
// A floor as an application describes it to motion planning: a grid of cells, poses on it, and the
// static obstacles as boxes (planner/floor_geometry.h turns them into FCL objects). Plain values, no FCL.

#include <cstdint>
#include <span>
#include <vector>

namespace interrap::planner {

/// A cell of a grid floor; x grows to the east, y to the north, (0, 0) is the south-west corner.
struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
  friend auto operator<=>(const Cell&, const Cell&) = default;
};

/// A position on the floor in metres (x east, y north) and a heading in radians, counter-clockwise from
/// east.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// An axis-aligned rectangle on the floor, in metres; min < max on both axes.
struct FloorBox {
  double min_x = 0.0;
  double min_y = 0.0;
  double max_x = 0.0;
  double max_y = 0.0;
  friend bool operator==(const FloorBox&, const FloorBox&) = default;
};

/// A rectangle of cells, [x0, x1) x [y0, y1).
struct CellRect {
  int x0 = 0;
  int y0 = 0;
  int x1 = 0;
  int y1 = 0;
  friend bool operator==(const CellRect&, const CellRect&) = default;
};

/// The cells set in `mask` (row-major, `columns` x `rows`) as few rectangles: runs along each row,
/// merged with the identical run of the row below. A robot sliding along a merged wall meets no seam.
std::vector<CellRect> merge_cells(std::span<const std::uint8_t> mask, int columns, int rows);

/// The box of a rectangle of cells `cell_size` metres across.
constexpr FloorBox box_of(const CellRect& r, double cell_size) {
  return FloorBox{r.x0 * cell_size, r.y0 * cell_size, r.x1 * cell_size, r.y1 * cell_size};
}

/// A static obstacle of a floor: a box and the application's label for it (what it stands for there).
struct FixedObstacle {
  FloorBox box;
  std::uint32_t label = 0;
};

/// What an application tells motion planning about its floor: `columns` x `rows` cells of `cell_size`
/// metres, and the static obstacles on it. A cell whose inside a box overlaps is not walkable.
struct FloorMap {
  int columns = 0;
  int rows = 0;
  double cell_size = 0.1;
  std::vector<FixedObstacle> obstacles;
};

}  // namespace interrap::planner
