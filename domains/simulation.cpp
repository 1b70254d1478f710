#include "domains/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <stdexcept>
#include <utility>

#include "domains/agent_runtime.h"
#include "domains/embedded.h"
#include "domains/forks_problem.h"
#include "domains/order_feasibility.h"
#include "domains/primitives.h"
#include "domains/world.h"
#include "kb/blackboard.h"
#include "kb/printer.h"
#include "reactor/behaviour_component.h"
#include "reactor/worker_pool.h"

namespace interrap::domains {

std::string_view to_string(OrderState s) {
  switch (s) {
    case OrderState::waiting:
      return "waiting";
    case OrderState::assigned:
      return "assigned";
    case OrderState::done:
      return "done";
    case OrderState::failed:
      return "failed";
  }
  return "waiting";
}

std::vector<std::string> pattern_files(WorldKind world, bool planned) {
  return {
      "domains/forks/patterns/common.pob",
      planned ? "domains/forks/patterns/plan.pob" : "domains/forks/patterns/orders.pob",
      world == WorldKind::grid ? "domains/forks/patterns/grid.pob" : "domains/forks/patterns/khepera.pob"};
}

bool load_forklift_library(WorldKind world, reactor::PatternLibrary& library, kb::Diagnostics& diagnostics,
                           bool planned, std::span<const std::string> extra_files) {
  for (const std::string& path : pattern_files(world, planned)) {
    const std::string_view text = embedded_file(path);
    if (text.empty()) {
      diagnostics.error(path, {}, "the pattern library is not embedded in this build");
      return false;
    }
    library.add_text(text, path, diagnostics);
  }
  for (const std::string& path : extra_files)
    library.add_file(path, diagnostics);
  return library.check(primitives_of(to_string(world)), diagnostics) && !diagnostics.has_errors();
}

namespace {

struct Agent {
  std::string id;
  AgentPort port;  // the world's side of its WIF
  std::unique_ptr<AgentHost> host;
  int order = -1;  // index into orders, or -1 when idle
  // What the last snapshot saw of the agent's counters, to tell this step's events.
  std::uint64_t seen_blocked = 0, seen_reactors = 0;
  double seen_replans = 0, seen_joint_plans = 0;
  bool crashed = false;  // a crash fault happened: the agent does nothing any more
  std::string box_from;  // where the box it carries (or carried last) came from
  // The synchronous step's keeping of what the agent's cycle sends: its messages and trace lines, for
  // the dock to route and write in agent order after every cycle; and whether the cycle answered.
  std::vector<kb::Term> outbox;
  reactor::MemoryTraceSink trace;
  bool answered = true;

  /// A message for the agent: it waits in its WIF's inbox for the BBC's next cycle, which passes it up.
  void deliver(const kb::Term& message) { port.inbox.push_back(message); }
};

std::string json_escape(std::string_view s) {
  return reactor::json_string(s);
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f", v);
  return buffer;
}

}  // namespace

double RunSummary::motion_query_quantile(double q) const {
  if (motion_query_seconds.empty()) return 0.0;
  const auto n = motion_query_seconds.size();
  const auto rank = static_cast<std::size_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(n)));
  return motion_query_seconds[std::clamp<std::size_t>(rank, 1, n) - 1];
}

double RunSummary::collision_share(std::size_t i) const {
  std::uint64_t total = 0;
  for (const RobotCollisionRecord& r : robot_collisions)
    total += r.caused;
  return total && i < robot_collisions.size() ? static_cast<double>(robot_collisions[i].caused) / total : 0.0;
}

