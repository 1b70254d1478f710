#include "domains/forks/forks_agent.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <tuple>
#include <utility>

#include <ompl/util/Console.h>

#include "domains/embedded.h"
#include "domains/forks/dock_floor.h"
#include "domains/forks_problem.h"
#include "kb/printer.h"
#include "planner/hddl_parser.h"

namespace interrap::domains {

using planner::BindingTable;
using planner::Domain;
using planner::FloorGeometry;
using planner::GoalEvent;
using planner::GoalRecord;
using planner::GoalState;
using planner::grid_route;
using planner::GridRoute;
using planner::ObstacleId;
using planner::parse_binding_table;
using planner::parse_domain;
using planner::parse_problem;
using planner::PlanningComponent;
using planner::PlanningOptions;
using planner::PlanningStatistics;
using planner::Problem;
using planner::resolve_bindings;

std::optional<ForksPlanLibrary> ForksPlanLibrary::load(kb::Diagnostics& diagnostics) {
  const std::string domain_file = "domains/forks/plans/forks.hddl";
  const std::string bindings_file = "domains/forks/plans/forks.bindings";
  const std::string_view domain_text = domains::embedded_file(domain_file);
  const std::string_view bindings_text = domains::embedded_file(bindings_file);
  if (domain_text.empty() || bindings_text.empty()) {
    diagnostics.error(domain_text.empty() ? domain_file : bindings_file, {},
                      "the FORKS plan library is not embedded in this build");
    return std::nullopt;
  }
  std::optional<Domain> domain = parse_domain(domain_text, domain_file, diagnostics);
  if (!domain) return std::nullopt;
  std::optional<BindingTable> table = parse_binding_table(bindings_text, bindings_file, diagnostics);
  if (!table || !resolve_bindings(*domain, *table, diagnostics)) return std::nullopt;
  return ForksPlanLibrary{std::move(*domain), std::move(*table)};
}

std::optional<std::vector<domains::Cell>> forks_landmarks(FloorGeometry& geometry, domains::Cell from,
                                                          domains::Cell to,
                                                          std::span<const domains::Cell> avoid,
                                                          std::span<const domains::Cell> never) {
  // First around the forklifts in the way, then through them (they may move on); never through one
  // presumed crashed.
  const auto block = [&](std::span<const domains::Cell> cells, std::vector<ObstacleId>& added) {
    for (const domains::Cell& c : cells) {
      if (c == from || c == to || !geometry.walkable(c)) continue;
      added.push_back(geometry.block_cell(c));
    }
  };
  std::vector<ObstacleId> wrecks, added;
  block(never, wrecks);
  block(avoid, added);
  GridRoute route = grid_route(geometry, from, to);
  for (ObstacleId id : added)
    geometry.remove_obstacle(id);
  if (!route && !added.empty()) route = grid_route(geometry, from, to);
  for (ObstacleId id : wrecks)
    geometry.remove_obstacle(id);
  if (!route) return std::nullopt;
  return route.landmarks;
}

namespace {

// kKheperaMotionIterations: RRTConnect iterations a KHEPERA motion query may take. The crowded dock's
// longest queries (through two one-cell aisles) need a few hundred; a query that finds nothing in this
// many falls back to the field route (counted as motion_fallbacks).
constexpr std::uint32_t kKheperaMotionIterations = 20'000;
// kKheperaFootprintMargin: the OMPL footprint is the KHEPERA's disc (planner::Footprint's default, 55 mm
// across) widened by this much (5 mm): the line-following walk_ahead wanders a few millimetres off the
// guiding line.
constexpr double kKheperaFootprintMargin = 0.005;

bool in_line(Cell a, Cell b, Cell c) {
  return (a.x == b.x && b.x == c.x) || (a.y == b.y && b.y == c.y);
}

}  // namespace

planner::MotionOptions khepera_motion_options(std::uint32_t local_seed) {
  planner::MotionOptions o;
  o.planner = "RRTConnect";
  // A differential drive turns on the spot, so it has no turning radius to respect: SE2 with straight
  // motions is its configuration space (Dubins and Reeds-Shepp curves would forbid turns it can make).
  o.space = planner::MotionSpace::se2;
  o.footprint = planner::Footprint::circle(planner::Footprint{}.half_size + kKheperaFootprintMargin);
  o.local_seed = local_seed;
  o.max_iterations = kKheperaMotionIterations;
  return o;
}

std::optional<std::vector<Cell>> landmark_fields(const FloorGeometry& geometry, Cell from, Cell to,
                                                 std::span<const planner::Pose> path) {
  const double cs = geometry.cell_size();
  std::vector<Cell> snapped{from};
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const Cell c{static_cast<int>(std::floor(path[i].x / cs)), static_cast<int>(std::floor(path[i].y / cs))};
    if (geometry.walkable(c) && !(c == snapped.back())) snapped.push_back(c);
  }
  if (!(snapped.back() == to)) snapped.push_back(to);
  std::vector<Cell> out{from};
  for (std::size_t i = 1; i < snapped.size(); ++i) {
    const Cell a = out.back(), b = snapped[i];
    if (a == b) continue;
    if (planner::straight_walkable(geometry, a, b)) {
      out.push_back(b);
      continue;
    }
    const Cell corners[2] = {{b.x, a.y}, {a.x, b.y}};
    bool joined = false;
    for (const Cell& c : corners) {
      if (planner::straight_walkable(geometry, a, c) && planner::straight_walkable(geometry, c, b)) {
        out.push_back(c);
        out.push_back(b);
        joined = true;
        break;
      }
    }
    if (joined) continue;
    const GridRoute route = grid_route(geometry, a, b);
    if (!route) return std::nullopt;
    out.insert(out.end(), route.landmarks.begin() + 1, route.landmarks.end());
  }
  // Drop landmarks that lie in line between their neighbours, and repeats.
  std::vector<Cell> lean;
  for (const Cell& c : out) {
    if (!lean.empty() && lean.back() == c) continue;
    while (lean.size() >= 2 && in_line(lean[lean.size() - 2], lean.back(), c) &&
           planner::straight_walkable(geometry, lean[lean.size() - 2], c))
      lean.pop_back();
    lean.push_back(c);
  }
  return lean;
}

