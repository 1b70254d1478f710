#include "cooperation/contract_net.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "kb/printer.h"

namespace interrap::cooperation {
namespace {

std::string format_number(double value) {
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, end);
}

// The states after which a contract needs no more messages: forget_finished may drop it.
bool is_final(ContractState s) {
  return s == ContractState::acknowledged || s == ContractState::cancelled || s == ContractState::expired ||
         s == ContractState::unacknowledged;
}

void check_seconds(double value, const char* type, const char* field, bool allow_zero) {
  if (!std::isfinite(value) || value < 0.0 || (!allow_zero && value == 0.0)) {
    throw std::invalid_argument(std::string(type) + "." + field + " must be a finite number of seconds " +
                                (allow_zero ? ">= 0" : "> 0") + ", got " + format_number(value));
  }
}

void check_count(int value, const char* type, const char* field) {
  if (value < 1) {
    throw std::invalid_argument(std::string(type) + "." + field + " must be at least 1, got " +
                                std::to_string(value));
  }
}

kb::Term compound(std::string_view functor, std::initializer_list<kb::Term> arguments) {
  return kb::Term::compound(functor, arguments);
}

// The task id of a contract-net content `f(Id, ...)` with functor `functor` and `arity` arguments, or
// nullopt when the content has another shape.
std::optional<std::string_view> content_task(const kb::Term& content, std::string_view functor,
                                             std::uint32_t arity) {
  if (!content.is_compound() || content.arity() != arity || content.functor().name() != functor)
    return std::nullopt;
  const kb::Term id = content.arguments()[0];
  if (!id.is_string()) return std::nullopt;
  return id.as_string();
}

std::string shape_error(std::string_view expected, const kb::Term& content, std::string_view task_id = {}) {
  std::string out = "malformed content: expected " + std::string(expected);
  if (!task_id.empty()) out += " for task \"" + std::string(task_id) + "\"";
  out += content.is_none() ? ", found none" : "";
  return out;
}

}  // namespace

std::string ProtocolAnomaly::format() const {
  std::string out = "t=" + format_number(time) + " from " + from + " " + std::string(to_string(performative));
  if (!conversation_id.empty()) out += " \"" + conversation_id + "\"";
  out += ": " + what;
  return out;
}

bool is_contract_net_message(const Message& message) {
  switch (message.performative) {
    case Performative::cfp:
    case Performative::propose:
    case Performative::accept_proposal:
    case Performative::reject_proposal:
    case Performative::inform_done:
      return true;  // no other protocol of the toolkit uses these
    default:
      break;
  }
  if (!message.content.is_compound()) return false;
  const std::string_view f = message.content.functor().name();
  return f == "task" || f == "refused" || f == "award" || f == "rejected" || f == "done" || f == "failed" ||
         f == "cancelled" || f == "acknowledged" || f == "working" || f == "extended";
}

// ---------------------------------------------------------------------------------------------------
// Manager

std::string_view to_string(TaskState state) {
  switch (state) {
    case TaskState::announced:
      return "announced";
    case TaskState::waiting:
      return "waiting";
    case TaskState::awarded:
      return "awarded";
    case TaskState::done:
      return "done";
    case TaskState::failed:
      return "failed";
  }
  return "?";
}

std::string_view to_string(ContractEvent::Kind kind) {
  using K = ContractEvent::Kind;
  switch (kind) {
    case K::announced:
      return "announced";
    case K::proposal:
      return "proposal";
    case K::refusal:
      return "refusal";
    case K::late_proposal:
      return "late_proposal";
    case K::no_proposals:
      return "no_proposals";
    case K::awarded:
      return "awarded";
    case K::failure_reported:
      return "failure_reported";
    case K::timed_out:
      return "timed_out";
    case K::done:
      return "done";
    case K::failed:
      return "failed";
  }
  return "?";
}

std::string ContractEvent::format() const {
  std::string out = "t=" + format_number(time) + " " + task + "#" + std::to_string(round) + " " +
                    std::string(to_string(kind));
  if (!agent.empty()) out += " " + agent;
  if (!detail.empty()) out += " " + detail;
  return out;
}

ContractNetManager::ContractNetManager(std::string name, Transport& transport, ManagerPolicy policy)
    : name_(std::move(name)), transport_(transport), policy_(policy) {
  if (name_.empty()) throw std::invalid_argument("ContractNetManager needs a non-empty agent name");
  check_seconds(policy_.bidding_time, "ManagerPolicy", "bidding_time", true);
  check_seconds(policy_.completion_timeout, "ManagerPolicy", "completion_timeout", false);
  check_seconds(policy_.reannounce_delay, "ManagerPolicy", "reannounce_delay", true);
  check_count(policy_.max_rounds_without_proposals, "ManagerPolicy", "max_rounds_without_proposals");
  check_count(policy_.max_awards, "ManagerPolicy", "max_awards");
  check_seconds(policy_.forget_after, "ManagerPolicy", "forget_after", true);
  transport_.register_agent(name_);
}

