#include "warehouse/fleet.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <memory>
#include <random>
#include <span>

#include "kb/blackboard.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"
#include "reactor/selection.h"
#include "reactor/world_interface.h"
#include "warehouse/route_planner.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The BBC's library: the PBC posts move_to(D) for the next time step; the reactor drives the robot.
constexpr const char* kDrivePatterns = R"(
// Drive one cell in the direction the planning layer asked for this time step (or stay).
(PoB drive
  :type reactor
  :args (d)
  :activation msg(move_to(d))
  :exec_body ex(move(d)))
)";

// Directions in the order of FloorGraph::neighbours, then staying put.
constexpr int kStay = 4;
constexpr std::array<const char*, 5> kDirectionNames = {"north", "east", "south", "west", "stay"};

// The terms the agents exchange with their BBCs, made once before any thread starts.
struct DriveVocabulary {
  DriveVocabulary() {
    for (std::size_t k = 0; k < kDirectionNames.size(); ++k) {
      direction[k] = kb::Term::symbol(kDirectionNames[k]);
      move_to[k] = kb::Term::compound("move_to", {direction[k]});
    }
  }
  std::array<kb::Term, 5> direction;
  std::array<kb::Term, 5> move_to;
};

// The agent's WIF: its drive. `move(D)` commands one step; the world carries it out at the end of the
// time step, for every robot at once.
class FloorDrive final : public reactor::WorldInterface {
 public:
  explicit FloorDrive(const DriveVocabulary& vocabulary) : vocabulary_(vocabulary) {}
  std::span<const reactor::PrimitiveSignature> primitives() const override { return signatures(); }
  reactor::ActionStatus execute(kb::Symbol, std::span<const kb::Term> arguments) override {
    for (int k = 0; k <= kStay; ++k) {
      if (arguments[0] == vocabulary_.direction[k]) {
        commanded = k;
        ++executed;
        return reactor::ActionStatus::success;
      }
    }
    return reactor::ActionStatus::failure;
  }
  void perceive(kb::FactBase&) override {}

  static std::span<const reactor::PrimitiveSignature> signatures() {
    static const std::vector<reactor::PrimitiveSignature> table{
        {"move", 1, "drive one cell north, east, south or west, or stay, in this time step"}};
    return table;
  }

  int commanded = kStay;  ///< the step commanded in this time step, read by the world
  std::uint64_t executed = 0;

 private:
  const DriveVocabulary& vocabulary_;
};

constexpr std::uint32_t kNoMessage = 0xffffffff;

// kWave: each round lets this many more agents, in priority order, plan their first route. All at
// once (synchronous prioritised planning as published) made every agent plan about five times at 400
// agents, each time against routes about to change; in waves the higher-priority routes have mostly
// settled when an agent first plans. Measured over even-1..5 at 400 agents, one thread: 32 a wave
// took 8.6 s in all, 16 6.3 s, 8 4.5 s, 4 3.6 s; 4 still gives both workers two searches a round.
constexpr std::size_t kWave = 4;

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

  WarehouseAgent(std::uint32_t index, CellIndex start, CellIndex goal, std::size_t fleet,
                 const reactor::PatternLibrary& library, const DriveVocabulary& vocabulary)
      : index_(index),
        start_(start),
        goal_(goal),
        known_(fleet, kNoMessage),
        drive_(vocabulary),
        vocabulary_(vocabulary),
        bbc_(library, blackboard_.behaviour_view(), drive_,
             std::make_unique<reactor::StaticPrioritySelection>()) {}

  // PBC: what it knows of the floor before the first plan, the distance of every cell to its goal.
  void learn_floor(const FloorGraph& graph) { distances_to(graph, goal_, distances_); }
  bool goal_reachable() const { return distances_[start_] != kUnreachable; }
  std::uint16_t distance() const { return distances_[start_]; }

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

  // One time step of execution: the PBC hands the BBC the next move of its route, the BBC runs it
  // through the WIF. An agent whose route is over stays where it is without a cycle.
  void act(std::uint32_t t) {
    drive_.commanded = kStay;
    if (t + 1 >= route_.size()) return;
    const CellIndex here = route_[t];
    const CellIndex next = route_[t + 1];
    int k = kStay;
    if (next + 1 == here)
      k = 3;
    else if (here + 1 == next)
      k = 1;
    else if (next < here)
      k = 0;
    else if (next > here)
      k = 2;
    bbc_.post_message(vocabulary_.move_to[k]);
    bbc_.run_cycle();
    ++cycles;
  }
  int commanded() const { return drive_.commanded; }
  std::uint64_t executed() const { return drive_.executed; }

  Said said = Said::nothing;
  std::uint64_t replans = 0;
  std::uint64_t failed_plans = 0;
  std::uint64_t expansions = 0;
  std::uint64_t deliveries = 0;
  std::uint64_t cycles = 0;

 private:
  std::uint32_t index_;
  CellIndex start_;
  CellIndex goal_;
  std::vector<std::uint16_t> distances_;
  Route route_;
  std::vector<std::uint32_t> known_;  ///< the last announcement heard from each agent
  bool check_all_ = true;
  kb::Blackboard blackboard_;
  FloorDrive drive_;
  const DriveVocabulary& vocabulary_;
  reactor::BehaviourComponent bbc_;
};