std::string RunSummary::to_json() const {
  std::string out =
      "{\"scenario\":" + json_escape(scenario) + ",\"world\":\"" + std::string(to_string(world)) + "\"";
  out += ",\"orders_total\":" + std::to_string(orders_total) +
         ",\"orders_done\":" + std::to_string(orders_done) +
         ",\"orders_failed\":" + std::to_string(orders_failed) +
         ",\"orders_impossible\":" + std::to_string(orders_impossible) +
         ",\"orders_lost_to_faults\":" + std::to_string(orders_lost_to_faults) +
         ",\"collisions\":" + std::to_string(collisions) +
         ",\"blocked_moves\":" + std::to_string(blocked_moves) + ",\"sim_seconds\":" + number(sim_seconds) +
         ",\"wall_seconds\":" + number(wall_seconds) + ",\"bbc_cycles\":" + std::to_string(bbc_cycles) +
         ",\"cycles_per_second\":" + number(cycles_per_second()) + ",\"steps\":" + std::to_string(steps) +
         ",\"messages\":" + std::to_string(messages) +
         ",\"undeliverable_messages\":" + std::to_string(undeliverable_messages) +
         ",\"dropped_messages\":" + std::to_string(dropped_messages) +
         ",\"interrupted\":" + (interrupted ? "true" : "false") +
         ",\"uncaused_collisions\":" + std::to_string(uncaused_collisions) + ",\"robots\":[";
  for (std::size_t i = 0; i < robot_collisions.size(); ++i) {
    const RobotCollisionRecord& r = robot_collisions[i];
    out += std::string(i ? "," : "") + "{\"id\":" + json_escape(r.id) +
           ",\"collisions_caused\":" + std::to_string(r.caused) +
           ",\"collisions_caused_static\":" + std::to_string(r.caused_static) +
           ",\"collision_share\":" + number(collision_share(i)) +
           ",\"collisions_suffered\":" + std::to_string(r.suffered) +
           ",\"max_pushing_seconds\":" + number(r.max_pushing_seconds) + "}";
  }
  out += "],\"orders\":[";
  for (std::size_t i = 0; i < orders.size(); ++i) {
    const OrderRecord& o = orders[i];
    if (i) out += ',';
    out += "{\"id\":" + json_escape(o.id) + ",\"state\":\"" + std::string(to_string(o.state)) +
           "\",\"forklift\":" + json_escape(o.forklift) + ",\"goods\":" + json_escape(o.goods) +
           ",\"from\":" + json_escape(o.from) + ",\"to\":" + json_escape(o.to) +
           ",\"released\":" + number(o.released) + ",\"finished\":" + number(o.finished) +
           ",\"reason\":" + json_escape(o.reason) + ",\"holders\":[";
    for (std::size_t h = 0; h < o.holders.size(); ++h)
      out += (h ? "," : "") + json_escape(o.holders[h]);
    out += "]}";
  }
  out += "]";
  out += ",\"faults\":[";
  for (std::size_t i = 0; i < faults.size(); ++i)
    out += (i ? "," : "") + json_escape(faults[i]);
  out += "],\"crashed\":[";
  for (std::size_t i = 0; i < crashed.size(); ++i)
    out += (i ? "," : "") + json_escape(crashed[i]);
  auto counter = [&](std::string_view name) {
    for (const auto& [n, v] : counters) {
      if (n == name) return v;
    }
    return 0.0;
  };
  out +=
      "],\"paths\":{\"reactive\":" + number(counter("paths.reactive")) +
      ",\"local_planning\":" + number(counter("paths.local_planning")) +
      ",\"cooperative_planning\":" + number(counter("paths.cooperative_planning")) +
      "},\"deadlocks_unresolved\":" + number(counter("deadlocks_unresolved")) +
      ",\"messages_per_order\":" + number(orders_total ? static_cast<double>(messages) / orders_total : 0.0);
  if (!selection.empty()) out += ",\"selection\":" + json_escape(selection);
  out += ",\"motion\":{\"queries\":" + std::to_string(motion_query_seconds.size()) +
         ",\"replans\":" + number(counter("motion_replans")) +
         ",\"median_ms\":" + number(motion_query_quantile(0.5) * 1000.0) +
         ",\"p95_ms\":" + number(motion_query_quantile(0.95) * 1000.0) + "}";
  out += ",\"counters\":{";
  for (std::size_t i = 0; i < counters.size(); ++i)
    out += (i ? "," : "") + json_escape(counters[i].first) + ":" + number(counters[i].second);
  out += "}}";
  return out;
}

