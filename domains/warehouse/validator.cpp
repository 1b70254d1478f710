#include "warehouse/validator.h"

#include <algorithm>
#include <cstdlib>

#include "reactor/worker_pool.h"

namespace interrap::warehouse {

std::string to_string(Cell cell) {
  return "(" + std::to_string(cell.x) + ", " + std::to_string(cell.y) + ")";
}

std::vector<Cell> starts_of(const std::vector<ScenarioAgent>& agents) {
  std::vector<Cell> cells;
  cells.reserve(agents.size());
  for (const ScenarioAgent& a : agents)
    cells.push_back({a.start_x, a.start_y});
  return cells;
}

std::vector<Cell> goals_of(const std::vector<ScenarioAgent>& agents) {
  std::vector<Cell> cells;
  cells.reserve(agents.size());
  for (const ScenarioAgent& a : agents)
    cells.push_back({a.goal_x, a.goal_y});
  return cells;
}

std::vector<int> bfs_distances(const GridMap& map, Cell from, std::optional<Cell> until) {
  std::vector<int> distance(static_cast<std::size_t>(map.width) * map.height, -1);
  if (!map.free(from.x, from.y)) return distance;
  // The cells in the order reached, each once: the queue is a vector and its head an index.
  std::vector<Cell> queue;
  queue.reserve(distance.size());
  distance[map.index(from.x, from.y)] = 0;
  queue.push_back(from);
  static constexpr int kDx[] = {1, -1, 0, 0};
  static constexpr int kDy[] = {0, 0, 1, -1};
  const std::size_t target =
      until && map.free(until->x, until->y) ? map.index(until->x, until->y) : distance.size();
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const Cell c = queue[head];
    const int d = distance[map.index(c.x, c.y)];
    if (target < distance.size() && distance[target] != -1) break;
    for (int k = 0; k < 4; ++k) {
      const Cell n{c.x + kDx[k], c.y + kDy[k]};
      if (!map.free(n.x, n.y)) continue;
      int& dn = distance[map.index(n.x, n.y)];
      if (dn != -1) continue;
      dn = d + 1;
      queue.push_back(n);
    }
  }
  return distance;
}

namespace {

void report(Validation& v, std::string message) {
  if (v.violations.size() < kMaxReportedViolations) v.violations.push_back(std::move(message));
  ++v.violation_count;
}

std::string agent(std::size_t i) {
  return "agent " + std::to_string(i);
}
std::string at_t(std::size_t t) {
  return "t=" + std::to_string(t);
}

}  // namespace

Validation lower_bounds(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                        unsigned threads) {
  reactor::WorkerPool pool(threads);
  return lower_bounds(map, starts, goals, pool);
}

Validation lower_bounds(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                        reactor::WorkerPool& pool) {
  Validation v;
  const std::size_t n = std::min(starts.size(), goals.size());
  v.lower_bounds.assign(n, -1);
  // One search a goal, each writing its own slot (on the pool's workers); the sums after, in order.
  pool.run(
      n,
      [&](std::size_t i, unsigned) {
        if (!map.free(goals[i].x, goals[i].y) || !map.free(starts[i].x, starts[i].y)) return;
        // From the goal: the same length on the undirected grid.
        const std::vector<int> d = bfs_distances(map, goals[i], starts[i]);
        v.lower_bounds[i] = d[map.index(starts[i].x, starts[i].y)];
      },
      4);
  for (std::size_t i = 0; i < n; ++i) {
    if (v.lower_bounds[i] < 0) continue;
    v.sum_of_costs_lb += v.lower_bounds[i];
    v.makespan_lb = std::max(v.makespan_lb, v.lower_bounds[i]);
  }
  return v;
}

Validation validate(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                    const Plan& plan, unsigned threads) {
  reactor::WorkerPool pool(threads);
  return validate(map, starts, goals, plan, pool);
}

