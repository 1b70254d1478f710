#include "warehouse/step_negotiation.h"

#include <algorithm>
#include <cassert>

namespace interrap::warehouse {

namespace {

// splitmix64 (Steele, Lea, Flood 2014): the agents' draws, the same with every standard library.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// kRankingGrain: agents a worker ranks at a time. One agent's ranking is about 0.1 us, a phase of the
// pool some microseconds: fleets below this size rank on the calling thread alone.
constexpr std::size_t kRankingGrain = 256;

}  // namespace

StepNegotiation::StepNegotiation(const FloorGraph& graph, std::size_t agents, std::uint64_t seed)
    : graph_(graph),
      agents_(agents),
      distances_(agents),
      guides_(agents),
      tie_breaker_(agents),
      waited_(agents, 0),
      order_(agents),
      candidates_(5 * agents),
      candidate_count_(agents, 0),
      occupant_(graph.cells, kNoAgent),
      occupant_stamp_(graph.cells, 0),
      claim_stamp_(graph.cells, 0),
      claim_owner_(graph.cells, kNoAgent),
      decided_stamp_(agents, 0),
      degree_(graph.cells, 0) {
  for (std::size_t c = 0; c < graph.cells; ++c) {
    for (int k = 0; k < 4; ++k)
      degree_[c] += graph.neighbours[4 * c + k] != FloorGraph::kNone ? 1 : 0;
  }
  for (std::size_t i = 0; i < agents; ++i) {
    tie_breaker_[i] = mix(seed ^ mix(i));
    order_[i] = static_cast<std::uint32_t>(i);
  }
}

void StepNegotiation::set_distances(std::size_t agent, std::span<const std::uint16_t> distances) {
  assert(distances.size() == graph_.cells);
  distances_[agent] = distances;
}

void StepNegotiation::set_guide(std::size_t agent, std::span<const CellIndex> guide) {
  guides_[agent] = guide;
}

void StepNegotiation::step(std::span<const CellIndex> here, std::span<CellIndex> next, WorkerPool& pool) {
  // The highest priority first: the longest wait since the goal, then the tie-breaker.
  std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (waited_[a] != waited_[b]) return waited_[a] > waited_[b];
    if (tie_breaker_[a] != tie_breaker_[b]) return tie_breaker_[a] > tie_breaker_[b];
    return a < b;
  });
  const bool ok = decide(here, next, order_, {}, pool);
  assert(ok && "without commitments every agent can at least stay");
  (void)ok;
  for (std::size_t a = 0; a < agents_; ++a)
    waited_[a] = distances_[a][next[a]] == 0 ? 0 : waited_[a] + 1;
}

