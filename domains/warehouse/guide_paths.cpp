#include "warehouse/guide_paths.h"

#include <algorithm>
#include <cassert>
#include <queue>
#include <random>

namespace interrap::warehouse {

namespace {

constexpr std::uint32_t kNever = 0xffffffff;

// The guide paths announced so far: how many are on each cell at each time, how many leave each cell
// at each time in each direction, and since when an agent's path has parked on its goal.
class GuideTable {
 public:
  GuideTable(const FloorGraph& graph, std::uint32_t horizon)
      : cells_(graph.cells),
        horizon_(horizon),
        on_(static_cast<std::size_t>(horizon) * graph.cells, 0),
        out_(static_cast<std::size_t>(horizon) * graph.cells, 0),
        parked_(graph.cells, kNever) {}

  void enrol(std::span<const CellIndex> path, int sign) {
    for (std::size_t t = 0; t < path.size(); ++t) {
      on_[t * cells_ + path[t]] = static_cast<std::uint16_t>(on_[t * cells_ + path[t]] + sign);
      if (t + 1 < path.size()) {
        const int k = direction_of_move(path[t], path[t + 1]);
        out_[t * cells_ + path[t]] += static_cast<std::uint32_t>(sign * (1 << (8 * k)));
      }
    }
    parked_[path.back()] = sign > 0 ? static_cast<std::uint32_t>(path.size() - 1) : kNever;
  }

  // The meetings of a step from `from` at `t` to `to` (direction k) with the paths announced, the
  // agent's own old path `own` left out.
  std::uint32_t meetings(CellIndex from, CellIndex to, int k, std::uint32_t t, std::span<const CellIndex> own,
                         CellIndex own_goal) const {
    std::uint32_t m = 0;
    const std::uint32_t next = t + 1;
    if (next < horizon_) {
      m += on_[static_cast<std::size_t>(next) * cells_ + to];
      if (next < own.size() && own[next] == to) --m;
      // A swap: another path leaves `to` at t towards `from`.
      const int back = (k + 2) % 4;
      m += (out_[static_cast<std::size_t>(t) * cells_ + to] >> (8 * back)) & 0xff;
      if (next < own.size() && own[t] == to && own[next] == from) --m;
    }
    if (parked_[to] != kNever && to != own_goal && next > parked_[to]) ++m;
    return m;
  }

