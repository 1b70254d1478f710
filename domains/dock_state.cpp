#include "domains/dock_state.h"

#include <algorithm>

namespace interrap::domains {

DockState::DockState(const Scenario& scenario)
    : scenario_(scenario),
      place_of_cell_(static_cast<std::size_t>(std::max(0, scenario.width) * std::max(0, scenario.height)),
                     -1),
      carried_(scenario.forklifts.size()) {
  auto add = [&](Cell c, Place p) {
    if (!scenario.inside(c)) return;
    place_of_cell_[static_cast<std::size_t>(c.y * scenario.width + c.x)] = static_cast<int>(places_.size());
    places_.push_back(std::move(p));
  };
  for (const auto& s : scenario.shelves)
    add(s.cell, Place{s.id, s.goods, s.capacity, false, false});
  for (const auto& t : scenario.trucks)
    add(t.bay, Place{t.id, t.goods, t.capacity, true, false});
}

DockState::Place* DockState::place(Cell cell) {
  if (!scenario_.inside(cell)) return nullptr;
  const int i = place_of_cell_[static_cast<std::size_t>(cell.y * scenario_.width + cell.x)];
  return i < 0 ? nullptr : &places_[static_cast<std::size_t>(i)];
}

const DockState::Place* DockState::place(Cell cell) const {
  if (!scenario_.inside(cell)) return nullptr;
  const int i = place_of_cell_[static_cast<std::size_t>(cell.y * scenario_.width + cell.x)];
  return i < 0 ? nullptr : &places_[static_cast<std::size_t>(i)];
}

const std::vector<std::string>* DockState::goods_at(Cell cell) const {
  const Place* p = place(cell);
  return p == nullptr ? nullptr : &p->goods;
}

std::string_view DockState::place_at(Cell cell) const {
  const Place* p = place(cell);
  return p == nullptr ? std::string_view() : std::string_view(p->id);
}

int DockState::capacity_at(Cell cell) const {
  const Place* p = place(cell);
  return p == nullptr ? 0 : p->capacity;
}

std::uint32_t DockState::revision_at(Cell cell) const {
  const Place* p = place(cell);
  return p == nullptr ? 0 : p->revision;
}

bool DockState::can_grasp(Cell cell, std::string_view goods) const {
  const Place* p = place(cell);
  if (p == nullptr || p->gone || p->goods.empty()) return false;
  return goods.empty() || std::find(p->goods.begin(), p->goods.end(), goods) != p->goods.end();
}

bool DockState::can_put(Cell cell) const {
  const Place* p = place(cell);
  return p != nullptr && !p->gone && static_cast<int>(p->goods.size()) < p->capacity;
}

bool DockState::grasp(std::size_t forklift, Cell cell, std::string_view goods, double time) {
  if (carried_[forklift] || !can_grasp(cell, goods)) return false;
  Place* p = place(cell);
  // Without a named type the oldest box goes first: a truck being unloaded keeps the boxes just loaded.
  auto it = goods.empty() ? p->goods.begin() : std::find(p->goods.begin(), p->goods.end(), goods);
  carried_[forklift] = *it;
  p->goods.erase(it);
  ++p->revision;
  transfers_.push_back(Transfer{time, scenario_.forklifts[forklift].id, *carried_[forklift], p->id, true});
  return true;
}

bool DockState::put(std::size_t forklift, Cell cell, double time) {
  if (!carried_[forklift] || !can_put(cell)) return false;
  Place* p = place(cell);
  p->goods.push_back(*carried_[forklift]);
  ++p->revision;
  transfers_.push_back(Transfer{time, scenario_.forklifts[forklift].id, *carried_[forklift], p->id, false});
  carried_[forklift].reset();
  return true;
}

void DockState::truck_leaves(std::string_view truck) {
  for (auto& p : places_) {
    if (p.truck && p.id == truck) p.gone = true;
  }
}

bool DockState::truck_gone(std::string_view truck) const {
  for (const auto& p : places_) {
    if (p.truck && p.id == truck) return p.gone;
  }
  return false;
}

}  // namespace interrap::domains
