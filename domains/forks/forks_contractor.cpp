#include "domains/forks/forks_contractor.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cooperation/contract_net.h"
#include "cooperation/message.h"
#include "cooperation/transport.h"
#include "cooperation/wait_graph.h"
#include "cooperation/wait_probe.h"

namespace interrap::domains {

using cooperation::CallForProposals;
using cooperation::Contract;
using cooperation::ContractNetContractor;
using cooperation::ContractState;
using cooperation::Delivery;
using cooperation::JointPlan;
using cooperation::MailboxTransport;
using cooperation::Message;
using cooperation::NeighbourFunction;
using cooperation::Performative;
using cooperation::WaitCycle;
using cooperation::WaitForProbes;
using cooperation::YieldCell;

namespace {

// A forklift with an order that has not left its field for kStuckSeconds, with a forklift on the field
// it faces, the one after (KHEPERA robots stop when their sensors see each other) or the next field of
// its route, is blocked: it waits for that forklift and tells it so (the probes' waiting_for). A joint
// plan has kAttemptSeconds to free the finder; a request not agreed is sent again every
// kRequestSeconds (it or the answer may be lost). When every member yielded once, the yield fields are
// looked for further away, up to kMaxEscalation fields. A commitment whose end was not heard (the
// finder's cancel lost) lapses after kCommitmentSeconds.
constexpr double kStuckSeconds = 20.0;
constexpr double kAttemptSeconds = 45.0;
constexpr double kRequestSeconds = 6.0;
constexpr int kMaxEscalation = 3;
constexpr double kCommitmentSeconds = 60.0;
// After kMaxFailedPlans joint plans that did not free it, a finder leaves the deadlock for
// kQuietSeconds.
constexpr int kMaxFailedPlans = 3;
constexpr double kQuietSeconds = 90.0;
// A forklift that waits holds its PBC's goals for this long at most, unless a joint plan is under way.
constexpr double kWaitHoldSeconds = 60.0;
// A forklift that cannot name what is in its way (KHEPERA) asks the fleet who stands there this often.
constexpr double kAskSeconds = 10.0;
// The route a waiting forklift tells with its probes: its next fields, enough for a yield field off it.
constexpr std::size_t kToldRouteFields = 12;
// A forklift that others wait for tells each of them, again this often while they wait, whether it has
// an order (idle(...) or busy(...)): so a waiter knows it is alive. One that a forklift has waited
// for kPresumeSeconds without a word from it is presumed crashed, the paper's robot that lost contact:
// the waiter's routes go round its field from then on, until it is heard from or seen elsewhere.
constexpr double kTellAgainSeconds = 10.0;
constexpr double kPresumeSeconds = 35.0;

kb::Term cell_term(Cell c) {
  return kb::Term::compound("cell", {kb::Term::integer(c.x), kb::Term::integer(c.y)});
}

std::optional<Cell> cell_of(const kb::Term& t) {
  if (!t.is_compound() || t.functor().name() != "cell" || t.arity() != 2 || !t.arguments()[0].is_integer() ||
      !t.arguments()[1].is_integer())
    return std::nullopt;
  return Cell{static_cast<int>(t.arguments()[0].as_integer()),
              static_cast<int>(t.arguments()[1].as_integer())};
}

bool is_compound(const kb::Term& t, std::string_view functor, std::size_t arity) {
  return t.is_compound() && t.functor().name() == functor && t.arity() == arity;
}

// One forklift's CC: its side of the dock's contract net, and the deadlocks it is in, found and
// resolved with the other forklifts' CCs by messages through its WIF.
class ForksContractorLayer final : public ForksCooperationLayer {
 public:
  ForksContractorLayer(AgentContext& context, ForksPlanner& planner, const ForksCooperationOptions& options)
      : context_(context),
        planner_(planner),
        transport_(context.id, [this](const Message& m, double now) { send(m, now); }),
        contractor_(
            context.id, transport_, [this](const CallForProposals& cfp) { return estimate(cfp); },
            options.contractor),
        probes_(context.id, transport_, options.probes),
        width_(context.scenario.width) {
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
    // The fields from which a shelf or truck is served: a forklift without an order is sent off them
    // first when it makes way, or it would come back into the way at once (clear_access_field).
    std::vector<Cell> places;
    for (const Shelf& s : context.scenario.shelves)
      places.push_back(s.cell);
    for (const Truck& t : context.scenario.trucks)
      places.push_back(t.bay);
    for (const Cell& p : places) {
      for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
        const Cell f = step(p, h);
        if (planner_.floor().walkable(f)) access_nodes_.push_back(node(f));
      }
    }
    for (const Forklift& f : context.scenario.forklifts) {
      if (f.id != context.id) fleet_.push_back(f.id);
    }
  }

