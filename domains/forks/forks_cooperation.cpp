#include "domains/forks/forks_cooperation.h"

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cooperation/wait_graph.h"
#include "domains/forks/dock_floor.h"
#include "planner/floor_geometry.h"
#include "planner/motion_planner.h"

namespace interrap::domains {

// The toolkit's cooperation layer, which this allocation is built from.
using namespace cooperation;  // NOLINT(google-build-using-namespace)

namespace {

// The network of the dock with the run's message faults (domains/faults.h): a message the dock sends
// may be lost, and every message takes the fault's delay on top of the network's latency. A message
// from a forklift arrives through the forklift's WIF, which already drew its loss (arrive).
class FaultyTransport final : public Transport {
 public:
  FaultyTransport(const InProcessOptions& options, domains::OrderOffice& office)
      : inner_(options), office_(office) {}
  void register_agent(std::string_view agent) override { inner_.register_agent(agent); }
  bool is_registered(std::string_view agent) const override { return inner_.is_registered(agent); }
  void send(Message message, double now) override {
    if (office_.drop_message(now)) {
      ++dropped_sends_;
      dropped_ += message.receivers.size();  // every copy is lost
      return;
    }
    arrive(std::move(message), now);
  }
  /// A message that was not lost on its way here: it takes the latency and the fault's delay.
  void arrive(Message message, double now) { inner_.send(std::move(message), now + office_.message_delay()); }
  std::size_t receive_into(std::string_view agent, double now, std::vector<Delivery>& out) override {
    return inner_.receive_into(agent, now, out);
  }
  TransportCounters counters() const override {
    TransportCounters c = inner_.counters();
    c.sends += dropped_sends_;
    c.sent += dropped_;
    c.dropped += dropped_;
    return c;
  }
  const std::vector<Delivery>& undeliverable() const override { return inner_.undeliverable(); }

 private:
  InProcessTransport inner_;
  domains::OrderOffice& office_;
  std::uint64_t dropped_sends_ = 0;
  std::uint64_t dropped_ = 0;  // copies
};

// The ground-truth observer of deadlocks, for measurement only: it reads where the forklifts truly
// are, and nothing it finds reaches any agent. The forklifts find and resolve their deadlocks
// themselves (domains/forks/forks_contractor.cpp); this counts those they leave unresolved.
//
// A forklift with an order that has not left its field for kStuckSeconds is stuck. A stuck forklift
// waits for the forklift on the field it faces (or the one after: KHEPERA robots stop when their
// sensors see each other) and for the one on the next field of its route, when that one is stuck too
// or has no order. A cycle of such waits, or a wait for a forklift without an order, is a deadlock; one
// that shares a forklift with one already open joins it. It is resolved when its forklifts no longer
// block each other: every member that had an order has left the field it was stuck on, or no other
// member stands where it waits any more. It is unresolved when it is still open at the end of the run,
// or when it ended otherwise: a member lost its order on the spot while still blocked, or crashed.
class DeadlockObserver {
 public:
  explicit DeadlockObserver(const domains::OrderOffice& office)
      : office_(office), geometry_(dock_floor_map(office.scenario())) {}