struct Simulation::Impl final : OrderOffice {
  Impl(const Scenario& given, const reactor::PatternLibrary& library, RunOptions options)
      : scenario_(given), library(library), options(options) {
    if (options.seed) scenario_.seed = *options.seed;
    schedule = FaultSchedule(scenario_, options.faults, scenario_.seed);
    advance_truck_departures(scenario_, schedule.faults());
    impossible_reasons = impossible_orders(scenario_);
    for (std::size_t i = 0; i < impossible_reasons.size(); ++i) {
      if (impossible_reasons[i]) impossible.push_back(i);
    }
    std::stable_sort(impossible.begin(), impossible.end(), [&](std::size_t a, std::size_t b) {
      return scenario_.orders[a].release < scenario_.orders[b].release;
    });
    world = make_world(options.world, scenario_);
    dock = &world->dock();
    if (synchronous()) {
      world->set_synchronous(true);
      pool = std::make_unique<reactor::WorkerPool>(options.hosts ? 1u : options.agent_threads);
    }
    for (std::size_t i = 0; i < scenario_.forklifts.size(); ++i) {
      auto a = std::make_unique<Agent>();
      a->id = scenario_.forklifts[i].id;
      a->port.id = a->id;
      a->port.index = i;
      a->port.robot = &world_interface(i);
      if (synchronous()) {
        Agent* agent = a.get();
        a->port.post = [agent](const kb::Term& m) { agent->outbox.push_back(m); };
        if (options.trace != nullptr) a->port.trace = &a->trace;
      } else {
        a->port.post = [this, i](const kb::Term& m) { route_message(i, m); };
      }
      a->host = options.hosts ? options.hosts(a->port)
                              : std::make_unique<LocalAgentHost>(scenario_, library, this->options, a->port);
      agents.push_back(std::move(a));
    }
    for (const Order& o : scenario_.orders) {
      OrderRecord r;
      r.id = o.id;
      r.goods = o.goods;
      r.released = o.release;
      orders.push_back(r);
    }
    if (options.allocation) allocation = options.allocation(*this);
    started = std::chrono::steady_clock::now();
  }

  // --- OrderOffice ---------------------------------------------------------------------------------
  double now() const override { return time(); }
  const Scenario& scenario() const override { return scenario_; }
  std::size_t order_count() const override { return orders.size(); }
  const OrderRecord& order(std::size_t i) const override { return orders[i]; }
  bool ready(std::size_t i) override {
    const OrderRecord& r = orders[i];
    return r.state == OrderState::waiting && r.released <= time() && route(i);
  }
  bool assign(std::size_t i, std::size_t a) override {
    if (a >= agents.size() || agents[a]->order >= 0 || !ready(i)) return false;
    OrderRecord& r = orders[i];
    Agent& agent = *agents[a];
    r.state = OrderState::assigned;
    r.forklift = agent.id;
    r.holders.push_back(agent.id);
    r.from_taken = false;
    agent.order = static_cast<int>(i);
    ++reserved[{r.from, r.goods}];
    ++reserved[{r.to, std::string()}];
    agent.deliver(kb::Term::compound("order", {kb::Term::symbol(r.id), kb::Term::symbol(r.goods),
                                               kb::Term::symbol(r.from), kb::Term::symbol(r.to)}));
    return true;
  }
  void fail(std::size_t i, std::string reason) override {
    if (ended(orders[i].state)) return;
    allocation_failing = true;
    fail_order(i, std::move(reason));
    allocation_failing = false;
  }
  std::size_t agent_count() const override { return agents.size(); }
  const std::string& agent_id(std::size_t a) const override { return agents[a]->id; }
  Cell agent_cell(std::size_t a) const override { return position(a); }
  Heading agent_heading(std::size_t a) const override { return world->heading_of(a); }
  bool agent_crashed(std::size_t a) const override { return agents[a]->crashed; }
  void tell_agent(std::size_t a, const kb::Term& message) override {
    if (!agents[a]->crashed) agents[a]->deliver(message);
  }
  bool agent_idle(std::size_t a) const override { return agents[a]->order < 0 && !agents[a]->crashed; }
  bool drop_message(double now) override {
    const bool lost = schedule.drop_message(now);
    if (lost) ++dropped;
    return lost;
  }
  double message_delay() const override { return schedule.message_delay(); }
  Cell place_cell(std::string_view id) const override {
    for (const Shelf& s : scenario_.shelves) {
      if (s.id == id) return s.cell;
    }
    for (const Truck& t : scenario_.trucks) {
      if (t.id == id) return t.bay;
    }
    return {};
  }

  void take_back(std::size_t i) override {
    if (orders[i].state == OrderState::assigned) unassign(i);
  }

  // The forklift gave the order back: it is waiting again, for the allocation to give it anew.
  void unassign(std::size_t i) {
    OrderRecord& r = orders[i];
    release_reservation(r, r.from_taken);
    for (auto& a : agents) {
      if (a->order == static_cast<int>(i)) {
        a->order = -1;
        a->deliver(kb::Term::compound("cancel", {kb::Term::symbol(r.id)}));
      }
    }
    r.state = OrderState::waiting;
    r.from.clear();
    r.to.clear();
    r.from_taken = false;
  }

