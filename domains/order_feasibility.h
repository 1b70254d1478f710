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

}  // namespace interrap::domains
