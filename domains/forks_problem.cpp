#include "domains/forks_problem.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <set>

namespace interrap::domains {

std::string location_name(Cell c) {
  return "l_" + std::to_string(c.x) + "_" + std::to_string(c.y);
}

std::string forks_problem(const Scenario& scenario, const ForksQuery& query) {
  std::set<std::string> goods;
  if (!query.goods.empty()) goods.insert(query.goods);
  if (query.carrying) goods.insert(*query.carrying);
  std::vector<std::pair<std::string, std::string>> stock = query.stock;
  if (stock.empty()) {
    for (const Shelf& s : scenario.shelves) {
      for (const auto& g : s.goods)
        stock.emplace_back(s.id, g);
    }
    for (const Truck& t : scenario.trucks) {
      for (const auto& g : t.goods)
        stock.emplace_back(t.id, g);
    }
  }
  std::sort(stock.begin(), stock.end());
  stock.erase(std::unique(stock.begin(), stock.end()), stock.end());
  for (const auto& [place, g] : stock)
    goods.insert(g);

  // The fields serving each place: its walkable neighbours.
  std::set<std::string> locations{location_name(query.position)};
  if (query.park) locations.insert(location_name(*query.park));
  std::vector<std::pair<std::string, std::string>> serves;
  auto add_place = [&](const std::string& id, Cell c) {
    const auto held = [&](Cell n) {
      return std::find(query.held.begin(), query.held.end(), n) != query.held.end();
    };
    bool free_field = false;
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell n = step(c, h);
      free_field = free_field || (scenario.is_floor(n) && !held(n));
    }
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell n = step(c, h);
      if (!scenario.is_floor(n) || (free_field && held(n))) continue;
      locations.insert(location_name(n));
      serves.emplace_back(location_name(n), id);
    }
  };
  for (const Shelf& s : scenario.shelves)
    add_place(s.id, s.cell);
  for (const Truck& t : scenario.trucks)
    add_place(t.id, t.bay);

  std::string out = "; Written by interrap's PBC for forklift " + query.forklift + ".\n";
  out += "(define (problem " + query.problem + ")\n  (:domain forks)\n  (:objects\n    " + query.forklift +
         " - forklift\n";
  if (!goods.empty()) {
    out += "   ";
    for (const auto& g : goods)
      out += " " + g;
    out += " - goods\n";
  }
  if (!scenario.shelves.empty()) {
    out += "   ";
    for (const Shelf& s : scenario.shelves)
      out += " " + s.id;
    out += " - shelf\n";
  }
  if (!scenario.trucks.empty()) {
    out += "   ";
    for (const Truck& t : scenario.trucks)
      out += " " + t.id;
    out += " - truck\n";
  }
  out += "   ";
  for (const auto& l : locations)
    out += " " + l;
  out += " - location\n  )\n";
  const std::string task =
      query.park ? "park " + query.forklift + " " + location_name(*query.park)
                 : "treat_order " + query.forklift + " " + query.goods + " " + query.from + " " + query.to;
  out += "  (:htn\n    :parameters ()\n    :ordered-subtasks (and (t1 (" + task + "))))\n";
  out += "  (:init\n    (at " + query.forklift + " " + location_name(query.position) + ")\n";
  if (query.carrying) {
    out += "    (carrying " + query.forklift + " " + *query.carrying + ")\n";
  } else {
    out += "    (empty " + query.forklift + ")\n";
  }
  for (const auto& [l, p] : serves)
    out += "    (serves " + l + " " + p + ")\n";
  for (const auto& [p, g] : stock)
    out += "    (stocked " + p + " " + g + ")\n";
  std::set<std::string> room(query.room.begin(), query.room.end());
  if (room.empty()) {
    for (const Shelf& s : scenario.shelves) {
      if (static_cast<int>(s.goods.size()) < s.capacity) room.insert(s.id);
    }
  }
  if (!query.to.empty()) room.insert(query.to);
  for (const auto& p : room)
    out += "    (room " + p + ")\n";
  out += "  )\n)\n";
  return out;
}

