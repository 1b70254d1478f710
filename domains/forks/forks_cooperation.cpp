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
        joint_transport_(options.transport, office),
        manager_("dock", transport_, options.manager),
        geometry_(dock_floor_map(office.scenario())),
        announced_(office.order_count(), false),
        why_not_given_(office.order_count()),
        open_bids_(office.agent_count()),
        offer_lifetime_(options.contractor.offer_lifetime) {
    for (std::size_t i = 0; i < office.order_count(); ++i)
      order_index_.emplace(office.order(i).id, i);
    // The fields from which a shelf or truck is served.
    std::vector<domains::Cell> places;
    for (const domains::Shelf& s : office.scenario().shelves)
      places.push_back(s.cell);
    for (const domains::Truck& t : office.scenario().trucks)
      places.push_back(t.bay);
    for (const domains::Cell& p : places) {
      for (domains::Heading h : {domains::Heading::north, domains::Heading::east, domains::Heading::south,
                                 domains::Heading::west}) {
        const domains::Cell f = domains::step(p, h);
        if (geometry_.walkable(f)) access_nodes_.push_back(node(f));
      }
    }
    for (std::size_t i = 1; i < office.order_count(); ++i) {
      if (office.order(i).released < office.order(i - 1).released) releases_sorted_ = false;
    }
    transport_.register_agent("dock");
    for (std::size_t a = 0; a < office.agent_count(); ++a) {
      const std::string& id = office.agent_id(a);
      transport_.register_agent(id);
      joint_transport_.register_agent(id);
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
        // A cfp opens a bid the forklift may make; the answer to its round closes it.
        if (d->performative == Performative::cfp) {
          open_bids_[a].emplace_back(d->conversation_id, d->reply_by.value_or(now) + offer_lifetime_);
        } else {
          std::erase_if(open_bids_[a], [&](const auto& b) { return b.first == d->conversation_id; });
        }
        office_.tell_agent(a, to_term(*d.message));
      }
    }
    // The joint plans' negotiation (still the dock's, see below).
    for (std::size_t a = 0; a < office_.agent_count(); ++a) {
      if (office_.agent_crashed(a)) continue;
      outbox_.clear();
      joint_transport_.receive_into(office_.agent_id(a), now, outbox_);
      for (const Delivery& d : outbox_)
        negotiate(a, *d.message, now);
    }
    resolve_conflicts(now);
    tell_members();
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
    const TransportCounters j = joint_transport_.counters();
    const std::uint64_t awards = manager_.counters().awards;
    const std::uint64_t reallocated = manager_.counters().done_reawarded;
    // Deadlocks still open at the end, and those that ended without freeing their forklifts, are
    // unresolved.
    const auto open = static_cast<std::uint64_t>(episodes_.size());
    return {{"cc_messages", static_cast<double>(t.sent + j.sent)},
            {"cc_dropped", static_cast<double>(t.dropped + j.dropped)},
            {"cc_malformed", static_cast<double>(malformed_)},
            {"awards", static_cast<double>(awards)},
            {"deadlocks", static_cast<double>(deadlocks_)},
            {"joint_plans", static_cast<double>(joint_plans_)},
            {"joint_plans_failed", static_cast<double>(joint_plans_failed_)},
            {"deadlocks_resolved_without_plan", static_cast<double>(resolved_without_plan_)},
            {"paths.cooperative_planning", static_cast<double>(resolved_ + reallocated)},
            {"deadlocks_unresolved", static_cast<double>(unresolved_ + open)}};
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

  // Forklifts the dock gave no order, with no bid out and not committed to make way in a joint plan:
  // each can take one more announcement. A forklift has a bid out from the cfp the dock gave it to the
  // answer to its round (or its refusal), as its CC counts it: a bid the manager never answers (the
  // round closed without it) lapses as the CC's offer does.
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
    for (const Episode& e : episodes_) {
      for (const auto& [a, fact] : e.commitments) {
        if (fact.arguments()[1].functor().name() == "yield") busy[a] = true;
      }
    }
    std::size_t free = 0;
    for (std::size_t a = 0; a < busy.size(); ++a)
      free += office_.agent_idle(a) && !busy[a] ? 1 : 0;
    return free;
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

  // --- Conflicts: joint plans (section 3, the cooperative planning path) -------------------------------
  //
  // A forklift with an order that has not left its field for kStuckSeconds is stuck. A stuck forklift
  // waits for the forklift on the field it faces (or the one after: KHEPERA robots stop when their
  // sensors see each other) and for the one on the next field of its route, when that one is stuck too
  // or has no order. A cycle of such waits (two forklifts face to face in an aisle, three or more round
  // a crossing), or a wait for a forklift without an order, is a deadlock that neither the BBC (dodge)
  // nor local replanning resolved. Each deadlock is an episode: its CCs agree joint plans, one at a
  // time, until its forklifts are free; each joint plan has kAttemptSeconds, and when it has not freed
  // them the next one is tried with another yielder (and, once every member has yielded, with yield
  // fields further away).
  //
  // An episode is resolved when its forklifts are no longer blocked by each other: every member that
  // had an order has left the field it was stuck on, or no other member stands where it waits any more.
  // It is unresolved when it is still open at the end of the run, or when it ended otherwise: a member
  // lost its order on the spot while still blocked (its PBC gave up, the dock took the order back) or
  // crashed.
  static constexpr double kStuckSeconds = 20.0;
  static constexpr double kAttemptSeconds = 45.0;
  static constexpr int kMaxEscalation = 3;

  struct Member {
    std::size_t agent = 0;
    domains::Cell cell;  // where it was stuck
    bool busy = false;   // it had an order
  };

  struct Episode {
    std::vector<Member> members;
    double since = 0.0;
    // The joint plan out: its conversation, yielder and passers, when it was sent, whether it was agreed.
    std::string conversation;
    std::size_t yielder = 0;
    std::vector<std::size_t> passers;
    double attempt_since = 0.0;
    bool agreed = false;
    bool ever_agreed = false;
    std::vector<std::size_t> tried;  // yielders tried at this escalation level
    int level = 0;
    // The commitments held for the plan out: (agent, fact in its social model).
    std::vector<std::pair<std::size_t, kb::Term>> commitments;

    bool has(std::size_t a) const {
      return std::any_of(members.begin(), members.end(), [a](const Member& m) { return m.agent == a; });
    }
  };

  int node(domains::Cell c) const { return c.y * office_.scenario().width + c.x; }
  domains::Cell cell(int n) const { return {n % office_.scenario().width, n / office_.scenario().width}; }
  static kb::Term cell_term(domains::Cell c) {
    return kb::Term::compound("cell", {kb::Term::integer(c.x), kb::Term::integer(c.y)});
  }

  // The fields a forklift still has to drive to: the field serving its source, or its destination.
  std::vector<int> route_of(std::size_t agent) const {
    std::vector<int> out;
    for (std::size_t i = 0; i < office_.order_count(); ++i) {
      const domains::OrderRecord& r = office_.order(i);
      if (r.state != domains::OrderState::assigned || r.forklift != office_.agent_id(agent)) continue;
      const domains::Cell place = office_.place_cell(r.from_taken ? r.to : r.from);
      for (domains::Heading h : {domains::Heading::north, domains::Heading::east, domains::Heading::south,
                                 domains::Heading::west}) {
        const domains::Cell f = domains::step(place, h);
        if (!geometry_.walkable(f)) continue;
        const planner::GridRoute route = planner::grid_route(geometry_, office_.agent_cell(agent), f);
        if (route && (out.empty() || route.cells.size() - 1 < out.size())) {
          out.clear();
          for (std::size_t k = 1; k < route.cells.size(); ++k)
            out.push_back(node(route.cells[k]));
        }
      }
    }
    return out;
  }

  void neighbours_of(int from, std::vector<int>& out) const {
    for (domains::Heading h :
         {domains::Heading::north, domains::Heading::east, domains::Heading::south, domains::Heading::west}) {
      const domains::Cell c = domains::step(cell(from), h);
      if (geometry_.walkable(c)) out.push_back(node(c));
    }
  }

  bool stuck(std::size_t a, double now) const {
    return !office_.agent_crashed(a) && now - still_since_[a] >= kStuckSeconds;
  }

  // Whom each stuck forklift with an order waits for (see above).
  WaitForGraph wait_graph(double now) const {
    WaitForGraph waits;
    const std::size_t n = office_.agent_count();
    const auto ahead = [&](std::size_t from, std::size_t to) {
      const domains::Cell one = domains::step(office_.agent_cell(from), office_.agent_heading(from));
      return one == office_.agent_cell(to) ||
             domains::step(one, office_.agent_heading(from)) == office_.agent_cell(to);
    };
    for (std::size_t a = 0; a < n; ++a) {
      if (office_.agent_idle(a) || !stuck(a, now)) continue;
      const std::vector<int> route = route_of(a);
      for (std::size_t b = 0; b < n; ++b) {
        if (b == a || office_.agent_crashed(b) || !(stuck(b, now) || office_.agent_idle(b))) continue;
        const bool on_route = !route.empty() && route.front() == node(office_.agent_cell(b));
        if (on_route || ahead(a, b)) waits.add_wait(office_.agent_id(a), office_.agent_id(b));
      }
    }
    return waits;
  }

  std::size_t index_of_agent(std::string_view id) const {
    for (std::size_t a = 0; a < office_.agent_count(); ++a) {
      if (office_.agent_id(a) == id) return a;
    }
    return office_.agent_count();
  }

  void resolve_conflicts(double now) {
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
    follow_episodes(now);
    // New deadlocks: the cycles of waits, and the waits for a forklift without an order. A deadlock that
    // shares a forklift with an open episode joins it.
    const WaitForGraph waits = wait_graph(now);
    if (waits.size() == 0) return;
    std::vector<std::vector<std::size_t>> found;
    for (const Deadlock& d : waits.find_deadlocks()) {
      std::vector<std::size_t> agents;
      for (const std::string& id : d.agents)
        agents.push_back(index_of_agent(id));
      found.push_back(std::move(agents));
    }
    for (std::size_t a = 0; a < n; ++a) {
      for (const std::string& b : waits.waits_of(office_.agent_id(a))) {
        const std::size_t j = index_of_agent(b);
        if (j < n && office_.agent_idle(j)) found.push_back({a, j});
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
        if (!episode->has(a))
          episode->members.push_back(Member{a, office_.agent_cell(a), !office_.agent_idle(a)});
      }
    }
    for (Episode& e : episodes_) {
      if (e.conversation.empty()) propose_joint_plan(e, now);
    }
  }

  // A forklift's CC tells its agent when it becomes a member of a deadlock episode, deadlock(open), and
  // when it is a member of none any more, deadlock(ended): meanwhile its PBC does not give its order up
  // (the plans fail against the forklifts the joint plans move).
  void tell_members() {
    const std::size_t n = office_.agent_count();
    if (in_episode_.size() != n) in_episode_.assign(n, false);
    for (std::size_t a = 0; a < n; ++a) {
      const bool member =
          std::any_of(episodes_.begin(), episodes_.end(), [a](const Episode& e) { return e.has(a); });
      if (member == in_episode_[a]) continue;
      in_episode_[a] = member;
      static const kb::Term open = kb::Term::compound("deadlock", {kb::Term::symbol("open")});
      static const kb::Term ended = kb::Term::compound("deadlock", {kb::Term::symbol("ended")});
      if (!office_.agent_crashed(a)) office_.tell_agent(a, member ? open : ended);
    }
  }

  // Open episodes: resolved when their forklifts are free; a joint plan that has not freed them in its
  // time is given up, and the next one is planned.
  void follow_episodes(double now) {
    for (Episode& e : episodes_) {
      bool free = true, abandoned = false;
      for (Member& m : e.members) {
        if (!m.busy && !office_.agent_idle(m.agent)) {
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
        } else if (office_.agent_idle(m.agent)) {
          abandoned = !delivered_since(m.agent, e.since) || abandoned;  // its order ended where it waited
        } else {
          free = false;
        }
      }
      if (abandoned) {
        ++unresolved_;
        end_plan(e);
        e.members.clear();
      } else if (free) {
        if (e.ever_agreed) {
          ++resolved_;
        } else {
          ++resolved_without_plan_;
        }
        end_plan(e);
        e.members.clear();
      } else if (!e.conversation.empty() && now - e.attempt_since > kAttemptSeconds) {
        ++joint_plans_failed_;
        end_plan(e);
      }
    }
    std::erase_if(episodes_, [](const Episode& e) { return e.members.empty(); });
  }

  // True when another member of the episode stands where the forklift waits for it: on the field it
  // faces or the one after, or on the next field of its route.
  bool blocked_by(std::size_t agent, const Episode& e) const {
    const domains::Cell one = domains::step(office_.agent_cell(agent), office_.agent_heading(agent));
    const domains::Cell two = domains::step(one, office_.agent_heading(agent));
    const std::vector<int> route = route_of(agent);
    for (const Member& k : e.members) {
      if (k.agent == agent || office_.agent_crashed(k.agent)) continue;
      const domains::Cell c = office_.agent_cell(k.agent);
      if (c == one || c == two || (!route.empty() && route.front() == node(c))) return true;
    }
    return false;
  }

  // True when the forklift brought an order's box since `since` (an order can end on the field where it
  // was stuck: the last put).
  bool delivered_since(std::size_t agent, double since) const {
    for (std::size_t i = 0; i < office_.order_count(); ++i) {
      const domains::OrderRecord& r = office_.order(i);
      if (r.state == domains::OrderState::done && r.forklift == office_.agent_id(agent) &&
          r.finished >= since)
        return true;
    }
    return false;
  }

  // The joint plan's end: its commitments are retracted from the social models.
  void end_plan(Episode& e) {
    for (const auto& [agent, fact] : e.commitments)
      office_.agent_cooperation_view(agent).social().retract_fact(fact);
    e.commitments.clear();
    e.conversation.clear();
    e.passers.clear();
    e.agreed = false;
  }

  // The next joint plan of an episode: the member (not yet tried at this level) with the nearest yield
  // field off the routes of all the others makes way, a forklift without an order before one with, a
  // clear yield path before one that is not; ties by name. Its CC is asked to commit by the CC of the
  // member that waits for it.
  void propose_joint_plan(Episode& e, double now) {
    for (int round = 0; round <= kMaxEscalation + 1; ++round) {
      if (try_joint_plan(e, now)) return;
      // Nobody can yield at all (no free field off the others' routes): wait for the floor to change.
      if (e.tried.empty() && e.level == 0) return;
      // Every member yielded at this level, or none can yield this far: yield further away (after the
      // furthest, start again).
      e.tried.clear();
      e.level = e.level >= kMaxEscalation ? 0 : e.level + 1;
    }
  }

  bool try_joint_plan(Episode& e, double now) {
    const NeighbourFunction neighbours = [this](int from, std::vector<int>& out) {
      neighbours_of(from, out);
    };
    // A yield path is clear when no step of it drives up to another forklift: the field beyond each
    // field it enters, in the direction it enters it, is free. A KHEPERA robot's sensors see a robot
    // there, and its move fails (walk_ahead), so a yield path that is not clear may never be driven.
    // Who stands on each field (the forklifts not crashed: -1 nobody, -2 more than one), looked up once,
    // not per step of a search.
    const domains::Scenario& dock = office_.scenario();
    std::vector<int> standing(static_cast<std::size_t>(dock.width * dock.height), -1);
    for (std::size_t k = 0; k < office_.agent_count(); ++k) {
      if (office_.agent_crashed(k)) continue;
      int& on = standing[static_cast<std::size_t>(node(office_.agent_cell(k)))];
      on = on == -1 ? static_cast<int>(k) : -2;
    }
    std::size_t yielder = 0;
    const NeighbourFunction clear_neighbours = [&](int from, std::vector<int>& out) {
      neighbours_of(from, out);
      const domains::Cell f = cell(from);
      std::erase_if(out, [&](int to) {
        const domains::Cell t = cell(to);
        const domains::Cell beyond{2 * t.x - f.x, 2 * t.y - f.y};
        if (!dock.inside(beyond)) return false;
        const int k = standing[static_cast<std::size_t>(node(beyond))];
        return k == -2 || (k >= 0 && static_cast<std::size_t>(k) != yielder);
      });
    };
    struct Choice {
      std::size_t yielder = 0;
      std::size_t passer = 0;
      YieldCell cell;
      int quality = 0;  // the first of the searches below that found it
    };
    std::optional<Choice> best;
    const auto better = [&](const Choice& c) {
      if (!best) return true;
      const bool idle_c = office_.agent_idle(c.yielder), idle_b = office_.agent_idle(best->yielder);
      if (idle_c != idle_b) return idle_c;
      if (c.quality != best->quality) return c.quality < best->quality;
      if (c.cell.steps() != best->cell.steps()) return c.cell.steps() < best->cell.steps();
      return office_.agent_id(c.yielder) < office_.agent_id(best->yielder);
    };
    for (const Member& y : e.members) {
      if (office_.agent_crashed(y.agent)) continue;
      if (std::find(e.tried.begin(), e.tried.end(), y.agent) != e.tried.end()) continue;
      // The passer: a member with an order, the one nearest to the yielder (ties by name).
      std::optional<std::size_t> passer;
      std::vector<int> route;
      for (const Member& p : e.members) {
        if (p.agent == y.agent || office_.agent_idle(p.agent) || office_.agent_crashed(p.agent)) continue;
        for (int v : route_of(p.agent))
          route.push_back(v);
        const auto d = [&](std::size_t a) {
          const domains::Cell c = office_.agent_cell(a), o = office_.agent_cell(y.agent);
          return std::abs(c.x - o.x) + std::abs(c.y - o.y);
        };
        if (!passer || d(p.agent) < d(*passer) ||
            (d(p.agent) == d(*passer) && office_.agent_id(p.agent) < office_.agent_id(*passer)))
          passer = p.agent;
      }
      if (!passer) continue;
      // Escalation: at level L the yield field is more than L fields from where the yielder stands.
      const int start = node(office_.agent_cell(y.agent));
      std::vector<int> layer{start}, next, buffer;
      std::vector<int> near{start};
      for (int l = 0; l < e.level; ++l) {
        next.clear();
        for (int v : layer) {
          buffer.clear();
          neighbours_of(v, buffer);
          for (int w : buffer) {
            if (std::find(near.begin(), near.end(), w) == near.end()) {
              near.push_back(w);
              next.push_back(w);
            }
          }
        }
        std::swap(layer, next);
      }
      // The yielder leaves its field (someone waits for it), and at level L it goes more than L fields.
      route.insert(route.end(), near.begin(), near.end());
      std::vector<int> blocked;
      for (std::size_t k = 0; k < office_.agent_count(); ++k) {
        if (k != y.agent && k != *passer) blocked.push_back(node(office_.agent_cell(k)));
      }
      // The searches, best first: a clear yield path, then any. A forklift without an order is sent to
      // a field that serves no shelf or truck first: it would leave an access field again at once
      // (clear_access_field), back into the way.
      yielder = y.agent;
      const bool idle = office_.agent_idle(y.agent);
      std::vector<int> off_access = route;
      if (idle) off_access.insert(off_access.end(), access_nodes_.begin(), access_nodes_.end());
      const int passer_node = node(office_.agent_cell(*passer));
      std::optional<YieldCell> cell;
      int quality = 0;
      for (int q = 0; q < 4 && !cell; ++q) {
        if (!idle && q % 2 == 0) continue;
        cell = find_yield_cell(q < 2 ? clear_neighbours : neighbours, start, passer_node,
                               q % 2 == 0 ? off_access : route, blocked);
        quality = q;
      }
      if (!cell) continue;
      Choice c{y.agent, *passer, std::move(*cell), quality};
      if (better(c)) best = std::move(c);
    }
    if (!best) return false;
    e.tried.push_back(best->yielder);
    e.yielder = best->yielder;
    e.passers.clear();
    e.passers.push_back(best->passer);
    for (const Member& m : e.members) {
      if (m.agent != best->yielder && m.agent != best->passer && !office_.agent_crashed(m.agent))
        e.passers.push_back(m.agent);
    }
    e.conversation = "joint#" + std::to_string(++joint_plans_);
    e.attempt_since = now;
    e.agreed = false;
    const JointPlan plan{office_.agent_id(best->passer), office_.agent_id(best->yielder), best->cell};
    Message request;
    request.performative = Performative::request;
    request.sender = plan.passer;
    request.receivers = {plan.yielder};
    request.conversation_id = e.conversation;
    request.reply_with = e.conversation;
    request.reply_by = now + kAttemptSeconds;
    request.content = plan.to_term();
    joint_transport_.send(std::move(request), now);
    return true;
  }

  Episode* episode_of(std::string_view conversation) {
    for (Episode& e : episodes_) {
      if (e.conversation == conversation) return &e;
    }
    return nullptr;
  }

  // The commitment a member of a joint plan holds in its social model:
  // committed(Self, yield(cell(X, Y)), Partner, Conversation) for the yielder (the yield field), and
  // committed(Self, pass(cell(X, Y)), Partner, Conversation) for the others (the field the yielder
  // leaves).
  void commit(Episode& e, std::size_t agent, const JointPlan& plan) {
    const bool yields = office_.agent_id(agent) == plan.yielder;
    const kb::Term what =
        yields ? kb::Term::compound("yield", {cell_term(cell(plan.yield.node))})
               : kb::Term::compound(
                     "pass",
                     {cell_term(cell(plan.yield.path.empty() ? plan.yield.node : plan.yield.path.front()))});
    const kb::Term fact =
        kb::Term::compound("committed", {kb::Term::symbol(office_.agent_id(agent)), what,
                                         kb::Term::symbol(yields ? plan.passer : plan.yielder),
                                         kb::Term::string(e.conversation)});
    if (office_.agent_cooperation_view(agent).social().assert_fact(fact))
      e.commitments.emplace_back(agent, fact);
  }

  // A joint-plan message reached the CC of `agent`. The yielder commits, tells its agent (which makes
  // way) and agrees; the passer, on the agreement, commits, tells its agent (which plans again soon)
  // and informs the other members, which do the same. Messages of a plan given up are ignored.
  void negotiate(std::size_t agent, const Message& m, double now) {
    const std::optional<JointPlan> plan = JointPlan::from_term(m.content);
    if (!plan) return;
    Episode* e = episode_of(m.conversation_id);
    if (e == nullptr) return;
    const std::string& me = office_.agent_id(agent);
    if (m.performative == Performative::request && plan->yielder == me) {
      commit(*e, agent, *plan);
      office_.tell_agent(agent, m.content);
      joint_transport_.send(make_reply(m, Performative::agree, me, m.content), now);
    } else if (m.performative == Performative::agree && plan->passer == me) {
      e->agreed = e->ever_agreed = true;
      commit(*e, agent, *plan);
      office_.tell_agent(agent, m.content);
      if (e->passers.size() > 1) {
        Message inform;
        inform.performative = Performative::inform;
        inform.sender = me;
        for (std::size_t k = 1; k < e->passers.size(); ++k)
          inform.receivers.push_back(office_.agent_id(e->passers[k]));
        inform.conversation_id = e->conversation;
        inform.content = m.content;
        joint_transport_.send(std::move(inform), now);
      }
    } else if (m.performative == Performative::inform && plan->passer != me && plan->yielder != me) {
      commit(*e, agent, *plan);
      office_.tell_agent(agent, m.content);
    }
  }

  domains::OrderOffice& office_;
  FaultyTransport transport_;        // the contract net's: the dock and the forklifts' WIFs
  FaultyTransport joint_transport_;  // the joint plans' negotiation between the forklifts' CCs
  ContractNetManager manager_;
  planner::FloorGeometry geometry_;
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
  double offer_lifetime_;              // the forklifts' CCs' (ContractorPolicy::offer_lifetime)
  std::size_t first_unannounced_ = 0;  // every order before it is announced or has ended
  bool releases_sorted_ = true;        // the orders are released in the order they are listed
  std::vector<domains::Cell> last_cell_;
  std::vector<double> still_since_;
  std::vector<Episode> episodes_;  // deadlocks open
  std::vector<bool> in_episode_;   // per forklift: its agent was told deadlock(open)
  std::vector<int> access_nodes_;  // the fields that serve a shelf or truck
  std::uint64_t deadlocks_ = 0, joint_plans_ = 0, joint_plans_failed_ = 0, resolved_ = 0,
                resolved_without_plan_ = 0, unresolved_ = 0;
};

}  // namespace

domains::OrderAllocationFactory contract_net_allocation(ForksCooperationOptions options) {
  return [options](domains::OrderOffice& office) -> std::unique_ptr<domains::OrderAllocation> {
    return std::make_unique<ContractNetAllocation>(office, options);
  };
}

}  // namespace interrap::domains
