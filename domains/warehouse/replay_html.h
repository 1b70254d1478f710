#pragma once
// An HTML replay of a plan on a movingai grid: one self-contained page (inline style, script and data,
// nothing fetched) with the map drawn on a canvas, each agent a coloured dot (the colours of the SVG
// replay, replay_svg.h) and a cross of its colour on its goal, a play/pause button, a step slider and a
// speed choice. The data is one JSON object in the page, `const replay = {...}`: width, height, agents,
// steps, the blocked cells as a string of 0 and 1 row by row, goals, colours, and `frames`, one line
// per time step with the agents' cells as y * width + x.

#include <string>
#include <vector>

#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace interrap::warehouse {

/// The page for `plan` (plan[t][i]) on `map`; `goals` may be empty (a lifelong run: goals change).
/// `title` heads the page (the map and scenario, say).
std::string replay_html(const GridMap& map, const std::vector<Cell>& goals, const Plan& plan,
                        const std::string& title);

}  // namespace interrap::warehouse
