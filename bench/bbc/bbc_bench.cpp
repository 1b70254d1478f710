// Benchmarks of the behaviour-based component's control cycle (Fig. 5).
//
// Anchor: BehaviorTree.CPP 4.10 on this machine kind ticks a ReactiveFallback of 50 ReactiveSequences
// (a condition and an action each, 151 nodes, every child visited) about 43,000 times a second (23 us a
// tick). BM_BbcReactive/50 is the same shape as patterns of behaviour; BM_BbcScale shows what a cycle
// costs as the library and the world model grow.

#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bbc/reactive_case.h"
#include "kb/blackboard.h"
#include "reactor/behaviour_component.h"
#include "reactor/pattern_library.h"

namespace {

using namespace interrap;

using bench::BenchWorld;
using bench::make_library;

// 50 reactors (bench/bbc/reactive_case.h): every cycle the perception rewrites all 50 reading facts,
// exactly one of them hot, so every activation condition is evaluated again and one reactor acts.
void BM_BbcReactive(benchmark::State& state) {
  bench::ReactiveCase reactive(static_cast<int>(state.range(0)));
  for (auto _ : state)
    reactive.cycle();
  if (reactive.actions() + 2 < static_cast<std::uint64_t>(state.iterations())) {
    state.SkipWithError("a cycle did not execute its reactor");
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["cycles_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["actions"] = static_cast<double>(reactive.actions());
}
BENCHMARK(BM_BbcReactive)->Arg(50)->ArgName("patterns");

// `patterns` reactors over `facts` facts spread over facts/10 predicates obs_g(K, V), 10 facts each.
// Reactor i reads obs_(i mod g): `:activation obs_g(K, V) and V > 990 :exec_body ex(act(K))`. Every
// cycle 1% of the facts get a new random value in 0..999, so about 1% of the values are hot.
void BM_BbcScale(benchmark::State& state) {
  const int patterns = static_cast<int>(state.range(0));
  const int facts = static_cast<int>(state.range(1));
  const int groups = std::max(1, facts / 10);
  std::string text;
  for (int i = 0; i < patterns; ++i) {
    text += "(PoB s" + std::to_string(i) + " :type reactor :activation obs_" + std::to_string(i % groups) +
            "(K, V) and V > 990 :exec_body ex(act(K)))\n";
  }
  reactor::PatternLibrary library = make_library(text);
  kb::Blackboard blackboard;
  BenchWorld world;
  std::vector<kb::Symbol> predicates;
  for (int g = 0; g < groups; ++g)
    predicates.push_back(kb::Symbol::intern("obs_" + std::to_string(g)));
  std::vector<std::int64_t> values(static_cast<std::size_t>(facts));
  std::mt19937_64 random(42);
  std::uniform_int_distribution<int> value(0, 999), which(0, facts - 1);
  bool initialised = false;
  const int changes = std::max(1, facts / 100);
  world.perception = [&](kb::FactBase& wm) {
    if (!initialised) {
      for (int k = 0; k < facts; ++k) {
        values[static_cast<std::size_t>(k)] = value(random);
        const kb::Term f[2]{kb::Term::integer(k), kb::Term::integer(values[static_cast<std::size_t>(k)])};
        wm.assert_fact(predicates[static_cast<std::size_t>(k % groups)], f);
      }
      initialised = true;
      return;
    }
    for (int c = 0; c < changes; ++c) {
      const int k = which(random);
      auto& v = values[static_cast<std::size_t>(k)];
      const kb::Term old_fact[2]{kb::Term::integer(k), kb::Term::integer(v)};
      v = value(random);
      const kb::Term new_fact[2]{kb::Term::integer(k), kb::Term::integer(v)};
      wm.replace_fact(predicates[static_cast<std::size_t>(k % groups)], old_fact, new_fact);
    }
  };
  reactor::BehaviourComponent bbc(library, blackboard.behaviour_view(), world,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  bbc.run_cycle();  // the first cycle loads every fact and evaluates every activation condition
  double active = 0;
  for (auto _ : state) {
    bbc.run_cycle();
    active += static_cast<double>(bbc.active_count());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["changes_per_cycle"] = changes;
  state.counters["mean_active"] = active / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BbcScale)
    ->ArgsProduct({{10, 100, 1000}, {100, 10000}})
    ->ArgNames({"patterns", "facts"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {
// The perception of BM_BbcReactive alone (no patterns read it): what rewriting 50 facts costs.
void BM_BbcReactivePerceptionOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  reactor::PatternLibrary library =
      make_library("(PoB idle :type reactor :activation never :exec_body ex(act(0)))\n");
  kb::Blackboard blackboard;
  BenchWorld world;
  const kb::Symbol reading = kb::Symbol::intern("reading");
  std::int64_t cycle = 0;
  world.perception = [&](kb::FactBase& wm) {
    const std::int64_t was_hot = (cycle - 1) % n, is_hot = cycle % n;  // as in BM_BbcReactive
    for (int i = 0; i < n; ++i) {
      const kb::Term old_fact[3]{kb::Term::integer(i), kb::Term::integer(cycle - 1),
                                 kb::Term::integer(was_hot == i)};
      const kb::Term new_fact[3]{kb::Term::integer(i), kb::Term::integer(cycle),
                                 kb::Term::integer(is_hot == i)};
      wm.replace_fact(reading, old_fact, new_fact);
    }
  };
  reactor::BehaviourComponent bbc(library, blackboard.behaviour_view(), world,
                                  std::make_unique<reactor::StaticPrioritySelection>());
  for (auto _ : state) {
    ++cycle;
    bbc.run_cycle();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BbcReactivePerceptionOnly)->Arg(50)->ArgName("facts");
}  // namespace

BENCHMARK_MAIN();