  void receive(const kb::Term& m) override {
    // acl(...) from the dock, or message(Sender, acl(...)) from another agent; order_done(Id) from the
    // dock when the box arrived.
    if (is_compound(m, "message", 2) && m.arguments()[0].is_symbol() && m.arguments()[1].is_compound() &&
        m.arguments()[1].functor().name() == "acl") {
      heard_.emplace_back(std::string(m.arguments()[0].as_symbol().name()), m.arguments()[1]);
    } else if (m.is_compound() && m.functor().name() == "acl") {
      heard_.emplace_back("dock", m);
    } else if (is_compound(m, "order_done", 1) && m.arguments()[0].is_symbol()) {
      done_.emplace_back(m.arguments()[0].as_symbol().name());
    }
  }

  void after_cycle(double now) override {
    for (const auto& [from, t] : heard_) {
      heard_from_[from] = now;
      std::optional<Message> m = cooperation::message_from_term(t);
      // The WIF says who sent it; a message that claims another sender is not taken.
      if (m && m->sender == from) {
        transport_.post(std::move(*m), now);
      } else {
        ++malformed_;
      }
    }
    heard_.clear();
    others_.clear();
    contractor_.update(now, &others_);
    for (const std::string& id : no_order_)
      contractor_.report_failure(id, "the award came without the order (it could not move any more)", now);
    no_order_.clear();
    for (const std::string& id : done_)
      contractor_.report_done(id, now);
    done_.clear();
    for (const Delivery& d : others_) {
      if (cooperation::is_wait_probe_message(*d)) {
        probes_.handle(*d, now);
      } else {
        cooperate(*d, now);
      }
    }
    watch_the_way(now);
    probes_.step(now);
    for (const WaitCycle& c : probes_.take_cycles())
      cycle_found(c, now);
    tell_idle(now);
    // The forklift it waits for has no order (it said so): a deadlock of two, which this one resolves,
    // again after a quiet time if the joint plans did not work.
    if (idle_blocker_ && probes_.waits_for() != idle_blocker_->name) idle_blocker_.reset();
    if (idle_blocker_ && !episode_.open && planner_.has_order())
      open_episode({me_as_member(), *idle_blocker_}, now);
    follow_episode(now);
    lapse_commitments(now);
    hold(now);
    yielding_ = yielding();
  }

  bool order_given_up(std::string_view order, std::string_view reason, double now) override {
    return contractor_.report_failure(order, reason, now);
  }

  std::vector<std::pair<std::string, double>> counters() const override {
    const cooperation::ContractorCounters& c = contractor_.counters();
    const cooperation::ProbeCounters& p = probes_.counters();
    return {{"cc_bids", static_cast<double>(c.proposals)},
            {"cc_refusals", static_cast<double>(c.refusals)},
            {"cc_anomalies", static_cast<double>(c.anomalies + malformed_)},
            {"probes", static_cast<double>(p.probes_sent + p.probes_forwarded)},
            {"deadlocks", static_cast<double>(deadlocks_)},
            {"joint_plans", static_cast<double>(joint_plans_)},
            {"joint_plans_refused", static_cast<double>(refused_)},
            {"joint_plans_failed", static_cast<double>(failed_)},
            {"paths.cooperative_planning", static_cast<double>(resolved_)},
            {"deadlocks_given_up", static_cast<double>(given_up_)},
            {"forklifts_presumed_crashed_by_forklifts", static_cast<double>(presumed_crashed_)}};
  }

 private:
  // --- The way ahead --------------------------------------------------------------------------------

