#pragma once
// The cooperation component of the FORKS forklifts: the dock announces every order with the contract
// net (cooperation/contract_net.h) and each forklift's CC bids the cost its planner estimates for it,
// given its commitments (section 3: "the possibility and the cost of locally solving a specific
// subproblem"). The winner gets the order as the message order(Id, Goods, From, To) and renews its
// contract while it works on it; when its PBC gives up, its CC reports failure and the order is announced
// again (to the others); a forklift that stays silent past the deadline (it crashed) loses the order the
// same way. `interrap run --agents cooperative` uses it.

#include <memory>

#include "cooperation/contract_net.h"
#include "cooperation/transport.h"
#include "cooperation/wait_probe.h"
#include "domains/simulation.h"

namespace interrap::domains {

struct ForksCooperationOptions {
  cooperation::InProcessOptions transport{.latency = 0.1,
                                          .jitter = 0.0,
                                          .drop_probability = 0.0,
                                          .reorder_probability = 0.0,
                                          .reorder_delay = 1.0,
                                          .seed = 1};
  // Times fit both worlds: a grid step is 1 s, so a cfp, its answers and the award take three steps.
  cooperation::ManagerPolicy manager{.bidding_time = 3.0,
                                     .completion_timeout = 120.0,
                                     .reannounce_delay = 2.0,
                                     .max_rounds_without_proposals = 1000,
                                     .max_awards = 6,
                                     .reannounce_on_failure = true,
                                     .close_when_all_answered = true,
                                     .exclude_previous_contractors = true,
                                     .accept_late_done = true,
                                     .record_bids = false};
  // A forklift renews its contract every 20 s while it works on the order (working(Id)): one held up
  // for long keeps it, one that crashed loses it 120 s after its last renewal. Its reports go through
  // its WIF and the dock's answers come back through it: three grid steps, so a report is repeated
  // after 4 s without an acknowledgement, not after every step.
  cooperation::ContractorPolicy contractor{.report_interval = 4.0, .renew_interval = 20.0};
  // A blocked forklift probes along its wait at once and every 5 s while it still waits: a probe goes a
  // field's agent per grid step, so a cycle of four is back in four steps.
  cooperation::ProbePolicy probes{.probe_after = 0.0, .probe_interval = 5.0};
};

/// The contract-net allocation of a run's orders (RunOptions::allocation).
OrderAllocationFactory contract_net_allocation(ForksCooperationOptions options = {});

}  // namespace interrap::domains
