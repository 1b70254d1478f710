#include "warehouse/route_planner.h"

#include <algorithm>
#include <cassert>
#include <cstdint>

#include <sys/mman.h>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace interrap::warehouse {

namespace {

// Directions in the order of FloorGraph::neighbours; opposite(k) = (k + 2) % 4.
constexpr int kDirections = 4;

}  // namespace

FloorGraph::FloorGraph(const GridMap& map)
    : width(map.width), height(map.height), cells(static_cast<std::uint32_t>(map.width * map.height)) {
  neighbours.assign(4 * static_cast<std::size_t>(cells), kNone);
  free.assign(cells, 0);
  constexpr int dx[kDirections] = {0, 1, 0, -1};
  constexpr int dy[kDirections] = {-1, 0, 1, 0};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!map.free(x, y)) continue;
      const std::size_t c = map.index(x, y);
      free[c] = 1;
      for (int k = 0; k < kDirections; ++k) {
        if (map.free(x + dx[k], y + dy[k])) {
          neighbours[4 * c + k] = static_cast<CellIndex>(map.index(x + dx[k], y + dy[k]));
        }
      }
    }
  }
}

void distances_to(const FloorGraph& graph, CellIndex goal, std::vector<std::uint16_t>& distances) {
  distances.assign(graph.cells, kUnreachable);
  if (goal >= graph.cells || graph.free[goal] == 0) return;
  std::vector<CellIndex> frontier;
  frontier.reserve(graph.cells);
  frontier.push_back(goal);
  distances[goal] = 0;
  for (std::size_t head = 0; head < frontier.size(); ++head) {
    const CellIndex c = frontier[head];
    const std::uint16_t next = static_cast<std::uint16_t>(distances[c] + 1);
    for (int k = 0; k < kDirections; ++k) {
      const CellIndex n = graph.neighbours[4 * static_cast<std::size_t>(c) + k];
      if (n != FloorGraph::kNone && distances[n] == kUnreachable) {
        distances[n] = next;
        frontier.push_back(n);
      }
    }
  }
}

std::vector<CellIndex> largest_region(const FloorGraph& graph) {
  // A flood fill from every free cell not yet reached.
  std::vector<std::uint32_t> region(graph.cells, 0);
  std::vector<CellIndex> largest;
  std::vector<CellIndex> frontier;
  std::uint32_t label = 0;
  for (CellIndex c = 0; c < graph.cells; ++c) {
    if (graph.free[c] == 0 || region[c] != 0) continue;
    ++label;
    frontier.assign(1, c);
    region[c] = label;
    for (std::size_t head = 0; head < frontier.size(); ++head) {
      for (int k = 0; k < kDirections; ++k) {
        const CellIndex n = graph.neighbours[4 * static_cast<std::size_t>(frontier[head]) + k];
        if (n != FloorGraph::kNone && region[n] == 0) {
          region[n] = label;
          frontier.push_back(n);
        }
      }
    }
    if (frontier.size() > largest.size()) largest = frontier;
  }
  std::sort(largest.begin(), largest.end());
  return largest;
}

void RouteScratch::begin(const FloorGraph& graph) {
  if (cells_ != graph.cells) {
    cells_ = graph.cells;
    rows_ = 0;
    reserved_stamp_.clear();
    moves_out_.clear();
    closed_.clear();
    parked_stamp_.assign(cells_, 0);
    parked_from_.assign(cells_, 0);
    last_visit_.assign(cells_, 0);
    visit_stamp_.assign(cells_, 0);
    stamp_ = 0;
    search_ = 0;
  }
  ++stamp_;
  horizon_ = 0;
}

namespace {

// Asks for transparent huge pages over the whole 2 MiB pages inside a vector's storage.
template <typename T>
void advise_huge_pages(std::vector<T>& v) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + v.capacity() * sizeof(T);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

}  // namespace

void RouteScratch::prepare(const FloorGraph& graph, std::uint32_t rows) {
  begin(graph);
  const std::size_t entries = static_cast<std::size_t>(rows) * cells_;
  if (reserved_stamp_.capacity() < entries) {
    reserved_stamp_.reserve(entries);
    moves_out_.reserve(entries);
    closed_.reserve(entries + cells_);
    advise_huge_pages(reserved_stamp_);
    advise_huge_pages(moves_out_);
    advise_huge_pages(closed_);
  }
}

void RouteScratch::grow_rows(std::uint32_t rows) {
  if (rows <= rows_) return;
  rows = std::max(rows, rows_ + rows_ / 2);
  reserved_stamp_.resize(static_cast<std::size_t>(rows) * cells_, 0);
  moves_out_.resize(static_cast<std::size_t>(rows) * cells_, 0);
  rows_ = rows;
}