  // Whom the forklift waits for now, from its own perception: with an order, no nearer to its next
  // place for kStuckSeconds (on the same field, or dodging back and forth), the forklift on the field it
  // faces, then the one after, then the next fields of its route (a forklift it sees there by name, or
  // one that answered its question who stands there).
  void watch_the_way(double now) {
    const std::optional<Cell> me = planner_.my_field();
    if (!me) return;
    if (!(*me == field_)) {
      // The fields it stood on lately: a forklift that dodges back and forth holds them all.
      recent_fields_.push_back(*me);
      if (recent_fields_.size() > 3) recent_fields_.erase(recent_fields_.begin());
    }
    field_ = *me;
    if (!names_forklifts_ && !planner_.forklifts_seen().empty()) names_forklifts_ = true;
    const bool busy = planner_.has_order(), loaded = planner_.carrying();
    if (!busy || busy != had_order_ || loaded != loaded_) {
      // A new leg (an order, its box grasped): its progress starts now.
      had_order_ = busy;
      loaded_ = loaded;
      best_left_ = std::numeric_limits<std::size_t>::max();
      progress_at_ = now;
      route_at_ = -1.0;
    }
    if (busy && now - route_at_ >= 1.0) {
      route_ = planner_.order_route();
      route_at_ = now;
      // Reaching the field that serves its place (no route left) is progress once: it takes or puts
      // the box there. Coming back to it again and again (two forklifts dodging each other in step in
      // front of their shelves) is not, or the dodge would go on for ever unseen.
      if (route_.size() < best_left_) {
        best_left_ = route_.size();
        progress_at_ = now;
      }
    }
    std::optional<std::string> blocker;
    if (busy && now - progress_at_ >= kStuckSeconds) {
      std::vector<kb::Term> told;
      for (std::size_t k = 0; k < route_.size() && k < kToldRouteFields; ++k)
        told.push_back(cell_term(route_[k]));
      probes_.set_note(kb::Term::compound(
          "note", {cell_term(*me), kb::Term::compound(kb::Symbol::intern("route"), told)}));
      const std::vector<Cell> way = fields_in_the_way(*me);
      std::optional<std::string> seen;
      int best = -1;
      for (const auto& [id, c] : planner_.forklifts_seen()) {
        for (std::size_t k = 0; k < way.size(); ++k) {
          if (c == way[k] && (best < 0 || static_cast<int>(k) < best)) {
            best = static_cast<int>(k);
            seen = id;
          }
        }
      }
      if (!seen && !names_forklifts_) {
        // A forklift that cannot name the forklifts it sees (a KHEPERA robot's sensors see a robot, not
        // which) asks the fleet who stands in its way; who stands there says so (in_the_way). One that
        // sees forklifts by name (agent_at) knows those fields are free of any it could wait for.
        int nearest = -1;
        for (const Answer& a : answers_) {
          if (now - a.at > 2.0 * kAskSeconds) continue;
          for (std::size_t k = 0; k < way.size(); ++k) {
            if (a.cell == way[k] && (nearest < 0 || static_cast<int>(k) < nearest)) {
              nearest = static_cast<int>(k);
              seen = a.name;
            }
          }
        }
        if (now - asked_at_ >= kAskSeconds) {
          asked_at_ = now;
          std::vector<kb::Term> fields;
          for (const Cell& c : way)
            fields.push_back(cell_term(c));
          Message ask;
          ask.performative = Performative::inform;
          ask.sender = context_.id;
          ask.receivers = fleet_;
          ask.conversation_id = "way:" + context_.id;
          ask.content = kb::Term::compound(
              "blocked_at",
              {kb::Term::symbol(context_.id), kb::Term::compound(kb::Symbol::intern("path"), fields)});
          transport_.send(std::move(ask), now);
        }
      }
      // The wait holds until the forklift gets on, or nobody has been seen in its way for 2 kAskSeconds:
      // perception flickers (a KHEPERA robot's sensors, a forklift seen at the edge of the range).
      if (seen) {
        blocker_ = seen;
        confirmed_at_ = now;
      } else if (blocker_ && now - confirmed_at_ > 2.0 * kAskSeconds) {
        blocker_.reset();
      }
      blocker = blocker_;
    } else {
      blocker_.reset();
    }
    if (!blocker) probes_.set_note(std::nullopt);
    probes_.wait_for(blocker, now);
    presume(blocker, now);
  }

  // A forklift waited for since `waited_since_` that has said nothing since is presumed crashed; one
  // presumed crashed that is heard from, or seen on another field, is not any more. The presumptions
  // are presumed_crashed(F, cell(X, Y)) in the social model, and the PBC's routes go round them.
  void presume(const std::optional<std::string>& blocker, double now) {
    if (blocker != waited_for_) {
      waited_for_ = blocker;
      waited_since_ = now;
    }
    const bool due = waited_for_ && now - waited_since_ >= kPresumeSeconds &&
                     std::none_of(presumed_.begin(), presumed_.end(),
                                  [&](const Presumed& p) { return p.name == *waited_for_; });
    if (presumed_.empty() && !due) return;  // the usual cycle: nothing to look at
    const std::vector<std::pair<std::string, Cell>> seen = planner_.forklifts_seen();
    const auto seen_at = [&seen](const std::string& name) {
      std::optional<Cell> at;
      for (const auto& s : seen)
        if (s.first == name) at = s.second;
      return at;
    };
    bool changed = std::erase_if(presumed_, [&](const Presumed& p) {
                     const auto heard = heard_from_.find(p.name);
                     const std::optional<Cell> at = seen_at(p.name);
                     const bool alive =
                         (heard != heard_from_.end() && heard->second > p.since) || (at && !(*at == p.cell));
                     if (alive) social().retract_fact(p.fact);
                     return alive;
                   }) > 0;
    if (due) {
      const auto heard = heard_from_.find(*waited_for_);
      std::optional<Cell> at = seen_at(*waited_for_);
      for (const Answer& a : answers_)
        if (!at && a.name == *waited_for_) at = a.cell;
      if ((heard == heard_from_.end() || heard->second < waited_since_) && at) {
        Presumed p{*waited_for_, *at, now,
                   kb::Term::compound("presumed_crashed", {kb::Term::symbol(*waited_for_), cell_term(*at)})};
        social().assert_fact(p.fact);
        presumed_.push_back(std::move(p));
        ++presumed_crashed_;
        changed = true;
      }
    }
    if (changed) {
      std::vector<Cell> fields;
      for (const Presumed& p : presumed_)
        fields.push_back(p.cell);
      planner_.presume_crashed(std::move(fields));
    }
  }

