#pragma once
// The guide paths of the warehouse agents' PBCs for the step negotiation: each agent's path from its
// start to its goal that meets the fewest paths the other agents announced (space utilisation
// optimisation: Han, Yu, "Optimizing Space Utilization for More Effective Multi-Robot Path Planning",
// ICRA 2022; as LaCAM3 uses it, Okumura, "Engineering LaCAM*", AAMAS 2024). The step negotiation ranks first
// the next cell of the agent's guide (step_negotiation.h), so that agents whose shortest paths would meet
// head-on in one corridor take parallel corridors instead; without guides every agent heads down its own
// shortest path and the negotiation spends the steps pushing (400 agents of even-1: sum of costs 1.8 x the
// lower bound).
//
// A guide is a path in space only (one cell a time step, no waits), at most kGuideMargin steps longer
// than the agent's shortest path. It meets another when both are on one cell at one time, when they
// swap two cells between two times, or when it crosses another agent's goal after that agent's path
// has arrived there. Agents plan in passes, in a seeded order, a batch of kGuideBatch at a time: each
// agent of a batch plans (on the workers) against the paths announced before the batch, its own old
// one left out; the batch's new paths are then announced in agent order, and an agent whose new path
// meets its batch-mates' announced before it more than it planned for plans again first. So the
// guides are the same for any number of threads.

#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "warehouse/route_planner.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

/// kGuideMargin: how many steps a guide may be longer than the shortest path (LaCAM3's margin).
inline constexpr std::uint16_t kGuideMargin = 10;
/// kGuideBatch: agents that plan at once in a pass; a batch does not see its own new paths.
inline constexpr std::size_t kGuideBatch = 16;
/// kMaxGuidePasses: passes over every agent at most; a pass that does not lower the meetings is
/// undone and ends them. The second pass (the first against every other path) does most: 400 agents
/// of even-1, 3 and 4 and seeds 2, 3, sum of costs 1.51 - 1.55 x the lower bound after one pass, 1.21 -
/// 1.34 after two, 1.19 - 1.34 after eight at two and a half times the time (the 2-core VM, with a
/// heap as the guide search's queue).
inline constexpr int kMaxGuidePasses = 2;

/// What the guide planning did.
struct GuideCounters {
  int passes = 0;
  std::uint64_t meetings_first = 0;  ///< meetings of the paths after the first pass
  std::uint64_t meetings_last = 0;   ///< after the last pass
  std::uint64_t expansions = 0;      ///< cells the searches expanded
  std::uint64_t replans = 0;         ///< guides planned again after their batch-mates' (see .cpp)
};

/// The guide paths of agents from `starts` to `goals` (fields: distances_to their goals, every goal
/// reachable); guides[i] runs from starts[i] to goals[i]. `seed` orders the passes. When `cancel` is
/// set (by another thread) the planning stops between two batches and the guides are unfinished.
std::vector<Route> plan_guide_paths(const FloorGraph& graph, std::span<const CellIndex> starts,
                                    std::span<const CellIndex> goals,
                                    std::span<const std::span<const std::uint16_t>> fields,
                                    std::uint64_t seed, WorkerPool& pool, GuideCounters& counters,
                                    const std::atomic<bool>* cancel = nullptr);

}  // namespace interrap::warehouse