Validation validate(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                    const Plan& plan, reactor::WorkerPool& pool) {
  Validation v = lower_bounds(map, starts, goals, pool);
  const std::size_t n = starts.size();
  if (goals.size() != n) {
    report(v, std::to_string(n) + " starts but " + std::to_string(goals.size()) + " goals");
    return v;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (v.lower_bounds[i] < 0) {
      report(v, agent(i) + " cannot reach its goal " + to_string(goals[i]) + " from its start " +
                    to_string(starts[i]));
    }
  }
  if (plan.empty()) {
    report(v, "the plan has no time steps");
    return v;
  }
  for (std::size_t t = 0; t < plan.size(); ++t) {
    if (plan[t].size() != n) {
      report(v, at_t(t) + " gives " + std::to_string(plan[t].size()) + " cells for " + std::to_string(n) +
                    " agents");
    }
  }
  if (v.violation_count != 0 &&
      std::any_of(plan.begin(), plan.end(), [&](const auto& s) { return s.size() != n; }))
    return v;

  const std::size_t last = plan.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (plan[0][i] != starts[i]) {
      report(v, agent(i) + " is on " + to_string(plan[0][i]) + " at t=0, not on its start " +
                    to_string(starts[i]));
    }
    if (plan[last][i] != goals[i]) {
      report(v, agent(i) + " ends on " + to_string(plan[last][i]) + " at " + at_t(last) +
                    ", not on its goal " + to_string(goals[i]));
    }
  }

  // owner[cell] = 1 + the agent on it at the current step (0: nobody); cleared after each step.
  std::vector<std::size_t> owner(static_cast<std::size_t>(map.width) * map.height, 0);
  std::vector<std::size_t> previous_owner(owner.size(), 0);
  for (std::size_t t = 0; t < plan.size(); ++t) {
    const std::vector<Cell>& now = plan[t];
    for (std::size_t i = 0; i < n; ++i) {
      const Cell c = now[i];
      if (!map.inside(c.x, c.y)) {
        report(v, agent(i) + " is outside the map on " + to_string(c) + " at " + at_t(t));
        continue;
      }
      if (!map.free(c.x, c.y))
        report(v, agent(i) + " is on the blocked cell " + to_string(c) + " at " + at_t(t));
      std::size_t& o = owner[map.index(c.x, c.y)];
      if (o != 0) {
        report(v, agent(o - 1) + " and " + agent(i) + " both on " + to_string(c) + " at " + at_t(t));
      } else {
        o = i + 1;
      }
    }
    if (t > 0) {
      const std::vector<Cell>& before = plan[t - 1];
      for (std::size_t i = 0; i < n; ++i) {
        const Cell a = before[i];
        const Cell b = now[i];
        if (a == b) continue;
        if (std::abs(a.x - b.x) + std::abs(a.y - b.y) != 1) {
          report(v, agent(i) + " jumps from " + to_string(a) + " to " + to_string(b) + " between " +
                        at_t(t - 1) + " and " + at_t(t));
          continue;
        }
        if (!map.inside(a.x, a.y) || !map.inside(b.x, b.y)) continue;
        // Agent j was on b before and is on a now: i and j swapped along one edge.
        const std::size_t j1 = previous_owner[map.index(b.x, b.y)];
        if (j1 != 0 && j1 - 1 > i && now[j1 - 1] == a) {
          report(v, agent(i) + " and " + agent(j1 - 1) + " swap " + to_string(a) + " and " + to_string(b) +
                        " between " + at_t(t - 1) + " and " + at_t(t));
        }
      }
      for (const Cell c : before)
        if (map.inside(c.x, c.y)) previous_owner[map.index(c.x, c.y)] = 0;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Cell c = now[i];
      if (!map.inside(c.x, c.y)) continue;
      std::size_t& p = previous_owner[map.index(c.x, c.y)];
      if (p == 0) p = i + 1;
      owner[map.index(c.x, c.y)] = 0;
    }
  }

  v.costs.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t c = last;
    while (c > 0 && plan[c - 1][i] == goals[i] && plan[c][i] == goals[i])
      --c;
    if (plan[last][i] != goals[i]) c = last;  // never arrived: the whole plan
    v.costs[i] = static_cast<long>(c);
    v.sum_of_costs += v.costs[i];
    v.makespan = std::max(v.makespan, v.costs[i]);
  }
  return v;
}

}  // namespace interrap::warehouse
