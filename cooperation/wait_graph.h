#pragma once
// Deadlocks between agents and the first step of resolving one: the wait-for relation (agent A waits
// for the cell agent B holds), its cycles found deterministically, and the choice of a yield cell that
// lets one agent pass the other, the core of a joint plan "who yields to which cell, who passes first".
// Generic: nodes are integer ids of any graph the caller describes with a neighbour callback.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kb/term.h"

namespace interrap::cooperation {

/// One deadlock: a set of agents each waiting, directly or not, for every other.
struct Deadlock {
  std::vector<std::string> agents;  ///< every agent of the strongly connected component, sorted
  /// One cycle of waits through them: cycle[i] waits for cycle[i + 1], the last for the first. It starts
  /// at the smallest name and is a shortest cycle through it; with one agent it waits for itself.
  std::vector<std::string> cycle;

  friend bool operator==(const Deadlock&, const Deadlock&) = default;
};

/// The wait-for relation between agents.
class WaitForGraph {
 public:
  /// Records that `waiter` waits for `holder`. Recording a wait twice is harmless.
  void add_wait(std::string_view waiter, std::string_view holder);
  /// Forgets that `waiter` waits for `holder`.
  void remove_wait(std::string_view waiter, std::string_view holder);
  /// Forgets every wait of `waiter` (it moved on).
  void clear_waits(std::string_view waiter);
  void clear() { waits_.clear(); }

  /// The agents `waiter` waits for, sorted.
  std::vector<std::string> waits_of(std::string_view waiter) const;
  std::size_t size() const;

  /// Every deadlock: the strongly connected components with a cycle (Tarjan 1972), sorted by their
  /// smallest agent. The result depends only on the relation, not on the order waits were added.
  std::vector<Deadlock> find_deadlocks() const;

 private:
  std::map<std::string, std::vector<std::string>, std::less<>> waits_;  // sorted both ways
};

/// The neighbours of a node of an undirected graph (free cells next to a cell). The order does not
/// matter: results are broken by node id.
using NeighbourFunction = std::function<void(int node, std::vector<int>& neighbours)>;

/// Where one agent steps aside.
struct YieldCell {
  int node = 0;           ///< the free cell off the passer's route
  std::vector<int> path;  ///< from the yielder's position (first) to `node` (last)
  std::size_t steps() const { return path.empty() ? 0 : path.size() - 1; }
};

/// kMaxYieldSearch: a yield cell further than this many nodes away (BFS visits) is not looked for. A
/// narrow passage has tens of cells; 100,000 is far beyond any sensible detour and bounds the time.
inline constexpr std::size_t kMaxYieldSearch = 100'000;

/// The nearest node (fewest steps; ties by smallest id) for the yielder to step to so that the passer
/// can follow `passer_route`: not on the route, not the passer's position, not `blocked` (other agents),
/// reached without entering the passer's position or a blocked node. The path may run along the
/// route. nullopt when no such node is within `max_nodes` visits.
std::optional<YieldCell> find_yield_cell(const NeighbourFunction& neighbours, int yielder_position,
                                         int passer_position, std::span<const int> passer_route,
                                         std::span<const int> blocked = {},
                                         std::size_t max_nodes = kMaxYieldSearch);

/// An agent in a conflict: where it is and the route it wants to follow (without its position).
struct AgentRoute {
  std::string agent;
  int position = 0;
  std::vector<int> route;
};

/// A joint plan for two agents blocking each other: `yielder` moves along `yield.path` and waits there
/// until `passer` has gone past on its route, then both carry on. Both agents commit to it.
struct JointPlan {
  std::string passer;
  std::string yielder;
  YieldCell yield;

  /// `joint_plan(Passer, Yielder, YieldNode, path(N0, N1, ...))`, the content of the request one CC sends
  /// the other (Passer and Yielder as symbols).
  kb::Term to_term() const;
  /// The plan back from to_term's shape; nullopt for any other term.
  static std::optional<JointPlan> from_term(const kb::Term& term);
};

/// The joint plan of least detour for two agents: each in turn is the one that yields, and the plan
/// whose yield path is shorter wins; on a tie the agent with the smaller name passes. nullopt when
/// neither can yield. `blocked` are nodes held by third agents.
std::optional<JointPlan> plan_yield(const NeighbourFunction& neighbours, const AgentRoute& a,
                                    const AgentRoute& b, std::span<const int> blocked = {});

}  // namespace interrap::cooperation
