#pragma once
// The world interface (WIF, section 4.1): the agent's only door to the world. The BBC executes named
// action primitives through it, reads perception from it into the world model, and exchanges messages.
//
// A WIF can be layered: a hardware interface underneath (set_speed, read_proximity_sensors, ...) and an
// abstraction interface on top (go, left_curve, walk_ahead ...) that implements its primitives with the
// ones below. LayeredWorldInterface is the base for such an upper layer.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kb/fact_base.h"
#include "kb/term.h"

namespace interrap::reactor {

/// The outcome of a primitive, as patterns test it with `return_status(name) = running|success|failure`.
enum class ActionStatus : std::uint8_t { running, success, failure };

std::string_view to_string(ActionStatus status);

/// One primitive a WIF offers: its name, arity and a one-line description for `interrap check`.
struct PrimitiveSignature {
  std::string name;
  std::uint32_t arity = 0;
  std::string description;
};

/// The interface the BBC talks to. Implementations are worlds (domains/) and test fixtures.
class WorldInterface {
 public:
  virtual ~WorldInterface() = default;

  /// The primitives `execute` accepts; the pattern checker resolves `ex(...)` against them.
  virtual std::span<const PrimitiveSignature> primitives() const = 0;

  /// Executes primitive `name(arguments)` (arity already checked) and returns its status now: success
  /// or failure for instantaneous actions, running for durative ones, whose later status arrives
  /// through `poll_status`.
  virtual ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) = 0;

  /// Writes the current perception into the world model. Implementations should change only what
  /// changed (see PerceptionWriter), so the journal stays small.
  virtual void perceive(kb::FactBase& world) = 0;

  /// Statuses of durative primitives that changed since the last call: (primitive name, status).
  virtual std::vector<std::pair<kb::Symbol, ActionStatus>> poll_status() { return {}; }

  /// Messages that arrived for this agent since the last call, each a kb term.
  virtual std::vector<kb::Term> receive() { return {}; }
  /// Sends a message (a kb term naming its receivers) to other agents.
  virtual void send(const kb::Term& message) { (void)message; }
};

/// An upper WIF layer over a lower one (section 4.1: an abstraction interface on a hardware interface).
/// By default it passes primitives, perception, status and messages through; subclasses implement their
/// own primitives with calls to `lower()`, or add to perception and communication.
class LayeredWorldInterface : public WorldInterface {
 public:
  explicit LayeredWorldInterface(WorldInterface& lower) : lower_(lower) {}
  void perceive(kb::FactBase& world) override { lower_.perceive(world); }
  std::vector<std::pair<kb::Symbol, ActionStatus>> poll_status() override { return lower_.poll_status(); }
  std::vector<kb::Term> receive() override { return lower_.receive(); }
  void send(const kb::Term& message) override { lower_.send(message); }

  std::span<const PrimitiveSignature> primitives() const override { return lower_.primitives(); }
  ActionStatus execute(kb::Symbol name, std::span<const kb::Term> arguments) override {
    return lower_.execute(name, arguments);
  }

 protected:
  WorldInterface& lower() { return lower_; }

 private:
  WorldInterface& lower_;
};

/// Brings the facts of some predicates in the world model to a new set while touching only the
/// differences: perception that did not change produces no journal entry.
class PerceptionWriter {
 public:
  explicit PerceptionWriter(kb::FactBase& world) : world_(world) {}

  /// Declares that the predicate is perceived: after `commit`, its facts are exactly those `add`ed.
  void own(kb::PredicateKey predicate);
  void add(kb::Symbol predicate, std::span<const kb::Term> arguments);
  void add(const kb::Term& atom) { add(atom.functor(), atom.arguments()); }
  /// Retracts the owned facts not added and asserts the added facts not present.
  void commit();

 private:
  kb::FactBase& world_;
  std::vector<kb::PredicateKey> owned_;
  std::vector<kb::Term> added_;
};

}  // namespace interrap::reactor
