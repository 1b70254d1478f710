#include "warehouse/route_planner.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdint>

#include <cstring>
#include <limits>
#include <new>

#include <sys/mman.h>

namespace interrap::warehouse {

namespace {

// Directions in the order of FloorGraph::neighbours; opposite(k) = (k + 2) % 4.
constexpr int kDirections = 4;

}  // namespace

FloorGraph::FloorGraph(const GridMap& map)
    : width(map.width), height(map.height), cells(static_cast<std::uint32_t>(map.width * map.height)) {
  neighbours.assign(4 * static_cast<std::size_t>(cells), kNone);
  free.assign(cells, 0);
  exits.assign(cells, 0);
  step = {-width, 1, width, -1};
  constexpr int dx[kDirections] = {0, 1, 0, -1};
  constexpr int dy[kDirections] = {-1, 0, 1, 0};
  free_index.assign(cells, kNone);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!map.free(x, y)) continue;
      const std::size_t c = map.index(x, y);
      free[c] = 1;
      free_index[c] = free_cells++;
      for (int k = 0; k < kDirections; ++k) {
        if (map.free(x + dx[k], y + dy[k])) {
          neighbours[4 * c + k] = static_cast<CellIndex>(map.index(x + dx[k], y + dy[k]));
          exits[c] = static_cast<std::uint8_t>(exits[c] | (1u << k));
        }
      }
    }
  }
}

