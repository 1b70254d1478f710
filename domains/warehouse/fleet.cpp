#include "warehouse/fleet.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <chrono>
#include <memory>
#include <optional>
#include <random>
#include <span>

#include "warehouse/agent_body.h"
#include "warehouse/configuration_search.h"
#include "warehouse/guide_paths.h"
#include "warehouse/route_planner.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr std::uint32_t kNoMessage = 0xffffffff;

// kWave: each round lets this many more agents, in priority order, plan their first route. All at
// once (synchronous prioritised planning as published) made every agent plan about five times at 400
// agents, each time against routes about to change; in waves the higher-priority routes have mostly
// settled when an agent first plans. Measured over even-1..5 at 400 agents, one thread: 32 a wave
// took 8.6 s in all, 16 6.3 s, 8 4.5 s, 4 3.6 s; 4 still gives both workers two searches a round.
constexpr std::size_t kWave = 4;

// The fallback's plan: guide paths, then the configuration search over the guided step negotiation.
struct Fallback {
  std::vector<Route> routes;
  bool solved = false;
  GuideCounters guide;
  ConfigurationSearchCounters search;
  double guide_ms = 0;
  double search_ms = 0;
};

void plan_fallback(const FloorGraph& graph, std::span<const CellIndex> from, std::span<const CellIndex> to,
                   std::span<const std::span<const std::uint16_t>> fields, WorkerPool& pool, Fallback& out,
                   const std::atomic<bool>* cancel) {
  const auto guide_start = Clock::now();
  const std::vector<Route> guides = plan_guide_paths(graph, from, to, fields, 1, pool, out.guide, cancel);
  out.guide_ms = ms_since(guide_start);
  const auto search_start = Clock::now();
  out.solved = search_configurations(graph, from, to, fields, guides, pool, out.routes, out.search, cancel);
  out.search_ms = ms_since(search_start);
}

// A route announcement on the fleet's broadcast channel.
struct Announcement {
  std::uint32_t sender = 0;
  Route route;
};

// True when two routes (each staying at its last cell afterwards) put two agents on one cell at one
// time or swap them between two times.
bool routes_meet(std::span<const CellIndex> a, std::span<const CellIndex> b) {
  const std::size_t last_a = a.size() - 1;
  const std::size_t last_b = b.size() - 1;
  const std::size_t last = std::max(last_a, last_b);
  CellIndex pa = a[0];
  CellIndex pb = b[0];
  if (pa == pb) return true;
  for (std::size_t t = 1; t <= last; ++t) {
    const CellIndex na = a[std::min(t, last_a)];
    const CellIndex nb = b[std::min(t, last_b)];
    if (na == nb || (na == pb && nb == pa)) return true;
    pa = na;
    pb = nb;
  }
  return false;
}

// One INTERRAP agent of the fleet.
class WarehouseAgent {
 public:
  enum class Said : std::uint8_t { nothing, route, failed };

  WarehouseAgent(std::uint32_t index, CellIndex start, CellIndex goal, std::size_t fleet)
      : index_(index), start_(start), goal_(goal), known_(fleet, kNoMessage) {}

  // PBC: what it knows of the floor before the first plan, the distance of every cell to its goal, in
  // `field` (graph.cells entries of the fleet's store of fields, this agent's alone).
  void learn_floor(const FloorGraph& graph, std::span<std::uint16_t> field) {
    distances_ = field;
    distances_to(graph, goal_, distances_);
  }
  bool goal_reachable() const { return distances_[start_] != kUnreachable; }
  std::uint16_t distance() const { return distances_[start_]; }
  std::span<const std::uint16_t> distances() const { return distances_; }