  Scenario scenario_;  // a copy: the seed may be overridden
  std::unique_ptr<OrderAllocation> allocation;
  FaultSchedule schedule;
  std::vector<std::string> faults_happened;
  std::uint64_t dropped = 0;
  bool allocation_failing = false;  // fail() called by the allocation: it knows
  const reactor::PatternLibrary& library;
  RunOptions options;
  std::unique_ptr<World> world;
  std::unique_ptr<reactor::WorkerPool> pool;  // the synchronous step's threads
  DockState* dock = nullptr;                  // the world's
  std::vector<std::unique_ptr<Agent>> agents;
  std::vector<OrderRecord> orders;
  std::vector<std::optional<std::string>> impossible_reasons;  // per order: why no fleet could do it
  std::vector<std::size_t> impossible;                         // the orders no fleet could do, by release
  std::size_t next_impossible = 0;                             // the first of them not yet refused
  std::size_t first_open_order = 0;                            // every order before it has ended
  std::uint64_t term_collections = 0, terms_freed = 0, term_collections_skipped = 0;
  double term_collection_seconds = 0.0;
  std::map<std::pair<std::string, std::string>, int> reserved;  // (place, goods) -> boxes promised
  std::uint64_t steps = 0;
  std::uint64_t cycles = 0;
  std::uint64_t messages = 0;
  std::uint64_t undeliverable = 0;
  bool interrupted = false;
  bool over = false;
  std::chrono::steady_clock::time_point started;
  double wall_seconds = 0.0;

  bool synchronous() const { return options.agent_threads > 0; }
  reactor::WorldInterface& world_interface(std::size_t i) { return world->interface(i); }
  double time() const { return world->time(); }
  Cell position(std::size_t i) const { return world->cell_of(i); }
  void advance_world() { world->step(); }
  const RobotCollisions& robot_collisions(std::size_t i) const { return world->collisions(i); }
  std::uint64_t collisions() const { return world->collision_count(); }

  // Delivers `tell(Receiver, Content)` from agent `from` as `message(Sender, Content)` in the
  // receiver's inbox, next cycle; anything else is counted as undeliverable.
  void route_message(std::size_t from, const kb::Term& m) {
    if (drop_message(time())) return;
    if (m.is_compound() && m.functor().name() == "tell" && m.arity() == 2 && m.arguments()[0].is_symbol() &&
        m.arguments()[0].as_symbol().name() == "dock") {
      if (allocation && allocation->receive(from, m.arguments()[1], time())) return;
      if (dock_message(from, m.arguments()[1])) return;
    }
    if (m.is_compound() && m.functor().name() == "tell" && m.arity() == 2 && m.arguments()[0].is_symbol()) {
      for (auto& a : agents) {
        if (a->id == m.arguments()[0].as_symbol().name()) {
          // A crashed robot reads nothing: what is sent to it is lost on the way, as to a dead process,
          // and does not pile up in an inbox nobody drains (the soak run, docs/reliability.md).
          if (a->crashed) break;
          a->deliver(kb::Term::compound("message", {kb::Term::symbol(agents[from]->id), m.arguments()[1]}));
          ++messages;
          return;
        }
      }
    }
    ++undeliverable;
  }

  // tell(dock, failed(Order, Reason)): the forklift that has the order cannot do it.
  bool dock_message(std::size_t from, const kb::Term& content) {
    Agent& a = *agents[from];
    if (!content.is_compound() || content.functor().name() != "failed" || content.arity() != 2) return false;
    if (a.order < 0 || !content.arguments()[0].is_symbol() ||
        orders[static_cast<std::size_t>(a.order)].id != content.arguments()[0].as_symbol().name())
      return false;
    const kb::Term& why = content.arguments()[1];
    const std::string reason =
        a.id + ": " + (why.is_string() ? std::string(why.as_string()) : kb::to_string(why));
    const auto i = static_cast<std::size_t>(a.order);
    ++messages;
    if (allocation && allocation->order_given_up(i, from, reason, time())) {
      unassign(i);
    } else {
      fail_order(i, reason);
    }
    return true;
  }

  int available(std::string_view place, std::string_view goods) const {
    const auto* g = dock->goods_at(place_cell(place));
    if (g == nullptr) return 0;
    int n = static_cast<int>(std::count(g->begin(), g->end(), goods));
    auto it = reserved.find({std::string(place), std::string(goods)});
    return n - (it == reserved.end() ? 0 : it->second);
  }

  int room(std::string_view place) const {
    const Cell c = place_cell(place);
    const auto* g = dock->goods_at(c);
    int promised = 0;
    for (const auto& [key, n] : reserved) {
      if (key.first == place && key.second.empty()) promised += n;
    }
    return dock->capacity_at(c) - static_cast<int>(g == nullptr ? 0 : g->size()) - promised;
  }