ForksAbstraction::ForksAbstraction(const Scenario& scenario, std::string forklift)
    : scenario_(scenario), forklift_(std::move(forklift)), me_(kb::Term::symbol(forklift_)) {}

void ForksAbstraction::seed(kb::FactBase& world) {
  auto add_place = [&](const std::string& id, Cell c) {
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell n = step(c, h);
      if (!scenario_.is_floor(n)) continue;
      const kb::Term l = kb::Term::symbol(location_name(n));
      world.assert_fact(kb::Term::compound("serves", {l, kb::Term::symbol(id)}));
      world.assert_fact(kb::Term::compound("field_at", {l, kb::Term::integer(n.x), kb::Term::integer(n.y)}));
    }
  };
  for (const Shelf& s : scenario_.shelves) {
    add_place(s.id, s.cell);
    for (const auto& g : s.goods)
      world.assert_fact(kb::Term::compound("stocked", {kb::Term::symbol(s.id), kb::Term::symbol(g)}));
  }
  for (const Truck& t : scenario_.trucks) {
    add_place(t.id, t.bay);
    for (const auto& g : t.goods)
      world.assert_fact(kb::Term::compound("stocked", {kb::Term::symbol(t.id), kb::Term::symbol(g)}));
  }
}

void ForksAbstraction::perceive(kb::FactBase& world, std::span<const kb::Term> messages) {
  static const kb::Term centred_fact = kb::Term::symbol("centred");
  static const kb::PredicateKey my_pos{kb::Symbol::intern("my_pos"), 2};
  static const kb::PredicateKey carrying_one{kb::Symbol::intern("carrying"), 1};
  std::optional<Cell> perceived;
  if (const kb::Relation* r = world.relation(my_pos)) {
    for (std::uint32_t id : r->rows()) {
      const auto a = r->row(id);
      if (a[0].is_integer() && a[1].is_integer())
        perceived = Cell{static_cast<int>(a[0].as_integer()), static_cast<int>(a[1].as_integer())};
    }
  }
  std::optional<kb::Term> carried;  // the goods, a symbol
  if (const kb::Relation* r = world.relation(carrying_one)) {
    for (std::uint32_t id : r->rows()) {
      const auto a = r->row(id);
      if (a[0].is_symbol()) carried = a[0];
    }
  }
  const bool centred = perceived && world.contains(centred_fact);
  const Cell position = perceived.value_or(Cell{});
  const kb::Symbol at = kb::Symbol::intern("at");
  if (centred && (!at_ || !(*at_ == position))) {
    const kb::Term now = kb::Term::symbol(location_name(position));
    if (at_) {
      const std::array<kb::Term, 2> old{me_, kb::Term::symbol(location_name(*at_))};
      world.replace_fact(at, old, std::array<kb::Term, 2>{me_, now});
    } else {
      world.assert_fact(at, std::array<kb::Term, 2>{me_, now});
    }
    at_ = position;
  }
  if (first_ || carried != carried_) {
    const kb::Symbol carrying = kb::Symbol::intern("carrying");
    const kb::Symbol empty = kb::Symbol::intern("empty");
    if (!first_) {
      if (carried_) {
        world.retract_fact(carrying, std::array<kb::Term, 2>{me_, *carried_});
      } else {
        world.retract_fact(empty, std::span<const kb::Term>(&me_, 1));
      }
    }
    if (carried) {
      world.assert_fact(carrying, std::array<kb::Term, 2>{me_, *carried});
    } else {
      world.assert_fact(empty, std::span<const kb::Term>(&me_, 1));
    }
    carried_ = carried;
    first_ = false;
  }
  // Goods perceived at a place, and the source of an order, are stocked.
  const kb::Symbol stocked = kb::Symbol::intern("stocked");
  for (const kb::Term& m : messages) {
    if (m.is_compound() && m.functor().name() == "order" && m.arity() == 4 && m.arguments()[1].is_symbol() &&
        m.arguments()[2].is_symbol()) {
      world.assert_fact(stocked, std::array<kb::Term, 2>{m.arguments()[2], m.arguments()[1]});
    }
  }
  const kb::PredicateKey goods_at{kb::Symbol::intern("goods_at"), 3};
  const kb::Journal& journal = world.journal();
  std::vector<std::array<kb::Term, 2>> seen;
  for (const kb::Change& change : journal.changes()) {
    if (change.kind != kb::ChangeKind::asserted || !(change.predicate == goods_at)) continue;
    const auto args = journal.arguments(change);
    seen.push_back({args[0], args[1]});
  }
  for (const auto& s : seen)
    world.assert_fact(stocked, s);
}

