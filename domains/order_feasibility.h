#pragma once
// Orders that no fleet could do, known before a run from the scenario alone: the stock, the trucks'
// loads, capacities and departures (the scenario's, moved by truck faults). The check is a relaxation
// that ignores travel time, the order of work and which forklift does what, so an order it calls
// impossible is impossible for any fleet; an order it lets through may still fail in a run. The run
// summary counts the two apart (RunSummary::orders_impossible).

#include <optional>
#include <string>
#include <vector>

#include "domains/scenario.h"

namespace interrap::domains {

/// Per order of `scenario` (in its order): why no fleet could do it, in words ("truck t1 carries 4
/// boxes of pears and this is the 5th order to unload pears from it"), or nothing when it may be done.
/// Where more orders want a good than could ever exist, the ones released last (file order on ties)
/// are the impossible ones. `scenario`'s truck departures must already include the run's faults
/// (advance_truck_departures).
std::vector<std::optional<std::string>> impossible_orders(const Scenario& scenario);

/// What the faults of a run left on the dock at its end, as the simulation's ground-truth observer
/// sees it (no agent can).
struct FaultAftermath {
  struct Crashed {
    std::string id;
    Cell cell;                         ///< where it stands, an obstacle for good
    std::optional<std::string> goods;  ///< the box on its forks, lost with it
    std::string box_from;              ///< the shelf or truck that box came from
  };
  std::vector<Crashed> crashed;
  std::vector<Cell> working;  ///< where the forklifts that did not crash stand
};

/// Per order of `scenario`: why no fleet could have done it after the faults, or nothing. Only orders
/// with `open[i]` (failed, and not impossible before the run) are judged. Two relaxations, like
/// impossible_orders: a place (the order's truck, its named shelf, or every shelf) that no working
/// forklift can reach a serving field of, with the crashed forklifts as obstacles; and boxes lost on a
/// crashed forklift's forks, which leave fewer of a kind than the orders for it (the ones released
/// last are judged lost, file order on ties).
std::vector<std::optional<std::string>> orders_lost_to_faults(const Scenario& scenario,
                                                              const FaultAftermath& aftermath,
                                                              const std::vector<bool>& open);

}  // namespace interrap::domains
