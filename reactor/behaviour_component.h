#pragma once
// The behaviour-based component (BBC): the control cycle of Fig. 5 over a checked pattern library.
//
// One call of run_cycle() is one pass of the loop:
//   WM(i+1)  := update_state(WM(i), PERC(i+1), ACT-REQ(i+1))
//   ACT(i+1) := det_active_pob(ACT(i), INACT(i), WM(i+1))
//   PoB(i+1) := select_pattern(ACT(i+1), WM(i+1))
//   WM(i+1)  := execute_pob(PoB(i+1), WM(i+1))
// Conditions are re-evaluated only when a predicate they read changed (the world model's journal and a
// predicate index), so a cycle costs what changed, not the size of the library. docs/behaviour.md
// gives the semantics chosen where the paper is silent.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kb/blackboard.h"
#include "kb/diagnostic.h"
#include "kb/query.h"
#include "reactor/pattern_library.h"
#include "reactor/selection.h"
#include "reactor/trace.h"
#include "reactor/world_interface.h"

namespace interrap::reactor {

/// kDefaultInstructionLimit: a step that runs this many statements without ending (no primitive outside
/// a block, or a block that never ends) is stopped with an error instead of hanging the agent. A real
/// step runs a handful; 10,000 leaves room for long atomic blocks and costs well under a millisecond.
inline constexpr std::uint32_t kDefaultInstructionLimit = 10000;

struct BehaviourOptions {
  std::uint32_t instruction_limit = kDefaultInstructionLimit;
  /// Writes one JSON line per cycle when set. Not owned.
  TraceSink* trace = nullptr;
  /// The agent's name in trace records.
  std::string agent = "agent";
};

/// A call(pbc, do(Goal)) made by a pattern, waiting for the PBC.
struct PlannerCall {
  std::uint64_t instance = 0;  ///< the calling instance
  kb::Term goal;               ///< Goal, with the caller's variables substituted
  std::uint64_t cycle = 0;
};

/// How an instance ended.
enum class Outcome : std::uint8_t { success, failure, aborted };
std::string_view to_string(Outcome outcome);

/// The end of a pattern instance that was requested from outside (the PBC's activation requests).
struct RequestOutcome {
  std::uint64_t request = 0;
  kb::Term call;
  Outcome outcome = Outcome::success;
  std::string reason;
};

/// A read-only description of an active instance, for tools and tests.
struct ActiveInstance {
  std::uint64_t id = 0;
  std::string name;  ///< `pattern(args)`
  std::int32_t pattern = -1;
  std::uint64_t parent = 0;  ///< 0 for a root
  bool suspended = false;    ///< waiting for patterns it activated
};

/// A runtime error (the instruction limit, an ungroundable fact): the pattern fails, the agent goes on.
struct RuntimeError {
  std::uint64_t cycle = 0;
  kb::Diagnostic diagnostic;
};

class BehaviourComponent {
 public:
  /// The library must be checked and outlive the component, as must the world model and the WIF. The
  /// library may grow (PatternLibrary::extend) while the component runs: new patterns count from the
  /// next cycle on.
  BehaviourComponent(const PatternLibrary& library, kb::BehaviourView view, WorldInterface& wif,
                     std::unique_ptr<SelectionStrategy> selection, BehaviourOptions options = {});
  ~BehaviourComponent();
  BehaviourComponent(const BehaviourComponent&) = delete;
  BehaviourComponent& operator=(const BehaviourComponent&) = delete;

  /// One pass of the BBC loop of Fig. 5.
  void run_cycle();

  /// An activation request from the PBC (ACT-REQ): `call` is `pattern(args)`, ground. It is delivered at
  /// the start of the next cycle; its end is reported through take_request_outcomes() with `request`.
  /// Returns false, activating nothing, when `call` names no pattern or has the wrong arity.
  bool request_activation(const kb::Term& call, std::uint64_t request);

  /// Ends the instance started by activation request `request` (and everything it activated) as
  /// aborted, with `reason`; its outcome is reported as for any request. False when no instance of that
  /// request is pending or active. Used by the PBC to drop a plan whose goal was withdrawn.
  bool abort_request(std::uint64_t request, std::string_view reason);

  /// Forgets the named patterns, which their library is about to retire (PatternLibrary::retire):
  /// their instances end as aborted (reported as usual), their pending requests and
  /// `return_status` facts go, and nothing of them stays in the component's indices. Call between
  /// cycles. Returns how many patterns it forgot.
  std::size_t forget_patterns(std::span<const kb::Symbol> names);

  /// A message from the agent's upper layers (the PBC's answer to a call, the CC's commitments): it is
  /// the fact `msg(message)` during the next cycle, as messages from other agents are.
  void post_message(const kb::Term& message);

  /// The messages from other agents that the last cycle read from the WIF (as msg(M) facts), in arrival
  /// order: how the layers above the BBC hear them (section 2: only the BBC touches the WIF). Valid
  /// until the next cycle.
  std::span<const kb::Term> received_messages() const;
  /// Sends a message of the upper layers (a kb term naming its receivers) to other agents through the
  /// WIF, now.
  void send_message(const kb::Term& message);

  /// Calls to the PBC made since the last take.
  std::vector<PlannerCall> take_planner_calls();
  /// Ends of requested instances since the last take.
  std::vector<RequestOutcome> take_request_outcomes();
  /// Runtime errors since the last take.
  std::vector<RuntimeError> take_runtime_errors();

  /// Reactor instances that ended in success: situations the BBC resolved on its own (the reactive
  /// path of section 3), such as a dodge around another robot.
  std::uint64_t reactor_successes() const;

  /// The number of cycles run.
  std::uint64_t cycle() const { return cycle_; }
  /// The active instances (ACT), in activation order.
  std::vector<ActiveInstance> active() const;
  /// The number of active instances, without describing them.
  std::size_t active_count() const;
  /// The instance selected in the last cycle, as `pattern(args)#id`, or empty.
  std::string last_selected() const;
  /// The instruction that ended the last cycle's step, as source text, or empty.
  std::string last_instruction() const;
  /// Where that instruction stands, as `file:line:col`, or empty.
  std::string last_position() const;
  SelectionStrategy& selection() { return *selection_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<SelectionStrategy> selection_;
  std::uint64_t cycle_ = 0;
};

}  // namespace interrap::reactor
