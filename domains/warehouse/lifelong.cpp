#include "warehouse/lifelong.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <climits>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>

#include "cooperation/contract_net.h"
#include "cooperation/transport.h"
#include "kb/term.h"
#include "warehouse/agent_body.h"
#include "warehouse/route_planner.h"
#include "warehouse/step_negotiation.h"
#include "warehouse/worker_pool.h"

namespace interrap::warehouse {

namespace {

using Clock = std::chrono::steady_clock;
using cooperation::ContractNetContractor;
using cooperation::ContractNetManager;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr const char* kDispatcher = "dispatcher";

// kForgetAfterSteps: a contractor forgets a contract this many steps after it ended. Its contracts are
// only its current task and its last few bids, so a short memory keeps 1,000 agents small.
constexpr double kForgetAfterSteps = 50.0;

// The content of a task's cfp, job(PickUp, DropOff), cells as integers: nothing to intern but the term.
kb::Term job_term(CellIndex pickup, CellIndex dropoff) {
  static const kb::Symbol job = kb::Symbol::intern("job");
  const kb::Term arguments[2] = {kb::Term::integer(pickup), kb::Term::integer(dropoff)};
  return kb::Term::compound(job, arguments);
}

// The pick-up and drop-off of a job(P, D) term; nothing for another shape.
std::optional<std::pair<CellIndex, CellIndex>> job_cells(const kb::Term& content, std::uint32_t cells) {
  if (!content.is_compound() || content.functor().name() != "job" || content.arity() != 2)
    return std::nullopt;
  const kb::Term p = content.arguments()[0];
  const kb::Term d = content.arguments()[1];
  if (!p.is_integer() || !d.is_integer()) return std::nullopt;
  if (p.as_integer() < 0 || d.as_integer() < 0 || p.as_integer() >= cells || d.as_integer() >= cells)
    return std::nullopt;
  return std::pair{static_cast<CellIndex>(p.as_integer()), static_cast<CellIndex>(d.as_integer())};
}

// One agent of the lifelong fleet: its CC (a contract net contractor), its PBC (a distance field to
// its current goal), its BBC and WIF (AgentBody).
class LifelongAgent {
 public:
  enum class Phase : std::uint8_t { idle, to_pickup, to_dropoff };

  LifelongAgent(std::uint32_t index, CellIndex start, const FloorGraph& graph,
                cooperation::Transport& transport)
      : name_("r" + std::to_string(index)),
        graph_(graph),
        here_(start),
        goal_(start),
        contractor_(
            name_, transport, [this](const cooperation::CallForProposals& c) { return estimate(c); },
            contractor_policy()) {
    contractor_.on_award([this](const cooperation::Contract& c, double) { accept(c); });
    field_dirty_ = true;
  }

  const std::string& name() const { return name_; }
  CellIndex here() const { return here_; }
  std::span<const std::uint16_t> field() const { return field_; }

  // CC: reads its mail. The calls for proposals come nearest pick-up first, so that its one bid (it
  // bids for one task at a time) goes to the task it is nearest to; the rest it refuses.
  void hear(cooperation::Transport& transport, double now, std::vector<cooperation::Delivery>& inbox) {
    inbox.clear();
    transport.receive_into(name_, now, inbox);
    auto rank = [&](const cooperation::Delivery& d) -> std::uint32_t {
      if (d->performative != cooperation::Performative::cfp || !d->content.is_compound() ||
          d->content.arity() != 2)
        return 0;
      const auto cells = job_cells(d->content.arguments()[1], graph_.cells);
      return cells ? 1u + field_[cells->first] : 0u;
    };
    if (phase_ == Phase::idle && inbox.size() > 1) {
      std::stable_sort(inbox.begin(), inbox.end(),
                       [&](const auto& a, const auto& b) { return rank(a) < rank(b); });
    }
    for (const cooperation::Delivery& d : inbox)
      contractor_.handle(*d, now);
    contractor_.step(now);
  }

  // PBC: the distance field to the current goal, after the goal changed.
  bool field_dirty() const { return field_dirty_; }
  void plan_field() {
    field_.resize(graph_.cells);
    distances_to(graph_, goal_, field_);
    field_dirty_ = false;
  }

  // BBC: one step toward `next`, the cell the step negotiation gave it.
  void act(CellIndex next) {
    if (next == here_) {
      body_.rest();
    } else {
      body_.drive(direction_of_move(here_, next));
    }
  }
  int commanded() const { return body_.commanded(); }
  // After the world moved: where the agent is now (its own dead reckoning).
  void moved(CellIndex next) { here_ = next; }

  // The task's progress after a move: at the pick-up it heads for the drop-off; at the drop-off it
  // reports the task done and waits there for the next (its distance field, to the drop-off, is its
  // field from there for bidding). True when it finished a task.
  bool progress(double now) {
    if (phase_ == Phase::to_pickup && here_ == goal_) {
      phase_ = Phase::to_dropoff;
      goal_ = dropoff_;
      field_dirty_ = true;
      return false;
    }
    if (phase_ == Phase::to_dropoff && here_ == goal_) {
      contractor_.report_done(task_, now);
      phase_ = Phase::idle;
      return true;
    }
    return false;
  }