  // The fields a forklift on `me` is blocked by: the one it faces and the one after, the next two of
  // its route.
  std::vector<Cell> fields_in_the_way(Cell me) const {
    std::vector<Cell> way;
    const std::optional<Heading> h = planner_.my_heading();
    if (h) {
      way.push_back(step(me, *h));
      way.push_back(step(way.back(), *h));
    }
    for (std::size_t k = 0; k < route_.size() && k < 2; ++k)
      way.push_back(route_[k]);
    return way;
  }

  // A forklift without an order that others wait for tells each of them so, once: the waiter asks it to
  // make way.
  void tell_idle(double now) {
    const std::vector<std::string> waiters = probes_.waited_by();
    const bool idle = !planner_.has_order();
    std::erase_if(told_idle_, [&](const Told& t) {
      return std::find(waiters.begin(), waiters.end(), t.waiter) == waiters.end() || t.idle != idle ||
             now - t.at >= kTellAgainSeconds;
    });
    const std::optional<Cell> me = planner_.my_field();
    if (!me) return;
    for (const std::string& w : waiters) {
      if (std::any_of(told_idle_.begin(), told_idle_.end(), [&](const Told& t) { return t.waiter == w; }))
        continue;
      told_idle_.push_back({w, idle, now});
      Message m;
      m.performative = Performative::inform;
      m.sender = context_.id;
      m.receivers = {w};
      m.conversation_id = "waits:" + w;
      m.content = kb::Term::compound(idle ? "idle" : "busy", {kb::Term::symbol(context_.id), cell_term(*me)});
      transport_.send(std::move(m), now);
    }
  }

  // --- Deadlocks: joint plans (section 3, the cooperative planning path) -----------------------------

  struct Member {
    std::string name;
    Cell cell;
    bool busy = true;        // it has an order (every forklift that waits has)
    std::vector<int> route;  // the fields it told it still drives, as nodes
  };

  // A deadlock this forklift found: the cycle its probe went round, or its wait for a forklift without
  // an order. It proposes joint plans, one at a time, until it is free.
  struct Episode {
    std::vector<Member> members;  // the finder first
    double since = 0.0;           // when it was found
    std::string conversation;     // the plan out, if any
    JointPlan plan;
    double attempt_since = 0.0, requested_at = 0.0;
    bool agreed = false, ever_agreed = false;
    std::vector<std::string> tried;                // yielders tried at this level
    std::vector<int> refused;                      // yield fields a yielder found occupied
    std::vector<std::string> committed_elsewhere;  // members that make way in another joint plan
    int level = 0;
    int failures = 0;  // plans that did not free the finder in their time
    bool open = false;
  };

  int node(Cell c) const { return c.y * width_ + c.x; }
  Cell cell(int n) const { return {n % width_, n / width_}; }

  void neighbours_of(int from, std::vector<int>& out) const {
    for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
      const Cell c = step(cell(from), h);
      if (planner_.floor().walkable(c)) out.push_back(node(c));
    }
  }

  Member me_as_member() const {
    Member m{context_.id, field_, planner_.has_order(), {}};
    for (const Cell& c : route_)
      m.route.push_back(node(c));
    return m;
  }

  void cycle_found(const WaitCycle& c, double now) {
    std::vector<Member> members{me_as_member()};
    for (std::size_t k = 1; k < c.cycle.size(); ++k) {
      const kb::Term& note = k < c.notes.size() ? c.notes[k] : kb::Term::symbol("none");
      if (!is_compound(note, "note", 2))
        return;  // a member that said nothing of itself: wait for the next probe
      const std::optional<Cell> at = cell_of(note.arguments()[0]);
      if (!at || !note.arguments()[1].is_compound()) return;
      Member m{c.cycle[k], *at, true, {}};
      for (const kb::Term& f : note.arguments()[1].arguments()) {
        if (const std::optional<Cell> fc = cell_of(f)) m.route.push_back(node(*fc));
      }
      members.push_back(std::move(m));
    }
    open_episode(std::move(members), now);
  }

  void open_episode(std::vector<Member> members, double now) {
    if (now < quiet_until_) return;
    if (episode_.open) {
      // A deadlock found again while it is worked on: what the members said is newer.
      for (Member& m : members) {
        for (Member& k : episode_.members) {
          if (k.name == m.name) k = m;
        }
        if (std::none_of(episode_.members.begin(), episode_.members.end(),
                         [&](const Member& k) { return k.name == m.name; }))
          episode_.members.push_back(std::move(m));
      }
      return;
    }
    episode_ = Episode{};
    episode_.members = std::move(members);
    episode_.since = now;
    episode_.open = true;
    ++deadlocks_;
    propose(now);
  }