namespace {

// kMakeWaySeconds: how long a forklift that stepped aside for a joint plan waits on its yield field
// before it plans its order again: enough for the passer to clear an aisle of ten fields in the grid.
constexpr double kMakeWaySeconds = 12.0;
// kPassWaitSeconds + kPassWaitPerField x (fields of the yield path): how long a forklift another one
// makes way for waits before it plans its order again.
constexpr double kPassWaitSeconds = 3.0;
constexpr double kPassWaitPerField = 2.0;
// kParkSeconds: how long a forklift near a truck's bay goes without an order, a goal, a joint plan or a
// deadlock it knows of before it parks on its home field; after a park goal failed it tries again
// kParkRetrySeconds later.
constexpr double kParkSeconds = 10.0;
constexpr double kParkRetrySeconds = 60.0;

// The planning layer of one forklift.
class ForksPlanningLayer final : public domains::AgentLayers, public ForksPlanner {
 public:
  ForksPlanningLayer(const ForksPlanLibrary& library, domains::AgentContext& context, PlanningOptions options)
      : context_(context),
        geometry_(dock_floor_map(context.scenario)),
        pbc_(
            library.domain, library.bindings, context.library, context.bbc,
            context.blackboard.planning_view(),
            [this](const kb::Term& goal, kb::PlanningView view, kb::Diagnostics& d) {
              return problem(goal, view, d);
            },
            [this](std::span<const kb::Term> args, std::string& error) { return motion(args, error); },
            with_agent(std::move(options), context.id)),
        domain_(library.domain) {
    // OMPL reports every query at its info and debug levels; a run with hundreds of queries says
    // only what went wrong.
    if (context.world == WorldKind::khepera && ompl::msg::getLogLevel() < ompl::msg::LOG_WARN)
      ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  }

  /// The cooperation layer above this PBC.
  void attach(std::unique_ptr<ForksCooperationLayer> cooperation) { cc_ = std::move(cooperation); }

