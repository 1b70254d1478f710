#pragma once
// Task allocation by the contract net protocol (R. G. Smith, "The Contract Net Protocol: High-Level
// Communication and Control in a Distributed Problem Solver", IEEE Trans. Computers C-29(12), 1980),
// with the time-outs of the paper's outlook (section 6): every phase has a deadline, so a lost message
// or a crashed contractor costs time, never a task.
//
// A ContractNetManager (the announcer) announces tasks; one ContractNetContractor
// per agent bids on them. Both are driven the same way, over any Transport:
//
//   manager.update(now);                     // = receive + handle each message + step(now)
//   for (auto& c : contractors) c.update(now);
//
// Each round of a task is one conversation (`<task>#<round>`). The contents, all ground kb terms, with
// Id the task id as a string:
//
//   cfp               task(Id, Content)          reply-by: the end of the bidding
//   propose           Cost                       a finite number, lower is better
//   refuse            refused(Id)
//   accept-proposal   award(Id, Content)         reply-by: the completion deadline
//   reject-proposal   rejected(Id, Why)          Why: not_cheapest, late or cancelled
//   inform-done       done(Id)                   retransmitted until acknowledged
//   failure           failed(Id, "reason")       retransmitted until acknowledged
//   cancel            cancelled(Id, "reason")
//   inform            acknowledged(Id)           the manager's receipt of inform-done or failure
//   inform            working(Id)                the contractor still works on it (a lease renewal)
//   inform            extended(Id)               reply-by: the completion deadline, moved on
//
// The renewal is this toolkit's addition to the protocol: a contract's deadline bounds how long a silent
// (crashed) contractor holds a task, and a task may take longer than that. A contractor with
// ContractorPolicy::renew_interval set says working(Id) that often while it holds the contract; the
// manager moves the deadline to completion_timeout after the renewal and says so. A crashed contractor
// says nothing, and loses the task completion_timeout after its last renewal.
//
// docs/cooperation.md has the state machines as tables. Every task ends in exactly one of done or
// failed (with a reason); history() records the way there.
//
// A bid is a bare number, not proposal(Id, Cost): the conversation already names the task, and for a
// fleet of 1,000 each order would make 1,000 new compound terms to intern (a third of the allocation
// time, measured in bench/coop).

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "cooperation/message.h"
#include "cooperation/transport.h"
#include "kb/term.h"

namespace interrap::cooperation {

/// Something a peer sent that the protocol does not allow at that point (an accept-proposal for an
/// unknown conversation, inform-done from an agent that holds no contract, a second inform-done...). It
/// is ignored and recorded here; it never changes a task's state.
struct ProtocolAnomaly {
  double time = 0.0;
  std::string from;  ///< the sender
  Performative performative = Performative::inform;
  std::string conversation_id;
  std::string what;  ///< what was wrong, as a sentence fragment

