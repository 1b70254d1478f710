#pragma once
// The wire protocol between a world process and its agent processes (docs/distribution.md, "The world
// as a remote interface"): the WIF of each agent served over the broker. Every message is an ACL
// message (cooperation/message.h) between the world, logged in as `world`, and one agent; its content
// is one of the terms below, in the kb's text form, which parse_message reads back.
//
//   agent -> world   ready                                  the agent process is up
//   world -> agent   start(Tracing)                         1: send the BBC's trace lines with each done
//   world -> agent   step(N, Now, percepts(C...), statuses(S...), inbox(M...))
//                                                          the agent's turn in world step N
//   agent -> world   execute(N, K, Primitive)               the K-th primitive of its cycle, name(args)
//   world -> agent   executed(N, K, Status)                 its status now: running, success, failure
//   agent -> world   done(N, sent(M...), trace(L...), report(Reactors, Selected, counters(c(Name,
//                    Value)...), motion(Seconds...)))
//                                                          the cycle is over
//   world -> agent   finish                                 the run is over: the agent process ends
//
// C is add(Fact), del(Fact) or set(Old, New) (a replace in place), in the order the world's interface
// made the changes, so that the agent's world model gets its facts in the same order as in one
// process; S is status(Name, Status). An empty list is its bare name (`inbox`). Nothing of the agent's
// knowledge base but what its WIF sends travels: the world never sees its mental or social model.
//
// Decoding never trusts its input: a term of another shape is an error with a reason, never a crash.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "cooperation/message.h"
#include "kb/fact_base.h"
#include "kb/term.h"
#include "reactor/world_interface.h"

namespace interrap::domains::remote {

/// The MQTT user name of the world process; no forklift may have it.
inline constexpr std::string_view kWorldName = "world";

/// One change of a perceived fact.
struct PerceptChange {
  enum class Kind : std::uint8_t { add, del, set };
  Kind kind = Kind::add;
  kb::Term fact;  ///< the fact added or deleted; for set, the new one
  kb::Term old;   ///< set: the fact it replaces in place
  friend bool operator==(const PerceptChange&, const PerceptChange&) = default;
};

struct Ready {};
struct Start {
  bool tracing = false;
};
struct StepRequest {
  std::uint64_t step = 0;
  double now = 0.0;
  std::vector<PerceptChange> percepts;
  std::vector<std::pair<kb::Symbol, reactor::ActionStatus>> statuses;
  std::vector<kb::Term> inbox;
};
struct Execute {
  std::uint64_t step = 0;
  std::uint64_t k = 0;
  kb::Term primitive;  ///< name or name(args)
};
struct Executed {
  std::uint64_t step = 0;
  std::uint64_t k = 0;
  reactor::ActionStatus status = reactor::ActionStatus::failure;
};
/// What an agent reports after each cycle for the run's summary.
struct AgentReport {
  std::uint64_t reactor_successes = 0;
  std::string selected;
  std::vector<std::pair<std::string, double>> counters;
  std::vector<double> motion_query_seconds;  ///< the queries since the last report
};
struct Done {
  std::uint64_t step = 0;
  std::vector<kb::Term> sent;
  std::vector<std::string> trace;
  AgentReport report;
};
struct Finish {};

/// Any message of the protocol.
using ProtocolMessage = std::variant<Ready, Start, StepRequest, Execute, Executed, Done, Finish>;

/// The content term of a protocol message.
kb::Term to_term(const ProtocolMessage& message);
/// Reads a content term; nullopt with `error` set ("step: expected 5 arguments, found 3") when it is not
/// one of the protocol's shapes.
std::optional<ProtocolMessage> from_term(const kb::Term& content, std::string& error);

/// The ACL message that carries `message` from `sender` to `receiver`.
cooperation::Message envelope(const ProtocolMessage& message, std::string sender, std::string receiver);

/// The changes of `journal` (a perception into an empty-at-start shadow base) as percept changes, in
/// order; a replace_fact's two halves become one set.
std::vector<PerceptChange> percept_changes(const kb::Journal& journal);
/// Makes the changes in `world`, as the world's interface made them in its shadow.
void apply_changes(std::span<const PerceptChange> changes, kb::FactBase& world);

}  // namespace interrap::domains::remote
