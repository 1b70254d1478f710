#pragma once
// An independent check of a multi-agent path finding solution on a movingai grid: it shares no code
// with any planner. A plan gives, per time step t = 0..T, each agent's cell; between two steps an agent
// waits or moves to one of its 4 neighbours.

#include <compare>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "reactor/worker_pool.h"
#include "warehouse/movingai.h"

namespace interrap::warehouse {

struct Cell {
  int x = 0;
  int y = 0;
  friend auto operator<=>(const Cell&, const Cell&) = default;
};

/// "(x, y)", as the violations write a cell.
std::string to_string(Cell cell);

/// plan[t][i]: the cell of agent i at time t.
using Plan = std::vector<std::vector<Cell>>;

/// The starts and goals of the agents of a scenario, in order.
std::vector<Cell> starts_of(const std::vector<ScenarioAgent>& agents);
std::vector<Cell> goals_of(const std::vector<ScenarioAgent>& agents);

/// The 4-connected shortest path length from `from` to every cell of `map` (breadth-first search), row-major
/// as GridMap::index; -1 for blocked and unreachable cells, all -1 when `from` is not a free cell. With
/// `until`, the search stops once that cell has its distance: cells farther than it may be left -1.
std::vector<int> bfs_distances(const GridMap& map, Cell from, std::optional<Cell> until = std::nullopt);

struct Validation {
  /// Every violation in words ("agent 3 and agent 7 both on (12, 4) at t=15"), agents numbered from 0 in
  /// the order of the plan; at most kMaxReportedViolations of them, `violation_count` counts them all.
  std::vector<std::string> violations;
  std::size_t violation_count = 0;
  /// Agent i's cost: the first time from which it is at its goal and stays there to the end of the plan.
  std::vector<long> costs;
  long sum_of_costs = 0;
  /// The largest cost: when the last agent arrives for good.
  long makespan = 0;
  /// The agents' 4-connected shortest path lengths (BFS on the map; -1 for an unreachable goal).
  std::vector<long> lower_bounds;
  long sum_of_costs_lb = 0;
  long makespan_lb = 0;

  bool valid() const { return violation_count == 0; }
};

/// The lower bounds alone (no plan): per-agent BFS lengths, their sum and maximum; the searches on
/// `threads` threads (the same result for any number).
Validation lower_bounds(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                        unsigned threads = 1);
/// The same, the searches on `pool`'s workers.
Validation lower_bounds(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                        reactor::WorkerPool& pool);

/// Checks `plan` for agents from `starts` to `goals` on `map`: every step has one cell per agent; step 0 is
/// the starts and the last step the goals; moves go to a 4-neighbour or wait; no cell is blocked or outside
/// the map; no two agents share a cell at one time (vertex conflict) or swap cells between t and t+1 (edge
/// conflict). Fills the costs and the lower bounds whatever it finds (the lower bounds' searches on
/// `threads` threads).
Validation validate(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                    const Plan& plan, unsigned threads = 1);
/// The same, the lower bounds' searches on `pool`'s workers.
Validation validate(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                    const Plan& plan, reactor::WorkerPool& pool);

inline constexpr std::size_t kMaxReportedViolations = 1000;

}  // namespace interrap::warehouse
