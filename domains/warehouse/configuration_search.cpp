#include "warehouse/configuration_search.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <random>
#include <unordered_map>

namespace interrap::warehouse {

namespace {

// A low-level constraint: `agent` committed to `cell`, on top of its parent's commitments.
struct Constraint {
  std::uint32_t parent = kNoAgent;  // index in the constraint pool; kNoAgent for a root
  std::uint32_t depth = 0;          // commitments on the chain, this one included
  std::uint32_t agent = kNoAgent;
  CellIndex cell = 0;
};

// A configuration reached, with what the search still has to try from it.
struct Configuration {
  std::vector<CellIndex> cells;
  std::uint32_t parent = kNoAgent;
  std::vector<float> priority;        // LaCAM's: +1 each step off the goal, the fraction kept at it
  std::vector<std::uint32_t> order;   // agents by priority, highest first
  std::deque<std::uint32_t> pending;  // constraints to try, oldest first
};

std::uint64_t hash_cells(std::span<const CellIndex> cells) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const CellIndex c : cells)
    h = (h ^ c) * 0x100000001b3ULL;
  return h ^ (h >> 29);
}

}  // namespace

bool search_configurations(const FloorGraph& graph, std::span<const CellIndex> starts,
                           std::span<const CellIndex> goals,
                           std::span<const std::span<const std::uint16_t>> fields,
                           std::span<const Route> guides, WorkerPool& pool, std::vector<Route>& routes,
                           ConfigurationSearchCounters& counters, const std::atomic<bool>* cancel) {
  const std::size_t n = starts.size();
  routes.clear();
  StepNegotiation negotiation(graph, n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    negotiation.set_distances(i, fields[i]);
    if (!guides.empty()) negotiation.set_guide(i, guides[i]);
  }
  std::mt19937_64 draw(1);
  std::vector<Configuration> reached;
  std::vector<Constraint> constraints;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> seen;
  const std::size_t max_configurations =
      std::max<std::size_t>(1, kMaxSearchCells / std::max<std::size_t>(1, n));

  auto add = [&](std::vector<CellIndex> cells, std::uint32_t parent, std::vector<float> priority) {
    Configuration c;
    c.cells = std::move(cells);
    c.parent = parent;
    c.priority = std::move(priority);
    c.order.resize(n);
    for (std::uint32_t i = 0; i < n; ++i)
      c.order[i] = i;
    std::stable_sort(c.order.begin(), c.order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return c.priority[a] > c.priority[b]; });
    constraints.push_back(Constraint{});
    c.pending.push_back(static_cast<std::uint32_t>(constraints.size() - 1));
    const auto id = static_cast<std::uint32_t>(reached.size());
    seen[hash_cells(c.cells)].push_back(id);
    reached.push_back(std::move(c));
    ++counters.configurations;
    return id;
  };
  auto find = [&](std::span<const CellIndex> cells) -> std::uint32_t {
    const auto it = seen.find(hash_cells(cells));
    if (it == seen.end()) return kNoAgent;
    for (const std::uint32_t id : it->second)
      if (std::equal(cells.begin(), cells.end(), reached[id].cells.begin())) return id;
    return kNoAgent;
  };

  // The first priorities: the longer trip first (as LaCAM), as fractions below 1.
  std::uint16_t longest = 0;
  for (std::size_t i = 0; i < n; ++i)
    longest = std::max(longest, fields[i][starts[i]]);
  std::vector<float> first(n);
  for (std::size_t i = 0; i < n; ++i)
    first[i] = static_cast<float>(fields[i][starts[i]]) / static_cast<float>(longest + 1);
  add(std::vector<CellIndex>(starts.begin(), starts.end()), kNoAgent, std::move(first));

  std::vector<std::uint32_t> open{0};
  std::vector<CellIndex> next(n);
  std::vector<Commitment> commitments;
  std::uint32_t found = kNoAgent;
  while (!open.empty()) {
    if (cancel != nullptr && cancel->load(std::memory_order_relaxed)) return false;
    const std::uint32_t at = open.back();
    if (std::equal(goals.begin(), goals.end(), reached[at].cells.begin())) {
      found = at;
      break;
    }
    if (reached[at].pending.empty()) {
      open.pop_back();
      continue;
    }
    const std::uint32_t constraint = reached[at].pending.front();
    reached[at].pending.pop_front();
    const Constraint c = constraints[constraint];
    if (c.depth < n) {
      // The next agent in the order gets one child constraint per cell it may take, in a seeded order.
      const std::uint32_t agent = reached[at].order[c.depth];
      const CellIndex from = reached[at].cells[agent];
      CellIndex cells[5];
      int count = 0;
      for (int k = 0; k < 4; ++k) {
        const CellIndex to = graph.neighbours[4 * static_cast<std::size_t>(from) + k];
        if (to != FloorGraph::kNone) cells[count++] = to;
      }
      cells[count++] = from;
      for (int i = count; i > 1; --i)
        std::swap(cells[i - 1], cells[draw() % static_cast<std::uint64_t>(i)]);
      for (int i = 0; i < count; ++i) {
        constraints.push_back(Constraint{constraint, c.depth + 1, agent, cells[i]});
        reached[at].pending.push_back(static_cast<std::uint32_t>(constraints.size() - 1));
      }
    }
    commitments.clear();
    for (std::uint32_t k = constraint; constraints[k].parent != kNoAgent; k = constraints[k].parent)
      commitments.push_back(Commitment{constraints[k].agent, constraints[k].cell});
    ++counters.negotiations;
    if (!negotiation.decide(reached[at].cells, next, reached[at].order, commitments, pool)) {
      ++counters.failed;
      continue;
    }
    if (const std::uint32_t known = find(next); known != kNoAgent) {
      ++counters.revisits;
      open.push_back(known);
      continue;
    }
    if (reached.size() >= max_configurations) break;
    std::vector<float> priority = reached[at].priority;
    for (std::size_t i = 0; i < n; ++i)
      priority[i] = next[i] == goals[i] ? priority[i] - std::floor(priority[i]) : priority[i] + 1.0f;
    open.push_back(add(next, at, std::move(priority)));
  }
  counters.steps = negotiation.counters();
  if (found == kNoAgent) return false;

  std::vector<std::uint32_t> path;
  for (std::uint32_t id = found; id != kNoAgent; id = reached[id].parent)
    path.push_back(id);
  std::reverse(path.begin(), path.end());
  routes.assign(n, Route{});
  for (std::size_t i = 0; i < n; ++i) {
    // Cut after the last arrival: the route stays at its last cell.
    std::size_t last = path.size() - 1;
    while (last > 0 && reached[path[last - 1]].cells[i] == goals[i])
      --last;
    routes[i].reserve(last + 1);
    for (std::size_t t = 0; t <= last; ++t)
      routes[i].push_back(reached[path[t]].cells[i]);
  }
  return true;
}

}  // namespace interrap::warehouse