  void step(double now) {
    const std::size_t n = office_.agent_count();
    if (last_cell_.size() != n) {
      last_cell_.resize(n);
      still_since_.assign(n, now);
    }
    for (std::size_t a = 0; a < n; ++a) {
      const domains::Cell c = office_.agent_cell(a);
      if (!(c == last_cell_[a])) still_since_[a] = now;
      last_cell_[a] = c;
    }
    follow(now);
    const WaitForGraph waits = wait_graph(now);
    if (waits.size() == 0) return;
    std::vector<std::vector<std::size_t>> found;
    for (const Deadlock& d : waits.find_deadlocks()) {
      std::vector<std::size_t> agents;
      for (const std::string& id : d.agents)
        agents.push_back(index_of(id));
      found.push_back(std::move(agents));
    }
    for (std::size_t a = 0; a < n; ++a) {
      for (const std::string& b : waits.waits_of(office_.agent_id(a))) {
        const std::size_t j = index_of(b);
        if (j < n && idle(j)) found.push_back({a, j});
      }
    }
    for (const std::vector<std::size_t>& agents : found) {
      Episode* episode = nullptr;
      for (Episode& e : episodes_) {
        if (std::any_of(agents.begin(), agents.end(), [&](std::size_t a) { return e.has(a); })) {
          episode = &e;
          break;
        }
      }
      if (episode == nullptr) {
        episodes_.emplace_back();
        episode = &episodes_.back();
        episode->since = now;
        ++deadlocks_;
      }
      for (std::size_t a : agents) {
        if (!episode->has(a)) episode->members.push_back(Member{a, office_.agent_cell(a), !idle(a)});
      }
    }
  }

  std::vector<std::pair<std::string, double>> counters() const {
    // Deadlocks still open at the end, and those that ended without freeing their forklifts.
    return {{"deadlocks_observed", static_cast<double>(deadlocks_)},
            {"deadlocks_unresolved", static_cast<double>(unresolved_ + episodes_.size())}};
  }

 private:
  static constexpr double kStuckSeconds = 20.0;

  struct Member {
    std::size_t agent = 0;
    domains::Cell cell;  // where it was stuck
    bool busy = false;   // it had an order
  };
  struct Episode {
    std::vector<Member> members;
    double since = 0.0;
    bool has(std::size_t a) const {
      return std::any_of(members.begin(), members.end(), [a](const Member& m) { return m.agent == a; });
    }
  };

  bool idle(std::size_t a) const { return office_.agent_idle(a); }
  int node(domains::Cell c) const { return c.y * office_.scenario().width + c.x; }

  std::size_t index_of(std::string_view id) const {
    for (std::size_t a = 0; a < office_.agent_count(); ++a) {
      if (office_.agent_id(a) == id) return a;
    }
    return office_.agent_count();
  }

  // The first field a forklift still has to drive to: towards the field serving its source, or its
  // destination; -1 when none.
  int next_field(std::size_t agent) const {
    int best = -1;
    std::size_t best_length = 0;
    for (std::size_t i = 0; i < office_.order_count(); ++i) {
      const domains::OrderRecord& r = office_.order(i);
      if (r.state != domains::OrderState::assigned || r.forklift != office_.agent_id(agent)) continue;
      const domains::Cell place = office_.place_cell(r.from_taken ? r.to : r.from);
      for (domains::Heading h : {domains::Heading::north, domains::Heading::east, domains::Heading::south,
                                 domains::Heading::west}) {
        const domains::Cell f = domains::step(place, h);
        if (!geometry_.walkable(f)) continue;
        const planner::GridRoute route = planner::grid_route(geometry_, office_.agent_cell(agent), f);
        if (route && route.cells.size() > 1 && (best < 0 || route.cells.size() - 1 < best_length)) {
          best = node(route.cells[1]);
          best_length = route.cells.size() - 1;
        }
      }
    }
    return best;
  }

  bool stuck(std::size_t a, double now) const {
    return !office_.agent_crashed(a) && now - still_since_[a] >= kStuckSeconds;
  }

  bool ahead(std::size_t from, std::size_t to) const {
    const domains::Cell one = domains::step(office_.agent_cell(from), office_.agent_heading(from));
    return one == office_.agent_cell(to) ||
           domains::step(one, office_.agent_heading(from)) == office_.agent_cell(to);
  }

  WaitForGraph wait_graph(double now) const {
    WaitForGraph waits;
    const std::size_t n = office_.agent_count();
    for (std::size_t a = 0; a < n; ++a) {
      if (idle(a) || !stuck(a, now)) continue;
      const int next = next_field(a);
      for (std::size_t b = 0; b < n; ++b) {
        if (b == a || office_.agent_crashed(b) || !(stuck(b, now) || idle(b))) continue;
        if (next == node(office_.agent_cell(b)) || ahead(a, b))
          waits.add_wait(office_.agent_id(a), office_.agent_id(b));
      }
    }
    return waits;
  }

