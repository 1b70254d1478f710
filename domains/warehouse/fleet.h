#pragma once
// A fleet of INTERRAP agents on a movingai warehouse grid, one agent a scenario row (docs/warehouse.md).
//
// Each agent has the toolkit's layers: a world interface (its drive: move one 4-connected cell or wait,
// one step per time unit), a BBC (reactor::BehaviourComponent over a one-pattern library) that runs the
// move the layers above ask for, a PBC that plans its route by space-time A* against the routes it has
// been told about (route_planner.h), and a CC that negotiates with the other agents by messages only.
// The negotiation is synchronous decentralised prioritised planning (Cap, Novak, Kleiner, Selecky:
// "Prioritized planning algorithms for trajectory coordination of multiple mobile robots", IEEE T-ASE
// 2015): in rounds, every agent whose route meets a route of a higher-priority agent it heard of replans
// and announces its new route; it ends when a round changes nothing. Agents join in waves of 4, in
// priority order, one wave a round. An agent whose PBC finds no route
// announces that it failed, and the fleet starts again with the failed agents first (restarts).
// Over its budget (kDefaultPlanningBudget states a agent), prioritised planning gives way to the
// configuration search over the agents' step negotiation with the swap and guide paths
// (configuration_search.h, step_negotiation.h, guide_paths.h).
//
// A run is a pure function of the map, the agents and the options apart from `threads`: the result is
// byte-identical for any number of threads.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "warehouse/movingai.h"
#include "warehouse/validator.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

/// kDefaultMaxRestarts: how many times the negotiation may start again with new priorities before the
/// fleet gives up. A restart costs about one negotiation; 100 bounds a hopeless instance at seconds.
inline constexpr int kDefaultMaxRestarts = 100;

/// kDefaultPlanningBudget: space-time states the PBCs may expand in prioritised planning, per agent,
/// before the fleet turns to the configuration search over the guided step negotiation (about 70 ms
/// a million states at 400 agents on the 2-core VM, unloaded). Prioritised planning gives the better
/// sums of costs (1.003 - 1.022 x the lower bound at 100 and 200 agents of even-1..5) and needs 800 -
/// 2,300 states an agent there; at 400 agents it needs 9,000 - 31,000 and restarts, while the guided
/// search takes 0.1 - 0.3 s for 1.22 - 1.25 x. At 4,000 the 200-agent fleets stay with prioritised
/// planning and the 400-agent ones give up after 1.6 M states.
inline constexpr std::uint64_t kDefaultPlanningBudget = 4'000;

/// kSpeculativeFleet: from this many agents on, and with two threads or more, the fallback (guide
/// paths, then the configuration search) starts on one worker beside prioritised planning, whose
/// rounds run on the other workers and, once the fallback is done, on that one too
/// (WorkerPool::start_beside). On even-1..5 of the warehouse prioritised planning converges within
/// its budget at 100 and 200 agents and never at 400. The fallback does not depend on it, so its
/// result is the same whenever it runs, and a run whose planning converges cancels it and drops its
/// plan.
inline constexpr std::size_t kSpeculativeFleet = 300;

struct FleetOptions {
  unsigned threads = 1;  ///< worker threads, counting the caller
  /// The workers to run on, when not null (`threads` is then its threads()): a pool made before the
  /// input was read has its threads running by the first phase, where a new thread may wait a
  /// scheduler tick to be put on a core of its own.
  WorkerPool* pool = nullptr;
  int max_restarts = kDefaultMaxRestarts;  ///< restarts of prioritised planning before the fallback
  /// States expanded per agent, summed over the fleet and the restarts, before the fallback.
  std::uint64_t planning_budget = kDefaultPlanningBudget;
  /// When prioritised planning does not converge: the search over the agents' step negotiations
  /// (configuration_search.h) takes over; false gives up.
  bool step_negotiation_fallback = true;
  /// No prioritised planning at all: the configuration search from the start.
  bool step_negotiation_only = false;
  /// Fleets of this many agents or more start the fallback beside prioritised planning when they have
  /// two threads or more (kSpeculativeFleet). Timing only: the result is the same.
  std::size_t speculate_from = kSpeculativeFleet;
};

/// What the agents did, for the summary.
struct FleetStatistics {
  std::uint64_t rounds = 0;  ///< negotiation rounds, over all restarts
  std::uint64_t restarts = 0;
  std::uint64_t replans = 0;         ///< routes planned by the PBCs
  std::uint64_t failed_plans = 0;    ///< searches that found no route
  std::uint64_t announcements = 0;   ///< route announcements sent (each a broadcast)
  std::uint64_t deliveries = 0;      ///< copies of messages received by agents
  std::uint64_t expansions = 0;      ///< space-time states the PBCs expanded
  std::uint64_t bbc_cycles = 0;      ///< BBC cycles run while moving
  std::uint64_t moves = 0;           ///< primitives the WIFs executed (moves and waits)
  std::uint64_t collisions = 0;      ///< vertex or swap conflicts the world observed while executing
  bool fallback = false;             ///< prioritised planning did not converge: the configuration search ran
  std::uint64_t guide_passes = 0;    ///< passes of the guide paths (guide_paths.h)
  std::uint64_t guide_meetings = 0;  ///< meetings of the guide paths after the last pass
  std::uint64_t configurations = 0;  ///< configurations the search reached
  std::uint64_t steps_negotiated = 0;  ///< steps it asked of the step negotiation
  std::uint64_t pushes = 0;            ///< its push messages
  std::uint64_t refusals = 0;          ///< pushes answered "cannot yield"
  std::uint64_t swaps = 0;             ///< agents that backed off for a head-on partner (the swap)
  double negotiation_ms = 0;           ///< all of the planning: prioritised planning, guide paths and search
  double guide_ms = 0;                 ///< of it, the guide paths
  double search_ms = 0;                ///< of it, the configuration search
  double execution_ms = 0;
};

struct FleetRun {
  bool solved = false;  ///< every agent reached its goal with no collision
  Plan plan;            ///< plan[t][i], as the world observed it
  FleetStatistics statistics;
  std::string failure;  ///< why not solved, in words
};

/// `agents` distinct starts and distinct goals drawn from the free cells of the largest 4-connected
/// region of `map` by a seeded generator (std::mt19937_64): instances larger than a scenario file.
/// Fewer when the region has fewer cells.
void random_instance(const GridMap& map, int agents, std::uint64_t seed, std::vector<Cell>& starts,
                     std::vector<Cell>& goals);

/// Runs the agents from `starts` to `goals` (the same length, distinct free cells of `map`).
FleetRun run_one_shot(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                      const FleetOptions& options);

}  // namespace interrap::warehouse
