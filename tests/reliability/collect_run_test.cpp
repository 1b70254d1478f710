// Collecting compound terms during a run (RunOptions::collect_terms_after, kb::collect_compounds)
// changes nothing the agents do: crowded.yaml with cooperative agents and faults, collecting every few
// hundred new terms, writes the same trace as without collecting, in both worlds, and the collections
// free terms. Same process, same seed: ids are reused differently, so anything that depended on a
// term's id, or read a freed term, would show here.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "domains/faults.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/term.h"
#include "reactor/trace.h"

namespace interrap {
namespace {

struct Outcome {
  domains::RunSummary summary;
  std::vector<std::string> trace;
};

Outcome run(domains::WorldKind world, std::size_t collect_after) {
  kb::Diagnostics d;
  auto scenario =
      domains::load_scenario(std::string(INTERRAP_SOURCE_DIR) + "/domains/forks/scenarios/crowded.yaml", d);
  EXPECT_TRUE(scenario) << d.format();
  reactor::PatternLibrary library;
  EXPECT_TRUE(domains::load_forklift_library(world, library, d, /*planned=*/true)) << d.format();
  const auto plans = domains::ForksPlanLibrary::load(d);
  EXPECT_TRUE(plans) << d.format();
  reactor::MemoryTraceSink sink;
  domains::RunOptions options;
  options.world = world;
  options.seed = 3;
  options.steps = world == domains::WorldKind::grid ? 6000 : 12000;
  options.trace = &sink;
  options.layers = domains::forks_cooperative_layers(*plans);
  options.allocation = domains::contract_net_allocation();
  options.collect_terms_after = collect_after;
  for (const char* spec : {"crash:f3@100", "drop:0.1"}) {
    std::string error;
    auto f = domains::parse_fault_option(spec, *scenario, error);
    EXPECT_TRUE(f) << error;
    if (f) options.faults.push_back(*f);
  }
  domains::Simulation simulation(*scenario, library, options);
  Outcome r;
  r.summary = simulation.run();
  r.trace = std::move(sink.lines);
  return r;
}

class CollectDuringRun : public ::testing::TestWithParam<domains::WorldKind> {};

TEST_P(CollectDuringRun, ChangesNothingTheAgentsDo) {
  const Outcome plain = run(GetParam(), 0);
  const Outcome collected = run(GetParam(), 300);
  EXPECT_EQ(plain.summary.term_collections, 0u);
  EXPECT_EQ(collected.summary.term_collections_skipped, 0u);  // it runs in every build, ASan's too
  EXPECT_GE(collected.summary.term_collections, 4u);
  EXPECT_GT(collected.summary.terms_freed, 1000u);
  EXPECT_GT(plain.summary.orders_done, 0u);
  EXPECT_EQ(collected.summary.orders_done, plain.summary.orders_done);
  ASSERT_EQ(collected.trace.size(), plain.trace.size());
  for (std::size_t i = 0; i < plain.trace.size(); ++i)
    ASSERT_EQ(collected.trace[i], plain.trace[i]) << "line " << i + 1;
}

INSTANTIATE_TEST_SUITE_P(BothWorlds, CollectDuringRun,
                         ::testing::Values(domains::WorldKind::grid, domains::WorldKind::khepera),
                         [](const auto& info) {
                           return info.param == domains::WorldKind::grid ? std::string("grid")
                                                                         : std::string("khepera");
                         });

}  // namespace
}  // namespace interrap