void ContractNetManager::add_contractor(std::string_view contractor) {
  auto it = contractor_slot_.find(contractor);
  if (it == contractor_slot_.end()) {
    contractor_slot_.emplace(std::string(contractor), slot_names_.size());
    slot_names_.emplace_back(contractor);
  } else if (std::find(contractors_.begin(), contractors_.end(), contractor) != contractors_.end()) {
    return;
  }
  contractors_.emplace_back(contractor);
}

void ContractNetManager::remove_contractor(std::string_view contractor) {
  auto it = std::find(contractors_.begin(), contractors_.end(), contractor);
  if (it != contractors_.end()) contractors_.erase(it);
}

std::vector<std::string> ContractNetManager::contractors() const {
  return contractors_;
}

bool ContractNetManager::announce(std::string task_id, kb::Term content, double now,
                                  std::optional<double> completion_timeout, std::string* error) {
  auto fail = [&](std::string why) {
    if (error) *error = std::move(why);
    return false;
  };
  if (task_id.empty()) return fail("a task needs a non-empty id");
  if (task_index_.find(task_id) != task_index_.end())
    return fail("task \"" + task_id + "\" was already announced");
  const double timeout = completion_timeout.value_or(policy_.completion_timeout);
  if (!std::isfinite(timeout) || timeout <= 0.0)
    return fail("task \"" + task_id +
                "\": the completion timeout must be a finite number of seconds > 0, got " +
                format_number(timeout));
  if (!content.is_none() && !content.is_ground())
    return fail("task \"" + task_id + "\": the content must be ground: it contains a variable");

  TaskRecord task;
  task.id = std::move(task_id);
  task.id_term = kb::Term::string(task.id);
  task.content = content;
  task.completion_timeout = timeout;
  task.created_at = now;
  const std::size_t index = first_sequence_ + tasks_.size();
  task.sequence = index;
  task_index_.emplace(task.id, index);
  tasks_.push_back(std::move(task));
  round_marks_.emplace_back();
  open_.push_back(index);
  ++open_count_;
  open_round(tasks_.back(), now);
  return true;
}

void ContractNetManager::record(const TaskRecord& task, ContractEvent::Kind kind, std::string agent,
                                std::string detail, double now, int round) {
  history_.push_back(
      ContractEvent{now, task.id, round < 0 ? task.round : round, kind, std::move(agent), std::move(detail)});
  trim(history_);
  if (on_event_) on_event_(history_.back());
}

template <typename Log>
void ContractNetManager::trim(Log& log) {
  if (policy_.history_limit == 0) return;
  while (log.size() > policy_.history_limit) {
    log.pop_front();
    ++counters_.history_dropped;
  }
}

void ContractNetManager::anomaly(const Message& message, std::string what, double now) {
  ++counters_.anomalies;
  anomalies_.push_back(
      ProtocolAnomaly{now, message.sender, message.performative, message.conversation_id, std::move(what)});
  trim(anomalies_);
}

void ContractNetManager::send(Message message, double now) {
  ++counters_.messages_sent;
  transport_.send(std::move(message), now);
}

void ContractNetManager::open_round(TaskRecord& task, double now) {
  ++task.round;
  task.conversation_id = task.id + "#" + std::to_string(task.round);
  const std::size_t index = task.sequence;
  conversations_.emplace(task.conversation_id, Conversation{index, task.round});
  task.state = TaskState::announced;
  task.reply_by = now + policy_.bidding_time;
  task.answers = 0;
  task.proposals.clear();
  task.invited.clear();
  auto& marks = round_marks_[index - first_sequence_];
  marks.assign(slot_names_.size(), 0);
  for (const auto& c : contractors_) {
    if (policy_.exclude_previous_contractors &&
        std::find(task.excluded.begin(), task.excluded.end(), c) != task.excluded.end())
      continue;
    task.invited.push_back(c);
    marks[contractor_slot_.find(c)->second] = 1;
  }
  ++counters_.announcements;
  record(task, ContractEvent::Kind::announced, "", "invited " + std::to_string(task.invited.size()), now);
  if (task.invited.empty()) {
    close_round(task, now);
    return;
  }
  Message cfp;
  cfp.performative = Performative::cfp;
  cfp.sender = name_;
  cfp.receivers = task.invited;
  cfp.conversation_id = task.conversation_id;
  cfp.reply_with = task.conversation_id;
  cfp.reply_by = task.reply_by;
  cfp.content =
      compound("task", {task.id_term, task.content.is_none() ? kb::Term::symbol("none") : task.content});
  send(std::move(cfp), now);
}