  // Chooses where the box of an order comes from and goes to; false when that is not possible now.
  bool route(std::size_t index) {
    const std::pair<const std::string*, const std::string*> places = find_route(index);
    if (places.first == nullptr) return false;
    OrderRecord& r = orders[index];
    r.from = *places.first;
    r.to = *places.second;
    return true;
  }

  // The places route() would choose (source, destination), or nulls when the box cannot move now;
  // then `why`, when given, says what the order waits for. The words are made only when asked for:
  // ready() calls this for every waiting order every step.
  std::pair<const std::string*, const std::string*> find_route(std::size_t index,
                                                               std::string* why = nullptr) const {
    const Order& o = scenario_.orders[index];
    auto waits_for = [why](auto&& words) {
      if (why != nullptr) *why = words();
      return std::pair<const std::string*, const std::string*>{};
    };
    const auto truck = [&o] { return "truck " + o.truck; };
    if (dock->truck_gone(o.truck)) return waits_for([&] { return truck() + ", which had left"; });
    if (o.kind == Order::Kind::load) {
      if (room(o.truck) <= 0)
        return waits_for([&] { return "room on " + truck() + " (every place on it full or promised)"; });
      for (const Shelf& s : scenario_.shelves) {
        if (available(s.id, o.goods) > 0) return {&s.id, &o.truck};
      }
      return waits_for([&] {
        return "a box of " + o.goods + " on a shelf (none there, or every one promised to other orders)";
      });
    }
    if (available(o.truck, o.goods) <= 0)
      return waits_for(
          [&] { return "a box of " + o.goods + " on " + truck() + " (none there, or every one promised)"; });
    for (const Shelf& s : scenario_.shelves) {
      if ((!o.shelf || *o.shelf == s.id) && room(s.id) > 0) return {&o.truck, &s.id};
    }
    return waits_for([&] {
      return std::string("room on ") + (o.shelf ? "shelf " + *o.shelf : std::string("a shelf")) +
             " (full or promised to other orders)";
    });
  }

  std::string waiting_for(std::size_t i) const override {
    const OrderRecord& r = orders[i];
    if (r.state != OrderState::waiting) return {};
    if (r.released > time()) {
      char at[48];
      std::snprintf(at, sizeof at, "its release, at %g s", r.released);
      return at;
    }
    std::string why;
    return find_route(i, &why).first != nullptr ? std::string() : why;
  }

  void dispatch() {
    const double now = time();
    if (allocation) {
      allocation->step(now);
      return;
    }
    for (std::size_t i = 0; i < orders.size(); ++i) {
      OrderRecord& r = orders[i];
      if (r.state != OrderState::waiting || r.released > now) continue;
      // The idle forklift nearest to where the box is (Manhattan distance), the first on ties.
      int best = -1;
      int best_distance = 0;
      if (!route(i)) continue;
      const Cell from = place_cell(r.from);
      for (std::size_t a = 0; a < agents.size(); ++a) {
        if (!agent_idle(a)) continue;
        const Cell p = position(a);
        const int d = std::abs(p.x - from.x) + std::abs(p.y - from.y);
        if (best < 0 || d < best_distance) {
          best = static_cast<int>(a);
          best_distance = d;
        }
      }
      if (best < 0) {
        r.from.clear();
        r.to.clear();
        return;  // no idle forklift: orders keep their release order
      }
      assign(i, static_cast<std::size_t>(best));
    }
  }

  void release_reservation(const OrderRecord& r, bool taken) {
    if (!taken) {
      if (auto it = reserved.find({r.from, r.goods}); it != reserved.end() && --it->second == 0)
        reserved.erase(it);
    }
    if (auto it = reserved.find({r.to, std::string()}); it != reserved.end() && --it->second == 0)
      reserved.erase(it);
  }

  // Orders end when their box arrives (a put transfer of the assigned forklift at the destination).
  void account_transfers() {
    const auto& transfers = dock->transfers();
    for (std::size_t k = 0; k < transfers.size(); ++k) {
      const Transfer& t = transfers[k];
      for (auto& a : agents) {
        if (a->id != t.forklift) continue;
        if (t.grasped) a->box_from = t.place;
        if (a->order < 0) continue;
        OrderRecord& r = orders[static_cast<std::size_t>(a->order)];
        if (t.grasped && t.place == r.from && t.goods == r.goods) {
          if (auto it = reserved.find({r.from, r.goods}); it != reserved.end() && --it->second == 0)
            reserved.erase(it);
          r.from_taken = true;
        }
        if (!t.grasped && t.place == r.to && t.goods == r.goods) {
          r.state = OrderState::done;
          r.finished = t.time;
          release_reservation(r, r.from_taken);
          const auto agent_index = static_cast<std::size_t>(&a - agents.data());
          a->order = -1;
          if (allocation)
            allocation->order_done(static_cast<std::size_t>(&r - orders.data()), agent_index, t.time);
          a->deliver(kb::Term::compound("order_done", {kb::Term::symbol(r.id)}));
        }
      }
    }
    dock->clear_transfers();
  }