  std::uint64_t cycles() const { return body_.cycles(); }
  std::uint64_t executed() const { return body_.executed(); }
  std::uint64_t bids() const { return contractor_.counters().proposals; }

 private:
  static cooperation::ContractorPolicy contractor_policy() {
    cooperation::ContractorPolicy p;
    p.forget_after = kForgetAfterSteps;
    return p;
  }

  // The bid: the distance from where it waits to the pick-up, by its own field; none while it works on
  // a task or has a bid out.
  std::optional<double> estimate(const cooperation::CallForProposals& cfp) {
    if (phase_ != Phase::idle || field_dirty_) return std::nullopt;
    for (const auto& [conversation, contract] : contractor_.contracts()) {
      if (contract.state == cooperation::ContractState::proposed ||
          contract.state == cooperation::ContractState::awarded)
        return std::nullopt;
    }
    const auto cells = job_cells(cfp.content, graph_.cells);
    if (!cells || field_[cells->first] == kUnreachable || field_[cells->second] == kUnreachable)
      return std::nullopt;
    return static_cast<double>(field_[cells->first]);
  }

  void accept(const cooperation::Contract& contract) {
    const auto cells = job_cells(contract.content, graph_.cells);
    if (!cells) {
      contractor_.report_failure(contract.task_id, "not a job(PickUp, DropOff)", 0.0);
      return;
    }
    task_ = contract.task_id;
    phase_ = Phase::to_pickup;
    goal_ = cells->first;
    dropoff_ = cells->second;
    field_dirty_ = true;
  }

  std::string name_;
  const FloorGraph& graph_;
  CellIndex here_;
  CellIndex goal_;
  CellIndex dropoff_ = 0;
  Phase phase_ = Phase::idle;
  std::string task_;
  std::vector<std::uint16_t> field_;
  bool field_dirty_ = false;
  ContractNetContractor contractor_;
  AgentBody body_;
};

// A task the dispatcher revealed, until it is done.
struct OpenTask {
  std::uint64_t revealed_at = 0;
  bool awarded = false;
};

}  // namespace

long resident_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.starts_with("VmRSS:")) return std::stol(line.substr(6));
  }
  return 0;
}

