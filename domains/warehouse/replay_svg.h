#pragma once
// An SVG replay of a plan on a movingai grid: the map (blocked cells dark), each agent a coloured dot
// that moves along its cells, one time step per `seconds_per_step`, with a cross on its goal. Browsers
// play it as it is (SMIL animation); nothing else is needed.

#include <string>
#include <vector>

#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace interrap::warehouse {

/// kCellPixels: the side of a cell in the picture; the 161 x 63 warehouse is then 1,288 x 504.
inline constexpr int kCellPixels = 8;

/// Agent i's colour, `hsl(H,70%,45%)`, hues spread round the circle by the golden angle so that
/// neighbours in the scenario differ.
std::string agent_colour(std::size_t agent);

/// The SVG text of `plan` (plan[t][i]) on `map`, goals from `goals`.
std::string replay_svg(const GridMap& map, const std::vector<Cell>& goals, const Plan& plan,
                       double seconds_per_step = 0.1);

}  // namespace interrap::warehouse