const reactor::PatternLibrary& drive_library() {
  static const reactor::PatternLibrary library = [] {
    reactor::PatternLibrary l;
    kb::Diagnostics diagnostics;
    const bool ok = l.add_text(kDrivePatterns, "warehouse/drive.pob", diagnostics) &&
                    l.check(FloorDrive::signatures(), diagnostics);
    assert(ok && "the drive library is part of the program");
    (void)ok;
    return l;
  }();
  return library;
}

}  // namespace

void random_instance(const GridMap& map, int agents, std::uint64_t seed, std::vector<Cell>& starts,
                     std::vector<Cell>& goals) {
  const FloorGraph graph(map);
  // The largest region, by a flood fill from every free cell not yet reached.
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
      for (int k = 0; k < 4; ++k) {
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
  static const DriveVocabulary vocabulary;
  const reactor::PatternLibrary& library = drive_library();
  WorkerPool pool(options.threads);
  std::vector<RouteScratch> scratch(pool.threads());

  std::vector<std::unique_ptr<WarehouseAgent>> agents(n);
  pool.run(
      n,
      [&](std::size_t i, unsigned) {
        agents[i] = std::make_unique<WarehouseAgent>(
            static_cast<std::uint32_t>(i), static_cast<CellIndex>(map.index(starts[i].x, starts[i].y)),
            static_cast<CellIndex>(map.index(goals[i].x, goals[i].y)), n, library, vocabulary);
        agents[i]->learn_floor(graph);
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
  pool.run(
      scratch.size(), [&](std::size_t w, unsigned) { scratch[w].prepare(graph, 2u * longest + 64u); }, 1);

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

  std::vector<Announcement> board;
  std::vector<std::uint32_t> news;
  std::vector<std::uint32_t> fresh;
  std::vector<std::uint32_t> failed;
  bool converged = false;
  std::uint32_t active = 0;
  while (!converged) {
    ++stats.rounds;
    active = static_cast<std::uint32_t>(std::min<std::size_t>(n, active + kWave));
    pool.run(n, [&](std::size_t i, unsigned worker) {
      agents[i]->negotiate(news, board, rank, order, active, graph, scratch[worker]);
    });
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
  stats.negotiation_ms = ms_since(negotiation_start);
  if (!converged) {
    run.failure = "no conflict-free routes after " + std::to_string(stats.restarts) + " restarts";
  }

  // Execution: every agent acts, then the world moves every robot at once and observes conflicts.
  const auto execution_start = Clock::now();
  std::size_t makespan = 0;
  for (const auto& agent : agents)
    makespan = std::max(makespan, agent->route().size() - 1);
  std::vector<CellIndex> position(n);
  std::vector<CellIndex> next(n);
  for (std::size_t i = 0; i < n; ++i)
    position[i] = static_cast<CellIndex>(map.index(starts[i].x, starts[i].y));
  std::vector<std::uint32_t> occupant(graph.cells, kNoMessage);
  std::vector<std::uint32_t> occupant_stamp(graph.cells, 0);
  run.plan.assign(makespan + 1, std::vector<Cell>(n));
  auto record = [&](std::size_t t) {
    for (std::size_t i = 0; i < n; ++i) {
      run.plan[t][i] =
          Cell{static_cast<int>(position[i] % graph.width), static_cast<int>(position[i] / graph.width)};
    }
  };
  record(0);
  for (std::uint32_t t = 0; t < makespan; ++t) {
    pool.run(
        n, [&](std::size_t i, unsigned) { agents[i]->act(t); }, 16);
    // The previous cells, for swaps.
    for (std::uint32_t i = 0; i < n; ++i) {
      occupant[position[i]] = i;
      occupant_stamp[position[i]] = 2 * t + 1;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const int k = agents[i]->commanded();
      CellIndex to = position[i];
      if (k != kStay) {
        const CellIndex n4 = graph.neighbours[4 * static_cast<std::size_t>(position[i]) + k];
        if (n4 != FloorGraph::kNone) to = n4;
      }
      next[i] = to;
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      if (next[i] != position[i] && occupant_stamp[next[i]] == 2 * t + 1) {
        const std::uint32_t j = occupant[next[i]];
        if (j != i && next[j] == position[i]) ++stats.collisions;  // counted once per agent of the pair
      }
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      if (occupant_stamp[next[i]] == 2 * t + 2) ++stats.collisions;
      occupant_stamp[next[i]] = 2 * t + 2;
    }
    position.swap(next);
    record(t + 1);
  }
  for (const auto& agent : agents) {
    stats.bbc_cycles += agent->cycles;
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