  // CC, one negotiation round: hear the announcements of the last round, decide whether the route
  // meets a higher-priority agent's, and if so have the PBC plan a new one against every route heard
  // of a higher-priority agent.
  // Agents ranked `active` or lower only listen: their turn to plan has not come yet.
  void negotiate(std::span<const std::uint32_t> news, const std::vector<Announcement>& board,
                 std::span<const std::uint32_t> rank, std::span<const std::uint32_t> order,
                 std::uint32_t active, const FloorGraph& graph, RouteScratch& scratch) {
    said = Said::nothing;
    const std::uint32_t mine = rank[index_];
    if (mine >= active) {
      for (const std::uint32_t id : news) {
        ++deliveries;
        if (board[id].sender != index_) known_[board[id].sender] = id;
      }
      return;
    }
    bool conflict = route_.empty();
    for (const std::uint32_t id : news) {
      const Announcement& heard = board[id];
      ++deliveries;
      if (heard.sender == index_) continue;
      known_[heard.sender] = id;
      if (!conflict && !check_all_ && rank[heard.sender] < mine && routes_meet(route_, heard.route)) {
        conflict = true;
      }
    }
    if (check_all_ && !conflict) {
      for (std::uint32_t r = 0; r < mine && !conflict; ++r) {
        const std::uint32_t id = known_[order[r]];
        conflict = id != kNoMessage && routes_meet(route_, board[id].route);
      }
    }
    check_all_ = false;
    if (!conflict) return;
    scratch.begin(graph);
    for (std::uint32_t r = 0; r < mine; ++r) {
      const std::uint32_t id = known_[order[r]];
      if (id != kNoMessage) scratch.reserve(board[id].route);
    }
    Route planned = scratch.plan(graph, start_, goal_, distances_);
    ++replans;
    expansions += scratch.expansions();
    if (scratch.walled()) ++walled_in;
    if (planned.empty()) {
      ++failed_plans;
      said = Said::failed;
      return;
    }
    route_ = std::move(planned);
    said = Said::route;
  }

  // After a restart: check the route against every higher-priority agent, not only the news.
  void recheck_all() { check_all_ = true; }
  const Route& route() const { return route_; }

  // The route the step negotiation found when prioritised planning did not converge.
  void adopt(Route route) { route_ = std::move(route); }

  // One time step of execution: the PBC hands the BBC the next move of its route, the BBC runs it
  // through the WIF. An agent whose route is over stays where it is without a cycle.
  void act(std::uint32_t t) {
    if (t + 1 >= route_.size()) {
      body_.rest();
      return;
    }
    body_.drive(direction_of_move(route_[t], route_[t + 1]));
  }
  int commanded() const { return body_.commanded(); }
  std::uint64_t executed() const { return body_.executed(); }
  std::uint64_t cycles() const { return body_.cycles(); }

  Said said = Said::nothing;
  std::uint64_t replans = 0;
  std::uint64_t failed_plans = 0;
  std::uint64_t expansions = 0;
  std::uint64_t walled_in = 0;  ///< searches that found the goal walled in (kHopelessCheckAfter)
  std::uint64_t deliveries = 0;

 private:
  std::uint32_t index_;
  CellIndex start_;
  CellIndex goal_;
  std::span<std::uint16_t> distances_;
  Route route_;
  std::vector<std::uint32_t> known_;  ///< the last announcement heard from each agent
  bool check_all_ = true;
  AgentBody body_;
};

}  // namespace

void random_instance(const GridMap& map, int agents, std::uint64_t seed, std::vector<Cell>& starts,
                     std::vector<Cell>& goals) {
  const FloorGraph graph(map);
  const std::vector<CellIndex> largest = largest_region(graph);
  std::mt19937_64 generator(seed);
  // A Fisher-Yates shuffle written out, so the draw is the same with any standard library.
  auto shuffled = [&] {
    std::vector<CellIndex> cells = largest;
    for (std::size_t i = cells.size(); i > 1; --i) {
      const std::size_t j = static_cast<std::size_t>(generator() % i);
      std::swap(cells[i - 1], cells[j]);
    }
    return cells;
  };
  const std::vector<CellIndex> from = shuffled();
  const std::vector<CellIndex> to = shuffled();
  const std::size_t n = std::min(from.size(), static_cast<std::size_t>(std::max(0, agents)));
  starts.clear();
  goals.clear();
  for (std::size_t i = 0; i < n; ++i) {
    starts.push_back(Cell{static_cast<int>(from[i] % graph.width), static_cast<int>(from[i] / graph.width)});
    goals.push_back(Cell{static_cast<int>(to[i] % graph.width), static_cast<int>(to[i] / graph.width)});
  }
}

