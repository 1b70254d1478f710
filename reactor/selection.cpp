#include "reactor/selection.h"

#include <algorithm>

namespace interrap::reactor {

std::size_t StaticPrioritySelection::select(std::span<const SelectionCandidate> candidates) const {
  std::size_t best = 0;
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    const auto& c = candidates[i];
    const auto& b = candidates[best];
    if (c.maslow_class < b.maslow_class || (c.maslow_class == b.maslow_class && c.instance < b.instance))
      best = i;
  }
  return best;
}

DynamicPrioritySelection::DynamicPrioritySelection() = default;

namespace {
// Cycles counted by the priority's resource and waiting terms, as a fraction of this horizon: a
// pattern that has run or waited 100 cycles (10 s of the KHEPERA's 0.1 s cycle, 100 grid steps) has
// the whole weight, so neither term grows without bound over a long run.
constexpr std::uint64_t kCycleHorizon = 100;

double cycle_fraction(std::uint64_t cycles) {
  return static_cast<double>(std::min(cycles, kCycleHorizon)) / static_cast<double>(kCycleHorizon);
}
}  // namespace

double DynamicPrioritySelection::priority(const SelectionCandidate& c) const {
  return class_weight_[static_cast<std::size_t>(c.maslow_class)] + dos_weight_ * c.dos +
         resource_weight_ * cycle_fraction(c.cycles_run) + waiting_weight_ * cycle_fraction(c.cycles_waiting);
}

std::size_t DynamicPrioritySelection::select(std::span<const SelectionCandidate> candidates) const {
  std::size_t best = 0;
  double best_priority = priority(candidates[0]);
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    const double p = priority(candidates[i]);
    if (p > best_priority || (p == best_priority && candidates[i].instance < candidates[best].instance)) {
      best = i;
      best_priority = p;
    }
  }
  return best;
}

std::vector<SelectionParameter> DynamicPrioritySelection::parameters() const {
  return {
      {"class_weight.physical", class_weight_[0], 0.0, 10.0,
       "base priority of physical patterns (avoid harm)"},
      {"class_weight.task", class_weight_[1], 0.0, 10.0, "base priority of task patterns (transport orders)"},
      {"class_weight.social", class_weight_[2], 0.0, 10.0, "base priority of social patterns (help others)"},
      {"class_weight.optimisation", class_weight_[3], 0.0, 10.0, "base priority of optimisation patterns"},
      {"dos_weight", dos_weight_, -5.0, 5.0,
       "weight of the degree of satisfaction (how much of the goal is achieved)"},
      {"resource_weight", resource_weight_, -5.0, 5.0,
       "weight of the cycles a pattern has run (the resources it consumed, up to 100)"},
      {"waiting_weight", waiting_weight_, 0.0, 5.0, "weight of the cycles a pattern has waited (up to 100)"},
  };
}

bool DynamicPrioritySelection::set_parameter(std::string_view name, double value) {
  static constexpr std::array<std::string_view, 4> kClasses{
      "class_weight.physical", "class_weight.task", "class_weight.social", "class_weight.optimisation"};
  for (std::size_t i = 0; i < kClasses.size(); ++i) {
    if (name == kClasses[i]) {
      class_weight_[i] = value;
      return true;
    }
  }
  if (name == "dos_weight") {
    dos_weight_ = value;
    return true;
  }
  if (name == "resource_weight") {
    resource_weight_ = value;
    return true;
  }
  if (name == "waiting_weight") {
    waiting_weight_ = value;
    return true;
  }
  return false;
}

}  // namespace interrap::reactor