  void after_cycle(double now) override {
    pbc_.step(now);
    for (const GoalEvent& e : pbc_.take_events()) {
      if (e.state != GoalState::failed) continue;
      if (is_park(e.goal)) {
        park_retry_at_ = now + kParkRetrySeconds;
        continue;
      }
      // The order cannot be done here: its CC reports it to the order's manager, and without one the
      // dock hears why.
      const std::optional<kb::Term> order = order_of(e.goal);
      if (!order) continue;
      if (!cc_ || !order->is_symbol() || !cc_->order_given_up(order->as_symbol().name(), e.reason, now))
        context_.bbc.send_message(kb::Term::compound(
            "tell",
            {kb::Term::symbol("dock"), kb::Term::compound("failed", {*order, kb::Term::string(e.reason)})}));
      // The forklift no longer intends the order: its CC stops renewing the contract, so the dock gives
      // the order to another even when the failure report is lost on the way.
      mental().retract_fact(order_goal_, std::array<kb::Term, 2>{*order, e.goal});
    }
    if (cc_) cc_->after_cycle(now);
    park(now);
  }

  void receive(const kb::Term& m) override {
    read(m);
    if (cc_) cc_->receive(m);
  }

  // --- ForksPlanner ----------------------------------------------------------------------------------
  std::optional<double> order_cost(const kb::Term& order) override {
    if (!order.is_compound() || order.functor().name() != "order" || order.arity() != 4) return std::nullopt;
    const auto a = order.arguments();
    if (!a[2].is_symbol() || !a[3].is_symbol()) return std::nullopt;
    const std::optional<Cell> me = my_field();
    if (!me) return std::nullopt;
    const GridRoute first = route_to(*me, a[2]);
    if (!first) return std::nullopt;
    const GridRoute second = route_to(first.cells.back(), a[3]);
    if (!second) return std::nullopt;
    return static_cast<double>(first.cells.size() + second.cells.size());
  }

  std::optional<Cell> my_field() const override {
    std::optional<Cell> me;
    if (const kb::Relation* r = world().relation({kb::Symbol::intern("my_pos"), 2})) {
      for (std::uint32_t id : r->rows()) {
        const auto p = r->row(id);
        if (p[0].is_integer() && p[1].is_integer())
          me = Cell{static_cast<int>(p[0].as_integer()), static_cast<int>(p[1].as_integer())};
      }
    }
    return me;
  }

  std::optional<Heading> my_heading() const override {
    std::optional<Heading> heading;
    if (const kb::Relation* r = world().relation({kb::Symbol::intern("heading"), 1})) {
      for (std::uint32_t id : r->rows()) {
        const auto a = r->row(id);
        if (a[0].is_symbol()) heading = domains::parse_heading(a[0].as_symbol().name());
      }
    }
    return heading;
  }

  std::vector<std::pair<std::string, Cell>> forklifts_seen() const override {
    std::vector<std::pair<std::string, Cell>> seen;
    for (const auto& [id, c] : seen_agents())
      seen.emplace_back(std::string(id), c);
    return seen;
  }

  bool object_in_front() const override { return world().contains(kb::Term::symbol("object_in_front")); }

  bool carrying() const override {
    const kb::Relation* r = world().relation({kb::Symbol::intern("carrying"), 2});
    return r != nullptr && !r->rows_with_first(kb::Term::symbol(context_.id)).empty();
  }

  std::vector<Cell> order_route() const override {
    std::vector<Cell> out;
    const kb::Relation* r = mental().relation({order_goal_, 2});
    const std::optional<Cell> me = my_field();
    if (r == nullptr || !me) return out;
    for (std::uint32_t row : r->rows()) {
      const kb::Term& goal = r->row(row)[1];
      if (!goal.is_compound() || goal.functor().name() != "treat_order" || goal.arity() != 4) continue;
      const auto a = goal.arguments();
      // With its box on the forks it drives to the destination, else to the source.
      const bool loaded =
          world().contains(kb::Symbol::intern("carrying"), std::array<kb::Term, 2>{a[0], a[1]});
      const GridRoute route = route_to(*me, loaded ? a[3] : a[2]);
      if (route) out.assign(route.cells.begin() + 1, route.cells.end());
      break;
    }
    return out;
  }

