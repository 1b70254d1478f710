#pragma once
// The cooperation component (CC) inside each FORKS forklift: its side of the dock's contract net
// (cooperation/contract_net.h). It bids what its own PBC estimates an order costs from the agent's
// beliefs (section 3: "the possibility and the cost of locally solving a specific subproblem"), renews
// its contract while its PBC works on the order, and reports the order done or given up. Every message
// it sends or receives passes through the agent's WIF: sent as tell(dock, acl(...)) with the BBC's
// send_message, heard as the BBC's received messages (cooperation::to_term gives the acl form).

#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_cooperation.h"

namespace interrap::domains {

/// The CC of each agent, over its FORKS PBC (forks_planning_layers' `cooperation`).
ForksCooperationFactory forks_contractor(ForksCooperationOptions options = {});

/// The layers of a cooperative forklift: the FORKS PBC with the CC of forks_contractor over it, the
/// agents that contract_net_allocation's dock talks to. `library` must outlive the run.
AgentLayersFactory forks_cooperative_layers(const ForksPlanLibrary& library,
                                            ForksCooperationOptions options = {},
                                            planner::PlanningOptions planning = {});

}  // namespace interrap::domains
