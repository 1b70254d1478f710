#pragma once
// The lifelong warehouse (as the League of Robot Runners runs it, Chan et al. 2024): agents never stop.
// Tasks, each a pick-up cell and a drop-off cell drawn from a seed, are revealed over time, a fixed
// number open at once (one more each time one is finished), and allocated by the contract net
// (cooperation/contract_net.h, R. G. Smith 1980): a dispatcher announces each task, every idle agent's
// CC bids its own distance estimate (its PBC's breadth-first distance from where it stands to the
// pick-up) for the nearest task it heard of, the cheapest bid wins. A busy agent does not bid; an agent
// that drops its last task off reports it done and bids again.
//
// The agents move by the step negotiation (step_negotiation.h) toward their current goal: the pick-up,
// then the drop-off; an idle agent holds its place (and yields when pushed). Every move goes through the
// agent's BBC and WIF (agent_body.h). The figure is tasks finished per 1,000 steps.
//
// A run is a pure function of the map, the starts and the options apart from `threads`.

#include <cstdint>
#include <string>
#include <vector>

#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace interrap::warehouse {

struct LifelongOptions {
  unsigned threads = 1;        ///< worker threads, counting the caller
  std::uint64_t steps = 1000;  ///< time steps to run
  std::uint64_t seed = 1;      ///< draws the tasks (and the step negotiation's tie-breakers)
  /// Tasks open at once (revealed and not yet finished); 0: one per agent.
  std::size_t revealed = 0;
  /// Keep every step's cells in LifelongRun::plan (for a replay); memory then grows with the steps.
  bool record_plan = false;
  /// Resident memory is sampled after this share of the steps (the warm-up) and at the end.
  double warm_up = 0.1;
};

struct LifelongStatistics {
  std::uint64_t steps = 0;
  std::uint64_t tasks_revealed = 0;   ///< announced by the dispatcher
  std::uint64_t tasks_awarded = 0;    ///< contracts the dispatcher awarded
  std::uint64_t tasks_finished = 0;   ///< dropped off and reported done
  std::uint64_t messages = 0;         ///< contract net message copies delivered
  std::uint64_t sends = 0;            ///< contract net send calls
  std::uint64_t bids = 0;             ///< proposals the agents sent
  std::uint64_t distance_fields = 0;  ///< breadth-first searches the PBCs ran (goals and bids)
  std::uint64_t pushes = 0;           ///< push messages of the step negotiation
  std::uint64_t refusals = 0;         ///< pushes answered "cannot yield"
  std::uint64_t bbc_cycles = 0;
  std::uint64_t moves = 0;        ///< primitives the WIFs executed
  std::uint64_t collisions = 0;   ///< vertex or swap conflicts the world observed
  double throughput = 0;          ///< tasks finished per 1,000 steps
  double mean_service_steps = 0;  ///< mean steps from a task's reveal to its drop-off
  long rss_warm_kib = 0;          ///< resident memory after the warm-up (VmRSS), 0 when unknown
  long rss_end_kib = 0;           ///< resident memory at the end
  double allocation_ms = 0;       ///< the contract net
  double negotiation_ms = 0;      ///< distance fields and the step negotiation
  double execution_ms = 0;        ///< BBC cycles and the world's moves
  double total_ms = 0;
};

struct LifelongRun {
  LifelongStatistics statistics;
  /// plan[t][i] with LifelongOptions::record_plan, else empty.
  Plan plan;
};

/// The resident set of this process in KiB (VmRSS of /proc/self/status), 0 where unknown.
long resident_kib();

/// Runs agents from `starts` (distinct free cells of one 4-connected region of `map`) for
/// options.steps steps.
LifelongRun run_lifelong(const GridMap& map, const std::vector<Cell>& starts, const LifelongOptions& options);

}  // namespace interrap::warehouse