  /// `t=12.5 from c3 inform-done "o1#2": second inform-done for the task`
  std::string format() const;
};

// ---------------------------------------------------------------------------------------------------
// The manager

/// Where a task is in its life. done and failed are final.
enum class TaskState : std::uint8_t {
  announced,  ///< a cfp is out; proposals are collected until reply_by
  waiting,    ///< the last round had no proposal; the next is announced at next_announcement
  awarded,    ///< one contractor holds the contract until completion_deadline
  done,
  failed,
};
std::string_view to_string(TaskState state);

/// The manager's rules where the protocol leaves a choice. Times are simulated seconds.
struct ManagerPolicy {
  double bidding_time = 1.0;         ///< cfp reply_by = announcement time + bidding_time
  double completion_timeout = 60.0;  ///< default time from award to the report; announce() can override it
  double reannounce_delay = 1.0;     ///< wait after a round without proposals before the next
  int max_rounds_without_proposals = 3;  ///< consecutive empty rounds (since the last award) before failing
  int max_awards = 3;  ///< contracts per task (each ended by failure or silence) before failing
  bool reannounce_on_failure = true;    ///< after a failure report: announce again (true) or fail the task
  bool close_when_all_answered = true;  ///< award as soon as every invited contractor answered
  bool exclude_previous_contractors = true;  ///< a contractor that failed or fell silent is not invited again
  bool accept_late_done = true;  ///< inform-done from an earlier contractor of the task still completes it
  bool record_bids = true;       ///< proposal and refusal events in the history (off for fleets of thousands)
  /// Events kept in history() and anomalies() each, the oldest dropped first (counted in
  /// ManagerCounters::history_dropped), so a manager that runs for days stays bounded; 0 keeps all.
  std::size_t history_limit = kDefaultHistoryLimit;
  static constexpr std::size_t kDefaultHistoryLimit = 1024;
  /// A task done or failed this long ago is forgotten: its record leaves tasks(), task() no longer
  /// finds it, and a late message for one of its rounds is an anomaly (unknown conversation). Tasks
  /// are forgotten oldest first, so one that stays open keeps the later ones until it ends. A manager
  /// that runs for days stays bounded; 0 keeps them all.
  double forget_after = 600.0;
};

/// True for a message of the contract net: a cfp, propose, accept-proposal, reject-proposal or
/// inform-done, or another performative whose content has one of the shapes of the header comment.
/// A caller that shares one transport between protocols routes with it.
bool is_contract_net_message(const Message& message);

/// One bid of the current round.
struct Proposal {
  std::string contractor;
  double cost = 0.0;
  double received_at = 0.0;
  std::string reply_with;  ///< the proposal's tag, quoted by the accept-proposal
};

/// One contract the manager awarded for a task.
struct Award {
  int round = 0;
  std::string contractor;
  std::string conversation_id;
  double cost = 0.0;
  double awarded_at = 0.0;
  double deadline = 0.0;
};

/// Everything the manager knows about one task.
struct TaskRecord {
  std::string id;
  std::size_t sequence =
      0;  ///< announcements before it, from 0 (its place in tasks() until some are forgotten)
  kb::Term content;
  kb::Term id_term;  ///< the id as a kb string, as the messages carry it
  TaskState state = TaskState::announced;
  double completion_timeout = 0.0;
  double created_at = 0.0;

  int round = 0;                     ///< announcements so far
  int rounds_without_proposals = 0;  ///< consecutive, since the last award
  std::string conversation_id;       ///< of the current (last) round
  double reply_by = 0.0;             ///< end of the bidding of the current round
  double next_announcement = 0.0;    ///< when waiting
  std::vector<std::string> invited;  ///< receivers of the current round's cfp
  std::size_t answers = 0;           ///< proposals and refusals of the current round
  std::vector<Proposal> proposals;   ///< of the current round, in arrival order

  std::vector<Award> awards;          ///< every contract awarded, oldest first; back() is the current one
  std::vector<std::string> excluded;  ///< contractors that failed or fell silent on this task
  double finished_at = 0.0;           ///< when done or failed
  std::string done_by;                ///< who completed it
  std::string reason;                 ///< why it failed

  bool final() const { return state == TaskState::done || state == TaskState::failed; }
  /// The contract in force while awarded.
  const Award* current_award() const {
    return state == TaskState::awarded && !awards.empty() ? &awards.back() : nullptr;
  }
};

/// One step of a task's history.
struct ContractEvent {
  enum class Kind : std::uint8_t {
    announced,         ///< a cfp went out (detail: how many invited)
    proposal,          ///< a bid in time (detail: the cost)
    refusal,           ///< a refuse in time
    late_proposal,     ///< a bid after its round closed; answered with reject-proposal
    no_proposals,      ///< a round closed without a bid
    awarded,           ///< accept-proposal sent (detail: the cost)
    failure_reported,  ///< the contractor reported failure (detail: its reason)
    timed_out,         ///< the contractor stayed silent past its deadline; cancel sent
    done,              ///< final: completed (detail says when it was a late report)
    failed,            ///< final: failed (detail: the reason)
  };
  double time = 0.0;
  std::string task;
  int round = 0;
  Kind kind = Kind::announced;
  std::string agent;
  std::string detail;

  /// `t=3.5 o1#1 awarded c2 cost 4.5`: one line, deterministic, for histories compared across runs.
  std::string format() const;
};
std::string_view to_string(ContractEvent::Kind kind);

/// What the manager did so far.
struct ManagerCounters {
  std::uint64_t announcements = 0;  ///< cfps, one per round
  std::uint64_t proposals = 0;      ///< in time
  std::uint64_t refusals = 0;
  std::uint64_t late_proposals = 0;
  std::uint64_t awards = 0;
  std::uint64_t failure_reports = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t renewals = 0;  ///< working(Id) from a current contractor: its deadline moved on
  std::uint64_t done = 0;
  std::uint64_t failed = 0;
  std::uint64_t anomalies = 0;
  std::uint64_t messages_sent = 0;    ///< send calls (a cfp to 1,000 agents is one)
  std::uint64_t history_dropped = 0;  ///< events and anomalies dropped past ManagerPolicy::history_limit
  std::uint64_t done_reawarded = 0;   ///< tasks done on a later contract than their first
  std::uint64_t forgotten = 0;        ///< final tasks forgotten after ManagerPolicy::forget_after
};

/// The announcer of the contract net. It owns nothing but its state: the transport must outlive it.
class ContractNetManager {
 public:
  /// Registers `name` with the transport. Throws std::invalid_argument when the policy is out of range
  /// (negative or non-finite times, max_* below 1), with a message naming the field.
  ContractNetManager(std::string name, Transport& transport, ManagerPolicy policy = {});