  const planner::FloorGeometry& floor() const override { return geometry_; }

  void make_way(Cell field) override {
    pbc_.make_way(kb::Term::compound("make_way", {kb::Term::integer(field.x), kb::Term::integer(field.y)}),
                  kMakeWaySeconds);
  }

  void passed_by(std::size_t fields) override {
    pbc_.replan_within(kPassWaitSeconds + kPassWaitPerField * static_cast<double>(fields));
  }

  void hold_goals(bool held) override { pbc_.hold_goals(held); }
  void presume_crashed(std::vector<domains::Cell> fields) override { wrecks_ = std::move(fields); }

  bool works_on(std::string_view order) const override {
    const kb::Relation* r = mental().relation({order_goal_, 2});
    return r != nullptr && !r->rows_with_first(kb::Term::symbol(order)).empty();
  }

  bool has_order() const override {
    const kb::Relation* r = mental().relation({order_goal_, 2});
    return r != nullptr && !r->rows().empty();
  }

  void drop_order(std::string_view order, std::string_view reason) override {
    const kb::Term id = kb::Term::symbol(order);
    const std::optional<kb::Term> goal = goal_of(id);
    if (!goal) return;
    pbc_.withdraw(*goal, reason);
    mental().retract_fact(order_goal_, std::array<kb::Term, 2>{id, *goal});
  }

 private:
  static bool is_park(const kb::Term& goal) {
    return goal.is_compound() && goal.functor().name() == "park" && goal.arity() == 2;
  }

  // Parking (docs/planning.md): a forklift on or next to a field serving a truck that has had no
  // order, no goal, no part in a joint plan and no deadlock its CC knows of (its goals not held) for
  // kParkSeconds drives to its home field, the field it was first centred on. Its last order ended at
  // the truck, where the next orders must pass; idle forklifts left there gridlock the bays. (Elsewhere
  // it stays: parked at home, a forklift stands on the corridors the others take round the shelves.)
  // The PBC plans park(F, L) with the plan library (m_park); an order withdraws it (read).
  void park(double now) {
    const std::optional<Cell> me = my_field();
    if (!home_ && me && world().contains(kb::Term::symbol("centred"))) home_ = me;
    if (!home_ || !me || has_order() || !pbc_.goals().empty() || pbc_.making_way() || pbc_.goals_held()) {
      calm_since_ = now;
      return;
    }
    if (*me == *home_ || now - calm_since_ < kParkSeconds || now < park_retry_at_ || !near_a_bay(*me)) return;
    pbc_.start(
        kb::Term::compound("park", {kb::Term::symbol(context_.id), kb::Term::symbol(location_name(*home_))}));
  }

  // True when `c` serves a truck or is next to a field that does: where every order's box is fetched
  // or delivered, in the dock's load and unload orders.
  bool near_a_bay(Cell c) const {
    constexpr int near = 1;
    for (const Truck& t : context_.scenario.trucks) {
      for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
        const Cell f = step(t.bay, h);
        if (!geometry_.walkable(f)) continue;
        if (std::abs(f.x - c.x) + std::abs(f.y - c.y) <= near) return true;
      }
    }
    return false;
  }