std::optional<Cell> parse_location(std::string_view name) {
  if (!name.starts_with("l_")) return std::nullopt;
  name.remove_prefix(2);
  const auto sep = name.find('_');
  if (sep == std::string_view::npos) return std::nullopt;
  Cell c;
  const auto x = std::from_chars(name.data(), name.data() + sep, c.x);
  const auto y = std::from_chars(name.data() + sep + 1, name.data() + name.size(), c.y);
  if (x.ec != std::errc() || x.ptr != name.data() + sep || y.ec != std::errc() ||
      y.ptr != name.data() + name.size())
    return std::nullopt;
  return c;
}

std::optional<ForksQuery> forks_query(const kb::FactBase& world, const std::string& forklift,
                                      const kb::Term& goal) {
  if (!goal.is_compound()) return std::nullopt;
  const bool order = goal.functor().name() == "treat_order" && goal.arity() == 4;
  const bool park = goal.functor().name() == "park" && goal.arity() == 2;
  if (!order && !park) return std::nullopt;
  for (const kb::Term& a : goal.arguments()) {
    if (!a.is_symbol()) return std::nullopt;
  }
  ForksQuery q;
  q.forklift = forklift;
  if (park) {
    q.park = parse_location(goal.arguments()[1].as_symbol().name());
    if (!q.park) return std::nullopt;
  } else {
    q.goods = std::string(goal.arguments()[1].as_symbol().name());
    q.from = std::string(goal.arguments()[2].as_symbol().name());
    q.to = std::string(goal.arguments()[3].as_symbol().name());
  }
  // Read from the relations, not world.facts(), which would intern every fact of the world model as a
  // term; the stock in kb::compare order of its facts, as a listing gives it.
  auto pairs = [&world](std::string_view predicate, auto visit) {
    const kb::Relation* r = world.relation({kb::Symbol::intern(predicate), 2});
    if (r == nullptr) return;
    for (std::uint32_t id : r->rows()) {
      const auto a = r->row(id);
      if (a[0].is_symbol() && a[1].is_symbol()) visit(a[0].as_symbol().name(), a[1].as_symbol().name());
    }
  };
  pairs("stocked",
        [&q](std::string_view place, std::string_view goods) { q.stock.emplace_back(place, goods); });
  std::sort(q.stock.begin(), q.stock.end());
  bool placed = false;
  pairs("at", [&](std::string_view who, std::string_view where) {
    if (who != forklift) return;
    if (auto c = parse_location(where)) {
      q.position = *c;
      placed = true;
    }
  });
  pairs("carrying", [&](std::string_view who, std::string_view goods) {
    if (who == forklift) q.carrying = std::string(goods);
  });
  if (!placed) return std::nullopt;
  if (const kb::Relation* r = world.relation({kb::Symbol::intern("agent_at"), 3})) {
    for (std::uint32_t id : r->rows()) {
      const auto a = r->row(id);
      if (a[0].is_symbol() && a[0].as_symbol().name() != forklift && a[1].is_integer() && a[2].is_integer())
        q.held.push_back({static_cast<int>(a[1].as_integer()), static_cast<int>(a[2].as_integer())});
    }
  }
  return q;
}

}  // namespace interrap::domains
