#pragma once
// Box accounting shared by the fault invariants and the soak run: no box is lost or made twice.

#include <map>
#include <string>

#include "domains/scenario.h"
#include "domains/simulation.h"

namespace interrap::testing {

/// Boxes per type of goods on the scenario's shelves and trucks at the start.
inline std::map<std::string, int> initial_boxes(const domains::Scenario& s) {
  std::map<std::string, int> boxes;
  for (const auto& shelf : s.shelves) {
    for (const auto& g : shelf.goods)
      ++boxes[g];
  }
  for (const auto& truck : s.trucks) {
    for (const auto& g : truck.goods)
      ++boxes[g];
  }
  return boxes;
}

/// Boxes per type of goods in a step's stock and on the robots' forks.
inline std::map<std::string, int> boxes_in(const domains::StepSnapshot& snapshot) {
  std::map<std::string, int> boxes;
  for (const auto& [place, goods] : snapshot.stock) {
    for (const auto& g : goods)
      ++boxes[g];
  }
  for (const auto& robot : snapshot.robots) {
    if (robot.carrying) ++boxes[*robot.carrying];
  }
  return boxes;
}

}  // namespace interrap::testing