  // True when another member of the episode stands where the forklift waits for it.
  bool blocked_by(std::size_t agent, const Episode& e) const {
    const int next = next_field(agent);
    for (const Member& k : e.members) {
      if (k.agent == agent || office_.agent_crashed(k.agent)) continue;
      if (ahead(agent, k.agent) || next == node(office_.agent_cell(k.agent))) return true;
    }
    return false;
  }

  bool delivered_since(std::size_t agent, double since) const {
    for (std::size_t i = 0; i < office_.order_count(); ++i) {
      const domains::OrderRecord& r = office_.order(i);
      if (r.state == domains::OrderState::done && r.forklift == office_.agent_id(agent) &&
          r.finished >= since)
        return true;
    }
    return false;
  }

  void follow(double) {
    for (Episode& e : episodes_) {
      bool free = true, abandoned = false;
      for (Member& m : e.members) {
        if (!m.busy && !idle(m.agent)) {
          // It was in the way without an order and has one now: from here on it must get free too.
          m.busy = true;
          m.cell = office_.agent_cell(m.agent);
        }
        if (!m.busy) continue;
        if (office_.agent_crashed(m.agent)) {
          abandoned = true;
        } else if (!(office_.agent_cell(m.agent) == m.cell)) {
          continue;  // it moved on
        } else if (!blocked_by(m.agent, e)) {
          continue;  // the way it waited for is clear
        } else if (idle(m.agent)) {
          abandoned = !delivered_since(m.agent, e.since) || abandoned;  // its order ended where it waited
        } else {
          free = false;
        }
      }
      if (abandoned) {
        ++unresolved_;
        e.members.clear();
      } else if (free) {
        e.members.clear();
      }
    }
    std::erase_if(episodes_, [](const Episode& e) { return e.members.empty(); });
  }

  const domains::OrderOffice& office_;
  planner::FloorGeometry geometry_;
  std::vector<domains::Cell> last_cell_;
  std::vector<double> still_since_;
  std::vector<Episode> episodes_;
  std::uint64_t deadlocks_ = 0, unresolved_ = 0;
};

// The dock's CC: the manager of the contract net. The forklifts' CCs (domains/forks/forks_contractor.h)
// are in the forklifts; the dock reaches them through their WIFs only: its messages are delivered to
// their inboxes as acl(...) terms (cooperation::to_term), theirs come to it as tell(dock, acl(...)).
// It decides from what it knows as the order office (its orders, their stock, whom it gave them) and
// what the forklifts tell it, never from where they are.
class ContractNetAllocation final : public domains::OrderAllocation {
 public:
  ContractNetAllocation(domains::OrderOffice& office, const ForksCooperationOptions& options)
      : office_(office),
        transport_(options.transport, office),
        manager_("dock", transport_, options.manager),
        observer_(office),
        announced_(office.order_count(), false),
        why_not_given_(office.order_count()),
        open_bids_(office.agent_count()),
        unanswered_since_(office.agent_count(), -1.0),
        offer_lifetime_(options.contractor.offer_lifetime) {
    for (std::size_t i = 0; i < office.order_count(); ++i)
      order_index_.emplace(office.order(i).id, i);
    for (std::size_t i = 1; i < office.order_count(); ++i) {
      if (office.order(i).released < office.order(i - 1).released) releases_sorted_ = false;
    }
    transport_.register_agent("dock");
    for (std::size_t a = 0; a < office.agent_count(); ++a) {
      const std::string& id = office.agent_id(a);
      transport_.register_agent(id);
      manager_.add_contractor(id);
      agent_index_.emplace(id, a);
    }
    manager_.on_event([this](const ContractEvent& e) {
      using Kind = ContractEvent::Kind;
      if (e.kind == Kind::failure_reported || e.kind == Kind::timed_out) events_.push_back(e);
    });
    manager_.on_final([this](const TaskRecord& task) {
      if (task.state != TaskState::failed) return;
      const std::size_t i = index_of(task.id);
      if (i >= announced_.size()) return;
      const std::string& why = why_not_given_[i];
      office_.fail(
          i, "no forklift could do it: " + task.reason +
                 (why.empty() ? std::string() : " (the order cannot move now: it waits for " + why + ")"));
    });
  }

