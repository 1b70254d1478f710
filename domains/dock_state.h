#pragma once
// The goods of a loading dock while a run goes on: boxes on shelves, on trucks and on forklifts, and
// every transfer between them. Both worlds keep their goods here, so orders are judged the same way.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "domains/scenario.h"

namespace interrap::domains {

/// One box moved by a forklift: from a shelf or truck onto the fork (grasp), or off it (put).
struct Transfer {
  double time = 0.0;
  std::string forklift;
  std::string goods;
  std::string place;    ///< the shelf or truck id
  bool grasped = true;  ///< true: taken from `place`; false: put onto it
};

class DockState {
 public:
  explicit DockState(const Scenario& scenario);

  /// The boxes at the shelf or truck at `cell`, oldest first; null when the cell holds neither.
  const std::vector<std::string>* goods_at(Cell cell) const;
  /// The shelf or truck id at `cell`, or empty.
  std::string_view place_at(Cell cell) const;
  int capacity_at(Cell cell) const;
  /// A count of the changes to the goods at `cell` (every grasp and put there); 0 where there is no
  /// shelf or truck. A perception that keeps what it made of a place's goods remakes it only when this
  /// changed.
  std::uint32_t revision_at(Cell cell) const;
  /// The box a forklift carries, if any.
  const std::optional<std::string>& carried(std::size_t forklift) const { return carried_[forklift]; }

  /// Forklift `forklift` takes a box from the place at `cell` (of `goods`, or the oldest when empty).
  /// Fails (returns false) when it already carries one, the place is empty, or holds no such goods.
  bool grasp(std::size_t forklift, Cell cell, std::string_view goods, double time);
  /// True when the place at `cell` would give a box of `goods` (empty: any) to a forklift with free
  /// forks: what grasp checks of the place. A world's synchronous step (domains/world.h) asks it.
  bool can_grasp(Cell cell, std::string_view goods) const;
  /// True when the place at `cell` would take a box: what put checks of the place.
  bool can_put(Cell cell) const;
  /// Forklift `forklift` puts its box onto the place at `cell`; fails when it carries nothing, the
  /// place is full, or a truck has left.
  bool put(std::size_t forklift, Cell cell, double time);
  /// Marks a truck as gone: nothing can be put on or taken from it any more.
  void truck_leaves(std::string_view truck);
  bool truck_gone(std::string_view truck) const;

  /// Every grasp and put since the last clear_transfers(), oldest first.
  const std::vector<Transfer>& transfers() const { return transfers_; }
  /// Drops the transfers seen so far; the simulation does so once it has accounted for them, so the
  /// log does not grow with the work done.
  void clear_transfers() { transfers_.clear(); }

 private:
  struct Place {
    std::string id;
    std::vector<std::string> goods;
    int capacity = 0;
    bool truck = false;
    bool gone = false;
    std::uint32_t revision = 0;  // grasps and puts here
  };
  Place* place(Cell cell);
  const Place* place(Cell cell) const;

  const Scenario& scenario_;
  std::vector<Place> places_;
  std::vector<int> place_of_cell_;  // field index -> index into places_, or -1: perception asks per field
  std::vector<std::optional<std::string>> carried_;
  std::vector<Transfer> transfers_;
};

}  // namespace interrap::domains
