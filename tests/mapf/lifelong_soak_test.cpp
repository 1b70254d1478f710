// Label soak (ctest -L soak): the lifelong fleet runs long with its memory flat after the warm-up.
// 200 agents for 5,000 steps on the warehouse; resident memory (VmRSS) may grow by at most 8 MiB from
// the end of the warm-up (the first 10 % of the steps) to the end, as docs/reliability.md asks of the
// dock's soak run. `interrap mapf ... --lifelong --steps 10000` with 400 agents prints the same figures
// (docs/warehouse.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/address_sanitizer.h"
#include "tests/mapf/seeded_fleet.h"
#include "warehouse/fleet.h"
#include "warehouse/lifelong.h"
#include "warehouse/movingai.h"

namespace {

using namespace interrap::warehouse;

TEST(LifelongSoak, TwoHundredAgentsFiveThousandStepsMemoryFlat) {
  const auto fleet = test_fleets::seeded_warehouse_fleet(200, 9);
  if (!fleet) GTEST_SKIP() << "no movingai data at " << test_fleets::kWarehouseMap;
  const GridMap* map = &fleet->map;
  const std::vector<Cell>& starts = fleet->starts;
  LifelongOptions options;
  options.steps = 5000;
  options.seed = 9;
  options.threads = 2;
  const LifelongRun run = run_lifelong(*map, starts, options);
  const LifelongStatistics& s = run.statistics;
  EXPECT_EQ(s.collisions, 0u);
  EXPECT_GT(s.tasks_finished, 5000u);
  ASSERT_GT(s.rss_warm_kib, 0);
  // Under AddressSanitizer freed blocks wait in its quarantine (256 MiB by default) and stay resident:
  // the resident set grows whatever the fleet does (91 MiB here), so it says nothing there.
  if (!INTERRAP_UNDER_ASAN) {
    EXPECT_LE(s.rss_end_kib - s.rss_warm_kib, 8 * 1024)
        << "warm-up " << s.rss_warm_kib << " KiB, end " << s.rss_end_kib << " KiB";
  }
}

}  // namespace