LifelongRun run_lifelong(const GridMap& map, const std::vector<Cell>& starts,
                         const LifelongOptions& options) {
  LifelongRun run;
  LifelongStatistics& stats = run.statistics;
  const auto run_start = Clock::now();
  const FloorGraph graph(map);
  const std::size_t n = starts.size();
  WorkerPool pool(options.threads);

  cooperation::InProcessTransport transport;
  cooperation::ManagerPolicy policy;
  // A cfp sent in a step is answered in that step or, sent after the agents heard their mail, at the
  // start of the next: the bidding ends one step after the call.
  policy.bidding_time = 1.0;
  policy.reannounce_delay = 1.0;
  policy.max_rounds_without_proposals = INT_MAX;  // a task waits for an idle agent, however long
  policy.completion_timeout = static_cast<double>(options.steps) + 1.0;
  policy.record_bids = false;
  ContractNetManager dispatcher(kDispatcher, transport, policy);

  std::vector<std::unique_ptr<LifelongAgent>> agents(n);
  std::vector<CellIndex> here(n);
  for (std::size_t i = 0; i < n; ++i) {
    here[i] = static_cast<CellIndex>(map.index(starts[i].x, starts[i].y));
    agents[i] = std::make_unique<LifelongAgent>(static_cast<std::uint32_t>(i), here[i], graph, transport);
    dispatcher.add_contractor(agents[i]->name());
  }
  std::unordered_map<std::string, OpenTask> open;
  double service_sum = 0;
  dispatcher.on_final([&](const cooperation::TaskRecord& task) {
    if (task.state != cooperation::TaskState::done) return;
    ++stats.tasks_finished;
    const auto it = open.find(task.id);
    if (it != open.end()) {
      service_sum += task.finished_at - static_cast<double>(it->second.revealed_at);
      open.erase(it);
    }
  });

  const std::vector<CellIndex> region = largest_region(graph);
  std::mt19937_64 draw(options.seed);
  const std::size_t revealed = options.revealed == 0 ? n : options.revealed;
  std::uint64_t task_number = 0;

  StepNegotiation negotiation(graph, n, options.seed);
  // The swap is for agents that must reach fixed goals: with goals that change every few steps it
  // lowered the throughput (400 agents of even-1, 1,000 steps: 2,165 tasks against 2,208; the room of
  // Lifelong.SixAgentsInARoom...: 35 against more than 50).
  negotiation.set_swap(false);
  FloorWorld world(graph, here);
  std::vector<CellIndex> next(n);
  std::vector<int> commanded(n, kStay);
  std::vector<cooperation::Delivery> inbox;
  auto plan_fields = [&] {
    const auto start = Clock::now();
    std::uint64_t planned = 0;
    for (const auto& agent : agents)
      planned += agent->field_dirty() ? 1 : 0;
    pool.run(
        n,
        [&](std::size_t i, unsigned) {
          if (agents[i]->field_dirty()) agents[i]->plan_field();
        },
        4);
    for (std::size_t i = 0; i < n; ++i)
      negotiation.set_distances(i, agents[i]->field());
    stats.distance_fields += planned;
    stats.negotiation_ms += ms_since(start);
  };
  auto record = [&] {
    if (!options.record_plan) return;
    std::vector<Cell>& step = run.plan.emplace_back(n);
    for (std::size_t i = 0; i < n; ++i)
      step[i] = Cell{static_cast<int>(here[i] % graph.width), static_cast<int>(here[i] / graph.width)};
  };
  record();
  const std::uint64_t warm_step =
      static_cast<std::uint64_t>(options.warm_up * static_cast<double>(options.steps));
  plan_fields();
  for (std::uint64_t t = 0; t < options.steps; ++t) {
    const double now = static_cast<double>(t);
    // Allocation: new tasks are revealed, the idle agents bid, the dispatcher awards, the winners hear.
    auto allocation_start = Clock::now();
    // A task needs two distinct cells: a floor of one free cell has none to offer.
    while (open.size() < revealed && region.size() >= 2) {
      std::uniform_int_distribution<std::size_t> cell(0, region.size() - 1);
      const CellIndex pickup = region[cell(draw)];
      CellIndex dropoff = region[cell(draw)];
      while (dropoff == pickup)
        dropoff = region[cell(draw)];
      std::string id = "t" + std::to_string(++task_number);
      open.emplace(id, OpenTask{t, false});
      dispatcher.announce(std::move(id), job_term(pickup, dropoff), now);
      ++stats.tasks_revealed;
    }
    for (auto& agent : agents)
      agent->hear(transport, now, inbox);
    dispatcher.update(now);
    for (auto& [id, task] : open) {
      if (task.awarded) continue;
      const cooperation::TaskRecord* record = dispatcher.task(id);
      if (record != nullptr && record->state == cooperation::TaskState::awarded) {
        // The winner is busy now: later calls go to the others.
        task.awarded = true;
        ++stats.tasks_awarded;
        dispatcher.remove_contractor(record->awards.back().contractor);
      }
    }
    for (auto& agent : agents)
      agent->hear(transport, now, inbox);
    stats.allocation_ms += ms_since(allocation_start);

    // Movement: the PBCs of agents with a new goal plan their fields, the CCs negotiate the step, the
    // BBCs drive, the world moves every robot at once.
    plan_fields();
    auto negotiation_start = Clock::now();
    negotiation.step(here, next, pool);
    stats.negotiation_ms += ms_since(negotiation_start);
    auto execution_start = Clock::now();
    pool.run(
        n,
        [&](std::size_t i, unsigned) {
          agents[i]->act(next[i]);
          commanded[i] = agents[i]->commanded();
        },
        16);
    world.step(commanded);
    for (std::size_t i = 0; i < n; ++i) {
      agents[i]->moved(next[i]);
      here[i] = next[i];
    }
    record();
    stats.execution_ms += ms_since(execution_start);

    // Progress: at a drop-off the agent reports done, and the dispatcher calls on it again.
    allocation_start = Clock::now();
    for (std::size_t i = 0; i < n; ++i) {
      if (agents[i]->progress(now + 1.0)) dispatcher.add_contractor(agents[i]->name());
    }
    stats.allocation_ms += ms_since(allocation_start);
    plan_fields();
    kb::collect_compounds_if_grown();
    ++stats.steps;
    if (t + 1 == warm_step) stats.rss_warm_kib = resident_kib();
  }
  // The last reports reach the dispatcher.
  const double end = static_cast<double>(options.steps);
  for (auto& agent : agents)
    agent->hear(transport, end, inbox);
  dispatcher.update(end);

  for (const auto& agent : agents) {
    stats.bbc_cycles += agent->cycles();
    stats.moves += agent->executed();
    stats.bids += agent->bids();
  }
  const cooperation::TransportCounters counters = transport.counters();
  stats.messages = counters.delivered;
  stats.sends = counters.sends;
  stats.pushes = negotiation.counters().pushes;
  stats.refusals = negotiation.counters().refusals;
  stats.collisions = world.collisions();
  stats.throughput = options.steps == 0 ? 0.0
                                        : 1000.0 * static_cast<double>(stats.tasks_finished) /
                                              static_cast<double>(options.steps);
  stats.mean_service_steps =
      stats.tasks_finished == 0 ? 0.0 : service_sum / static_cast<double>(stats.tasks_finished);
  stats.rss_end_kib = resident_kib();
  stats.total_ms = ms_since(run_start);
  return run;
}

}  // namespace interrap::warehouse