  // The next joint plan of the episode: the member (not yet tried at this level) with the nearest yield
  // field off the routes of all the others makes way, a forklift without an order before one with, a
  // clear yield path before one that is not; ties by name. The yield field is chosen from what this
  // agent believes: its map, where the members said they are, the forklifts it sees.
  void propose(double now) {
    for (int round = 0; round <= kMaxEscalation + 1; ++round) {
      if (try_plan(now)) return;
      if (episode_.tried.empty() && episode_.level == 0) break;  // nobody can yield: wait for the floor
      episode_.tried.clear();
      episode_.level = episode_.level >= kMaxEscalation ? 0 : episode_.level + 1;
    }
    episode_.conversation.clear();
    episode_.attempt_since = now;  // look again after kAttemptSeconds
  }

  bool try_plan(double now) {
    Episode& e = episode_;
    const NeighbourFunction neighbours = [this](int from, std::vector<int>& out) {
      neighbours_of(from, out);
    };
    // Who stands where, as this agent believes: the members where they said they are, the forklifts it
    // sees where it sees them, those that answered its question where they said (-1 nobody, -2 more
    // than one, else the index into `who`).
    std::vector<std::pair<std::string, int>> who;
    for (const Member& m : e.members)
      who.emplace_back(m.name, node(m.cell));
    for (const auto& [seen, c] : planner_.forklifts_seen()) {
      const std::string& id = seen;  // a lambda may not capture a structured binding before C++20's clang 16
      if (std::none_of(who.begin(), who.end(), [&](const auto& w) { return w.first == id; }))
        who.emplace_back(id, node(c));
    }
    for (const Answer& a : answers_) {
      if (now - a.at <= 2.0 * kAskSeconds &&
          std::none_of(who.begin(), who.end(), [&](const auto& w) { return w.first == a.name; }))
        who.emplace_back(a.name, node(a.cell));
    }
    const int size = width_ * context_.scenario.height;
    std::vector<int> standing(static_cast<std::size_t>(size), -1);
    for (std::size_t k = 0; k < who.size(); ++k) {
      if (who[k].second < 0 || who[k].second >= size) continue;
      int& on = standing[static_cast<std::size_t>(who[k].second)];
      on = on == -1 ? static_cast<int>(k) : -2;
    }
    std::size_t yielder_index = 0;
    // A yield path is clear when no step of it drives up to another forklift: the field beyond each
    // field it enters, in the direction it enters it, is free. A KHEPERA robot's sensors see a robot
    // there, and its move fails (walk_ahead), so such a yield field may never be reached.
    const NeighbourFunction clear_neighbours = [&](int from, std::vector<int>& out) {
      neighbours_of(from, out);
      const Cell f = cell(from);
      std::erase_if(out, [&](int to) {
        const Cell t = cell(to);
        const Cell beyond{2 * t.x - f.x, 2 * t.y - f.y};
        if (!context_.scenario.inside(beyond)) return false;
        const int k = standing[static_cast<std::size_t>(node(beyond))];
        return k == -2 || (k >= 0 && static_cast<std::size_t>(k) != yielder_index);
      });
    };
    struct Choice {
      std::size_t yielder = 0, passer = 0;
      YieldCell cell;
      int quality = 0;
    };
    std::optional<Choice> best;
    const auto better = [&](const Choice& c) {
      if (!best) return true;
      const bool idle_c = !e.members[c.yielder].busy, idle_b = !e.members[best->yielder].busy;
      if (idle_c != idle_b) return idle_c;
      if (c.quality != best->quality) return c.quality < best->quality;
      if (c.cell.steps() != best->cell.steps()) return c.cell.steps() < best->cell.steps();
      return e.members[c.yielder].name < e.members[best->yielder].name;
    };
    for (std::size_t y = 0; y < e.members.size(); ++y) {
      const Member& yielder = e.members[y];
      if (std::find(e.tried.begin(), e.tried.end(), yielder.name) != e.tried.end() ||
          std::find(e.committed_elsewhere.begin(), e.committed_elsewhere.end(), yielder.name) !=
              e.committed_elsewhere.end())
        continue;
      // The passer: a member with an order, the one nearest to the yielder (ties by name).
      std::optional<std::size_t> passer;
      std::vector<int> route;
      const auto d = [&](std::size_t a) {
        return std::abs(e.members[a].cell.x - yielder.cell.x) +
               std::abs(e.members[a].cell.y - yielder.cell.y);
      };
      for (std::size_t p = 0; p < e.members.size(); ++p) {
        if (p == y || !e.members[p].busy) continue;
        route.insert(route.end(), e.members[p].route.begin(), e.members[p].route.end());
        if (!passer || d(p) < d(*passer) ||
            (d(p) == d(*passer) && e.members[p].name < e.members[*passer].name))
          passer = p;
      }
      if (!passer) continue;
      // Escalation: at level L the yield field is more than L fields from where the yielder stands.
      const int start = node(yielder.cell);
      std::vector<int> layer{start}, next, buffer, near{start};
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
      route.insert(route.end(), near.begin(), near.end());
      std::vector<int> blocked = e.refused;
      // This agent as the passer may be on any of the fields it stood on lately: the yield path keeps
      // off them.
      if (e.members[*passer].name == context_.id) {
        for (const Cell& c : recent_fields_)
          blocked.push_back(node(c));
      }
      for (std::size_t k = 0; k < who.size(); ++k) {
        if (who[k].first != yielder.name && who[k].first != e.members[*passer].name)
          blocked.push_back(who[k].second);
      }
      yielder_index = y;
      const bool idle = !yielder.busy;
      std::vector<int> off_access = route;
      if (idle) off_access.insert(off_access.end(), access_nodes_.begin(), access_nodes_.end());
      const int passer_node = node(e.members[*passer].cell);
      std::optional<YieldCell> found;
      int quality = 0;
      for (int q = 0; q < 4 && !found; ++q) {
        if (!idle && q % 2 == 0) continue;
        found = cooperation::find_yield_cell(q < 2 ? clear_neighbours : neighbours, start, passer_node,
                                             q % 2 == 0 ? off_access : route, blocked);
        quality = q;
      }
      if (!found) continue;
      Choice c{y, *passer, std::move(*found), quality};
      if (better(c)) best = std::move(c);
    }
    if (!best) return false;
    e.tried.push_back(e.members[best->yielder].name);
    e.plan = JointPlan{e.members[best->passer].name, e.members[best->yielder].name, best->cell};
    e.conversation = "joint:" + context_.id + "#" + std::to_string(++joint_plans_);
    e.attempt_since = now;
    e.agreed = false;
    request(now);
    return true;
  }