bool StepNegotiation::decide(std::span<const CellIndex> here, std::span<CellIndex> next,
                             std::span<const std::uint32_t> order, std::span<const Commitment> commitments,
                             WorkerPool& pool) {
  assert(here.size() == agents_ && next.size() == agents_ && order.size() == agents_);
  ++counters_.steps;
  if (++stamp_ == 0) {
    std::fill(occupant_stamp_.begin(), occupant_stamp_.end(), 0);
    std::fill(claim_stamp_.begin(), claim_stamp_.end(), 0);
    std::fill(decided_stamp_.begin(), decided_stamp_.end(), 0);
    stamp_ = 1;
  }
  here_ = here;
  next_ = next;
  failed_ = false;
  for (std::uint32_t i = 0; i < agents_; ++i) {
    occupant_[here[i]] = i;
    occupant_stamp_[here[i]] = stamp_;
  }
  // The PBCs rank their cells, each agent its own slots.
  const std::uint64_t draw = mix(counters_.steps);
  pool.run(
      agents_,
      [&](std::size_t a, unsigned) {
        const std::span<const std::uint16_t> d = distances_[a];
        const CellIndex from = here[a];
        // The next cell of its guide, when it stands on it, comes first.
        CellIndex guided = FloorGraph::kNone;
        const std::span<const CellIndex> guide = guides_[a];
        if (!guide.empty()) {
          const auto on = std::find(guide.begin(), guide.end() - 1, from);
          if (on != guide.end() - 1) guided = *(on + 1);
        }
        std::uint64_t keys[5];
        CellIndex cells[5];
        int count = 0;
        for (int k = 0; k <= 4; ++k) {
          const CellIndex c = k < 4 ? graph_.neighbours[4 * static_cast<std::size_t>(from) + k] : from;
          if (c == FloorGraph::kNone) continue;
          const std::uint64_t taken = occupant_stamp_[c] == stamp_ && c != from ? 1 : 0;
          // Distance first, then a free cell, then the agent's draw for this step (16 bits).
          keys[count] = (static_cast<std::uint64_t>(d[c]) << 20) | (taken << 16) |
                        (mix(tie_breaker_[a] ^ draw ^ c) & 0xffff);
          if (c == guided) keys[count] = 0;
          cells[count] = c;
          ++count;
        }
        // Insertion sort of at most five.
        for (int i = 1; i < count; ++i) {
          for (int j = i; j > 0 && keys[j] < keys[j - 1]; --j) {
            std::swap(keys[j], keys[j - 1]);
            std::swap(cells[j], cells[j - 1]);
          }
        }
        for (int i = 0; i < count; ++i)
          candidates_[5 * a + i] = cells[i];
        candidate_count_[a] = static_cast<std::uint8_t>(count);
      },
      kRankingGrain);
  for (const Commitment& c : commitments) {
    if (claim_stamp_[c.cell] == stamp_) return false;  // two agents committed to one cell
    claim_stamp_[c.cell] = stamp_;
    claim_owner_[c.cell] = c.agent;
    decided_stamp_[c.agent] = stamp_;
    next[c.agent] = c.cell;
  }
  for (const Commitment& c : commitments) {
    // Two committed agents swapping cells.
    if (occupant_stamp_[c.cell] == stamp_) {
      const std::uint32_t other = occupant_[c.cell];
      if (other != c.agent && decided_stamp_[other] == stamp_ && next[other] == here[c.agent]) return false;
    }
  }
  for (const std::uint32_t a : order) {
    if (decided_stamp_[a] != stamp_) negotiate(a, kNoAgent);
    if (failed_) return false;
  }
  return true;
}

bool StepNegotiation::negotiate(std::uint32_t agent, std::uint32_t pusher) {
  decided_stamp_[agent] = stamp_;
  const int count = candidate_count_[agent];
  CellIndex mine[5] = {};
  std::copy_n(&candidates_[5 * static_cast<std::size_t>(agent)], count, mine);
  // A head-on meeting in a corridor that pushing cannot resolve: back off (the candidates reversed) and
  // pull the partner into the cell left.
  const std::uint32_t partner = swap_partner(agent, mine[0]);
  if (partner != kNoAgent) {
    std::reverse(mine, mine + count);
    ++counters_.swaps;
  }
  for (int k = 0; k < count; ++k) {
    const CellIndex c = mine[k];
    if (claim_stamp_[c] == stamp_) continue;
    if (pusher != kNoAgent && c == here_[pusher]) continue;  // that would be a swap with the pusher
    const std::uint32_t other = occupant_stamp_[c] == stamp_ ? occupant_[c] : kNoAgent;
    // A swap with an agent already decided (committed) to come here.
    if (other != kNoAgent && other != agent && decided_stamp_[other] == stamp_ &&
        next_[other] == here_[agent])
      continue;
    claim_stamp_[c] = stamp_;
    claim_owner_[c] = agent;
    next_[agent] = c;
    if (other != kNoAgent) {
      if (other != agent && decided_stamp_[other] != stamp_) {
        // The push: the agent on the cell inherits this agent's priority and must move first.
        ++counters_.pushes;
        if (!negotiate(other, agent)) {
          ++counters_.refusals;  // it stays on c: try the next cell
          continue;
        }
      }
    }
    // Backed off as planned: the partner follows into the cell this agent leaves, when still free.
    const CellIndex own = here_[agent];
    if (k == 0 && partner != kNoAgent && decided_stamp_[partner] != stamp_ && claim_stamp_[own] != stamp_) {
      decided_stamp_[partner] = stamp_;
      next_[partner] = own;
      claim_stamp_[own] = stamp_;
      claim_owner_[own] = partner;
      ++counters_.pulls;
    }
    return true;
  }
  // No cell: it stays. Its own cell can be claimed only by its pusher (who tries another then) or,
  // when a commitment took it, by that commitment: then the step fails.
  const CellIndex own = here_[agent];
  if (claim_stamp_[own] == stamp_ && claim_owner_[own] != pusher && claim_owner_[own] != agent)
    failed_ = true;
  next_[agent] = own;
  claim_stamp_[own] = stamp_;
  claim_owner_[own] = agent;
  ++counters_.stuck;
  return false;
}