void ContractNetManager::close_round(TaskRecord& task, double now) {
  if (!task.proposals.empty()) {
    award(task, now);
    return;
  }
  ++task.rounds_without_proposals;
  record(task, ContractEvent::Kind::no_proposals, "",
         std::to_string(task.answers) + " of " + std::to_string(task.invited.size()) + " answered", now);
  if (task.rounds_without_proposals >= policy_.max_rounds_without_proposals) {
    finish(task, TaskState::failed, "",
           "no proposals in " + std::to_string(task.rounds_without_proposals) + " round" +
               (task.rounds_without_proposals == 1 ? "" : "s"),
           now);
    return;
  }
  task.state = TaskState::waiting;
  task.next_announcement = now + policy_.reannounce_delay;
}

void ContractNetManager::award(TaskRecord& task, double now) {
  // The cheapest bid wins; equal costs go to the lexicographically smallest name, so the outcome does
  // not depend on the order the bids arrived in.
  std::size_t best = 0;
  for (std::size_t i = 1; i < task.proposals.size(); ++i) {
    const Proposal& p = task.proposals[i];
    const Proposal& b = task.proposals[best];
    if (p.cost < b.cost || (p.cost == b.cost && p.contractor < b.contractor)) best = i;
  }
  const Proposal& winner = task.proposals[best];
  task.awards.push_back(Award{task.round, winner.contractor, task.conversation_id, winner.cost, now,
                              now + task.completion_timeout});
  task.state = TaskState::awarded;
  task.rounds_without_proposals = 0;
  ++counters_.awards;
  record(task, ContractEvent::Kind::awarded, winner.contractor, "cost " + format_number(winner.cost), now);

  Message accept;
  accept.performative = Performative::accept_proposal;
  accept.sender = name_;
  accept.receivers.push_back(winner.contractor);
  accept.conversation_id = task.conversation_id;
  accept.reply_with = task.conversation_id + "/award";
  accept.in_reply_to = winner.reply_with;
  accept.reply_by = task.awards.back().deadline;
  accept.content =
      compound("award", {task.id_term, task.content.is_none() ? kb::Term::symbol("none") : task.content});
  send(std::move(accept), now);

  if (task.proposals.size() > 1) {
    Message reject;
    reject.performative = Performative::reject_proposal;
    reject.sender = name_;
    reject.receivers.reserve(task.proposals.size() - 1);
    for (std::size_t i = 0; i < task.proposals.size(); ++i) {
      if (i != best) reject.receivers.push_back(task.proposals[i].contractor);
    }
    reject.conversation_id = task.conversation_id;
    reject.in_reply_to = task.conversation_id;
    reject.content = compound("rejected", {task.id_term, kb::Term::symbol("not_cheapest")});
    send(std::move(reject), now);
  }
}

void ContractNetManager::end_contract(TaskRecord& task, std::string why, double now) {
  const std::string& contractor = task.awards.back().contractor;
  if (std::find(task.excluded.begin(), task.excluded.end(), contractor) == task.excluded.end())
    task.excluded.push_back(contractor);
  if (static_cast<int>(task.awards.size()) >= policy_.max_awards) {
    finish(task, TaskState::failed, "",
           why + "; " + std::to_string(task.awards.size()) + " contract" +
               (task.awards.size() == 1 ? "" : "s") + " awarded, the limit",
           now);
    return;
  }
  open_round(task, now);
}

void ContractNetManager::finish(TaskRecord& task, TaskState state, std::string agent, std::string detail,
                                double now) {
  task.state = state;
  task.finished_at = now;
  if (state == TaskState::done) {
    task.done_by = agent;
    ++counters_.done;
    record(task, ContractEvent::Kind::done, std::move(agent), std::move(detail), now);
  } else {
    task.reason = detail;
    ++counters_.failed;
    record(task, ContractEvent::Kind::failed, std::move(agent), std::move(detail), now);
  }
  // A final task needs no bidding state; for a fleet of 1,000 that is most of its memory.
  task.invited = {};
  task.proposals = {};
  round_marks_[task.sequence - first_sequence_] = {};
  if (state == TaskState::done && task.awards.size() > 1) ++counters_.done_reawarded;
  --open_count_;
  if (on_final_) on_final_(task);
}