  // The request to the yielder, or, when the finder yields itself, its own commitment.
  void request(double now) {
    Episode& e = episode_;
    e.requested_at = now;
    if (e.plan.yielder == context_.id) {
      if (const std::optional<kb::Term> why = refusal(e.plan, e.conversation)) {
        refused(*why, now);
      } else {
        commit_yield(e.plan, e.conversation, now);
        agreed(now);
      }
      return;
    }
    Message m;
    m.performative = Performative::request;
    m.sender = context_.id;
    m.receivers = {e.plan.yielder};
    m.conversation_id = e.conversation;
    m.reply_with = e.conversation;
    m.reply_by = now + kAttemptSeconds;
    m.content = e.plan.to_term();
    transport_.send(std::move(m), now);
  }

  // The yielder refused the plan out, saying why: the next plan. Occupied: that field is out for this
  // episode; committed to another joint plan: that member is, until the next plan after
  // kAttemptSeconds.
  void refused(const kb::Term& why, double now) {
    Episode& e = episode_;
    ++refused_;
    if (is_compound(why, "occupied", 1)) {
      if (const std::optional<Cell> taken = cell_of(why.arguments()[0])) e.refused.push_back(node(*taken));
    } else {
      e.committed_elsewhere.push_back(e.plan.yielder);
    }
    e.conversation.clear();
    propose(now);
  }

  // The yielder agreed: the passers commit, this agent as one of them directly, the others told.
  void agreed(double now) {
    Episode& e = episode_;
    if (e.agreed) return;
    e.agreed = e.ever_agreed = true;
    Message inform;
    inform.performative = Performative::inform;
    inform.sender = context_.id;
    inform.conversation_id = e.conversation;
    inform.content = e.plan.to_term();
    for (const Member& m : e.members) {
      if (m.name == e.plan.yielder) continue;
      if (m.name == context_.id) {
        commit_pass(e.plan, e.conversation, now);
      } else {
        inform.receivers.push_back(m.name);
      }
    }
    if (!inform.receivers.empty()) transport_.send(std::move(inform), now);
  }

  // The plan out is over (the episode ended, or the next plan replaces it): the members hear so and
  // retract their commitments.
  void end_plan(double now) {
    Episode& e = episode_;
    if (e.conversation.empty()) return;
    Message cancel;
    cancel.performative = Performative::cancel;
    cancel.sender = context_.id;
    cancel.conversation_id = e.conversation;
    cancel.content = e.plan.to_term();
    for (const Member& m : e.members) {
      if (m.name != context_.id) cancel.receivers.push_back(m.name);
    }
    if (!cancel.receivers.empty()) transport_.send(std::move(cancel), now);
    retract(e.conversation);
    e.conversation.clear();
    e.agreed = false;
  }

  // The finder follows its episode from its own perception: resolved when it came nearer to its next
  // place or nothing stands in its way any more; given up when it lost its order; the plan out
  // replaced by the next when it has not freed the finder in kAttemptSeconds.
  void follow_episode(double now) {
    Episode& e = episode_;
    if (!e.open) return;
    if (progress_at_ > e.since || !probes_.waits_for()) {
      if (e.ever_agreed) ++resolved_;
      end_plan(now);
      e.open = false;
      return;
    }
    if (!planner_.has_order()) {
      ++given_up_;
      end_plan(now);
      e.open = false;
      return;
    }
    if (now - e.attempt_since > kAttemptSeconds) {
      if (!e.conversation.empty()) {
        ++failed_;
        if (++e.failures >= kMaxFailedPlans) {
          // Joint plans do not free it: what holds it up is not what it believes. It stops working on
          // the deadlock for kQuietSeconds, its goals no longer held, so its own plans may find a way
          // or give the order up for another forklift to do.
          ++given_up_;
          end_plan(now);
          e.open = false;
          quiet_until_ = now + kQuietSeconds;
          return;
        }
      }
      end_plan(now);
      e.committed_elsewhere.clear();
      propose(now);
    } else if (!e.conversation.empty() && !e.agreed && now - e.requested_at >= kRequestSeconds) {
      request(now);  // the request or its answer was lost
    }
  }