  const std::string& name() const { return name_; }
  const ManagerPolicy& policy() const { return policy_; }

  /// Adds a contractor that later cfps invite, in the order added. Adding a name twice is harmless.
  void add_contractor(std::string_view contractor);
  /// Stops inviting `contractor`; contracts it holds run on to their deadline.
  void remove_contractor(std::string_view contractor);
  /// The contractors invited to new rounds, in the order added.
  std::vector<std::string> contractors() const;

  /// Announces a new task at `now`: a cfp to every contractor. `completion_timeout` overrides the
  /// policy's for this task. Returns false, with `error` set, when the id is empty or already used or
  /// the timeout is not a finite number > 0.
  bool announce(std::string task_id, kb::Term content, double now,
                std::optional<double> completion_timeout = std::nullopt, std::string* error = nullptr);

  /// Cancels an open task: a cancel to the contractor holding it or to the invited of the open round;
  /// the task fails with reason "cancelled by the manager: <reason>". False when the task is unknown
  /// or already final.
  bool cancel(std::string_view task_id, std::string_view reason, double now);

  /// Handles one message addressed to the manager, received at `now`.
  void handle(const Message& message, double now);
  /// Acts on every deadline reached by `now`: closes rounds, awards, times contracts out, re-announces.
  /// Call it after handling the messages of `now`, so that a reply due exactly at a deadline counts.
  void step(double now);
  /// Receives the manager's messages due by `now` from the transport, handles them, then step(now).
  void update(double now);

  /// The task `task_id`, or null. The record stays where it is until it is forgotten
  /// (ManagerPolicy::forget_after): later announcements do not move it.
  const TaskRecord* task(std::string_view task_id) const;
  /// Every task not forgotten, in the order announced.
  const std::deque<TaskRecord>& tasks() const { return tasks_; }
  /// Tasks neither done nor failed.
  std::size_t open_tasks() const { return open_count_; }
  /// Open tasks in bidding: announced, or waiting to be announced again.
  std::size_t bidding_tasks() const;
  /// The history of the tasks, in the order it happened: the last ManagerPolicy::history_limit events.
  const std::deque<ContractEvent>& history() const { return history_; }
  const std::deque<ProtocolAnomaly>& anomalies() const { return anomalies_; }
  const ManagerCounters& counters() const { return counters_; }

  /// Called once per task when it becomes done or failed, after its record is updated. The callback
  /// must not call back into the manager.
  void on_final(std::function<void(const TaskRecord&)> callback) { on_final_ = std::move(callback); }
  /// Called with every event as history() records it (awarded, failure_reported, timed_out, ...), so
  /// the manager's owner can act on the protocol's decisions. The callback must not call back into the
  /// manager.
  void on_event(std::function<void(const ContractEvent&)> callback) { on_event_ = std::move(callback); }

 private:
  struct Conversation {
    std::size_t task = 0;
    int round = 0;
  };

  void open_round(TaskRecord& task, double now);
  void close_round(TaskRecord& task, double now);
  void award(TaskRecord& task, double now);
  void end_contract(TaskRecord& task, std::string why, double now);
  void finish(TaskRecord& task, TaskState state, std::string agent, std::string detail, double now);
  void record(const TaskRecord& task, ContractEvent::Kind kind, std::string agent, std::string detail,
              double now, int round = -1);
  void anomaly(const Message& message, std::string what, double now);
  template <typename Log>
  void trim(Log& log);
  void send(Message message, double now);
  void acknowledge(const Message& report, const TaskRecord& task, double now);