bool ContractNetManager::cancel(std::string_view task_id, std::string_view reason, double now) {
  auto it = task_index_.find(task_id);
  if (it == task_index_.end()) return false;
  TaskRecord& task = at(it->second);
  if (task.final()) return false;
  const std::string why = "cancelled by the manager: " + std::string(reason);
  Message cancel;
  cancel.performative = Performative::cancel;
  cancel.sender = name_;
  cancel.conversation_id = task.conversation_id;
  cancel.content = compound("cancelled", {task.id_term, kb::Term::string(why)});
  if (task.state == TaskState::awarded) {
    cancel.receivers.push_back(task.awards.back().contractor);
  } else if (task.state == TaskState::announced) {
    cancel.receivers = task.invited;
  }
  if (!cancel.receivers.empty()) send(std::move(cancel), now);
  finish(task, TaskState::failed, "", why, now);
  return true;
}

void ContractNetManager::acknowledge(const Message& report, const TaskRecord& task, double now) {
  Message ack = make_reply(report, Performative::inform, name_, compound("acknowledged", {task.id_term}));
  send(std::move(ack), now);
}

void ContractNetManager::handle(const Message& message, double now) {
  const Performative p = message.performative;
  if (p != Performative::propose && p != Performative::refuse && p != Performative::inform_done &&
      p != Performative::failure && p != Performative::inform) {
    anomaly(message, "unexpected " + std::string(to_string(p)) + " to the manager", now);
    return;
  }
  auto it = conversations_.find(message.conversation_id);
  if (it == conversations_.end()) {
    anomaly(message, std::string(to_string(p)) + " for an unknown conversation", now);
    return;
  }
  const Conversation conversation = it->second;
  TaskRecord& task = at(conversation.task);
  if (p == Performative::propose || p == Performative::refuse) {
    handle_answer(message, task, conversation, now);
  } else if (p == Performative::inform) {
    handle_renewal(message, task, conversation, now);
  } else {
    handle_report(message, task, conversation, now);
  }
}

void ContractNetManager::handle_answer(const Message& message, TaskRecord& task,
                                       const Conversation& conversation, double now) {
  const bool propose = message.performative == Performative::propose;
  double cost = 0.0;
  if (propose) {
    const kb::Term c = message.content;
    if (!c.is_number() || !std::isfinite(c.as_number())) {
      anomaly(message, shape_error("a finite number, the cost,", message.content, task.id), now);
      return;
    }
    cost = c.as_number();
  } else {
    const auto id = content_task(message.content, "refused", 1);
    if (!id || *id != task.id) {
      anomaly(message, shape_error("refused(Id)", message.content, task.id), now);
      return;
    }
  }

  const bool open =
      task.state == TaskState::announced && conversation.round == task.round && now <= task.reply_by;
  if (!open) {
    if (!propose) {
      anomaly(message, "refuse after the round closed", now);
      return;
    }
    ++counters_.late_proposals;
    record(task, ContractEvent::Kind::late_proposal, message.sender, "cost " + format_number(cost), now,
           conversation.round);
    Message reject = make_reply(message, Performative::reject_proposal, name_,
                                compound("rejected", {task.id_term, kb::Term::symbol("late")}));
    send(std::move(reject), now);
    return;
  }

  auto& marks = round_marks_[conversation.task - first_sequence_];
  auto slot = contractor_slot_.find(message.sender);
  std::uint8_t* mark =
      slot != contractor_slot_.end() && slot->second < marks.size() ? &marks[slot->second] : nullptr;
  if (mark == nullptr || *mark == 0) {
    anomaly(message,
            std::string(to_string(message.performative)) + " from " + message.sender +
                ", who was not invited to this round",
            now);
    return;
  }
  if (*mark == 2) {
    anomaly(message, "second answer from " + message.sender + " in this round", now);
    return;
  }
  *mark = 2;
  ++task.answers;
  if (propose) {
    ++counters_.proposals;
    task.proposals.push_back(Proposal{message.sender, cost, now, message.reply_with});
    if (policy_.record_bids)
      record(task, ContractEvent::Kind::proposal, message.sender, "cost " + format_number(cost), now);
  } else {
    ++counters_.refusals;
    if (policy_.record_bids) record(task, ContractEvent::Kind::refusal, message.sender, "", now);
  }
  if (policy_.close_when_all_answered && task.answers == task.invited.size()) close_round(task, now);
}

