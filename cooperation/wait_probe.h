#pragma once
// Deadlocks found by the agents themselves: Chandy, Misra and Haas's edge chasing (K. M. Chandy, J.
// Misra, L. M. Haas, "Distributed Deadlock Detection", ACM TOCS 1(2), 1983) for one wait per agent. Each
// agent knows only its own out-edge, whom it waits for now; nobody sees the wait-for graph.
//
// An agent that starts to wait tells the one it waits for (inform waiting_for(Me, You)), so the other
// knows someone waits for it. While it waits it sends a probe along its edge every probe_interval:
//
//   inform   probe(Initiator, Sequence, path(A1, ..., Ak))   conversation "probe:<Initiator>#<Sequence>"
//
// An agent that receives a probe and waits itself passes it on along its own edge with its name added
// to the path; an agent that waits for nobody drops it. A probe that comes back to its initiator has
// gone round a cycle of waits: the path is that cycle, as the agents' edges were when the probe passed
// them. To find each cycle once, an agent drops the probes of initiators with a greater name than its
// own while it waits: every member of a cycle probes, so the probe of the member with the smallest name
// goes round, and only that member reports the cycle. A lost probe costs one probe_interval.
// A probe that passes an agent twice (the path meets itself without coming back to its initiator, a
// wait for a cycle the initiator is not in) is dropped.
//
// An agent may give a note about itself (set_note: where it is, what it needs), which travels with the
// probe as a fourth argument, notes(N1, ..., Nk), one per agent of the path (`none` for an agent without
// one); the finder of a cycle then knows of every member what the member said, without asking. A probe
// whose agents gave no note has no fourth argument.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cooperation/message.h"
#include "cooperation/transport.h"

namespace interrap::cooperation {

/// How often probes go out. Times are simulated seconds.
struct ProbePolicy {
  double probe_after = 0.0;     ///< an agent probes once it has waited this long for the same agent
  double probe_interval = 5.0;  ///< and again this often while it still waits for it
};

/// What one agent's edge chasing did so far.
struct ProbeCounters {
  std::uint64_t probes_sent = 0;       ///< probes started by this agent
  std::uint64_t probes_forwarded = 0;  ///< probes of others passed on
  std::uint64_t probes_dropped = 0;    ///< probes not passed on (no edge, a smaller name, a loop)
  std::uint64_t cycles_found = 0;
};

/// A cycle of waits one agent found: cycle[i] waits for cycle[i + 1], the last for the first; the
/// finder is cycle[0].
struct WaitCycle {
  std::vector<std::string> cycle;
  /// What each member said about itself (set_note) when the probe passed it, `none` when nothing.
  std::vector<kb::Term> notes;
  double found_at = 0.0;
  friend bool operator==(const WaitCycle&, const WaitCycle&) = default;
};

/// True for a message of this protocol: inform probe(...) or inform waiting_for(...).
bool is_wait_probe_message(const Message& message);

/// One agent's side of the edge chasing. The transport must outlive it.
class WaitForProbes {
 public:
  WaitForProbes(std::string name, Transport& transport, ProbePolicy policy = {});
  const std::string& name() const { return name_; }
  /// Whom the agent waits for from `now` on; nullopt: nobody. A new edge is told to the agent waited
  /// for at once (waiting_for(Me, You)); setting the same edge again changes nothing.
  void wait_for(std::optional<std::string> other, double now);
  /// The note this agent adds to every probe it sends or passes on (nullopt: none).
  void set_note(std::optional<kb::Term> note) { note_ = std::move(note); }
  /// Whom the agent waits for, if anyone.
  const std::optional<std::string>& waits_for() const { return waits_for_; }
  /// Handles one message of the protocol, received at `now`.
  void handle(const Message& message, double now);
  /// Sends the agent's probe when it is due.
  void step(double now);
  /// Receives the agent's messages due by `now`, handles them, then step(now). Messages of other
  /// protocols are moved to `others` when given, and dropped otherwise.
  void update(double now, std::vector<Delivery>* others = nullptr);
  /// The cycles found since the last take, in the order found.
  std::vector<WaitCycle> take_cycles();
  /// The agents that told this one they wait for it and have not said otherwise since, sorted.
  std::vector<std::string> waited_by() const;
  const ProbeCounters& counters() const { return counters_; }

 private:
  void send_probe(const std::string& initiator, std::int64_t sequence, const std::vector<kb::Term>& path,
                  const std::vector<kb::Term>& notes, double now);

  std::string name_;
  Transport& transport_;
  ProbePolicy policy_;
  std::optional<std::string> waits_for_;
  std::optional<kb::Term> note_;
  double waiting_since_ = 0.0;
  double next_probe_ = 0.0;
  std::int64_t sequence_ = 0;
  std::vector<std::pair<std::string, double>> waited_by_;  // who said it waits for this agent, since
  std::vector<WaitCycle> cycles_;
  ProbeCounters counters_;
  std::vector<Delivery> inbox_;
};

}  // namespace interrap::cooperation