  void step(double now) override {
    manager_.update(now);
    presumed_ = 0;
    for (std::size_t a = 0; a < office_.agent_count(); ++a)
      presumed_ += presumed_crashed(a, now) ? 1 : 0;
    // What the manager decided: a failure report or a silent contractor (crashed, or it lost the order)
    // takes the order back.
    for (const ContractEvent& e : std::exchange(events_, {})) {
      const std::size_t agent = agent_of(e.agent);
      if (agent < office_.agent_count()) taken_back(e.task, agent);
    }
    // The dock's messages due now go to the forklifts' WIFs; the order goes with its award.
    for (std::size_t a = 0; a < office_.agent_count(); ++a) {
      outbox_.clear();
      transport_.receive_into(office_.agent_id(a), now, outbox_);
      for (const Delivery& d : outbox_) {
        if (d->performative == Performative::accept_proposal && d->content.is_compound() &&
            d->content.arity() == 2 && d->content.arguments()[0].is_string())
          awarded(std::string(d->content.arguments()[0].as_string()), a);
        // A cfp opens a bid the forklift may make; the answer to its round closes it. A forklift that
        // works answers every cfp: one that stays silent is presumed crashed (presumed_crashed).
        if (d->performative == Performative::cfp) {
          open_bids_[a].emplace_back(d->conversation_id, d->reply_by.value_or(now) + offer_lifetime_);
          if (unanswered_since_[a] < 0.0) unanswered_since_[a] = now;
        } else {
          std::erase_if(open_bids_[a], [&](const auto& b) { return b.first == d->conversation_id; });
        }
        office_.tell_agent(a, to_term(*d.message));
      }
    }
    // Deadlocks are the forklifts' to find and resolve (domains/forks/forks_contractor.cpp); the
    // observer only counts, from the simulation's truth, those they leave unresolved.
    observer_.step(now);
    // New orders are announced while some forklift is free to bid: in release order, at most as many
    // at once as there are free forklifts (without an order from the dock and without a bid out).
    std::size_t bidding = manager_.bidding_tasks();
    const std::size_t free = free_forklifts(now);
    // Only the orders not yet announced are looked at, so a step costs the same after 10 orders as
    // after 100,000.
    while (first_unannounced_ < announced_.size() &&
           (announced_[first_unannounced_] || domains::ended(office_.order(first_unannounced_).state)))
      ++first_unannounced_;
    for (std::size_t i = first_unannounced_; i < announced_.size() && bidding < free; ++i) {
      if (releases_sorted_ && office_.order(i).released > now) break;  // and so are all after it
      if (announced_[i] || !office_.ready(i)) continue;
      const domains::OrderRecord& r = office_.order(i);
      const kb::Term content =
          kb::Term::compound("order", {kb::Term::symbol(r.id), kb::Term::symbol(r.goods),
                                       kb::Term::symbol(r.from), kb::Term::symbol(r.to)});
      if (manager_.announce(r.id, content, now)) {
        announced_[i] = true;
        ++bidding;
      }
    }
  }

  // The forklift's CC reports the order itself (inform-done) when its agent hears the box arrived.
  void order_done(std::size_t, std::size_t, double) override {}

