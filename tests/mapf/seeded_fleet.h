#pragma once
// Seeded fleets on movingai's warehouse-10-20-10-2-1 (../shared/data/mapf, INTERRAP_DATA_DIR) for the
// warehouse tests: random_instance's starts and goals, larger than the scenarios' 450 rows if asked.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "warehouse/fleet.h"
#include "warehouse/movingai.h"

namespace interrap::warehouse::test_fleets {

/// The warehouse map's path.
inline const std::string kWarehouseMap = std::string(INTERRAP_DATA_DIR) + "/mapf/warehouse-10-20-10-2-1.map";

struct SeededFleet {
  GridMap map;
  std::vector<Cell> starts;
  std::vector<Cell> goals;
};

/// `agents` agents drawn from `seed` on the warehouse; nothing when the data is missing (the caller
/// skips) or the map does not load.
inline std::optional<SeededFleet> seeded_warehouse_fleet(int agents, std::uint64_t seed) {
  if (!std::filesystem::exists(kWarehouseMap)) return std::nullopt;
  kb::Diagnostics d;
  auto map = load_map(kWarehouseMap, d);
  if (!map) return std::nullopt;
  SeededFleet fleet{std::move(*map), {}, {}};
  random_instance(fleet.map, agents, seed, fleet.starts, fleet.goals);
  return fleet;
}

}  // namespace interrap::warehouse::test_fleets
