#pragma once
// Pattern selection (section 4.3): choose the one active pattern that executes in a cycle.
//
// Two strategies from the paper: static priorities by Maslow class, and dynamic priorities computed
// from the degree of satisfaction (DoS). Both break ties the same deterministic way: the pattern
// activated first wins (lowest instance id), so a run is a function of its inputs.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "reactor/pattern.h"

namespace interrap::reactor {

/// What a strategy knows of one runnable pattern instance.
struct SelectionCandidate {
  std::uint64_t instance = 0;  ///< instance id: activation order
  std::int32_t pattern = -1;   ///< index in the library
  MaslowClass maslow_class = MaslowClass::task;
  double dos = 0.0;                  ///< degree of satisfaction in [0, 1], when the strategy needs it
  std::uint64_t cycles_waiting = 0;  ///< cycles since the instance last executed (or was activated)
  std::uint64_t cycles_run = 0;      ///< cycles the instance has executed: the resources it consumed
};

/// A named numeric parameter with its range, so tools (interrap tune) can list and sweep them.
struct SelectionParameter {
  std::string name;
  double value = 0.0;
  double lower = 0.0;
  double upper = 1.0;
  std::string description;
};

/// The select_pattern function of Fig. 5: picks one candidate.
class SelectionStrategy {
 public:
  virtual ~SelectionStrategy() = default;
  /// The index of the chosen candidate; `candidates` is never empty.
  virtual std::size_t select(std::span<const SelectionCandidate> candidates) const = 0;
  /// True when candidates need their DoS computed (it costs a condition evaluation per candidate).
  virtual bool needs_degree_of_satisfaction() const { return false; }
  virtual std::string_view name() const = 0;
  /// The tunable parameters; empty for strategies without any.
  virtual std::vector<SelectionParameter> parameters() const { return {}; }
  /// Sets a parameter by name; false when there is no such parameter.
  virtual bool set_parameter(std::string_view name, double value) {
    (void)name;
    (void)value;
    return false;
  }
};

/// Static priorities: physical > task > social > optimisation (the Maslow pyramid), then activation order.
class StaticPrioritySelection final : public SelectionStrategy {
 public:
  std::size_t select(std::span<const SelectionCandidate> candidates) const override;
  std::string_view name() const override { return "static"; }
};

/// Dynamic priorities from the degree of satisfaction (section 4.3: "a function of the amount of
/// resources consumed by the pattern, and of how much of the goal ... has already been achieved"):
///   priority = class_weight[class] + dos_weight * DoS + resource_weight * min(cycles_run, 100) / 100
///              + waiting_weight * min(cycles_waiting, 100) / 100
/// A negative dos_weight favours patterns far from their goal, a positive one patterns close to
/// finishing; a negative resource_weight lowers patterns that have used many cycles (a positive one
/// lets them finish what they started); waiting_weight keeps long-waiting patterns from starving.
class DynamicPrioritySelection final : public SelectionStrategy {
 public:
  DynamicPrioritySelection();
  std::size_t select(std::span<const SelectionCandidate> candidates) const override;
  bool needs_degree_of_satisfaction() const override { return true; }
  std::string_view name() const override { return "dynamic"; }
  std::vector<SelectionParameter> parameters() const override;
  bool set_parameter(std::string_view name, double value) override;

  double priority(const SelectionCandidate& c) const;

 private:
  std::array<double, 4> class_weight_{3.0, 2.0, 1.0, 0.0};
  double dos_weight_ = -0.5;
  double resource_weight_ = 0.0;
  double waiting_weight_ = 0.25;
};

}  // namespace interrap::reactor