std::uint32_t StepNegotiation::occupant(CellIndex cell) const {
  return occupant_stamp_[cell] == stamp_ ? occupant_[cell] : kNoAgent;
}

bool StepNegotiation::blocks_pull(CellIndex cell) const {
  // A dead end whose agent is home (it answers so when asked) cannot take a pulled agent.
  if (degree_[cell] != 1) return false;
  const std::uint32_t a = occupant(cell);
  return a != kNoAgent && distances_[a][cell] == 0;
}

int StepNegotiation::ways_on(CellIndex from, CellIndex to, CellIndex& way) const {
  // The cells an agent moving from `from` to `to` may go on to: the neighbours of `to` but `from`
  // and home dead ends. `way` is the last of them.
  int ways = 0;
  for (int k = 0; k < 4; ++k) {
    const CellIndex u = graph_.neighbours[4 * static_cast<std::size_t>(to) + k];
    if (u == FloorGraph::kNone || u == from || blocks_pull(u)) continue;
    ++ways;
    way = u;
  }
  return ways;
}

bool StepNegotiation::swap_required(std::uint32_t pusher, std::uint32_t puller, CellIndex at_pusher,
                                    CellIndex at_puller) const {
  // Walk the corridor ahead of the pusher while the puller's side brings it nearer its goal; a cell
  // with two ways on is a passing place, where pushing works.
  const std::span<const std::uint16_t> d_pusher = distances_[pusher];
  const std::span<const std::uint16_t> d_puller = distances_[puller];
  CellIndex v_pusher = at_pusher;
  CellIndex v_puller = at_puller;
  while (d_pusher[v_puller] < d_pusher[v_pusher]) {
    CellIndex way = FloorGraph::kNone;
    const int ways = ways_on(v_pusher, v_puller, way);
    if (ways >= 2) return false;
    if (ways == 0) break;
    v_pusher = v_puller;
    v_puller = way;
  }
  // The puller (asked) wants the pusher's side, and the pusher the puller's side or it is home.
  return d_puller[v_pusher] < d_puller[v_puller] &&
         (d_pusher[v_pusher] == 0 || d_pusher[v_puller] < d_pusher[v_pusher]);
}

bool StepNegotiation::swap_possible(CellIndex at_pusher, CellIndex at_puller) const {
  // Walk back along the corridor behind the puller until a cell with two ways on (room to let the
  // other pass) or a dead end (none).
  CellIndex v_pusher = at_pusher;
  CellIndex v_puller = at_puller;
  while (v_puller != at_pusher) {
    CellIndex way = FloorGraph::kNone;
    const int ways = ways_on(v_pusher, v_puller, way);
    if (ways >= 2) return true;
    if (ways == 0) return false;
    v_pusher = v_puller;
    v_puller = way;
  }
  return false;
}

std::uint32_t StepNegotiation::swap_partner(std::uint32_t agent, CellIndex best) const {
  if (!swap_) return kNoAgent;
  const CellIndex from = here_[agent];
  if (best == from) return kNoAgent;  // it wants to stay: nothing to pass
  // Head on: the agent on the wanted cell wants this agent's side, and the corridor behind this agent
  // has room for it to back into.
  const std::uint32_t ahead = occupant(best);
  if (ahead != kNoAgent && decided_stamp_[ahead] != stamp_ && swap_required(agent, ahead, from, best) &&
      swap_possible(best, from))
    return ahead;
  // Clearing the way: an agent behind that wants to pass through this agent's cell towards `best`.
  for (int k = 0; k < 4; ++k) {
    const CellIndex u = graph_.neighbours[4 * static_cast<std::size_t>(from) + k];
    if (u == FloorGraph::kNone || u == best) continue;
    const std::uint32_t behind = occupant(u);
    if (behind == kNoAgent) continue;
    if (swap_required(behind, agent, from, best) && swap_possible(best, from)) return behind;
  }
  return kNoAgent;
}

}  // namespace interrap::warehouse
