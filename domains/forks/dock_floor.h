#pragma once
// The loading dock as motion planning sees it (planner/floor.h): walls and shelves merged into
// rectangles, a box per truck bay, each labelled with what it is.

#include <cstdint>

#include "domains/scenario.h"
#include "planner/floor.h"

namespace interrap::domains {

/// What a fixed obstacle of the dock floor is (planner::FixedObstacle::label).
enum class DockObstacle : std::uint32_t { wall = 1, shelf = 2, truck = 3 };

/// The dock of `scenario` as a floor map: its cells, walls and shelves merged into rectangles (walls
/// first), then one box per truck bay. Cells outside the dock are left out.
planner::FloorMap dock_floor_map(const Scenario& scenario);

}  // namespace interrap::domains
