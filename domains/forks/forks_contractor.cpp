#include "domains/forks/forks_contractor.h"

#include <string>
#include <utility>
#include <vector>

#include "cooperation/contract_net.h"
#include "cooperation/message.h"
#include "cooperation/transport.h"

namespace interrap::domains {

using cooperation::CallForProposals;
using cooperation::Contract;
using cooperation::ContractNetContractor;
using cooperation::ContractState;
using cooperation::MailboxTransport;
using cooperation::Message;

namespace {

// One forklift's CC.
class ForksContractorLayer final : public ForksCooperationLayer {
 public:
  ForksContractorLayer(AgentContext& context, ForksPlanner& planner, const ForksCooperationOptions& options)
      : context_(context),
        planner_(planner),
        transport_(context.id, [this](const Message& m, double now) { send(m, now); }),
        contractor_(
            context.id, transport_, [this](const CallForProposals& cfp) { return estimate(cfp); },
            options.contractor) {
    contractor_.on_award([this](const Contract& c, double) {
      // The dock gives the order with the award (order(Id, ...) to the PBC); an award without it (the
      // order could not move any more) is reported as a failure after this update.
      if (!planner_.works_on(c.task_id)) no_order_.push_back(c.task_id);
    });
    contractor_.on_cancel([this](const Contract& c, double) {
      planner_.drop_order(c.task_id, "the dock took the order back");
    });
    contractor_.on_expire([this](const Contract& c, double) {
      planner_.drop_order(c.task_id, "its contract expired: the dock gives it to another");
    });
    contractor_.renew_while([this](const Contract& c, double) { return planner_.works_on(c.task_id); });
  }

  void receive(const kb::Term& m) override {
    // acl(...) from the dock, or message(Sender, acl(...)) from another agent; order_done(Id) from the
    // dock when the box arrived.
    const kb::Term& content =
        m.is_compound() && m.functor().name() == "message" && m.arity() == 2 ? m.arguments()[1] : m;
    if (content.is_compound() && content.functor().name() == "acl") {
      heard_.push_back(content);
    } else if (content.is_compound() && content.functor().name() == "order_done" && content.arity() == 1 &&
               content.arguments()[0].is_symbol()) {
      done_.emplace_back(content.arguments()[0].as_symbol().name());
    }
  }

  void after_cycle(double now) override {
    for (const kb::Term& t : heard_) {
      if (std::optional<Message> m = cooperation::message_from_term(t)) {
        transport_.post(std::move(*m), now);
      } else {
        ++malformed_;
      }
    }
    heard_.clear();
    contractor_.update(now);
    for (const std::string& id : no_order_)
      contractor_.report_failure(id, "the award came without the order (it could not move any more)", now);
    no_order_.clear();
    for (const std::string& id : done_)
      contractor_.report_done(id, now);
    done_.clear();
    yielding_ = yielding();
  }

  bool order_given_up(std::string_view order, std::string_view reason, double now) override {
    return contractor_.report_failure(order, reason, now);
  }

  std::vector<std::pair<std::string, double>> counters() const override {
    const cooperation::ContractorCounters& c = contractor_.counters();
    return {{"cc_bids", static_cast<double>(c.proposals)},
            {"cc_refusals", static_cast<double>(c.refusals)},
            {"cc_anomalies", static_cast<double>(c.anomalies + malformed_)}};
  }

 private:
  // Every message goes out through the agent's WIF: tell(Receiver, acl(...)), one per receiver.
  void send(const Message& m, double) {
    const kb::Term acl = cooperation::to_term(m);
    for (const std::string& r : m.receivers)
      context_.bbc.send_message(kb::Term::compound("tell", {kb::Term::symbol(r), acl}));
  }

  // The bid: what the agent's PBC estimates the order costs it; a refusal while the agent has an order,
  // an open bid or contract, or a commitment to make way (committed(Me, yield(...), ...) in its social
  // model when its last cycle ended: section 3, the cost given its commitments).
  std::optional<double> estimate(const CallForProposals& cfp) {
    if (planner_.has_order() || yielding_) return std::nullopt;
    for (const auto& [id, c] : contractor_.contracts()) {
      if (c.state == ContractState::proposed || c.state == ContractState::awarded) return std::nullopt;
    }
    return planner_.order_cost(cfp.content);
  }

  bool yielding() const {
    static const kb::PredicateKey committed{kb::Symbol::intern("committed"), 4};
    const kb::Relation* r = context_.blackboard.cooperation_view().social().relation(committed);
    if (r == nullptr) return false;
    for (std::uint32_t row : r->rows_with_first(kb::Term::symbol(context_.id))) {
      const kb::Term& what = r->row(row)[1];
      if (what.is_compound() && what.functor().name() == "yield") return true;
    }
    return false;
  }

  AgentContext& context_;
  ForksPlanner& planner_;
  MailboxTransport transport_;
  ContractNetContractor contractor_;
  std::vector<kb::Term> heard_;        // acl messages of this cycle, handled after it
  std::vector<std::string> no_order_;  // awards that came without their order
  std::vector<std::string> done_;      // orders whose box arrived
  std::uint64_t malformed_ = 0;        // acl terms that were no message
  bool yielding_ = false;              // committed to make way when the last cycle ended
};

}  // namespace

ForksCooperationFactory forks_contractor(ForksCooperationOptions options) {
  return [options](AgentContext& context, ForksPlanner& planner) -> std::unique_ptr<ForksCooperationLayer> {
    return std::make_unique<ForksContractorLayer>(context, planner, options);
  };
}

AgentLayersFactory forks_cooperative_layers(const ForksPlanLibrary& library, ForksCooperationOptions options,
                                            planner::PlanningOptions planning) {
  return forks_planning_layers(library, std::move(planning), forks_contractor(std::move(options)));
}

}  // namespace interrap::domains
