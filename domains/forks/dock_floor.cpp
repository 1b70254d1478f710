#include "domains/forks/dock_floor.h"

#include <algorithm>
#include <vector>

namespace interrap::domains {

planner::FloorMap dock_floor_map(const Scenario& scenario) {
  planner::FloorMap map;
  map.columns = std::max(0, scenario.width);
  map.rows = std::max(0, scenario.height);
  map.cell_size = scenario.cell_size;
  const int w = map.columns, h = map.rows;
  const double cs = map.cell_size;
  auto inside = [&](Cell c) { return c.x >= 0 && c.y >= 0 && c.x < w && c.y < h; };
  auto index = [&](Cell c) { return static_cast<std::size_t>(c.y) * w + c.x; };
  std::vector<std::uint8_t> walls(static_cast<std::size_t>(w) * h, 0), shelves(walls.size(), 0);
  for (Cell c : scenario.walls) {
    if (inside(c)) walls[index(c)] = 1;
  }
  for (const Shelf& s : scenario.shelves) {
    if (inside(s.cell)) shelves[index(s.cell)] = 1;
  }
  auto add_rects = [&](const std::vector<std::uint8_t>& mask, DockObstacle what) {
    for (const planner::CellRect& r : planner::merge_cells(mask, w, h))
      map.obstacles.push_back(
          planner::FixedObstacle{planner::box_of(r, cs), static_cast<std::uint32_t>(what)});
  };
  add_rects(walls, DockObstacle::wall);
  add_rects(shelves, DockObstacle::shelf);
  for (const Truck& t : scenario.trucks) {
    if (!inside(t.bay)) continue;
    map.obstacles.push_back(
        planner::FixedObstacle{planner::box_of({t.bay.x, t.bay.y, t.bay.x + 1, t.bay.y + 1}, cs),
                               static_cast<std::uint32_t>(DockObstacle::truck)});
  }
  return map;
}

}  // namespace interrap::domains
