#pragma once
// The route planning of one warehouse agent (its PBC's search): space-time A* on the 4-connected grid
// against the routes of higher-priority agents it has been told about (Silver, "Cooperative
// Pathfinding", AIIDE 2005: a reservation table in space and time, true-distance heuristic from a
// breadth-first search back from the goal). All working memory lives in a RouteScratch that a worker
// thread lends to one agent at a time and that keeps its buffers between searches: no allocation per
// search once warm.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "warehouse/movingai.h"

namespace interrap::warehouse {

/// A cell index, GridMap::index of (x, y).
using CellIndex = std::uint32_t;
/// A route: the agent's cell at t = 0, 1, ..., T; after T it stays at route.back().
using Route = std::vector<CellIndex>;

/// kUnreachable: the distance of a cell from which the goal cannot be reached.
inline constexpr std::uint16_t kUnreachable = 0xffff;

/// The map as the agents know it: free cells and their 4-neighbours, shared read-only by every agent.
struct FloorGraph {
  explicit FloorGraph(const GridMap& map);
  int width = 0;
  int height = 0;
  std::uint32_t cells = 0;
  /// neighbours[4 * c + k]: the k-th neighbour of c (north, east, south, west), or kNone.
  std::vector<CellIndex> neighbours;
  std::vector<std::uint8_t> free;
  /// exits[c]: bit k set when neighbours[4 * c + k] is a cell, which is c + step[k]. A byte a cell where
  /// the neighbour table has 16: the breadth-first searches every agent makes read these.
  std::vector<std::uint8_t> exits;
  std::array<std::int32_t, 4> step{};
  /// free_index[c]: c's place among the free cells in index order (kNone for a blocked cell); the
  /// route tables have a column a free cell, not a cell (5,699 of the warehouse's 10,143).
  std::vector<std::uint32_t> free_index;
  std::uint32_t free_cells = 0;
  static constexpr CellIndex kNone = 0xffffffff;
};

/// kStay: the direction index of waiting, after north, east, south and west (FloorGraph::neighbours).
inline constexpr int kStay = 4;

/// The direction (0 north, 1 east, 2 south, 3 west, kStay) of a step from `from` to `to`, two equal or
/// 4-neighbouring cells of a FloorGraph (north is -width, east +1, south +width, west -1).
inline int direction_of_move(CellIndex from, CellIndex to) {
  if (to == from) return kStay;
  if (to + 1 == from) return 3;
  if (from + 1 == to) return 1;
  return to < from ? 0 : 2;
}

/// Distances of every cell to `goal` (breadth-first search); kUnreachable where no path exists. Writes
/// into `distances`, one entry a cell of the graph (graph.cells).
void distances_to(const FloorGraph& graph, CellIndex goal, std::span<std::uint16_t> distances);

/// The free cells of the largest 4-connected region of the graph, in index order (the first found of
/// the largest when two are as large).
std::vector<CellIndex> largest_region(const FloorGraph& graph);

/// kMaxExpansions: a search that expands this many space-time states gives up (the agent then asks the
/// fleet for a higher priority). A route of the 161 x 63 warehouse with 400 agents expands a few
/// thousand; 200,000 bounds one failed search at some tens of milliseconds on the 2-core VM.
inline constexpr std::size_t kMaxExpansions = 200'000;

/// kHopelessCheckAfter: a search that has expanded this many states asks once whether any route can
/// reach the goal at all past the routes that end on the way (RouteScratch::plan). Every search that
/// ran into kMaxExpansions on the warehouse's scenarios was one whose goal the parked agents had
/// walled in; a successful search there expands a few hundred to a few thousand states, and the check
/// costs one breadth-first search of the floor, less than the states before it. A search the check
/// ends has expanded exactly this many.
inline constexpr std::size_t kHopelessCheckAfter = 8'192;

/// A table of `T` that reads zero until written and grows without writing: its storage is an anonymous
/// mapping, whose pages the kernel hands out zeroed when they are first touched (in huge pages where it
/// has them), so a table costs the pages a search touches, not its size. Moves, never copies.
template <typename T>
class ZeroTable {
 public:
  ZeroTable() = default;
  ZeroTable(ZeroTable&& other) noexcept { swap(other); }
  ZeroTable& operator=(ZeroTable&& other) noexcept {
    swap(other);
    return *this;
  }
  ZeroTable(const ZeroTable&) = delete;
  ZeroTable& operator=(const ZeroTable&) = delete;
  ~ZeroTable() { unmap(); }

  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  /// At least `n` entries; the new ones read zero. Maps a larger table (and copies) only past the room
  /// reserved.
  void grow(std::size_t n);
  /// Room for `n` entries without mapping again.
  void reserve(std::size_t n);
  /// Every entry reads zero again; the pages go back to the kernel.
  void zero();
  /// No entries, no mapping.
  void clear() {
    unmap();
    size_ = 0;
  }

