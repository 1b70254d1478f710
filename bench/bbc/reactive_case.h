#pragma once
// What bbc_bench and the BehaviorTree.CPP comparison (bbc_vs_behaviortree) share: a WIF whose
// perception the benchmark sets, and the reactive case of issue 16. `patterns` reactors, reactor i:
// `:activation reading(i, C, 1) :exec_body ex(act(i))`; every cycle the perception rewrites all the
// reading facts (C is the cycle number) and exactly one has the flag 1, so every activation condition
// is evaluated again and one reactor runs its action.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "kb/blackboard.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"

namespace interrap::bench {

inline const std::vector<reactor::PrimitiveSignature>& bench_primitives() {
  static const std::vector<reactor::PrimitiveSignature> table{{"act", 1, "the benchmark's one action"}};
  return table;
}

// A WIF whose perception is a function the benchmark sets, and whose one action succeeds.
class BenchWorld : public reactor::WorldInterface {
 public:
  std::span<const reactor::PrimitiveSignature> primitives() const override { return bench_primitives(); }
  reactor::ActionStatus execute(kb::Symbol, std::span<const kb::Term>) override {
    ++actions;
    return reactor::ActionStatus::success;
  }
  void perceive(kb::FactBase& world) override { perception(world); }

  std::function<void(kb::FactBase&)> perception;
  std::uint64_t actions = 0;
};

inline reactor::PatternLibrary make_library(const std::string& text) {
  reactor::PatternLibrary library;
  kb::Diagnostics diagnostics;
  library.add_text(text, "bench.pob", diagnostics);
  library.check(bench_primitives(), diagnostics);
  if (diagnostics.has_errors()) throw std::runtime_error(diagnostics.format());
  return library;
}

inline std::string reactive_patterns(int n) {
  std::string text;
  for (int i = 0; i < n; ++i) {
    text += "(PoB r" + std::to_string(i) + " :type reactor :activation reading(" + std::to_string(i) +
            ", C, 1) :exec_body ex(act(" + std::to_string(i) + ")))\n";
  }
  return text;
}

// The reactive case: its BBC, its world, its cycle.
class ReactiveCase {
 public:
  explicit ReactiveCase(int n) : n_(n), library_(make_library(reactive_patterns(n))) {
    world_.perception = [this](kb::FactBase& wm) { perceive(wm); };
  }
  /// One BBC cycle: perception (n replaces), selection, the hot reactor's action.
  void cycle() {
    ++cycle_;
    bbc_.run_cycle();
  }
  std::uint64_t actions() const { return world_.actions; }
  /// The reading that is hot in cycle `c` (the same rotation in the BehaviorTree.CPP twin).
  static std::int64_t hot(std::int64_t c, int n) { return c % n; }

 private:
  void perceive(kb::FactBase& wm) {
    // Which reading was and is hot, computed once: inside the loop the compiler must assume
    // replace_fact may change `cycle_` and would divide twice per fact, timing the harness.
    const std::int64_t was_hot = hot(cycle_ - 1, n_), is_hot = hot(cycle_, n_);
    for (int i = 0; i < n_; ++i) {
      const std::int64_t hot_before = was_hot == i ? 1 : 0;
      const std::int64_t now_hot = is_hot == i ? 1 : 0;
      const kb::Term old_fact[3]{kb::Term::integer(i), kb::Term::integer(cycle_ - 1),
                                 kb::Term::integer(hot_before)};
      const kb::Term new_fact[3]{kb::Term::integer(i), kb::Term::integer(cycle_), kb::Term::integer(now_hot)};
      wm.replace_fact(reading_, old_fact, new_fact);
    }
  }

  int n_;
  std::int64_t cycle_ = 0;
  kb::Symbol reading_ = kb::Symbol::intern("reading");
  reactor::PatternLibrary library_;
  kb::Blackboard blackboard_;
  BenchWorld world_;
  reactor::BehaviourComponent bbc_{library_, blackboard_.behaviour_view(), world_,
                                   std::make_unique<reactor::StaticPrioritySelection>()};
};

}  // namespace interrap::bench