void RouteScratch::reserve(std::span<const CellIndex> route) {
  if (route.empty()) return;
  const auto last = static_cast<std::uint32_t>(route.size() - 1);
  grow_rows(last + 1);
  for (std::uint32_t t = 0; t <= last; ++t) {
    const CellIndex c = route[t];
    const std::size_t at = static_cast<std::size_t>(t) * cells_ + c;
    if (reserved_stamp_[at] != stamp_) {
      reserved_stamp_[at] = stamp_;
      moves_out_[at] = 0;
    }
    if (t < last && route[t + 1] != c) {
      // Moves are between 4-neighbours: the PBC plans no other.
      const int k = direction_of_move(c, route[t + 1]);
      moves_out_[at] |= static_cast<std::uint8_t>(1u << k);
    }
    if (visit_stamp_[c] != stamp_) {
      visit_stamp_[c] = stamp_;
      last_visit_[c] = t;
    } else {
      last_visit_[c] = std::max(last_visit_[c], t);
    }
  }
  const CellIndex end = route[last];
  if (parked_stamp_[end] != stamp_ || parked_from_[end] > last) {
    parked_stamp_[end] = stamp_;
    parked_from_[end] = last;
  }
  horizon_ = std::max(horizon_, last + 1);
}

__attribute__((always_inline)) inline bool RouteScratch::occupied(std::uint32_t t, CellIndex c) const {
  if (t < horizon_ && reserved_stamp_[static_cast<std::size_t>(t) * cells_ + c] == stamp_) return true;
  return parked_stamp_[c] == stamp_ && t >= parked_from_[c];
}

Route RouteScratch::plan(const FloorGraph& graph, CellIndex start, CellIndex goal,
                         std::span<const std::uint16_t> distances) {
  expansions_ = 0;
  if (distances[start] == kUnreachable) return {};
  if (occupied(0, start)) return {};
  if (++search_ == 0) {
    std::fill(closed_.begin(), closed_.end(), 0);
    search_ = 1;
  }
  // From horizon_ on nothing moves any more: states later than that differ only in time, so they
  // share the row horizon_ of the closed table and the search is finite.
  const std::size_t closed_size = static_cast<std::size_t>(horizon_ + 1) * cells_;
  if (closed_.size() < closed_size) closed_.resize(closed_size, 0);
  const bool goal_visited = visit_stamp_[goal] == stamp_;
  const std::uint32_t must_arrive_after = goal_visited ? last_visit_[goal] : 0;
  // A route needs at most the time the last reservation ends plus a walk over every cell.
  const std::uint32_t time_limit = horizon_ + cells_;

  for (auto& bucket : buckets_)
    bucket.clear();
  nodes_.clear();
  // No route arrives for good before the goal's last reserved visit: a lower bound of every state's cost
  // besides t + distance, which keeps the search from spreading over the whole floor while it waits.
  const std::uint32_t earliest_arrival = goal_visited ? must_arrive_after + 1 : 0;
  std::size_t f = std::numeric_limits<std::size_t>::max();
  auto push = [&](CellIndex cell, std::uint32_t time, std::uint32_t parent) {
    const std::uint32_t key = std::max(time + distances[cell], earliest_arrival);
    if (key >= buckets_.size()) buckets_.resize(key + 1);
    buckets_[key].push_back(static_cast<std::uint32_t>(nodes_.size()));
    if (key < f) f = key;
    nodes_.push_back(Node{cell, time, parent});
  };
  closed_[start] = search_;
  push(start, 0, 0xffffffff);
  while (true) {
    while (f < buckets_.size() && buckets_[f].empty())
      ++f;
    if (f >= buckets_.size()) return {};
    // Last in, first out within one f: the deepest state first, which breaks ties towards the goal.
    const std::uint32_t id = buckets_[f].back();
    buckets_[f].pop_back();
    const Node node = nodes_[id];
    if (node.cell == goal && (!goal_visited || node.time > must_arrive_after)) {
      Route route(node.time + 1);
      for (std::uint32_t at = id; at != 0xffffffff; at = nodes_[at].parent) {
        route[nodes_[at].time] = nodes_[at].cell;
      }
      return route;
    }
    if (++expansions_ > kMaxExpansions) return {};
    if (node.time >= time_limit) continue;
    const std::uint32_t next = node.time + 1;
    const std::uint32_t row = std::min(next, horizon_);
    const bool swaps_possible = node.time < horizon_;
    for (int k = 0; k <= kDirections; ++k) {
      const CellIndex to =
          k < kDirections ? graph.neighbours[4 * static_cast<std::size_t>(node.cell) + k] : node.cell;
      if (to == FloorGraph::kNone || distances[to] == kUnreachable) continue;
      if (occupied(next, to)) continue;
      if (k < kDirections && swaps_possible) {
        const std::size_t there = static_cast<std::size_t>(node.time) * cells_ + to;
        if (reserved_stamp_[there] == stamp_ && (moves_out_[there] & (1u << ((k + 2) % 4))) != 0) continue;
      }
      std::uint32_t& closed = closed_[static_cast<std::size_t>(row) * cells_ + to];
      if (closed == search_) continue;
      closed = search_;
      push(to, next, id);
    }
  }
}

}  // namespace interrap::warehouse