  // A forklift whose CC holds no contract for the order gave it up (tell(dock, failed(...))): the order
  // waits again; the manager gives it to another when the contract ends (no renewal comes).
  bool order_given_up(std::size_t order, std::size_t, std::string_view, double) override {
    const TaskRecord* task = manager_.task(office_.order(order).id);
    return task != nullptr && !task->final();
  }

  void order_failed(std::size_t order, double now) override {
    if (announced_[order]) manager_.cancel(office_.order(order).id, office_.order(order).reason, now);
  }

  // tell(dock, acl(...)) from a forklift's CC: to the manager, after the network's latency.
  bool receive(std::size_t agent, const kb::Term& content, double now) override {
    if (!content.is_compound() || content.functor().name() != "acl") return false;
    std::optional<Message> m = message_from_term(content);
    // The WIF says who sent it; a message that claims another sender is not taken.
    if (m && m->sender == office_.agent_id(agent)) {
      unanswered_since_[agent] = -1.0;  // it works
      // A refusal closes the forklift's bid at once; a failure report gives the order back to the office
      // at once (the manager announces it again when the report reaches it).
      if (m->performative == Performative::refuse)
        std::erase_if(open_bids_[agent], [&](const auto& b) { return b.first == m->conversation_id; });
      if (m->performative == Performative::failure && m->content.is_compound() && m->content.arity() == 2 &&
          m->content.arguments()[0].is_string())
        taken_back(std::string(m->content.arguments()[0].as_string()), agent);
      transport_.arrive(std::move(*m), now);
    } else {
      ++malformed_;
    }
    return true;
  }

  std::vector<std::pair<std::string, double>> counters() const override {
    const TransportCounters t = transport_.counters();
    const std::uint64_t awards = manager_.counters().awards;
    const std::uint64_t reallocated = manager_.counters().done_reawarded;
    std::vector<std::pair<std::string, double>> out = {
        {"cc_messages", static_cast<double>(t.sent)},
        {"cc_dropped", static_cast<double>(t.dropped)},
        {"cc_malformed", static_cast<double>(malformed_)},
        {"awards", static_cast<double>(awards)},
        {"paths.cooperative_planning", static_cast<double>(reallocated)},
        {"forklifts_presumed_crashed", static_cast<double>(presumed_)}};
    for (auto& c : observer_.counters())
      out.push_back(std::move(c));
    return out;
  }

 private:
  // The order a task is about (a task's id is its order's), or order_count().
  std::size_t index_of(const std::string& task) const {
    const auto it = order_index_.find(task);
    return it == order_index_.end() ? office_.order_count() : it->second;
  }

  // The forklift of a name, or agent_count().
  std::size_t agent_of(const std::string& id) const {
    const auto it = agent_index_.find(id);
    return it == agent_index_.end() ? office_.agent_count() : it->second;
  }

  // Forklifts the dock gave no order (as its own records say), with no bid out and not presumed
  // crashed: each can take one more announcement. A forklift has a bid out from the cfp the dock gave it to
  // the answer to its round (or its refusal), as its CC counts it: a bid the manager never answers (the round
  // closed without it) lapses as the CC's offer does.
  std::size_t free_forklifts(double now) {
    std::vector<bool> busy(office_.agent_count(), false);
    for (std::size_t a = 0; a < busy.size(); ++a) {
      std::erase_if(open_bids_[a], [&](const auto& b) {
        if (now > b.second) return true;
        const std::string_view conversation = b.first;
        const TaskRecord* t = manager_.task(conversation.substr(0, conversation.rfind('#')));
        if (t == nullptr) return true;
        if (t->conversation_id == conversation && t->state == TaskState::announced) return false;
        // The round closed: the bid stays open only while the answer to it is on the way.
        return t->conversation_id != conversation ||
               std::none_of(t->proposals.begin(), t->proposals.end(),
                            [&](const Proposal& p) { return p.contractor == office_.agent_id(a); });
      });
      busy[a] = !open_bids_[a].empty();
    }
    for (std::size_t i = 0; i < office_.order_count(); ++i) {
      const domains::OrderRecord& r = office_.order(i);
      if (r.state != domains::OrderState::assigned) continue;
      const std::size_t a = agent_of(r.forklift);
      if (a < busy.size()) busy[a] = true;
    }
    std::size_t free = 0;
    for (std::size_t a = 0; a < busy.size(); ++a)
      free += !busy[a] && !presumed_crashed(a, now) ? 1 : 0;
    return free;
  }

