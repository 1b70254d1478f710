#include "domains/remote/agent_process.h"

#include <utility>

#include "domains/primitives.h"
#include "reactor/trace.h"

namespace interrap::domains::remote {

using Clock = std::chrono::steady_clock;

// The robot's interface as the agent sees it: the perception and statuses of the step request, and the
// primitives, each executed by the world at once (one round trip).
class AgentProcess::RemoteInterface final : public reactor::WorldInterface {
 public:
  RemoteInterface(AgentProcess& process, WorldKind world)
      : process_(process), primitives_(primitives_of(to_string(world))) {}
  std::span<const reactor::PrimitiveSignature> primitives() const override { return primitives_; }
  reactor::ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override {
    return process_.execute(arguments.empty() ? kb::Term::symbol(name) : kb::Term::compound(name, arguments));
  }
  void perceive(kb::FactBase& world) override {
    apply_changes(percepts, world);
    percepts.clear();
  }
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> poll_status() override {
    return std::exchange(statuses, {});
  }

  std::vector<PerceptChange> percepts;
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> statuses;

 private:
  AgentProcess& process_;
  std::span<const reactor::PrimitiveSignature> primitives_;
};

// The BBC's trace lines of a cycle, for the world to write in cycle order.
class AgentProcess::CollectingTrace final : public reactor::TraceSink {
 public:
  void write(std::string_view json_line) override { lines.emplace_back(json_line); }
  std::vector<std::string> lines;
};

AgentProcess::AgentProcess(const Scenario& scenario, const reactor::PatternLibrary& library,
                           const RunOptions& options, std::size_t index,
                           cooperation::MqttTransport& transport, AgentProcessOptions process)
    : scenario_(scenario),
      library_(library),
      options_(options),
      index_(index),
      id_(scenario.forklifts[index].id),
      transport_(transport),
      mailbox_(transport, id_, process.outage),
      process_(process),
      wif_(std::make_unique<RemoteInterface>(*this, options.world)) {}

AgentProcess::~AgentProcess() = default;

void AgentProcess::send(const ProtocolMessage& message) {
  transport_.send(envelope(message, id_, std::string(kWorldName)), 0.0);
}

std::optional<ProtocolMessage> AgentProcess::next(Clock::time_point& deadline) {
  for (;;) {
    const std::optional<cooperation::Delivery> arrived = mailbox_.next(deadline);
    if (!arrived) return std::nullopt;
    const cooperation::Delivery& d = *arrived;
    std::string error;
    std::optional<ProtocolMessage> message;
    if (d->sender != kWorldName) {
      error = "a message from " + d->sender + ", not from the world";
    } else {
      message = from_term(d->content, error);
    }
    if (message && (std::holds_alternative<Ready>(*message) || std::holds_alternative<Execute>(*message) ||
                    std::holds_alternative<Done>(*message))) {
      message.reset();
      error = "a message only agents send";
    }
    if (!message) {
      ++dropped_;
      last_rejection_ = std::move(error);
      continue;
    }
    return message;
  }
}

reactor::ActionStatus AgentProcess::execute(const kb::Term& primitive) {
  const std::uint64_t k = ++executed_;
  if (process_.before_execute) process_.before_execute(cycles_ + 1);
  send(Execute{step_, k, primitive});
  auto deadline = Clock::now() + process_.world_timeout;
  while (!world_silent_ && !finished_) {
    std::optional<ProtocolMessage> m = next(deadline);
    if (!m) break;
    if (auto* e = std::get_if<Executed>(&*m); e != nullptr && e->step == step_ && e->k == k) return e->status;
    if (std::holds_alternative<Finish>(*m)) {
      // A free-running world may end the run while this cycle still runs: the rest of it is in vain.
      finished_ = true;
      return reactor::ActionStatus::failure;
    }
    ++dropped_;
    last_rejection_ = "a message out of turn while a primitive ran";
  }
  if (!finished_) world_silent_ = true;
  return reactor::ActionStatus::failure;
}

void AgentProcess::cycle(StepRequest request) {
  step_ = request.step;
  executed_ = 0;
  wif_->percepts = std::move(request.percepts);
  wif_->statuses = std::move(request.statuses);
  inbox_ = std::move(request.inbox);
  runtime_->cycle(request.now);
  ++cycles_;
  if (finished_) return;
  if (process_.after_cycle) process_.after_cycle(cycles_);
  Done done;
  done.step = step_;
  done.sent = std::exchange(sent_, {});
  if (trace_) done.trace = std::exchange(trace_->lines, {});
  done.report.reactor_successes = runtime_->bbc().reactor_successes();
  done.report.selected = runtime_->bbc().last_selected();
  if (const AgentLayers* layers = runtime_->layers()) {
    done.report.counters = layers->counters();
    const std::vector<double> motion = layers->motion_query_seconds();
    if (motion.size() > motion_reported_)
      done.report.motion_query_seconds.assign(motion.begin() + static_cast<std::ptrdiff_t>(motion_reported_),
                                              motion.end());
    motion_reported_ = motion.size();
  }
  send(done);
  // As the simulation does after each step: the terms nothing holds any more are freed.
  if (options_.collect_terms_after > 0) kb::collect_compounds_if_grown(options_.collect_terms_after);
}

AgentProcessEnd AgentProcess::run() {
  // Ready, said again until the world answers: the world may come up after the agent.
  std::optional<Start> start;
  const auto give_up = Clock::now() + process_.world_timeout;
  while (!start && Clock::now() < give_up) {
    send(Ready{});
    auto deadline = std::min(give_up, Clock::now() + process_.ready_interval);
    while (!start) {
      std::optional<ProtocolMessage> m = next(deadline);
      if (!m) break;
      if (auto* s = std::get_if<Start>(&*m)) start = *s;
      if (std::holds_alternative<Finish>(*m)) return AgentProcessEnd::finished;
    }
  }
  if (!start) return AgentProcessEnd::world_silent;
  if (start->tracing) trace_ = std::make_unique<CollectingTrace>();
  runtime_ = std::make_unique<AgentRuntime>(
      scenario_, library_, options_, index_, *wif_, inbox_, [this](const kb::Term& m) { sent_.push_back(m); },
      trace_.get());
  while (!world_silent_) {
    if (finished_) {
      transport_.flush(std::chrono::seconds(5));
      return AgentProcessEnd::finished;
    }
    auto deadline = Clock::now() + process_.world_timeout;
    std::optional<ProtocolMessage> m = next(deadline);
    if (!m) break;
    if (std::holds_alternative<Finish>(*m)) {
      transport_.flush(std::chrono::seconds(5));
      return AgentProcessEnd::finished;
    }
    // The next step in lockstep; a free-running world skips the steps this agent missed.
    if (auto* s = std::get_if<StepRequest>(&*m); s != nullptr && s->step > step_) {
      cycle(std::move(*s));
      continue;
    }
    if (std::holds_alternative<Start>(*m)) continue;  // a second answer to a repeated ready
    ++dropped_;
    last_rejection_ = "a message out of turn";
  }
  return AgentProcessEnd::world_silent;
}

}  // namespace interrap::domains::remote
