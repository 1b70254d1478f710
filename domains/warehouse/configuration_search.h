#pragma once
// The fleet's way out when prioritised planning does not converge: LaCAM, a search over the fleet's
// configurations (one cell per agent) whose successors are steps of the agents' step negotiation
// (Okumura, "LaCAM: Search-Based Algorithm for Quick Multi-Agent Pathfinding", AAAI 2023).
//
// The step negotiation alone (step_negotiation.h) brings every agent to its goal at some time, but
// in a one-shot run an agent already home may be pushed away while others pass, and on floors with
// dead ends two agents can wait on each other for ever. The search keeps every configuration it
// reached; from each it asks the negotiation for the next step, and when that step leads back to a
// configuration seen before (a loop) or fails, it asks again with one more agent committed to one of
// its cells (the paper's low-level constraints, added agent by agent in the node's priority order), so
// that, given time, every step from a configuration is tried. Depth first, so the first solution comes
// fast; it is complete on a finite floor: it ends with a solution or with every configuration tried.
//
// It runs in the fleet as a whole (a coordinator of the negotiations), not in one agent: this is where
// the fleet gives up pure decentralisation, and only when prioritised planning did.

#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "warehouse/route_planner.h"
#include "warehouse/step_negotiation.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

/// kMaxSearchCells: the search stops when its configurations would hold more cells than this (4 bytes
/// each, with their priorities and orders 12: about 400 MB). A 1,000-agent warehouse needs a few
/// hundred configurations, about a thousandth of it.
inline constexpr std::size_t kMaxSearchCells = 32'000'000;

/// What the search did.
struct ConfigurationSearchCounters {
  std::uint64_t configurations = 0;  ///< distinct configurations reached
  std::uint64_t negotiations = 0;    ///< steps asked of the step negotiation
  std::uint64_t failed = 0;          ///< of them, steps that could not keep their commitments
  std::uint64_t revisits = 0;        ///< steps that led to a configuration seen before
  StepNegotiationCounters steps;     ///< the negotiation's own counters
};

/// Routes for agents from `starts` to the cells where their fields (distances_to their goals) are 0:
/// routes[i] is agent i's cell at t = 0, 1, ..., cut after it arrived for good. False, with routes
/// empty, when the search ran out of room (kMaxSearchCells) or tried every configuration. `guides`
/// (guide_paths.h), when not empty, are the agents' guide paths for the negotiation. When `cancel` is
/// set (by another thread) the search stops at its next configuration and returns false.
bool search_configurations(const FloorGraph& graph, std::span<const CellIndex> starts,
                           std::span<const CellIndex> goals,
                           std::span<const std::span<const std::uint16_t>> fields,
                           std::span<const Route> guides, WorkerPool& pool, std::vector<Route>& routes,
                           ConfigurationSearchCounters& counters, const std::atomic<bool>* cancel = nullptr);

}  // namespace interrap::warehouse