  // A forklift that has not answered a cfp for kSilentSeconds (it answers every one, a bid or a
  // refusal, within the bidding time) is presumed crashed, the paper's robot that lost contact: the
  // dock counts on it no more until it is heard from again. Its order, if it had one, goes to another
  // when its contract runs out (the manager's completion deadline).
  static constexpr double kSilentSeconds = 15.0;
  bool presumed_crashed(std::size_t a, double now) const {
    return unanswered_since_[a] >= 0.0 && now - unanswered_since_[a] > kSilentSeconds;
  }

  // The manager's award of the order reaches `agent`: the dock gives it the order with it (order(Id,
  // Goods, From, To) reaches its PBC through its WIF with the accept-proposal; a lost award gives
  // nothing).
  void awarded(const std::string& task, std::size_t agent) {
    const std::size_t i = index_of(task);
    if (i >= announced_.size()) return;
    // The manager ended the last contract (its forklift fell silent): the order is the new contractor's.
    if (office_.order(i).state == domains::OrderState::assigned &&
        office_.order(i).forklift != office_.agent_id(agent))
      office_.take_back(i);
    if (office_.assign(i, agent)) {
      why_not_given_[i].clear();
      return;
    }
    // Ready when announced, the order may not be now: other orders took its box or the room for it. The
    // winner's CC hears the award without the order and reports the failure.
    why_not_given_[i] = office_.waiting_for(i);
  }

  void taken_back(const std::string& task, std::size_t agent) {
    const std::size_t i = index_of(task);
    if (i < announced_.size() && office_.order(i).state == domains::OrderState::assigned &&
        office_.order(i).forklift == office_.agent_id(agent))
      office_.take_back(i);
  }

  domains::OrderOffice& office_;
  FaultyTransport transport_;  // the contract net's: the dock and the forklifts' WIFs
  ContractNetManager manager_;
  DeadlockObserver observer_;  // measurement only
  std::vector<bool> announced_;
  std::vector<std::string> why_not_given_;  // per order: what it waited for when its award failed
  std::unordered_map<std::string, std::size_t> order_index_;  // order id -> order
  std::unordered_map<std::string, std::size_t> agent_index_;  // forklift id -> forklift
  std::vector<ContractEvent> events_;                         // the manager's decisions of this step
  std::vector<Delivery> outbox_;                              // messages due for one forklift
  std::uint64_t malformed_ = 0;                               // acl messages from forklifts not taken
  // Per forklift: the rounds whose cfp it was given and whose answer it has not had, with when its offer
  // lapses.
  std::vector<std::vector<std::pair<std::string, double>>> open_bids_;
  std::vector<double> unanswered_since_;  // per forklift: the first cfp since it was last heard, or -1
  std::uint64_t presumed_ = 0;            // forklifts presumed crashed at the last step
  double offer_lifetime_;                 // the forklifts' CCs' (ContractorPolicy::offer_lifetime)
  std::size_t first_unannounced_ = 0;     // every order before it is announced or has ended
  bool releases_sorted_ = true;           // the orders are released in the order they are listed
};

}  // namespace

domains::OrderAllocationFactory contract_net_allocation(ForksCooperationOptions options) {
  return [options](domains::OrderOffice& office) -> std::unique_ptr<domains::OrderAllocation> {
    return std::make_unique<ContractNetAllocation>(office, options);
  };
}

}  // namespace interrap::domains