  // A message for the PBC: an order, a cancellation, an order done. (Joint plans come from its CC,
  // through make_way, passed_by and hold_goals.)
  void read(const kb::Term& m) {
    if (!m.is_compound() || !m.arguments()[0].is_symbol()) return;
    const std::string_view name = m.functor().name();
    if (name == "order" && m.arity() == 4) {
      for (const GoalRecord& g : pbc_.goals()) {
        if (!is_park(g.goal)) continue;
        const kb::Term goal = g.goal;  // withdraw ends the record
        pbc_.withdraw(goal, "an order came");
        break;
      }
      const auto a = m.arguments();
      const kb::Term goal =
          kb::Term::compound("treat_order", {kb::Term::symbol(context_.id), a[1], a[2], a[3]});
      // The mental model holds which order each goal serves: order_goal(Id, Goal).
      if (const std::optional<kb::Term> earlier = order_of(goal))
        mental().retract_fact(order_goal_, std::array<kb::Term, 2>{*earlier, goal});
      mental().assert_fact(order_goal_, std::array<kb::Term, 2>{a[0], goal});
    } else if (name == "cancel" && m.arity() == 1) {
      const kb::Term& id = m.arguments()[0];
      if (const std::optional<kb::Term> goal = goal_of(id)) {
        for (const GoalRecord& g : pbc_.goals()) {
          if (g.goal == *goal) {
            pbc_.withdraw(g.goal, "order " + std::string(id.as_symbol().name()) + " was cancelled");
            break;
          }
        }
        mental().retract_fact(order_goal_, std::array<kb::Term, 2>{id, *goal});
      }
    } else if (name == "order_done" && m.arity() == 1) {
      const kb::Term& id = m.arguments()[0];
      if (const std::optional<kb::Term> goal = goal_of(id))
        mental().retract_fact(order_goal_, std::array<kb::Term, 2>{id, *goal});
    }
  }

 public:
  std::vector<std::pair<std::string, double>> counters() const override {
    const PlanningStatistics& s = pbc_.statistics();
    std::vector<std::pair<std::string, double>> out = {
        {"plans", static_cast<double>(s.plans)},
        {"replans", static_cast<double>(s.replans)},
        {"paths.local_planning", static_cast<double>(s.done_after_replanning)},
        {"joint_plans_carried_out", static_cast<double>(s.joint_plans)},
        {"goals_failed", static_cast<double>(s.goals_failed)},
        {"planning_seconds", s.planning_seconds},
        {"motion_queries", static_cast<double>(motion_query_seconds_.size())},
        {"motion_replans", static_cast<double>(motion_replans_)},
        {"motion_fallbacks", static_cast<double>(motion_fallbacks_)}};
    if (cc_) {
      for (auto& c : cc_->counters())
        out.push_back(std::move(c));
    }
    return out;
  }

  std::vector<double> motion_query_seconds() const override { return motion_query_seconds_; }

 private:
  static PlanningOptions with_agent(PlanningOptions o, const std::string& id) {
    o.agent = id;
    // A forklift with the box of its order on its forks does not give the order up: no other forklift
    // could take the box from it, so the order would be lost (the dock offers boxes on shelves and
    // trucks only). It plans the delivery again, however long the way stays blocked.
    if (!o.keep_goal) o.keep_goal = carries_goods_of;
    return o;
  }

  // treat_order(F, Goods, From, To) while the world model holds carrying(F, Goods).
  static bool carries_goods_of(const kb::Term& goal, kb::PlanningView view) {
    if (!goal.is_compound() || goal.functor().name() != "treat_order" || goal.arity() != 4) return false;
    static const kb::Symbol carrying = kb::Symbol::intern("carrying");
    const auto a = goal.arguments();
    return view.world().contains(carrying, std::array<kb::Term, 2>{a[0], a[1]});
  }

  std::optional<Problem> problem(const kb::Term& goal, kb::PlanningView view, kb::Diagnostics& diagnostics) {
    std::optional<domains::ForksQuery> query = domains::forks_query(view.world(), context_.id, goal);
    if (!query) {
      diagnostics.error(
          "<pbc " + context_.id + ">", {},
          "cannot plan " + kb::to_string(goal) +
              ": expected treat_order(Forklift, Goods, From, To) or park(Forklift, Field) for a forklift "
              "centred on a field");
      return std::nullopt;
    }
    query->problem = query->park ? "park" : "order";
    query->held.insert(query->held.end(), wrecks_.begin(), wrecks_.end());
    const std::string text = domains::forks_problem(context_.scenario, *query);
    return parse_problem(text, "<problem " + context_.id + ">", domain_, diagnostics);
  }