FleetRun run_one_shot(const GridMap& map, const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                      const FleetOptions& options) {
  assert(starts.size() == goals.size());
  FleetRun run;
  FleetStatistics& stats = run.statistics;
  const auto negotiation_start = Clock::now();
  const FloorGraph graph(map);
  const std::size_t n = starts.size();
  std::optional<WorkerPool> own_pool;
  WorkerPool& pool = options.pool != nullptr ? *options.pool : own_pool.emplace(options.threads);
  std::vector<RouteScratch> scratch(pool.threads());

  // The agents' distance fields in one mapping (in huge pages where the kernel has them): as a vector
  // each, 20 KB apiece on the warehouse, their pages faulted in one at a time, and the first touch of
  // a page costs microseconds on a VM: at 100 agents, 10 ms of the 17 ms negotiation.
  ZeroTable<std::uint16_t> fields_store;
  fields_store.grow(n * graph.cells);
  std::vector<std::unique_ptr<WarehouseAgent>> agents(n);
  pool.run(
      n,
      [&](std::size_t i, unsigned) {
        agents[i] = std::make_unique<WarehouseAgent>(
            static_cast<std::uint32_t>(i), static_cast<CellIndex>(map.index(starts[i].x, starts[i].y)),
            static_cast<CellIndex>(map.index(goals[i].x, goals[i].y)), n);
        agents[i]->learn_floor(graph, std::span<std::uint16_t>(&fields_store[i * graph.cells], graph.cells));
      },
      4);
  for (std::size_t i = 0; i < n; ++i) {
    if (!agents[i]->goal_reachable()) {
      run.failure = "agent " + std::to_string(i) + " cannot reach its goal " + to_string(goals[i]) +
                    " from " + to_string(starts[i]);
      return run;
    }
  }

  // Room for routes up to twice the longest trip, the most the tables need on a crowded floor.
  std::uint16_t longest = 0;
  for (const auto& agent : agents)
    longest = std::max(longest, agent->distance());
  // Room only: the tables' pages are mapped when a reservation or a search first touches them.
  for (RouteScratch& s : scratch)
    s.prepare(graph, 2u * longest + 64u);

  // The first priorities: the shortest trip first, so that an agent soon at its goal parks there and the
  // others plan around it, rather than finding its goal crossed by long trips until late (ties: the
  // scenario's order). On a restart the agents that failed move to the front.
  std::vector<std::uint32_t> order(n);
  std::vector<std::uint32_t> rank(n);
  for (std::uint32_t i = 0; i < n; ++i)
    order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return agents[a]->distance() < agents[b]->distance();
  });
  for (std::uint32_t r = 0; r < n; ++r)
    rank[order[r]] = r;

  std::vector<std::span<const std::uint16_t>> fields(n);
  std::vector<CellIndex> from(n);
  std::vector<CellIndex> to(n);
  for (std::size_t i = 0; i < n; ++i) {
    fields[i] = agents[i]->distances();
    from[i] = static_cast<CellIndex>(map.index(starts[i].x, starts[i].y));
    to[i] = static_cast<CellIndex>(map.index(goals[i].x, goals[i].y));
  }
  const bool fallback_wanted = options.step_negotiation_fallback || options.step_negotiation_only;
  const bool speculate =
      pool.threads() >= 2 && n >= options.speculate_from && fallback_wanted && !options.step_negotiation_only;
  Fallback fallback;
  std::atomic<bool> cancel{false};
  if (speculate) {
    // On the last worker, which joins prioritised planning's rounds when it is done.
    pool.start_beside([&] {
      WorkerPool one(1);
      plan_fallback(graph, from, to, fields, one, fallback, &cancel);
    });
  }

  std::vector<Announcement> board;
  std::vector<std::uint32_t> news;
  std::vector<std::uint32_t> fresh;
  std::vector<std::uint32_t> failed;
  bool converged = false;
  std::uint32_t active = 0;
  while (!converged && !options.step_negotiation_only) {
    ++stats.rounds;
    active = static_cast<std::uint32_t>(std::min<std::size_t>(n, active + kWave));
    // Blocks of two: a round's work is its few replans, and small blocks spread them over the workers.
    pool.run(
        n,
        [&](std::size_t i, unsigned worker) {
          agents[i]->negotiate(news, board, rank, order, active, graph, scratch[worker]);
        },
        2);
    fresh.clear();
    failed.clear();
    for (std::uint32_t i = 0; i < n; ++i) {
      WarehouseAgent& agent = *agents[i];
      if (agent.said == WarehouseAgent::Said::route) {
        fresh.push_back(static_cast<std::uint32_t>(board.size()));
        board.push_back(Announcement{i, agent.route()});
      } else if (agent.said == WarehouseAgent::Said::failed) {
        failed.push_back(i);
      }
    }
    stats.announcements += fresh.size() + failed.size();
    news.swap(fresh);
    if (!failed.empty() || !news.empty() || active < n) {
      // Not done and over budget: the floor is too full for this negotiation to converge soon.
      // A search that found its goal walled in costs the budget what one that runs out of states
      // costs, as nearly all such searches did before the check ended them early: the budget
      // measures how hard the negotiation struggles, not how soon a search gives up.
      constexpr std::uint64_t kWalledInCharge = kMaxExpansions + 1 - kHopelessCheckAfter;
      std::uint64_t charged = 0;
      for (const auto& agent : agents)
        charged += agent->expansions + agent->walled_in * kWalledInCharge;
      if (charged > options.planning_budget * n) break;
    }
    if (!failed.empty()) {
      if (static_cast<int>(stats.restarts) >= options.max_restarts) break;
      ++stats.restarts;
      std::sort(failed.begin(), failed.end(), [&](auto a, auto b) { return rank[a] < rank[b]; });
      std::vector<std::uint32_t> next = failed;
      for (const std::uint32_t a : order) {
        if (std::find(failed.begin(), failed.end(), a) == failed.end()) next.push_back(a);
      }
      order = std::move(next);
      for (std::uint32_t r = 0; r < n; ++r)
        rank[order[r]] = r;
      for (auto& agent : agents)
        agent->recheck_all();
      continue;
    }
    converged = news.empty() && active == n;
  }
  for (const auto& agent : agents) {
    stats.replans += agent->replans;
    stats.failed_plans += agent->failed_plans;
    stats.expansions += agent->expansions;
    stats.deliveries += agent->deliveries;
  }
  if (!converged && fallback_wanted) {
    // Prioritised planning ran out of orders: the search over the agents' step negotiations instead.
    stats.fallback = true;
    if (speculate) {
      pool.wait_beside();
    } else {
      plan_fallback(graph, from, to, fields, pool, fallback, nullptr);
    }
    converged = fallback.solved;
    stats.guide_ms = fallback.guide_ms;
    stats.search_ms = fallback.search_ms;
    stats.configurations = fallback.search.configurations;
    stats.steps_negotiated = fallback.search.negotiations;
    stats.pushes = fallback.search.steps.pushes;
    stats.refusals = fallback.search.steps.refusals;
    stats.swaps = fallback.search.steps.swaps;
    stats.guide_passes = static_cast<std::uint64_t>(fallback.guide.passes);
    stats.guide_meetings = fallback.guide.meetings_last;
    for (std::size_t i = 0; i < n; ++i)
      agents[i]->adopt(converged ? std::move(fallback.routes[i]) : Route{from[i]});
  }
  if (speculate && !stats.fallback) {
    // Prioritised planning converged: the fallback's plan is not needed.
    cancel.store(true, std::memory_order_relaxed);
    pool.wait_beside();
  }
  stats.negotiation_ms = ms_since(negotiation_start);
  if (!converged) {
    run.failure = stats.fallback
                      ? "the configuration search ended without a solution after " +
                            std::to_string(stats.configurations) + " configurations"
                      : "no conflict-free routes after " + std::to_string(stats.restarts) + " restarts";
  }

  // Execution: every agent acts, then the world moves every robot at once and observes conflicts.
  const auto execution_start = Clock::now();
  std::size_t makespan = 0;
  for (const auto& agent : agents)
    makespan = std::max(makespan, agent->route().size() - 1);
  std::vector<CellIndex> position(n);
  for (std::size_t i = 0; i < n; ++i)
    position[i] = static_cast<CellIndex>(map.index(starts[i].x, starts[i].y));
  FloorWorld world(graph, position);
  std::vector<int> commanded(n, kStay);
  run.plan.assign(makespan + 1, std::vector<Cell>(n));
  auto record = [&](std::size_t t) {
    const std::span<const CellIndex> cells = world.cells();
    for (std::size_t i = 0; i < n; ++i)
      run.plan[t][i] =
          Cell{static_cast<int>(cells[i] % graph.width), static_cast<int>(cells[i] / graph.width)};
  };
  record(0);
  for (std::uint32_t t = 0; t < makespan; ++t) {
    pool.run(
        n,
        [&](std::size_t i, unsigned) {
          agents[i]->act(t);
          commanded[i] = agents[i]->commanded();
        },
        16);
    world.step(commanded);
    record(t + 1);
  }
  stats.collisions = world.collisions();
  for (const auto& agent : agents) {
    stats.bbc_cycles += agent->cycles();
    stats.moves += agent->executed();
  }
  stats.execution_ms = ms_since(execution_start);
  bool at_goals = true;
  for (std::size_t i = 0; i < n; ++i)
    at_goals = at_goals && run.plan.back()[i] == goals[i];
  run.solved = converged && at_goals && stats.collisions == 0;
  if (run.failure.empty() && !run.solved) {
    run.failure = at_goals ? "the world observed " + std::to_string(stats.collisions) + " collisions"
                           : "an agent is not at its goal at the end";
  }
  return run;
}

}  // namespace interrap::warehouse