 private:
  void swap(ZeroTable& other) noexcept {
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    std::swap(capacity_, other.capacity_);
  }
  void unmap();
  T* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

/// Reservations of higher-priority routes, and the search's own buffers.
class RouteScratch {
 public:
  /// Forgets every reservation (O(1): stamps).
  void begin(const FloorGraph& graph);
  /// Reserves room in the tables for routes of up to `rows` time steps (ZeroTable: the pages are
  /// touched only when a reservation or a search reaches them).
  void prepare(const FloorGraph& graph, std::uint32_t rows);
  /// Reserves `route` of a higher-priority agent: its cells in time, its moves (for swaps), and its last
  /// cell from its arrival on for ever.
  void reserve(std::span<const CellIndex> route);
  /// A route from `start` to `goal` avoiding every reservation, arriving at `goal` for good, shortest in
  /// arrival time; empty when none is found within kMaxExpansions, or when after kHopelessCheckAfter
  /// states the routes that park on the way are found to wall the goal in. `distances` are
  /// distances_to(goal).
  Route plan(const FloorGraph& graph, CellIndex start, CellIndex goal,
             std::span<const std::uint16_t> distances);
  /// States expanded by the last plan.
  std::size_t expansions() const { return expansions_; }
  /// True when the last plan ended because the parked routes wall its goal in (walled_in).
  bool walled() const { return walled_; }

 private:
  struct Node {
    CellIndex cell;
    std::uint32_t time;
    std::uint32_t parent;
  };
  bool occupied(std::uint32_t t, CellIndex c) const;
  /// True when no route from `start` can stay at `goal` for good even with every route that ends
  /// somewhere (parks) standing still until it ends and every other reservation ignored.
  bool walled_in(const FloorGraph& graph, CellIndex start, CellIndex goal);
  void grow_rows(std::uint32_t rows);

  static constexpr std::uint32_t kStamps = 1u << 28;  ///< reservation generations a word holds
  std::uint32_t cells_ = 0;                           ///< cells of the graph, the per-cell arrays' size
  std::uint32_t columns_ = 0;              ///< free cells of the graph, the time tables' row length
  const std::uint32_t* column_ = nullptr;  ///< FloorGraph::free_index of the graph begun with
  std::uint32_t rows_ = 0;                 ///< rows of the time tables
  std::uint32_t horizon_ = 0;              ///< the last time any reservation names, plus one
  std::uint32_t stamp_ = 0;                ///< the current reservation generation, below kStamps
  std::uint16_t search_ = 0;               ///< the current search generation
  /// [t * columns_ + column_[c]]: stamp_ << 4 when a reserved route is at c at t, or'ed with the
  /// directions (bit k for direction k) it moves out of c to at t + 1.
  ZeroTable<std::uint32_t> reserved_;
  std::vector<std::uint32_t> parked_stamp_;  ///< [c]: a reserved route ends at c ...
  std::vector<std::uint32_t> parked_from_;   ///< ... and stays there from this time on
  std::vector<std::uint32_t> last_visit_;    ///< [c]: last reserved time at c (valid with visit_stamp_)
  std::vector<std::uint32_t> visit_stamp_;
  ZeroTable<std::uint16_t> closed_;  ///< [t * columns_ + column_[c]]: search_ when generated
  std::vector<std::vector<std::uint32_t>> buckets_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> arrival_;  ///< walled_in's earliest arrivals
  std::vector<CellIndex> reached_;      ///< walled_in's cells in the order reached
  std::size_t expansions_ = 0;
  bool walled_ = false;
};

}  // namespace interrap::warehouse
