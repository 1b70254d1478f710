#pragma once
// The aisle (tests/scenarios/aisle.yaml) as the cooperation tests run it: the scenario, the grid
// world's pattern library for planning forklifts and the FORKS plan library.
#include <optional>
#include <string>

#include "domains/forks/forks_agent.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/diagnostic.h"
#include "reactor/pattern_library.h"

namespace interrap::cooperation {

struct AisleDock {
  AisleDock() {
    scenario =
        domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/tests/scenarios/aisle.yaml", diagnostics);
    if (scenario &&
        domains::load_forklift_library(domains::WorldKind::grid, library, diagnostics, /*planned=*/true))
      plans = domains::ForksPlanLibrary::load(diagnostics);
  }
  /// True when everything loaded; diagnostics says what did not otherwise.
  bool loaded() const { return scenario && plans; }

  kb::Diagnostics diagnostics;
  std::optional<domains::Scenario> scenario;
  reactor::PatternLibrary library;
  std::optional<domains::ForksPlanLibrary> plans;
};

}  // namespace interrap::cooperation
