#include "warehouse/agent_body.h"

#include <cassert>
#include <vector>

#include "reactor/pattern_library.h"
#include "reactor/selection.h"

namespace interrap::warehouse {

namespace {

// The BBC's library: the PBC posts move_to(D) for the next time step; the reactor drives the robot.
constexpr const char* kDrivePatterns = R"(
// Drive one cell in the direction the planning layer asked for this time step (or stay).
(PoB drive
  :type reactor
  :args (d)
  :activation msg(move_to(d))
  :exec_body ex(move(d)))
)";

constexpr std::array<const char*, 5> kDirectionNames = {"north", "east", "south", "west", "stay"};

const reactor::PatternLibrary& drive_library() {
  static const reactor::PatternLibrary library = [] {
    reactor::PatternLibrary l;
    kb::Diagnostics diagnostics;
    const bool ok = l.add_text(kDrivePatterns, "warehouse/drive.pob", diagnostics) &&
                    l.check(FloorDrive::signatures(), diagnostics);
    assert(ok && "the drive library is part of the program");
    (void)ok;
    l.pin_terms();  // every agent's BBC copies its activation's msg(move_to(D)), on every thread
    return l;
  }();
  return library;
}

const DriveVocabulary& vocabulary() {
  static const DriveVocabulary v;
  return v;
}

}  // namespace

DriveVocabulary::DriveVocabulary() {
  for (std::size_t k = 0; k < kDirectionNames.size(); ++k) {
    direction[k] = kb::Term::symbol(kDirectionNames[k]);
    move_to[k] = kb::Term::compound("move_to", {direction[k]});
    drive[k] = kb::Term::compound("drive", {direction[k]});
    move[k] = kb::Term::compound("move", {direction[k]});
    // Every agent's BBC makes or copies these every cycle, on every worker thread.
    kb::pin(move_to[k]);
    kb::pin(drive[k]);
    kb::pin(move[k]);
  }
}

reactor::ActionStatus FloorDrive::execute(kb::Symbol, std::span<const kb::Term> arguments) {
  for (int k = 0; k <= kStay; ++k) {
    if (arguments[0] == vocabulary_.direction[k]) {
      commanded = k;
      ++executed;
      return reactor::ActionStatus::success;
    }
  }
  return reactor::ActionStatus::failure;
}

std::span<const reactor::PrimitiveSignature> FloorDrive::signatures() {
  static const std::vector<reactor::PrimitiveSignature> table{
      {"move", 1, "drive one cell north, east, south or west, or stay, in this time step"}};
  return table;
}

AgentBody::AgentBody()
    : drive_(vocabulary()),
      bbc_(drive_library(), blackboard_.behaviour_view(), drive_,
           std::make_unique<reactor::StaticPrioritySelection>()) {}

void AgentBody::drive(int direction) {
  drive_.commanded = kStay;
  bbc_.post_message(vocabulary().move_to[direction]);
  bbc_.run_cycle();
  ++cycles_;
}

FloorWorld::FloorWorld(const FloorGraph& graph, std::span<const CellIndex> cells)
    : graph_(graph),
      cells_(cells.begin(), cells.end()),
      next_(cells.size()),
      occupant_(graph.cells, 0),
      stamp_(graph.cells, 0) {}

void FloorWorld::step(std::span<const int> commanded) {
  const std::size_t n = cells_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int k = commanded[i];
    CellIndex to = cells_[i];
    if (k != kStay) {
      const CellIndex n4 = graph_.neighbours[4 * static_cast<std::size_t>(cells_[i]) + k];
      if (n4 != FloorGraph::kNone) to = n4;
    }
    next_[i] = to;
  }
  // Stamps 2t + 1 mark the cells before the step (for swaps), 2t + 2 the cells after it.
  const std::uint64_t before = 2 * time_ + 1;
  const std::uint64_t after = 2 * time_ + 2;
  for (std::uint32_t i = 0; i < n; ++i) {
    occupant_[cells_[i]] = i;
    stamp_[cells_[i]] = before;
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    if (next_[i] != cells_[i] && stamp_[next_[i]] == before) {
      const std::uint32_t j = occupant_[next_[i]];
      if (j != i && next_[j] == cells_[i]) ++collisions_;
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    if (stamp_[next_[i]] == after) ++collisions_;
    stamp_[next_[i]] = after;
  }
  cells_.swap(next_);
  ++time_;
}

}  // namespace interrap::warehouse
