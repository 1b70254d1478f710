#pragma once
// The step-by-step negotiation of the warehouse agents' CCs: priority inheritance with backtracking
// (Okumura, Machida, Defago, Tamura: "Priority Inheritance with Backtracking for Iterative Multi-agent
// Path Finding", IJCAI 2019 and AIJ 2022).
//
// Every time step each agent's PBC ranks the cells it may occupy next (its four neighbours and its own
// cell) by its distance field to its goal, nearest first (ties: a cell nobody stands on, then a draw
// from the agent's own seed). Then the CCs negotiate, the highest priority first: an agent claims its
// best cell not claimed for the next step (and not the cell of the agent that pushed it, which would be
// a swap); when another agent stands on that cell, it sends that agent a push. The pushed agent inherits
// the pusher's priority and claims a cell in its turn, pushing further; when it has none it answers that
// it cannot yield (it stays), and the pusher backtracks to its next cell. An agent with no cell at all
// stays. No two agents ever claim one cell, and no two swap.
//
// Priorities (the paper's): the time since the agent last stood on its goal, then a fixed
// tie-breaker; an agent at its goal has the lowest. So an agent that waits long pushes through, and
// every agent reaches its goal on a graph where every two cells lie on a cycle (the paper's theorem).
//
// A step is a pure function of the cells, the distance fields and the priorities: the candidate ranking
// runs on all workers (each agent writes its own slots), the negotiation in priority order on one.

#include <cstdint>
#include <span>
#include <vector>

#include "warehouse/route_planner.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

/// kNoAgent: no agent (the pusher of an agent no one pushed, the occupant of an empty cell).
inline constexpr std::uint32_t kNoAgent = 0xffffffff;

/// An agent committed to a cell for the next step (by the configuration search, configuration_search.h).
struct Commitment {
  std::uint32_t agent = 0;
  CellIndex cell = 0;
};

/// What the negotiation did, summed over the steps.
struct StepNegotiationCounters {
  std::uint64_t steps = 0;
  std::uint64_t pushes = 0;    ///< push messages: an agent asked the agent on its cell to yield
  std::uint64_t refusals = 0;  ///< pushes answered "cannot yield": the pusher backtracked
  std::uint64_t stuck = 0;     ///< agents that found no cell and stayed
};

/// One fleet's step negotiation. It keeps its buffers between steps: no allocation per step once warm.
class StepNegotiation {
 public:
  /// For `agents` agents on `graph` (which must outlive it); `seed` draws the agents' tie-breakers.
  StepNegotiation(const FloorGraph& graph, std::size_t agents, std::uint64_t seed);

  /// Agent i's distance field to its current goal (distances_to), read by its PBC; not owned, must stay
  /// valid while steps run. Changing it (a new goal) is the caller's, between steps.
  void set_distances(std::size_t agent, std::span<const std::uint16_t> distances);

  /// One time step: every agent's next cell from `here` (distinct cells), written to `next`, on
  /// `pool`'s workers for the ranking. `next` holds no vertex and no swap conflict. The priorities are
  /// the paper's (the wait since the goal, then the tie-breaker), updated after the step.
  void step(std::span<const CellIndex> here, std::span<CellIndex> next, WorkerPool& pool);

  /// One time step with the priority order `order` (every agent once, highest first) and the agents of
  /// `commitments` committed to their cells (each the agent's cell or a neighbour). False when no step
  /// without conflict keeps the commitments; else `next` as step(). The priorities are not updated.
  bool decide(std::span<const CellIndex> here, std::span<CellIndex> next,
              std::span<const std::uint32_t> order, std::span<const Commitment> commitments,
              WorkerPool& pool);

  /// True when agent i stood on its goal (distance 0) after the last step.
  bool at_goal(std::size_t agent, CellIndex cell) const { return distances_[agent][cell] == 0; }
  /// The counters so far.
  const StepNegotiationCounters& counters() const { return counters_; }

 private:
  bool negotiate(std::uint32_t agent, std::uint32_t pusher);

  const FloorGraph& graph_;
  std::size_t agents_;
  std::vector<std::span<const std::uint16_t>> distances_;
  std::vector<std::uint64_t> tie_breaker_;  ///< per agent, fixed
  std::vector<std::uint64_t> waited_;       ///< per agent: steps since it last stood on its goal
  std::vector<std::uint32_t> order_;        ///< agents by priority, highest first
  std::vector<CellIndex> candidates_;       ///< [5 * agent + k]: its cells for the next step, best first
  std::vector<std::uint8_t> candidate_count_;
  std::vector<std::uint32_t> occupant_;  ///< [cell]: who stands there now (valid with occupant_stamp_)
  std::vector<std::uint32_t> occupant_stamp_;
  std::vector<std::uint32_t> claim_stamp_;    ///< [cell]: claimed for the next step in this step
  std::vector<std::uint32_t> claim_owner_;    ///< [cell]: by whom
  std::vector<std::uint32_t> decided_stamp_;  ///< [agent]: its next cell is decided in this step
  std::span<const CellIndex> here_;
  std::span<CellIndex> next_;
  std::uint32_t stamp_ = 0;
  bool failed_ = false;  ///< a commitment left an agent no cell, not even its own
  StepNegotiationCounters counters_;
};

}  // namespace interrap::warehouse