void ContractNetManager::handle_renewal(const Message& message, TaskRecord& task,
                                        const Conversation& conversation, double now) {
  const auto id = content_task(message.content, "working", 1);
  if (!id || *id != task.id) {
    anomaly(message, shape_error("working(Id)", message.content, task.id), now);
    return;
  }
  if (task.state != TaskState::awarded || task.awards.back().round != conversation.round ||
      task.awards.back().contractor != message.sender) {
    // A renewal crossing the contract's end (a time-out, a cancel): the contractor hears cancel or
    // already did.
    anomaly(message,
            "working from " + message.sender + ", who holds no current contract for task \"" + task.id + "\"",
            now);
    return;
  }
  Award& award = task.awards.back();
  award.deadline = std::max(award.deadline, now + task.completion_timeout);
  ++counters_.renewals;
  Message extended = make_reply(message, Performative::inform, name_, compound("extended", {task.id_term}));
  extended.reply_by = award.deadline;
  send(std::move(extended), now);
}

void ContractNetManager::handle_report(const Message& message, TaskRecord& task,
                                       const Conversation& conversation, double now) {
  const bool done = message.performative == Performative::inform_done;
  std::string reason;
  if (done) {
    const auto id = content_task(message.content, "done", 1);
    if (!id || *id != task.id) {
      anomaly(message, shape_error("done(Id)", message.content, task.id), now);
      return;
    }
  } else {
    const auto id = content_task(message.content, "failed", 2);
    if (!id || *id != task.id) {
      anomaly(message, shape_error("failed(Id, Reason)", message.content, task.id), now);
      return;
    }
    const kb::Term r = message.content.arguments()[1];
    reason = r.is_string() ? std::string(r.as_string()) : kb::to_string(r);
  }
  const std::string what = std::string(to_string(message.performative));

  const Award* award = nullptr;
  for (const Award& a : task.awards) {
    if (a.round == conversation.round && a.contractor == message.sender) award = &a;
  }
  if (award == nullptr) {
    anomaly(message,
            what + " from " + message.sender + ", who holds no contract for task \"" + task.id + "\"", now);
    return;
  }
  if (task.state == TaskState::done) {
    acknowledge(message, task, now);
    anomaly(message,
            done && task.done_by == message.sender ? "second inform-done for the task"
                                                   : what + " for a task already done by " + task.done_by,
            now);
    return;
  }
  if (task.state == TaskState::failed) {
    acknowledge(message, task, now);
    anomaly(message, what + " for a task that already failed (" + task.reason + ")", now);
    return;
  }
  const bool current = task.state == TaskState::awarded && award == &task.awards.back();
  if (current) {
    acknowledge(message, task, now);
    if (done) {
      finish(task, TaskState::done, message.sender, "", now);
      return;
    }
    ++counters_.failure_reports;
    record(task, ContractEvent::Kind::failure_reported, message.sender, reason, now);
    const std::string why = "contractor " + message.sender + " reported failure: " + reason;
    if (!policy_.reannounce_on_failure) {
      if (std::find(task.excluded.begin(), task.excluded.end(), message.sender) == task.excluded.end())
        task.excluded.push_back(message.sender);
      finish(task, TaskState::failed, "", why, now);
    } else {
      end_contract(task, why, now);
    }
    return;
  }
  // A report on an earlier contract of this task, which timed out or failed.
  acknowledge(message, task, now);
  if (!done || !policy_.accept_late_done) {
    anomaly(message, what + " from " + message.sender + " after its contract ended", now);
    return;
  }
  // The work is done after all: take back whatever the task's open round or contract has given out.
  Message withdraw;
  withdraw.sender = name_;
  withdraw.conversation_id = task.conversation_id;
  if (task.state == TaskState::awarded) {
    withdraw.performative = Performative::cancel;
    withdraw.receivers.push_back(task.awards.back().contractor);
    withdraw.content = compound("cancelled", {task.id_term, kb::Term::string("done by " + message.sender)});
  } else if (task.state == TaskState::announced) {
    withdraw.performative = Performative::reject_proposal;
    for (const auto& p : task.proposals)
      withdraw.receivers.push_back(p.contractor);
    withdraw.content = compound("rejected", {task.id_term, kb::Term::symbol("cancelled")});
  }
  if (!withdraw.receivers.empty()) send(std::move(withdraw), now);
  finish(task, TaskState::done, message.sender,
         "late report on the contract of round " + std::to_string(award->round), now);
}