  // A joint-plan message from another forklift's CC.
  void cooperate(const Message& m, double now) {
    const kb::Term& c = m.content;
    if (m.performative == Performative::inform && is_compound(c, "idle", 2) && c.arguments()[0].is_symbol()) {
      // The forklift this one waits for has no order: a deadlock of two, which this one resolves.
      const std::string other(c.arguments()[0].as_symbol().name());
      const std::optional<Cell> at = cell_of(c.arguments()[1]);
      if (at && probes_.waits_for() == other) idle_blocker_ = Member{other, *at, false, {}};
      return;
    }
    if (m.performative == Performative::inform && is_compound(c, "blocked_at", 2)) {
      // Someone asks who stands where it is blocked: this one, if it believes it stands there.
      const std::optional<Cell> me = planner_.my_field();
      if (!me || !c.arguments()[0].is_symbol() || !c.arguments()[1].is_compound()) return;
      for (const kb::Term& f : c.arguments()[1].arguments()) {
        if (cell_of(f) == me) {
          transport_.send(make_reply(m, Performative::inform, context_.id,
                                     kb::Term::compound("in_the_way", {kb::Term::symbol(context_.id), f})),
                          now);
          return;
        }
      }
      return;
    }
    if (m.performative == Performative::inform && is_compound(c, "in_the_way", 2) &&
        c.arguments()[0].is_symbol()) {
      // Who stands where, as it said: the blocker, and a field the yield paths keep clear of.
      const std::optional<Cell> at = cell_of(c.arguments()[1]);
      if (!at) return;
      const std::string who(c.arguments()[0].as_symbol().name());
      std::erase_if(answers_, [&](const Answer& a) { return a.name == who; });
      answers_.push_back({who, *at, now});
      return;
    }
    if (m.performative == Performative::refuse && is_compound(c, "joint_plan_refused", 2)) {
      Episode& e = episode_;
      if (!e.open || m.conversation_id != e.conversation) return;
      refused(c.arguments()[1], now);
      return;
    }
    const std::optional<JointPlan> plan = JointPlan::from_term(c);
    if (!plan) return;
    if (m.performative == Performative::request && plan->yielder == context_.id) {
      if (std::optional<kb::Term> why = refusal(*plan, m.conversation_id)) {
        transport_.send(make_reply(m, Performative::refuse, context_.id,
                                   kb::Term::compound("joint_plan_refused", {c, *why})),
                        now);
        return;
      }
      commit_yield(*plan, m.conversation_id, now);
      transport_.send(make_reply(m, Performative::agree, context_.id, c), now);
    } else if (m.performative == Performative::agree && episode_.open &&
               m.conversation_id == episode_.conversation) {
      agreed(now);
    } else if (m.performative == Performative::inform) {
      commit_pass(*plan, m.conversation_id, now);
    } else if (m.performative == Performative::cancel) {
      retract(m.conversation_id);
    }
  }

  // Why this forklift does not make way as asked, from what it believes, or nothing: it is committed to
  // make way in another joint plan, or it sees a forklift on the yield field or the path to it.
  std::optional<kb::Term> refusal(const JointPlan& plan, const std::string& conversation) const {
    for (const Commitment& k : commitments_) {
      if (k.conversation != conversation && k.yields) return k.fact;
    }
    for (const auto& [id, c] : planner_.forklifts_seen()) {
      for (std::size_t s = 1; s < plan.yield.path.size(); ++s) {
        if (node(c) == plan.yield.path[s]) return kb::Term::compound("occupied", {cell_term(c)});
      }
    }
    return std::nullopt;
  }

  // --- Commitments: the social model -----------------------------------------------------------------
  //
  // committed(Me, yield(cell(X, Y)), Passer, Conversation) for the yielder (the yield field), and
  // committed(Me, pass(cell(X, Y)), Yielder, Conversation) for the others (the field the yielder
  // leaves), until the finder ends the plan or the commitment lapses.
  struct Commitment {
    kb::Term fact;
    std::string conversation;
    double until = 0.0;
    bool yields = false;
  };

  void commit_yield(const JointPlan& plan, const std::string& conversation, double now) {
    if (holds(conversation)) return;  // a request again: its answer was lost
    retract_yields();
    const kb::Term fact =
        kb::Term::compound("committed", {kb::Term::symbol(context_.id),
                                         kb::Term::compound("yield", {cell_term(cell(plan.yield.node))}),
                                         kb::Term::symbol(plan.passer), kb::Term::string(conversation)});
    social().assert_fact(fact);
    commitments_.push_back({fact, conversation, now + kCommitmentSeconds, true});
    planner_.make_way(cell(plan.yield.node));
  }