 private:
  std::uint32_t cells_;
  std::uint32_t horizon_;
  std::vector<std::uint16_t> on_;   ///< [t * cells + c]
  std::vector<std::uint32_t> out_;  ///< [t * cells + c]: four 8-bit counts, one a direction
  std::vector<std::uint32_t> parked_;
};

// The meetings of `path` with the paths announced, the agent's own old path `own` left out.
std::uint32_t path_meetings(const GuideTable& table, std::span<const CellIndex> path,
                            std::span<const CellIndex> own, CellIndex goal) {
  std::uint32_t m = 0;
  for (std::size_t t = 0; t + 1 < path.size(); ++t)
    m += table.meetings(path[t], path[t + 1], direction_of_move(path[t], path[t + 1]),
                        static_cast<std::uint32_t>(t), own, goal);
  return m;
}

// One worker's search buffers.
struct GuideScratch {
  struct Entry {
    CellIndex cell;
    CellIndex parent;
    std::uint32_t g;
    std::uint32_t meetings;
  };
  std::vector<std::uint32_t> closed_stamp;
  std::vector<CellIndex> parent;
  // Open states by (meetings, f): bucket meetings * (kGuideMargin + 1) + f - the start's distance.
  // Along a step neither falls, so one cursor going up finds the least. With a heap the guides and
  // the search took 1.5 - 1.7 times as long at 400 agents.
  std::vector<std::vector<Entry>> buckets;
  std::uint32_t stamp = 0;
  std::uint64_t expansions = 0;
};

// A guide for one agent: the fewest meetings, then the shortest, within the margin (a search over
// cells, each closed when first taken; the time at a cell is the steps to it). Within one bucket the
// last state in comes out first.
Route plan_guide(const FloorGraph& graph, const GuideTable& table, CellIndex start, CellIndex goal,
                 std::span<const std::uint16_t> d, std::span<const CellIndex> own, GuideScratch& s,
                 std::uint32_t* meetings_out) {
  if (s.closed_stamp.size() != graph.cells) {
    s.closed_stamp.assign(graph.cells, 0);
    s.parent.assign(graph.cells, FloorGraph::kNone);
  }
  if (++s.stamp == 0) {
    std::fill(s.closed_stamp.begin(), s.closed_stamp.end(), 0);
    s.stamp = 1;
  }
  constexpr std::uint32_t kSlots = kGuideMargin + 1;
  const std::uint32_t d0 = d[start];
  const std::uint32_t bound = d0 + kGuideMargin;
  std::size_t used = 0;  // buckets [0, used) may hold states
  auto push = [&](const GuideScratch::Entry& e, std::uint32_t f) {
    const std::size_t key = static_cast<std::size_t>(e.meetings) * kSlots + (f - d0);
    if (key >= s.buckets.size()) s.buckets.resize(key + 1);
    s.buckets[key].push_back(e);
    used = std::max(used, key + 1);
  };
  push({start, FloorGraph::kNone, 0, 0}, d0);
  Route path;
  for (std::size_t key = 0; key < used;) {
    if (s.buckets[key].empty()) {
      ++key;
      continue;
    }
    const GuideScratch::Entry e = s.buckets[key].back();
    s.buckets[key].pop_back();
    if (s.closed_stamp[e.cell] == s.stamp) continue;
    s.closed_stamp[e.cell] = s.stamp;
    s.parent[e.cell] = e.parent;
    ++s.expansions;
    if (e.cell == goal) {
      for (CellIndex c = goal; c != FloorGraph::kNone; c = s.parent[c])
        path.push_back(c);
      std::reverse(path.begin(), path.end());
      *meetings_out = e.meetings;
      break;
    }
    for (int k = 0; k < 4; ++k) {
      const CellIndex u = graph.neighbours[4 * static_cast<std::size_t>(e.cell) + k];
      if (u == FloorGraph::kNone || u == start || s.closed_stamp[u] == s.stamp) continue;
      const std::uint32_t f = e.g + 1 + d[u];
      if (f > bound) continue;
      push({u, e.cell, e.g + 1, e.meetings + table.meetings(e.cell, u, k, e.g, own, goal)}, f);
    }
  }
  for (std::size_t key = 0; key < used; ++key)
    s.buckets[key].clear();
  // Empty when the goal was not reached within the bound (it cannot be: the shortest path is within
  // it); the caller keeps the old guide.
  if (path.empty()) *meetings_out = 0;
  return path;
}

}  // namespace

std::vector<Route> plan_guide_paths(const FloorGraph& graph, std::span<const CellIndex> starts,
                                    std::span<const CellIndex> goals,
                                    std::span<const std::span<const std::uint16_t>> fields,
                                    std::uint64_t seed, WorkerPool& pool, GuideCounters& counters,
                                    const std::atomic<bool>* cancel) {
  const std::size_t n = starts.size();
  std::uint32_t longest = 0;
  for (std::size_t i = 0; i < n; ++i)
    longest = std::max<std::uint32_t>(longest, fields[i][starts[i]]);
  GuideTable table(graph, longest + kGuideMargin + 2);
  std::vector<Route> guides(n);
  std::vector<Route> fresh(n);
  std::vector<std::uint32_t> meetings(n, 0);
  std::vector<GuideScratch> scratch(pool.threads());
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i)
    order[i] = i;
  std::mt19937_64 draw(seed);
  std::uint64_t last = ~0ULL;
  for (int pass = 0; pass < kMaxGuidePasses; ++pass) {
    // A Fisher-Yates shuffle written out, the same with any standard library.
    for (std::size_t i = n; i > 1; --i)
      std::swap(order[i - 1], order[draw() % i]);
    std::vector<Route> previous = guides;
    for (std::size_t begin = 0; begin < n; begin += kGuideBatch) {
      if (cancel != nullptr && cancel->load(std::memory_order_relaxed)) return guides;
      const std::size_t end = std::min(n, begin + kGuideBatch);
      pool.run(
          end - begin,
          [&](std::size_t k, unsigned worker) {
            const std::uint32_t a = order[begin + k];
            fresh[a] = plan_guide(graph, table, starts[a], goals[a], fields[a], guides[a], scratch[worker],
                                  &meetings[a]);
          },
          1);
      for (std::size_t k = begin; k < end; ++k) {
        const std::uint32_t a = order[k];
        if (fresh[a].empty()) continue;
        // Its batch-mates before it have announced new guides it did not see: when its own now
        // meets more than it planned for, it plans again (here, in agent order), so that two agents of
        // one batch do not both swerve into the same corridor.
        if (k > begin && path_meetings(table, fresh[a], guides[a], goals[a]) > meetings[a]) {
          fresh[a] =
              plan_guide(graph, table, starts[a], goals[a], fields[a], guides[a], scratch[0], &meetings[a]);
          ++counters.replans;
        }
        if (!guides[a].empty()) table.enrol(guides[a], -1);
        guides[a] = std::move(fresh[a]);
        table.enrol(guides[a], +1);
      }
    }
    // The meetings of the paths as they stand now (each met pair counted from both sides).
    std::uint64_t total = 0;
    for (std::size_t a = 0; a < n; ++a)
      total += path_meetings(table, guides[a], guides[a], goals[a]);
    ++counters.passes;
    if (pass == 0) counters.meetings_first = total;
    counters.meetings_last = total;
    if (total >= last) {
      // No better than the pass before: keep that one's paths.
      guides = std::move(previous);
      counters.meetings_last = last;
      break;
    }
    if (total == 0) break;
    last = total;
  }
  for (const GuideScratch& s : scratch)
    counters.expansions += s.expansions;
  return guides;
}

}  // namespace interrap::warehouse