void ContractNetManager::step(double now) {
  for (std::size_t index : open_) {
    TaskRecord& task = at(index);
    switch (task.state) {
      case TaskState::announced:
        if (now >= task.reply_by) close_round(task, now);
        break;
      case TaskState::waiting:
        if (now >= task.next_announcement) open_round(task, now);
        break;
      case TaskState::awarded: {
        const Award& award = task.awards.back();
        if (now < award.deadline) break;
        ++counters_.timeouts;
        const std::string deadline = format_number(award.deadline);
        record(task, ContractEvent::Kind::timed_out, award.contractor, "silent past its deadline " + deadline,
               now);
        Message cancel;
        cancel.performative = Performative::cancel;
        cancel.sender = name_;
        cancel.receivers.push_back(award.contractor);
        cancel.conversation_id = award.conversation_id;
        cancel.content =
            compound("cancelled", {task.id_term, kb::Term::string("no report by the deadline " + deadline)});
        send(std::move(cancel), now);
        end_contract(task, "contractor " + award.contractor + " silent past its deadline " + deadline, now);
        break;
      }
      case TaskState::done:
      case TaskState::failed:
        break;
    }
  }
  std::erase_if(open_, [&](std::size_t index) { return at(index).final(); });
  forget_final(now);
}

void ContractNetManager::forget_final(double now) {
  if (policy_.forget_after <= 0.0) return;
  while (!tasks_.empty() && tasks_.front().final() &&
         now - tasks_.front().finished_at >= policy_.forget_after) {
    const TaskRecord& task = tasks_.front();
    for (int round = 1; round <= task.round; ++round) {
      if (auto c = conversations_.find(task.id + "#" + std::to_string(round)); c != conversations_.end())
        conversations_.erase(c);
    }
    if (auto i = task_index_.find(task.id); i != task_index_.end() && i->second == task.sequence)
      task_index_.erase(i);
    tasks_.pop_front();
    round_marks_.pop_front();
    ++first_sequence_;
    ++counters_.forgotten;
  }
}

std::size_t ContractNetManager::bidding_tasks() const {
  std::size_t n = 0;
  for (std::size_t index : open_) {
    const TaskState s = tasks_[index - first_sequence_].state;
    n += s == TaskState::announced || s == TaskState::waiting ? 1 : 0;
  }
  return n;
}

void ContractNetManager::update(double now) {
  inbox_.clear();
  transport_.receive_into(name_, now, inbox_);
  for (const Delivery& d : inbox_)
    handle(*d, now);
  inbox_.clear();
  step(now);
}

const TaskRecord* ContractNetManager::task(std::string_view task_id) const {
  auto it = task_index_.find(task_id);
  return it == task_index_.end() ? nullptr : &tasks_[it->second - first_sequence_];
}

// ---------------------------------------------------------------------------------------------------
// Contractor

std::string_view to_string(ContractState state) {
  switch (state) {
    case ContractState::proposed:
      return "proposed";
    case ContractState::awarded:
      return "awarded";
    case ContractState::reported_done:
      return "reported_done";
    case ContractState::reported_failure:
      return "reported_failure";
    case ContractState::acknowledged:
      return "acknowledged";
    case ContractState::cancelled:
      return "cancelled";
    case ContractState::expired:
      return "expired";
    case ContractState::unacknowledged:
      return "unacknowledged";
  }
  return "?";
}

ContractNetContractor::ContractNetContractor(std::string name, Transport& transport, CostEstimator estimator,
                                             ContractorPolicy policy)
    : name_(std::move(name)), transport_(transport), estimator_(std::move(estimator)), policy_(policy) {
  if (name_.empty()) throw std::invalid_argument("ContractNetContractor needs a non-empty agent name");
  if (!estimator_)
    throw std::invalid_argument("ContractNetContractor '" + name_ + "' needs a cost estimator");
  check_seconds(policy_.offer_lifetime, "ContractorPolicy", "offer_lifetime", true);
  check_seconds(policy_.report_interval, "ContractorPolicy", "report_interval", false);
  check_count(policy_.max_reports, "ContractorPolicy", "max_reports");
  check_seconds(policy_.forget_after, "ContractorPolicy", "forget_after", true);
  check_seconds(policy_.renew_interval, "ContractorPolicy", "renew_interval", true);
  transport_.register_agent(name_);
}

void ContractNetContractor::anomaly(const Message& message, std::string what, double now) {
  ++counters_.anomalies;
  anomalies_.push_back(
      ProtocolAnomaly{now, message.sender, message.performative, message.conversation_id, std::move(what)});
  if (policy_.anomaly_limit > 0 && anomalies_.size() > policy_.anomaly_limit) anomalies_.pop_front();
}

