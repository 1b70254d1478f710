#pragma once
// HDDL problems for the FORKS plan library (domains/forks/plans/forks.hddl), written from what a
// forklift knows: the dock's places and the fields that serve them, where it stands, what it carries.
// This is how the PBC turns a goal from the BBC into a planning problem.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "domains/scenario.h"
#include "kb/fact_base.h"

namespace interrap::domains {

/// The HDDL name of a field: l_X_Y.
std::string location_name(Cell c);
/// The field of an HDDL name l_X_Y; nothing for another name.
std::optional<Cell> parse_location(std::string_view name);

/// What the problem starts from and asks for.
struct ForksQuery {
  std::string problem = "forks_order";
  std::string forklift;
  Cell position;                        ///< the field the forklift stands on
  std::optional<std::string> carrying;  ///< goods on its fork
  std::string goods;
  std::string from;  ///< place id
  std::string to;    ///< place id
  /// Goods per place the forklift believes in (place id, goods); empty: the scenario's initial stock.
  std::vector<std::pair<std::string, std::string>> stock;
  /// Places believed to have room for a box; empty: the shelves the scenario does not fill. The
  /// destination `to` always has room (the dispatcher checked it).
  std::vector<std::string> room;
  /// Fields the forklift sees another forklift stand on (agent_at(F, X, Y)). A place is served from
  /// them only when it has no other serving field: a forklift that waits on one may never leave (it
  /// crashed, or waits itself), so a plan made or made again while it is seen there goes round it.
  std::vector<Cell> held;
  /// A field to park on: the problem asks for `(park forklift l_X_Y)` instead of the order, and
  /// goods, from and to are empty.
  std::optional<Cell> park;
};

/// The problem `(treat_order forklift goods from to)`, or `(park forklift l_X_Y)` for a query with a
/// field to park on, for the dock of `scenario`: objects, the fields serving each place (`serves`), the
/// stock, and the forklift's state.
std::string forks_problem(const Scenario& scenario, const ForksQuery& query);

/// The query for the goal `treat_order(F, Goods, From, To)` or `park(F, L)` (L a field l_X_Y) from a
/// world model the ForksAbstraction writes: the field of at(F, L), the goods of carrying(F, G), the
/// stocked(P, G) beliefs. Nothing when the goal has another shape or the forklift has not been centred
/// on a field yet.
std::optional<ForksQuery> forks_query(const kb::FactBase& world, const std::string& forklift,
                                      const kb::Term& goal);

/// The abstraction interface of a planning forklift (section 4.1: a world interface layered on the
/// hardware interface). It writes into the world model, in the vocabulary of the plan library
/// (forks.hddl), what the forklift perceives of itself and believes of the dock, so that the guards of
/// compiled plans can test their preconditions and effects:
///
///   serves(L, P), field_at(L, X, Y)  the fields from which place P is served (static)
///   at(F, L)                         L is the last field the forklift was centred on
///   carrying(F, G) / empty(F)        what is on its fork
///   stocked(P, G)                    P holds G: the scenario's stock, goods perceived at P
///                                    (goods_at(P, G, N)), and the source of every order received
///
/// `stocked` is a belief that only grows, as the plan library's abstraction says (taking a box leaves a
/// place stocked); the dock's dispatcher only sends orders whose goods are there.
class ForksAbstraction {
 public:
  ForksAbstraction(const Scenario& scenario, std::string forklift);

  /// The static facts and the initial beliefs.
  void seed(kb::FactBase& world);
  /// Updates the facts from what the forklift's own perception wrote into `world` this cycle (its field
  /// my_pos(X, Y), centred, carrying(G)) and the messages about to be delivered (order(Id, Goods, From,
  /// To) makes From stocked with Goods). It reads nothing else: the abstraction knows what the WIF told.
  void perceive(kb::FactBase& world, std::span<const kb::Term> messages);

 private:
  const Scenario& scenario_;
  std::string forklift_;
  kb::Term me_;
  std::optional<Cell> at_;
  std::optional<kb::Term> carried_;  // the goods on the fork, a symbol
  bool first_ = true;
};

}  // namespace interrap::domains