  void trucks_leave() {
    const double now = time();
    for (const Truck& t : scenario_.trucks) {
      if (!t.leaves_at || *t.leaves_at > now || dock->truck_gone(t.id)) continue;
      dock->truck_leaves(t.id);
      for (std::size_t i = 0; i < orders.size(); ++i) {
        OrderRecord& r = orders[i];
        const Order& o = scenario_.orders[i];
        if (o.truck != t.id || ended(r.state)) continue;
        fail_order(i, "truck " + t.id + " left before the order was done");
      }
    }
  }

  // Orders no fleet could do fail at their release, before any forklift is offered them.
  void refuse_impossible_orders() {
    const double now = time();
    while (next_impossible < impossible.size() && orders[impossible[next_impossible]].released <= now) {
      const std::size_t i = impossible[next_impossible++];
      if (ended(orders[i].state)) continue;
      orders[i].impossible = true;
      fail_order(i, "no fleet could do it: " + *impossible_reasons[i]);
    }
  }

  void fail_order(std::size_t i, std::string reason) {
    OrderRecord& r = orders[i];
    if (r.state == OrderState::assigned) {
      release_reservation(r, r.from_taken);
      for (auto& a : agents) {
        if (a->order == static_cast<int>(i)) {
          a->order = -1;
          a->deliver(kb::Term::compound("cancel", {kb::Term::symbol(r.id)}));
        }
      }
    }
    r.state = OrderState::failed;
    r.finished = time();
    r.reason = std::move(reason);
    if (allocation && !allocation_failing) allocation->order_failed(i, time());
  }

