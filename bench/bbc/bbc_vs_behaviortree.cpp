// The BBC against BehaviorTree.CPP 4 doing the same work, in one process (issue 16). Built only when
// find_package(behaviortree_cpp 4) finds BehaviorTree.CPP (not a Debian package); nothing else of
// interrap depends on it.
//
// The tree: a ReactiveFallback of `patterns` ReactiveSequences [Reading_i, Act_i]. Every tick the
// harness writes the `patterns` readings to the tree's blackboard, exactly one of them 1 (the same
// rotation as the BBC's perception, bench/bbc/reactive_case.h), and ticks once: the readings before
// the hot one fail, the hot one's Act runs, and the fallback stops there. So the tree reads half the
// conditions on average where the BBC evaluates every activation condition: a ratio in the tree's
// favour. The BBC side is BM_BbcReactive's case.
//
// By default the two benchmarks run interleaved at random, 10 repetitions each; the program then
// prints the ratio of the medians (BehaviorTree.CPP's tick over the BBC's cycle, CPU time). Flags of
// Google Benchmark override the defaults.

#include <behaviortree_cpp/bt_factory.h>
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/bbc/reactive_case.h"

namespace {

class Reading final : public BT::ConditionNode {
 public:
  Reading(const std::string& name, const BT::NodeConfig& config) : BT::ConditionNode(name, config) {}
  static BT::PortsList providedPorts() { return {BT::InputPort<int>("value")}; }
  BT::NodeStatus tick() override {
    const BT::Expected<int> v = getInput<int>("value");
    return v && *v == 1 ? BT::NodeStatus::SUCCESS : BT::NodeStatus::FAILURE;
  }
};

std::uint64_t acts = 0;

class Act final : public BT::SyncActionNode {
 public:
  Act(const std::string& name, const BT::NodeConfig& config) : BT::SyncActionNode(name, config) {}
  static BT::PortsList providedPorts() { return {}; }
  BT::NodeStatus tick() override {
    ++acts;
    return BT::NodeStatus::SUCCESS;
  }
};

std::string tree_xml(int n) {
  std::string xml = R"(<root BTCPP_format="4"><BehaviorTree ID="Main"><ReactiveFallback>)";
  for (int i = 0; i < n; ++i) {
    xml += R"(<ReactiveSequence><Reading value="{r)" + std::to_string(i) + R"(}"/><Act/></ReactiveSequence>)";
  }
  return xml + "</ReactiveFallback></BehaviorTree></root>";
}

void BM_BehaviorTreeCpp(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BT::BehaviorTreeFactory factory;
  factory.registerNodeType<Reading>("Reading");
  factory.registerNodeType<Act>("Act");
  BT::Tree tree = factory.createTreeFromText(tree_xml(n));
  const BT::Blackboard::Ptr board = tree.rootBlackboard();
  std::vector<std::string> keys;
  for (int i = 0; i < n; ++i)
    keys.push_back("r" + std::to_string(i));
  std::int64_t tick = 0;
  acts = 0;
  for (auto _ : state) {
    ++tick;
    const std::int64_t hot = interrap::bench::ReactiveCase::hot(tick, n);
    for (int i = 0; i < n; ++i)
      board->set<int>(keys[static_cast<std::size_t>(i)], hot == i ? 1 : 0);
    tree.tickOnce();
  }
  if (acts + 2 < static_cast<std::uint64_t>(state.iterations())) state.SkipWithError("a tick did not act");
  state.counters["actions"] = static_cast<double>(acts);
}
BENCHMARK(BM_BehaviorTreeCpp)->Arg(50)->ArgName("patterns");

void BM_Bbc(benchmark::State& state) {
  interrap::bench::ReactiveCase reactive(static_cast<int>(state.range(0)));
  for (auto _ : state)
    reactive.cycle();
  if (reactive.actions() + 2 < static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a cycle did not execute its reactor");
  state.counters["actions"] = static_cast<double>(reactive.actions());
}
BENCHMARK(BM_Bbc)->Arg(50)->ArgName("patterns");

// The console report, and the medians kept for the ratio.
class RatioReporter final : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median")
        medians[r.run_name.function_name] = r.GetAdjustedCPUTime();
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> medians;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::string repetitions = "--benchmark_repetitions=10";
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  if (argc == 1) {
    args.push_back(repetitions.data());
    args.push_back(interleave.data());
  }
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const auto bt = reporter.medians.find("BM_BehaviorTreeCpp");
  const auto bbc = reporter.medians.find("BM_Bbc");
  if (bt != reporter.medians.end() && bbc != reporter.medians.end() && bbc->second > 0) {
    std::printf("BehaviorTree.CPP tick / BBC cycle (medians, CPU time, one run): %.2f\n",
                bt->second / bbc->second);
  } else {
    std::printf("no ratio: run both benchmarks with repetitions (--benchmark_repetitions=N)\n");
  }
  benchmark::Shutdown();
  return 0;
}