  std::optional<std::vector<std::vector<kb::Term>>> motion(std::span<const kb::Term> args,
                                                           std::string& error) {
    std::optional<domains::Cell> from, to;
    if (args.size() == 2 && args[0].is_symbol() && args[1].is_symbol()) {
      from = domains::parse_location(args[0].as_symbol().name());
      to = domains::parse_location(args[1].as_symbol().name());
    }
    if (!from || !to) {
      error = "expected two fields l_X_Y";
      return std::nullopt;
    }
    std::vector<domains::Cell> avoid;
    for (const auto& s : seen_agents())
      avoid.push_back(s.second);
    // Something in front (a robot the KHEPERA sensors see, which has no agent_at): the field ahead.
    if (object_in_front()) {
      const std::optional<domains::Cell> me = my_field();
      const std::optional<domains::Heading> heading = my_heading();
      if (me && heading) avoid.push_back(domains::step(*me, *heading));
    }
    avoid.insert(avoid.end(), wrecks_.begin(), wrecks_.end());
    const auto landmarks = context_.world == WorldKind::khepera
                               ? khepera_landmarks(*from, *to, avoid)
                               : forks_landmarks(geometry_, *from, *to, avoid, wrecks_);
    if (!landmarks) {
      error = "no route from " + domains::location_name(*from) + " to " + domains::location_name(*to);
      return std::nullopt;
    }
    std::vector<std::vector<kb::Term>> out;
    for (const domains::Cell& c : *landmarks)
      out.push_back({kb::Term::integer(c.x), kb::Term::integer(c.y)});
    return out;
  }