void ContractNetContractor::handle(const Message& message, double now) {
  const std::string what = std::string(to_string(message.performative));
  if (message.performative == Performative::cfp) {
    ++counters_.cfps;
    const auto id = content_task(message.content, "task", 2);
    if (!id) {
      anomaly(message, shape_error("task(Id, Content)", message.content), now);
      return;
    }
    if (contracts_.find(message.conversation_id) != contracts_.end()) {
      anomaly(message, "second cfp for the conversation", now);
      return;
    }
    const double reply_by = message.reply_by.value_or(now);
    if (now > reply_by) {
      ++counters_.late_cfps;
      return;
    }
    const kb::Term task_content = message.content.arguments()[1];
    const std::optional<double> cost =
        estimator_(CallForProposals{*id, task_content, message.sender, reply_by, now});
    const kb::Term id_term = message.content.arguments()[0];
    if (!cost || !std::isfinite(*cost)) {
      ++counters_.refusals;
      transport_.send(make_reply(message, Performative::refuse, name_, compound("refused", {id_term})), now);
      return;
    }
    Contract contract;
    contract.task_id = std::string(*id);
    contract.conversation_id = message.conversation_id;
    contract.manager = message.sender;
    contract.content = task_content;
    contract.cost = *cost;
    contract.offer_expires = reply_by + policy_.offer_lifetime;
    contract.proposal_tag = message.conversation_id + "/" + name_;
    Message propose = make_reply(message, Performative::propose, name_, kb::Term::real(*cost));
    propose.reply_with = contract.proposal_tag;
    contracts_.emplace(message.conversation_id, std::move(contract));
    ++counters_.proposals;
    transport_.send(std::move(propose), now);
    return;
  }

  if (message.performative != Performative::accept_proposal &&
      message.performative != Performative::reject_proposal && message.performative != Performative::cancel &&
      message.performative != Performative::inform) {
    anomaly(message, "unexpected " + what + " to a contractor", now);
    return;
  }
  auto it = contracts_.find(message.conversation_id);
  if (it == contracts_.end()) {
    anomaly(message, what + " for an unknown conversation", now);
    return;
  }
  Contract& contract = it->second;
  if (message.sender != contract.manager) {
    anomaly(message, what + " from " + message.sender + ", not the manager " + contract.manager, now);
    return;
  }
  const std::string already = what + " for a contract already " + std::string(to_string(contract.state));
  switch (message.performative) {
    case Performative::accept_proposal:
      if (contract.state != ContractState::proposed) {
        anomaly(message, already, now);
        return;
      }
      contract.state = ContractState::awarded;
      contract.deadline = message.reply_by;
      contract.awarded_at = now;
      contract.last_renewal_at = now;
      ++counters_.awards;
      if (on_award_) on_award_(contract, now);
      return;
    case Performative::reject_proposal:
      if (contract.state != ContractState::proposed) {
        anomaly(message, already, now);
        return;
      }
      ++counters_.rejections;
      contracts_.erase(it);
      return;
    case Performative::cancel:
      switch (contract.state) {
        case ContractState::proposed:
          contracts_.erase(it);  // the offer is withdrawn with the round
          return;
        case ContractState::awarded:
          contract.state = ContractState::cancelled;
          ++counters_.cancellations;
          if (on_cancel_) on_cancel_(contract, now);
          return;
        case ContractState::reported_done:
        case ContractState::reported_failure:
          // The manager gave up before it had the report: repeat it at once.
          send_report(contract, now);
          return;
        case ContractState::expired:
          return;  // the manager's time-out crossing ours: both sides agree the contract is over
        default:
          anomaly(message, already, now);
          return;
      }
    case Performative::inform: {
      if (message.content.is_compound() && message.content.functor().name() == "extended") {
        const auto id = content_task(message.content, "extended", 1);
        if (!id || *id != contract.task_id) {
          anomaly(message, shape_error("extended(Id)", message.content, contract.task_id), now);
          return;
        }
        if (contract.state != ContractState::awarded) return;  // crossed the report: nothing to extend
        if (!message.reply_by || !std::isfinite(*message.reply_by)) {
          anomaly(message, "extended(Id) without a reply-by", now);
          return;
        }
        ++counters_.extensions;
        contract.deadline = std::max(contract.deadline.value_or(*message.reply_by), *message.reply_by);
        return;
      }
      const auto id = content_task(message.content, "acknowledged", 1);
      if (!id || *id != contract.task_id) {
        anomaly(message, shape_error("acknowledged(Id)", message.content, contract.task_id), now);
        return;
      }
      if (contract.state == ContractState::reported_done ||
          contract.state == ContractState::reported_failure ||
          contract.state == ContractState::unacknowledged) {
        contract.state = ContractState::acknowledged;
        return;
      }
      anomaly(message, already, now);
      return;
    }
    default:
      return;
  }
}