  // The ground truth's judgement at the end: failed orders that no fleet could have done after the
  // faults (a crashed forklift in the only way to a truck, a box gone down with one). The agents are
  // not told; the summary counts them apart from the orders they failed.
  void judge_orders_lost_to_faults() {
    FaultAftermath aftermath;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const Agent& a = *agents[i];
      if (!a.crashed) {
        aftermath.working.push_back(position(i));
        continue;
      }
      const std::optional<std::string>& box = dock->carried(i);
      aftermath.crashed.push_back({a.id, position(i), box, box ? a.box_from : std::string()});
    }
    if (aftermath.crashed.empty()) return;
    std::vector<bool> open(orders.size());
    for (std::size_t i = 0; i < orders.size(); ++i)
      open[i] = orders[i].state == OrderState::failed && !orders[i].impossible;
    const std::vector<std::optional<std::string>> lost = orders_lost_to_faults(scenario_, aftermath, open);
    for (std::size_t i = 0; i < orders.size(); ++i) {
      if (!lost[i]) continue;
      orders[i].lost_to_faults = true;
      orders[i].reason += "; after the faults no fleet could have done it: " + *lost[i];
    }
  }

  // Orders end for good, so the first one still open only moves forward: a step costs the same after
  // 10 orders as after 100,000.
  bool all_orders_ended() {
    while (first_open_order < orders.size() && ended(orders[first_open_order].state))
      ++first_open_order;
    return first_open_order == orders.size();
  }

  void collect_terms() {
    if (options.collect_terms_after == 0) return;
    const kb::CollectionStats c = kb::collect_compounds_if_grown(options.collect_terms_after);
    if (c.ran) {
      ++term_collections;
      terms_freed += c.freed;
      term_collection_seconds += c.seconds;
    }
  }

  bool step() {
    if (over) return false;
    if (options.stop != nullptr && options.stop->load()) {
      interrupted = true;
      finish();
      return false;
    }
    trucks_leave();
    refuse_impossible_orders();
    dispatch();
    const double now = time();
    if (synchronous()) {
      run_cycles_synchronously(now);
    } else {
      for (std::size_t i = 0; i < agents.size(); ++i) {
        Agent& a = *agents[i];
        if (a.crashed) continue;
        if (!a.host->run_cycle(now)) {
          agent_silent(i, now);
          continue;
        }
        ++cycles;
      }
    }
    account_transfers();
    advance_world();
    ++steps;
    inject_faults();
    collect_terms();
    if (options.observer) {
      StepSnapshot s = snapshot();
      collect_events(s);
      options.observer(s);
    }
    const double limit = scenario_.time_limit;
    if ((!options.until_time_limit && all_orders_ended()) || time() >= limit ||
        (options.steps && steps >= *options.steps))
      finish();
    return !over;
  }

  // The agent did not answer (its process died, or it missed its step deadline): the paper's crashed
  // robot, as a crash fault makes it.
  void agent_silent(std::size_t i, double now) {
    Fault crash;
    crash.robot = agents[i]->id;
    crash.robot_index = i;
    crash.at = now;
    crash_agent(crash);
  }

  // The synchronous step (RunOptions::agent_threads): the cycles on the pool's threads, each touching
  // only its own agent, the world's shared state read only (World::prepare_cycles); then, on this
  // thread and in agent order, what they kept: the world does their primitives, the dock routes
  // their messages and writes their trace lines. Nothing an agent does depends on which thread ran it
  // or when, so the step is the same on one thread or many.
  void run_cycles_synchronously(double now) {
    world->prepare_cycles();
    pool->run(
        agents.size(),
        [this, now](std::size_t i, unsigned) {
          Agent& a = *agents[i];
          if (!a.crashed) a.answered = a.host->run_cycle(now);
        },
        1);
    world->apply_actions();
    for (std::size_t i = 0; i < agents.size(); ++i) {
      Agent& a = *agents[i];
      if (a.crashed) continue;
      for (const std::string& line : a.trace.lines)
        options.trace->write(line);
      a.trace.lines.clear();
      for (const kb::Term& m : a.outbox)  // routing fills inboxes, never an outbox
        route_message(i, m);
      a.outbox.clear();
      if (!a.answered) {
        agent_silent(i, now);
        continue;
      }
      ++cycles;
    }
  }

  // The faults whose time has come (domains/faults.h). Truck departures were folded into the scenario.
  void inject_faults() {
    for (const Fault* f : schedule.due(time())) {
      if (f->kind == Fault::Kind::crash && f->robot_index < agents.size()) {
        crash_agent(*f);
      } else {
        faults_happened.push_back(to_string(*f));
        world->apply_fault(*f);
      }
    }
  }

  // A crashed forklift stays where it is, an obstacle, and its agent does nothing any more. With the
  // contract net its silence costs it the order at the deadline; the plain dispatcher notices at once
  // and gives the order again.
  void crash_agent(const Fault& crash) {
    faults_happened.push_back(to_string(crash));
    world->apply_fault(crash);
    Agent& a = *agents[crash.robot_index];
    a.crashed = true;
    a.port.inbox.clear();
    if (a.order >= 0 && !allocation) unassign(static_cast<std::size_t>(a.order));
  }

  // The step's events, from the counters that changed since the last snapshot (only computed for an
  // observer).
  void collect_events(StepSnapshot& s) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      Agent& a = *agents[i];
      const StepSnapshot::Robot& r = s.robots[i];
      auto event = [&](const char* kind) { s.events.push_back(StepSnapshot::Event{a.id, kind, r.x, r.y}); };
      const std::uint64_t blocked = world->blocked_moves(i);
      if (blocked > a.seen_blocked) event("blocked");
      a.seen_blocked = blocked;
      const std::uint64_t reactors = a.host->reactor_successes();
      if (reactors > a.seen_reactors) event("dodge");
      a.seen_reactors = reactors;
      if (!a.host->has_layers()) continue;
      double replans = 0, joint = 0;
      for (const auto& [name, value] : a.host->counters()) {
        if (name == "replans") replans = value;
        if (name == "joint_plans_carried_out") joint = value;
      }
      if (replans > a.seen_replans) event("replan");
      if (joint > a.seen_joint_plans) event("joint_plan");
      a.seen_replans = replans;
      a.seen_joint_plans = joint;
    }
  }

  StepSnapshot snapshot() const {
    StepSnapshot s;
    s.time = time();
    s.step = steps;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      StepSnapshot::Robot r;
      r.id = agents[i]->id;
      r.cell = position(i);
      const planner::Pose pose = world->pose_in_cells(i);
      r.x = pose.x;
      r.y = pose.y;
      r.theta = pose.theta;
      r.carrying = dock->carried(i);
      r.selected = agents[i]->host->last_selected();
      const RobotCollisions& c = robot_collisions(i);
      r.pushing_seconds = c.pushing_seconds;
      r.collisions_caused = c.caused;
      s.robots.push_back(std::move(r));
    }
    s.collisions_begun = world->step_collisions();
    for (const auto& o : orders) {
      if (o.state == OrderState::done) ++s.orders_done;
      if (o.state == OrderState::failed) ++s.orders_failed;
    }
    s.orders_total = orders.size();
    s.collisions = collisions();
    s.bbc_cycles = cycles;
    for (const Shelf& sh : scenario_.shelves) {
      const auto* g = dock->goods_at(sh.cell);
      s.stock.emplace_back(sh.id, g ? *g : std::vector<std::string>{});
    }
    for (const Truck& t : scenario_.trucks) {
      if (dock->truck_gone(t.id)) s.trucks_gone.push_back(t.id);
      const auto* g = dock->goods_at(t.bay);
      s.stock.emplace_back(t.id, g ? *g : std::vector<std::string>{});
    }
    return s;
  }

  void finish() {
    if (over) return;
    over = true;
    for (std::size_t i = 0; i < orders.size(); ++i) {
      const OrderState s = orders[i].state;
      if (ended(s)) continue;
      std::string reason =
          interrupted ? "the run was interrupted" : "the run ended before the order was done";
      if (const std::string wait = waiting_for(i); !wait.empty()) reason += ": it waited for " + wait;
      fail_order(i, std::move(reason));
    }
    judge_orders_lost_to_faults();
    wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }

  RunSummary summary() const {
    RunSummary s;
    s.scenario = scenario_.name;
    s.world = options.world;
    s.orders_total = orders.size();
    for (const auto& o : orders) {
      if (o.state == OrderState::done) ++s.orders_done;
      if (o.state == OrderState::failed) ++s.orders_failed;
      if (o.impossible) ++s.orders_impossible;
      if (o.lost_to_faults) ++s.orders_lost_to_faults;
    }
    s.blocked_moves = world->blocked_moves();
    s.collisions = collisions();
    s.sim_seconds = time();
    s.wall_seconds = over ? wall_seconds
                          : std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    s.bbc_cycles = cycles;
    s.steps = steps;
    s.messages = messages;
    s.undeliverable_messages = undeliverable;
    s.dropped_messages = dropped;
    s.faults = faults_happened;
    for (const auto& a : agents) {
      if (a->crashed) s.crashed.push_back(a->id);
    }
    s.interrupted = interrupted;
    s.orders = orders;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const RobotCollisions& c = robot_collisions(i);
      s.robot_collisions.push_back(
          RobotCollisionRecord{agents[i]->id, c.caused, c.caused_static, c.suffered, c.max_pushing_seconds});
    }
    s.uncaused_collisions = world->uncaused_collisions();
    s.term_collections = term_collections;
    s.terms_freed = terms_freed;
    s.term_collections_skipped = term_collections_skipped;
    s.term_collection_seconds = term_collection_seconds;
    std::vector<std::pair<std::string, double>> all;
    double reactive = 0;
    for (const auto& a : agents)
      reactive += static_cast<double>(a->host->reactor_successes());
    all.emplace_back("paths.reactive", reactive);
    if (allocation) {
      const auto c = allocation->counters();
      all.insert(all.end(), c.begin(), c.end());
    }
    for (const auto& a : agents) {
      if (a->host->has_layers()) {
        const auto c = a->host->counters();
        all.insert(all.end(), c.begin(), c.end());
        const auto q = a->host->motion_query_seconds();
        s.motion_query_seconds.insert(s.motion_query_seconds.end(), q.begin(), q.end());
      }
    }
    std::sort(s.motion_query_seconds.begin(), s.motion_query_seconds.end());
    for (const auto& [name, value] : all) {
      if (name == "cc_messages") s.messages += static_cast<std::uint64_t>(value);
    }
    {
      for (const auto& counter : all) {
        auto it = std::find_if(s.counters.begin(), s.counters.end(),
                               [&](const auto& c) { return c.first == counter.first; });
        if (it == s.counters.end()) {
          s.counters.push_back(counter);
        } else {
          it->second += counter.second;
        }
      }
    }
    return s;
  }
};

Simulation::Simulation(const Scenario& scenario, const reactor::PatternLibrary& library, RunOptions options)
    : impl_(std::make_unique<Impl>(scenario, library, options)) {}

Simulation::~Simulation() = default;

bool Simulation::step() {
  return impl_->step();
}

RunSummary Simulation::run() {
  while (impl_->step()) {
  }
  return impl_->summary();
}

RunSummary Simulation::summary() const {
  return impl_->summary();
}

}  // namespace interrap::domains