void distances_to(const FloorGraph& graph, CellIndex goal, std::span<std::uint16_t> distances) {
  assert(distances.size() == graph.cells);
  std::fill(distances.begin(), distances.end(), kUnreachable);
  if (goal >= graph.cells || graph.free[goal] == 0) return;
  // The cells in the order reached, each once; one buffer per thread, as every agent searches once.
  thread_local std::vector<CellIndex> frontier;
  frontier.resize(graph.cells);
  CellIndex* const queue = frontier.data();
  std::uint16_t* const d = distances.data();
  const std::uint8_t* const exits = graph.exits.data();
  std::size_t tail = 0;
  queue[tail++] = goal;
  d[goal] = 0;
  for (std::size_t head = 0; head < tail; ++head) {
    const CellIndex c = queue[head];
    const auto next = static_cast<std::uint16_t>(d[c] + 1);
    for (unsigned m = exits[c]; m != 0; m &= m - 1) {
      const auto n = static_cast<CellIndex>(static_cast<std::int64_t>(c) + graph.step[std::countr_zero(m)]);
      if (d[n] == kUnreachable) {
        d[n] = next;
        queue[tail++] = n;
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
  column_ = graph.free_index.data();
  if (cells_ != graph.cells || columns_ != graph.free_cells) {
    cells_ = graph.cells;
    columns_ = graph.free_cells;
    rows_ = 0;
    reserved_.clear();
    closed_.clear();
    parked_stamp_.assign(cells_, 0);
    parked_from_.assign(cells_, 0);
    last_visit_.assign(cells_, 0);
    visit_stamp_.assign(cells_, 0);
    stamp_ = 0;
    search_ = 0;
  }
  if (++stamp_ == kStamps) {
    reserved_.zero();
    stamp_ = 1;
  }
  horizon_ = 0;
}

template <typename T>
void ZeroTable<T>::reserve(std::size_t n) {
  if (n <= capacity_) return;
  // Whole 2 MiB pages, so that the kernel can back the table with huge pages: a page fault per 4 KiB
  // was a third of a 100-agent run on a VM.
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t bytes = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
  void* mapped =
      mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (mapped == MAP_FAILED) throw std::bad_alloc();
  madvise(mapped, bytes, MADV_HUGEPAGE);
  T* data = static_cast<T*>(mapped);
  if (size_ != 0) std::memcpy(data, data_, size_ * sizeof(T));
  const std::size_t size = size_;
  unmap();
  data_ = data;
  size_ = size;
  capacity_ = bytes / sizeof(T);
}

template <typename T>
void ZeroTable<T>::grow(std::size_t n) {
  if (n <= size_) return;
  if (n > capacity_) reserve(std::max(n, capacity_ + capacity_ / 2));
  size_ = n;
}

template <typename T>
void ZeroTable<T>::zero() {
  if (data_ != nullptr) madvise(data_, capacity_ * sizeof(T), MADV_DONTNEED);
}

template <typename T>
void ZeroTable<T>::unmap() {
  if (data_ != nullptr) munmap(data_, capacity_ * sizeof(T));
  data_ = nullptr;
  capacity_ = 0;
}

template class ZeroTable<std::uint16_t>;
template class ZeroTable<std::uint32_t>;

void RouteScratch::prepare(const FloorGraph& graph, std::uint32_t rows) {
  begin(graph);
  const std::size_t entries = static_cast<std::size_t>(rows) * columns_;
  reserved_.reserve(entries);
  closed_.reserve(entries + columns_);
}

void RouteScratch::grow_rows(std::uint32_t rows) {
  if (rows <= rows_) return;
  rows = std::max(rows, rows_ + rows_ / 2);
  reserved_.grow(static_cast<std::size_t>(rows) * columns_);
  rows_ = rows;
}

void RouteScratch::reserve(std::span<const CellIndex> route) {
  if (route.empty()) return;
  const auto last = static_cast<std::uint32_t>(route.size() - 1);
  grow_rows(last + 1);
  for (std::uint32_t t = 0; t <= last; ++t) {
    const CellIndex c = route[t];
    const std::size_t at = static_cast<std::size_t>(t) * columns_ + column_[c];
    if ((reserved_[at] >> 4) != stamp_) reserved_[at] = stamp_ << 4;
    if (t < last && route[t + 1] != c) {
      // Moves are between 4-neighbours: the PBC plans no other.
      reserved_[at] |= 1u << direction_of_move(c, route[t + 1]);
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
  if (t < horizon_ && (reserved_[static_cast<std::size_t>(t) * columns_ + column_[c]] >> 4) == stamp_)
    return true;
  return parked_stamp_[c] == stamp_ && t >= parked_from_[c];
}

bool RouteScratch::walled_in(const FloorGraph& graph, CellIndex start, CellIndex goal) {
  // A cell where a route parks can be crossed only before the route arrives there for good; nothing
  // else is in the way. Such a cell, once closed, stays closed, so arriving earlier is never worse and
  // the first arrival of a breadth-first search is the earliest: a real route arrives no earlier.
  if (parked_stamp_[goal] == stamp_) return true;
  if (start == goal) return false;
  constexpr std::uint32_t kNever = 0xffffffff;
  arrival_.assign(cells_, kNever);
  reached_.clear();
  arrival_[start] = 0;
  reached_.push_back(start);
  for (std::size_t head = 0; head < reached_.size(); ++head) {
    const CellIndex c = reached_[head];
    const std::uint32_t next = arrival_[c] + 1;
    for (unsigned m = graph.exits[c]; m != 0; m &= m - 1) {
      const auto n = static_cast<CellIndex>(static_cast<std::int64_t>(c) + graph.step[std::countr_zero(m)]);
      if (arrival_[n] != kNever) continue;
      if (parked_stamp_[n] == stamp_ && next >= parked_from_[n]) continue;
      if (n == goal) return false;
      arrival_[n] = next;
      reached_.push_back(n);
    }
  }
  return true;
}

Route RouteScratch::plan(const FloorGraph& graph, CellIndex start, CellIndex goal,
                         std::span<const std::uint16_t> distances) {
  expansions_ = 0;
  walled_ = false;
  if (distances[start] == kUnreachable) return {};
  if (occupied(0, start)) return {};
  if (++search_ == 0) {
    closed_.zero();
    search_ = 1;
  }
  // From horizon_ on nothing moves any more: states later than that differ only in time, so they
  // share the row horizon_ of the closed table and the search is finite.
  const std::size_t closed_size = static_cast<std::size_t>(horizon_ + 1) * columns_;
  closed_.grow(closed_size);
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
  closed_[column_[start]] = search_;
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
    if (expansions_ == kHopelessCheckAfter && walled_in(graph, start, goal)) {
      walled_ = true;
      return {};
    }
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
        const std::size_t there = static_cast<std::size_t>(node.time) * columns_ + column_[to];
        const std::uint32_t word = reserved_[there];
        if ((word >> 4) == stamp_ && (word & (1u << ((k + 2) % 4))) != 0) continue;
      }
      std::uint16_t& closed = closed_[static_cast<std::size_t>(row) * columns_ + column_[to]];
      if (closed == search_) continue;
      closed = search_;
      push(to, next, id);
    }
  }
}

}  // namespace interrap::warehouse