  void handle_answer(const Message& message, TaskRecord& task, const Conversation& conversation, double now);
  void handle_report(const Message& message, TaskRecord& task, const Conversation& conversation, double now);
  void handle_renewal(const Message& message, TaskRecord& task, const Conversation& conversation, double now);
  TaskRecord& at(std::size_t sequence) { return tasks_[sequence - first_sequence_]; }
  void forget_final(double now);

  std::string name_;
  Transport& transport_;
  ManagerPolicy policy_;

  std::vector<std::string> contractors_;  // in the order added; removed ones are erased
  // Per contractor name, a slot in round_marks_: 0 not invited, 1 invited, 2 answered this round.
  detail::NameMap<std::size_t> contractor_slot_;
  std::vector<std::string> slot_names_;
  std::deque<std::vector<std::uint8_t>> round_marks_;  // per task (as tasks_), per slot

  // A deque, so that task() pointers stay valid; forgotten tasks leave from the front.
  std::deque<TaskRecord> tasks_;
  std::size_t first_sequence_ = 0;           // the sequence of tasks_.front()
  detail::NameMap<std::size_t> task_index_;  // id -> sequence
  detail::NameMap<Conversation> conversations_;
  std::vector<std::size_t> open_;  // sequences of tasks not final (and some just ended), in announce order
  std::size_t open_count_ = 0;

  std::deque<ContractEvent> history_;
  std::deque<ProtocolAnomaly> anomalies_;
  ManagerCounters counters_;
  std::function<void(const TaskRecord&)> on_final_;
  std::function<void(const ContractEvent&)> on_event_;
  std::vector<Delivery> inbox_;
};

// ---------------------------------------------------------------------------------------------------
// The contractor

/// A call for proposals as the cost estimator sees it.
struct CallForProposals {
  std::string_view task_id;
  kb::Term content;
  std::string_view manager;
  double reply_by = 0.0;  ///< end of the bidding
  double now = 0.0;
};

/// The agent's estimate of what a task would cost it given its current commitments (the PBC's cost
/// estimate, section 3); nullopt declines (refuse). A non-finite cost declines too.
using CostEstimator = std::function<std::optional<double>(const CallForProposals&)>;

/// Where a contract is from the contractor's side.
enum class ContractState : std::uint8_t {
  proposed,          ///< a bid is out, until the manager answers or the offer lapses
  awarded,           ///< the agent works on it until `deadline`
  reported_done,     ///< inform-done sent, repeated until acknowledged
  reported_failure,  ///< failure sent, repeated until acknowledged
  acknowledged,      ///< final: the manager has the report
  cancelled,         ///< final: the manager took the contract back
  expired,           ///< final: the deadline passed without a report; the manager will give it to another
  unacknowledged,    ///< final: the report was repeated max_reports times without an acknowledgement
};
std::string_view to_string(ContractState state);

/// The contractor's rules. Times are simulated seconds.
struct ContractorPolicy {
  double offer_lifetime = 10.0;  ///< an unanswered bid lapses this long after the cfp's reply_by
  double report_interval = 1.0;  ///< a report is repeated this often until acknowledged
  int max_reports = 30;          ///< reports sent (first one included) before giving up
  /// While the agent holds a contract, working(Id) is sent this often and the manager moves the deadline
  /// on (see the header comment); 0: never, so a contract ends at the award's deadline.
  double renew_interval = 0.0;
  /// A contract in a final state is forgotten (as forget_finished does) between forget_after and twice
  /// that after it ended, so a contractor that works for days stays bounded; 0 keeps them all.
  double forget_after = 600.0;
  /// Protocol anomalies kept in anomalies(), the oldest dropped first; 0 keeps all.
  std::size_t anomaly_limit = ManagerPolicy::kDefaultHistoryLimit;
};

/// One of the contractor's bids or contracts.
struct Contract {
  std::string task_id;
  std::string conversation_id;
  std::string manager;
  kb::Term content;
  ContractState state = ContractState::proposed;
  double cost = 0.0;
  double offer_expires = 0.0;      ///< while proposed
  std::optional<double> deadline;  ///< the accept-proposal's reply_by: report before it
  double awarded_at = 0.0;
  int reports_sent = 0;
  double last_report_at = 0.0;
  double last_renewal_at = 0.0;  ///< the award, or the last working(Id) sent
  std::string failure_reason;
  std::string proposal_tag;  ///< reply_with of the bid
  bool seen_final = false;   ///< in a final state at the last sweep of ContractorPolicy::forget_after
};

struct ContractorCounters {
  std::uint64_t cfps = 0;
  std::uint64_t proposals = 0;
  std::uint64_t refusals = 0;
  std::uint64_t late_cfps = 0;  ///< arrived after their reply_by: not answered
  std::uint64_t awards = 0;
  std::uint64_t rejections = 0;
  std::uint64_t lapsed_offers = 0;
  std::uint64_t cancellations = 0;
  std::uint64_t expirations = 0;
  std::uint64_t reports_sent = 0;   ///< inform-done and failure, repeats included
  std::uint64_t renewals_sent = 0;  ///< working(Id)
  std::uint64_t extensions = 0;     ///< extended(Id) from the manager: the deadline moved on
  std::uint64_t anomalies = 0;
};

/// One agent's side of the contract net. The transport must outlive it.
class ContractNetContractor {
 public:
  /// Registers `name` with the transport. Throws std::invalid_argument for an empty estimator or a
  /// policy out of range, with a message naming the field.
  ContractNetContractor(std::string name, Transport& transport, CostEstimator estimator,
                        ContractorPolicy policy = {});