  void commit_pass(const JointPlan& plan, const std::string& conversation, double now) {
    if (holds(conversation)) return;
    const int left = plan.yield.path.empty() ? plan.yield.node : plan.yield.path.front();
    const kb::Term fact = kb::Term::compound(
        "committed", {kb::Term::symbol(context_.id), kb::Term::compound("pass", {cell_term(cell(left))}),
                      kb::Term::symbol(plan.yielder), kb::Term::string(conversation)});
    social().assert_fact(fact);
    commitments_.push_back({fact, conversation, now + kCommitmentSeconds, false});
    planner_.passed_by(plan.yield.path.size());
  }

  bool holds(const std::string& conversation) const {
    return std::any_of(commitments_.begin(), commitments_.end(),
                       [&](const Commitment& k) { return k.conversation == conversation; });
  }

  void retract(const std::string& conversation) {
    std::erase_if(commitments_, [&](const Commitment& k) {
      if (k.conversation != conversation) return false;
      social().retract_fact(k.fact);
      return true;
    });
  }

  void retract_yields() {
    std::erase_if(commitments_, [&](const Commitment& k) {
      if (!k.yields) return false;
      social().retract_fact(k.fact);
      return true;
    });
  }

  void lapse_commitments(double now) {
    std::erase_if(commitments_, [&](const Commitment& k) {
      if (now < k.until) return false;
      social().retract_fact(k.fact);
      return true;
    });
  }

  // The PBC holds its goals while the agent is in a deadlock as it knows it: it found one, it is
  // committed to a joint plan, or it waits for a forklift in its way (for kWaitHoldSeconds at most:
  // what it waits for may have crashed, and then its own plans must find a way round or give up).
  void hold(double now) {
    const bool held = episode_.open || !commitments_.empty() ||
                      (probes_.waits_for() && now - progress_at_ < kStuckSeconds + kWaitHoldSeconds);
    if (held == held_) return;
    held_ = held;
    planner_.hold_goals(held);
  }

  kb::FactBase& social() { return context_.blackboard.cooperation_view().social(); }

  // --- The contract net ------------------------------------------------------------------------------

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
  WaitForProbes probes_;
  int width_;
  std::vector<int> access_nodes_;                        // the fields that serve a shelf or truck
  std::vector<std::string> fleet_;                       // the other forklifts of the dock
  std::vector<std::pair<std::string, kb::Term>> heard_;  // (sender, acl) messages of this cycle
  std::vector<Delivery> others_;                         // messages of other protocols than the contract net
  std::vector<std::string> no_order_;                    // awards that came without their order
  std::vector<std::string> done_;                        // orders whose box arrived
  std::uint64_t malformed_ = 0;  // acl terms that were no message, or claimed another sender
  bool yielding_ = false;        // committed to make way when the last cycle ended
  // The way ahead.
  Cell field_{-1, -1};
  std::vector<Cell> recent_fields_;  // the last three fields it stood on, the present one last
  bool had_order_ = false, loaded_ = false;
  std::size_t best_left_ = 0;  // the fewest fields its route had left on this leg
  double progress_at_ = 0.0;   // when it had
  std::vector<Cell> route_;
  double route_at_ = -1.0;
  double asked_at_ = -1e9;
  bool names_forklifts_ = false;        // it has seen a forklift by name (agent_at)
  std::optional<std::string> blocker_;  // whom it waits for
  double confirmed_at_ = 0.0;           // when it last saw or heard that one was in its way
  // The answers to its question who stands in its way: who said it stands where, and when.
  struct Answer {
    std::string name;
    Cell cell;
    double at = 0.0;
  };
  std::vector<Answer> answers_;
  // The waiters it told whether it has an order: whom, what, when.
  struct Told {
    std::string waiter;
    bool idle = false;
    double at = 0.0;
  };
  std::vector<Told> told_idle_;
  // Forklifts presumed crashed (presume): whom, on which field, since when, the social model's fact.
  struct Presumed {
    std::string name;
    Cell cell;
    double since = 0.0;
    kb::Term fact;
  };
  std::vector<Presumed> presumed_;
  std::map<std::string, double> heard_from_;  // when each forklift's last message arrived
  std::optional<std::string> waited_for_;     // whom it has waited for since waited_since_
  double waited_since_ = 0.0;
  std::uint64_t presumed_crashed_ = 0;
  // Deadlocks and joint plans.
  std::optional<Member> idle_blocker_;  // the forklift it waits for, which said it has no order
  Episode episode_;
  double quiet_until_ = -1.0;  // no deadlock is worked on before (after joint plans that did not work)
  std::vector<Commitment> commitments_;
  bool held_ = false;
  std::uint64_t deadlocks_ = 0, joint_plans_ = 0, refused_ = 0, failed_ = 0, resolved_ = 0, given_up_ = 0;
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