void ContractNetContractor::send_renewal(Contract& contract, double now) {
  Message renewal;
  renewal.performative = Performative::inform;
  renewal.sender = name_;
  renewal.receivers.push_back(contract.manager);
  renewal.conversation_id = contract.conversation_id;
  renewal.content = compound("working", {kb::Term::string(contract.task_id)});
  contract.last_renewal_at = now;
  ++counters_.renewals_sent;
  transport_.send(std::move(renewal), now);
}

void ContractNetContractor::send_report(Contract& contract, double now) {
  Message report;
  report.sender = name_;
  report.receivers.push_back(contract.manager);
  report.conversation_id = contract.conversation_id;
  report.reply_with = contract.conversation_id + "/" + name_ + "/report";
  const kb::Term id = kb::Term::string(contract.task_id);
  if (contract.state == ContractState::reported_done) {
    report.performative = Performative::inform_done;
    report.content = compound("done", {id});
  } else {
    report.performative = Performative::failure;
    report.content = compound("failed", {id, kb::Term::string(contract.failure_reason)});
  }
  ++contract.reports_sent;
  contract.last_report_at = now;
  ++counters_.reports_sent;
  transport_.send(std::move(report), now);
}

void ContractNetContractor::step(double now) {
  for (auto it = contracts_.begin(); it != contracts_.end();) {
    Contract& c = it->second;
    switch (c.state) {
      case ContractState::proposed:
        if (now > c.offer_expires) {
          ++counters_.lapsed_offers;
          it = contracts_.erase(it);
          continue;
        }
        break;
      case ContractState::awarded:
        if (c.deadline && now >= *c.deadline) {
          c.state = ContractState::expired;
          ++counters_.expirations;
          if (on_expire_) on_expire_(c, now);
        } else if (policy_.renew_interval > 0.0 && now >= c.last_renewal_at + policy_.renew_interval &&
                   (!working_ || working_(c, now))) {
          send_renewal(c, now);
        }
        break;
      case ContractState::reported_done:
      case ContractState::reported_failure:
        if (now >= c.last_report_at + policy_.report_interval) {
          if (c.reports_sent >= policy_.max_reports) {
            c.state = ContractState::unacknowledged;
          } else {
            send_report(c, now);
          }
        }
        break;
      default:
        break;
    }
    ++it;
  }
}

void ContractNetContractor::update(double now, std::vector<Delivery>* others) {
  inbox_.clear();
  transport_.receive_into(name_, now, inbox_);
  for (Delivery& d : inbox_) {
    if (others != nullptr && !is_contract_net_message(*d)) {
      others->push_back(std::move(d));
      continue;
    }
    handle(*d, now);
  }
  inbox_.clear();
  step(now);
  if (policy_.forget_after > 0.0 && now >= next_sweep_) {
    // Forget what was final at the last sweep; mark what is final now for the next one.
    for (auto it = contracts_.begin(); it != contracts_.end();) {
      Contract& c = it->second;
      if (is_final(c.state) && c.seen_final) {
        it = contracts_.erase(it);
        continue;
      }
      c.seen_final = is_final(c.state);
      ++it;
    }
    next_sweep_ = now + policy_.forget_after;
  }
}

Contract* ContractNetContractor::held(std::string_view task_id) {
  for (auto& [conversation, c] : contracts_) {
    if (c.state == ContractState::awarded && c.task_id == task_id) return &c;
  }
  return nullptr;
}

bool ContractNetContractor::holds(std::string_view task_id) const {
  return const_cast<ContractNetContractor*>(this)->held(task_id) != nullptr;
}

std::vector<std::string> ContractNetContractor::held_tasks() const {
  std::vector<std::string> out;
  for (const auto& [conversation, c] : contracts_) {
    if (c.state == ContractState::awarded) out.push_back(c.task_id);
  }
  return out;
}

bool ContractNetContractor::report(std::string_view task_id, bool done, std::string_view reason, double now) {
  Contract* c = held(task_id);
  if (c == nullptr) return false;
  if (c->deadline && now >= *c->deadline) {
    c->state = ContractState::expired;
    ++counters_.expirations;
    if (on_expire_) on_expire_(*c, now);
    return false;
  }
  c->state = done ? ContractState::reported_done : ContractState::reported_failure;
  c->failure_reason = std::string(reason);
  send_report(*c, now);
  return true;
}

bool ContractNetContractor::report_done(std::string_view task_id, double now) {
  return report(task_id, true, {}, now);
}

bool ContractNetContractor::report_failure(std::string_view task_id, std::string_view reason, double now) {
  return report(task_id, false, reason, now);
}

std::size_t ContractNetContractor::forget_finished() {
  return std::erase_if(contracts_, [](const auto& entry) { return is_final(entry.second.state); });
}

}  // namespace interrap::cooperation