  const std::string& name() const { return name_; }

  /// Handles one message addressed to this agent, received at `now`.
  void handle(const Message& message, double now);
  /// Lapses old offers, expires contracts past their deadline, repeats unacknowledged reports.
  void step(double now);
  /// Receives this agent's messages due by `now`, handles them, then step(now). With `others`, messages
  /// that are not of the contract net (is_contract_net_message) are moved there instead of being
  /// recorded as anomalies.
  void update(double now, std::vector<Delivery>* others = nullptr);

  /// Reports the task done. False when the agent holds no awarded contract for it (never awarded,
  /// cancelled, expired or already reported): the caller must not count the task as its own.
  bool report_done(std::string_view task_id, double now);
  /// Reports failure with a reason; false as for report_done.
  bool report_failure(std::string_view task_id, std::string_view reason, double now);

  /// True while the agent holds an awarded, unreported contract for `task_id`.
  bool holds(std::string_view task_id) const;
  /// The task ids of the contracts the agent holds, by conversation id (deterministic).
  std::vector<std::string> held_tasks() const;
  /// Every bid and contract still remembered, by conversation id.
  const std::map<std::string, Contract>& contracts() const { return contracts_; }
  /// Forgets the contracts in a final state (acknowledged, cancelled, expired, unacknowledged), which
  /// a long run would otherwise accumulate; returns how many. A later message about one of them is an
  /// anomaly "unknown conversation".
  std::size_t forget_finished();
  /// The last ContractorPolicy::anomaly_limit protocol anomalies (all of them are counted).
  const std::deque<ProtocolAnomaly>& anomalies() const { return anomalies_; }
  const ContractorCounters& counters() const { return counters_; }

  /// Called when a contract is awarded (start working), cancelled or expired (stop working). The
  /// callbacks must not call back into the contractor.
  void on_award(std::function<void(const Contract&, double now)> callback) {
    on_award_ = std::move(callback);
  }
  void on_cancel(std::function<void(const Contract&, double now)> callback) {
    on_cancel_ = std::move(callback);
  }
  void on_expire(std::function<void(const Contract&, double now)> callback) {
    on_expire_ = std::move(callback);
  }
  /// With ContractorPolicy::renew_interval: a contract is renewed only while this says the agent still
  /// works on it (its plans hold the task), so a task the agent dropped, or never heard of, goes back to
  /// the manager at the deadline. Without one, every held contract is renewed.
  void renew_while(std::function<bool(const Contract&, double now)> working) {
    working_ = std::move(working);
  }

 private:
  Contract* held(std::string_view task_id);
  bool report(std::string_view task_id, bool done, std::string_view reason, double now);
  void send_report(Contract& contract, double now);
  void send_renewal(Contract& contract, double now);
  void anomaly(const Message& message, std::string what, double now);

  std::string name_;
  Transport& transport_;
  CostEstimator estimator_;
  ContractorPolicy policy_;
  std::map<std::string, Contract> contracts_;  // by conversation id
  std::deque<ProtocolAnomaly> anomalies_;
  ContractorCounters counters_;
  double next_sweep_ = -1.0;  // when update() next forgets the contracts final since the last sweep
  std::function<void(const Contract&, double)> on_award_, on_cancel_, on_expire_;
  std::function<bool(const Contract&, double)> working_;
  std::vector<Delivery> inbox_;
};

}  // namespace interrap::cooperation