  // A KHEPERA move: an OMPL query for the robot's footprint from the centre of field `from` (where the
  // robot believes it is) to the centre of `to`, among the static obstacles and the robots it knows
  // about (`avoid`, blocked as whole fields), then without those robots when no path avoids them (they
  // may move on). Its simplified path becomes field landmarks (landmark_fields).
  std::optional<std::vector<Cell>> khepera_landmarks(Cell from, Cell to, std::span<const Cell> avoid) {
    const bool replanning = std::any_of(pbc_.goals().begin(), pbc_.goals().end(), [](const GoalRecord& g) {
      return g.state == GoalState::running && g.request == 0 && g.attempts > 1;
    });
    if (replanning) ++motion_replans_;
    const double theta = heading_theta();
    const planner::Pose start = motion_.pose_of(from, theta), goal = motion_.pose_of(to, theta);
    FloorGeometry& g = motion_.geometry();
    std::vector<ObstacleId> added;
    for (const Cell& c : avoid) {
      if (c == from || c == to || !g.walkable(c)) continue;
      added.push_back(g.block_cell(c));
    }
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) {
        if (added.empty()) break;
        for (ObstacleId id : added)
          g.remove_obstacle(id);
        added.clear();
      }
      // The agent's index and the number of its query: a run's queries have seeds of their own.
      const planner::MotionOptions options = khepera_motion_options(
          static_cast<std::uint32_t>(context_.index * 1'000'003u + motion_query_seconds_.size() + 1));
      const auto began = std::chrono::steady_clock::now();
      const planner::MotionResult result = motion_.plan(start, goal, options);
      motion_query_seconds_.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count());
      if (!result) continue;
      std::optional<std::vector<Cell>> fields = landmark_fields(g, from, to, result.landmarks);
      for (ObstacleId id : added)
        g.remove_obstacle(id);
      if (fields) return fields;
      break;
    }
    for (ObstacleId id : added)
      g.remove_obstacle(id);
    ++motion_fallbacks_;
    return forks_landmarks(geometry_, from, to, avoid);
  }

  // The heading the agent believes it has, in radians counter-clockwise from east (east when unknown).
  double heading_theta() const {
    const kb::FactBase& world = context_.blackboard.planning_view().world();
    if (const kb::Relation* r = world.relation({kb::Symbol::intern("heading"), 1})) {
      for (std::uint32_t id : r->rows()) {
        const auto a = r->row(id);
        if (!a[0].is_symbol()) continue;
        if (const auto h = domains::parse_heading(a[0].as_symbol().name())) return heading_angle(*h);
      }
    }
    return 0.0;
  }

  kb::FactBase& mental() const { return context_.blackboard.planning_view().mental(); }
  const kb::FactBase& world() const { return context_.blackboard.planning_view().world(); }

  // A shortest route on the agent's map from `from` to the nearest field next to `place` (where the
  // agent knows it is: place(Place, X, Y)), ties in the order north, east, south, west; empty when it
  // knows no such route.
  GridRoute route_to(Cell from, const kb::Term& place) const {
    GridRoute best;
    const kb::Relation* places = world().relation({kb::Symbol::intern("place"), 3});
    if (places == nullptr) return best;
    for (std::uint32_t id : places->rows_with_first(place)) {
      const auto p = places->row(id);
      if (!p[1].is_integer() || !p[2].is_integer()) continue;
      const Cell at{static_cast<int>(p[1].as_integer()), static_cast<int>(p[2].as_integer())};
      for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
        const Cell field = step(at, h);
        if (!geometry_.walkable(field)) continue;
        GridRoute route = grid_route(geometry_, from, field);
        if (route && (!best || route.cells.size() < best.cells.size())) best = std::move(route);
      }
    }
    return best;
  }

  // Forklifts the agent sees now: agent_at(Id, X, Y), in kb::compare order of the facts. Read from the
  // relations, not world.facts(): that would intern every percept as a term.
  std::vector<std::pair<std::string_view, Cell>> seen_agents() const {
    std::vector<std::pair<std::string_view, Cell>> seen;
    if (const kb::Relation* r = world().relation({kb::Symbol::intern("agent_at"), 3})) {
      for (std::uint32_t id : r->rows()) {
        const auto a = r->row(id);
        if (a[0].is_symbol() && a[1].is_integer() && a[2].is_integer())
          seen.emplace_back(a[0].as_symbol().name(),
                            Cell{static_cast<int>(a[1].as_integer()), static_cast<int>(a[2].as_integer())});
      }
    }
    std::sort(seen.begin(), seen.end(), [](const auto& a, const auto& b) {
      return std::tie(a.first, a.second.x, a.second.y) < std::tie(b.first, b.second.x, b.second.y);
    });
    return seen;
  }
  // The order a goal serves, and the goal of an order: order_goal(Id, Goal) in the mental model. Finds
  // the fact whose argument `known` (0: the order, 1: the goal) is `value` and returns the other one.
  std::optional<kb::Term> order_goal_other(std::size_t known, const kb::Term& value) const {
    if (const kb::Relation* r = mental().relation({order_goal_, 2})) {
      for (std::uint32_t row : r->rows()) {
        const auto a = r->row(row);
        if (a[known] == value) return a[1 - known];
      }
    }
    return std::nullopt;
  }
  std::optional<kb::Term> order_of(const kb::Term& goal) const { return order_goal_other(1, goal); }
  std::optional<kb::Term> goal_of(const kb::Term& order) const { return order_goal_other(0, order); }

  domains::AgentContext& context_;
  FloorGeometry geometry_;
  planner::MotionPlanner motion_{dock_floor_map(context_.scenario)};
  std::vector<double> motion_query_seconds_;  // wall time of each OMPL query, for the summary only
  std::uint64_t motion_replans_ = 0;
  std::vector<domains::Cell> wrecks_;  // fields of forklifts its CC presumes crashed (presume_crashed)
  std::optional<Cell> home_;           // where it parks (park)
  double calm_since_ = 0.0;            // since when it has had nothing to do
  double park_retry_at_ = 0.0;         // no park goal before this, after one failed
  std::uint64_t motion_fallbacks_ = 0;
  PlanningComponent pbc_;
  const Domain& domain_;
  const kb::Symbol order_goal_ = kb::Symbol::intern("order_goal");
  std::unique_ptr<ForksCooperationLayer> cc_;  // the CC above, if any
};

}  // namespace

domains::AgentLayersFactory forks_planning_layers(const ForksPlanLibrary& library, PlanningOptions options,
                                                  ForksCooperationFactory cooperation) {
  return [&library, options,
          cooperation](domains::AgentContext& context) -> std::unique_ptr<domains::AgentLayers> {
    auto layer = std::make_unique<ForksPlanningLayer>(library, context, options);
    if (cooperation) layer->attach(cooperation(context, *layer));
    return layer;
  };
}

}  // namespace interrap::domains
