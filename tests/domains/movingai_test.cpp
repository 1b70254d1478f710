// The movingai readers (warehouse/movingai.h), the MAPF solution validator (warehouse/validator.h) and
// LaCAM3's result format (warehouse/lacam_result.h). Bad inputs are files under tests/mapf/ with the
// exact diagnostics they must give in NAME.expected.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "kb/diagnostic.h"
#include "warehouse/lacam_result.h"
#include "warehouse/movingai.h"
#include "warehouse/validator.h"

namespace {

using namespace interrap;
using namespace interrap::warehouse;

const std::filesystem::path kDataDir = std::filesystem::path(INTERRAP_SOURCE_DIR) / "tests" / "mapf";

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

GridMap good_map() {
  kb::Diagnostics d;
  std::optional<GridMap> map = parse_map(slurp(kDataDir / "good.map"), "good.map", d);
  EXPECT_TRUE(map) << d.format();
  return map.value_or(GridMap{});
}

TEST(MovingaiMap, GoodMapParsesToItsCells) {
  kb::Diagnostics d;
  const std::optional<GridMap> map = load_map((kDataDir / "good.map").string(), d);
  ASSERT_TRUE(map) << d.format();
  EXPECT_TRUE(d.empty());
  EXPECT_EQ(map->width, 6);
  EXPECT_EQ(map->height, 4);
  const char* rows[] = {"......", ".@@.T.", "......", "G.O..."};
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x)
      EXPECT_EQ(map->free(x, y), rows[y][x] == '.' || rows[y][x] == 'G') << x << "," << y;
  EXPECT_FALSE(map->free(-1, 0));
  EXPECT_FALSE(map->free(6, 0));
  EXPECT_FALSE(map->free(0, 4));
}

TEST(MovingaiMap, HugeHeaderWithoutRowsAllocatesNothing) {
  kb::Diagnostics d;
  EXPECT_FALSE(parse_map("type octile\nheight 16384\nwidth 16384\nmap\n...\n", "h.map", d));
  EXPECT_EQ(d.format(),
            "h.map:5:4: error: expected 16384 cells in the row of y=0, found 3\n"
            "h.map:6:1: error: expected 16384 rows after 'map', found 1\n");
  d.clear();
  EXPECT_FALSE(parse_map("type octile\nheight 0\nwidth 99999\nmap\n", "s.map", d));
  EXPECT_EQ(d.format(),
            "s.map:2:8: error: expected the height as a whole number from 1 to 16384, found '0'\n"
            "s.map:3:7: error: expected the width as a whole number from 1 to 16384, found '99999'\n");
}

TEST(MovingaiMap, MissingTypeLineAndMissingLastNewline) {
  kb::Diagnostics d;
  EXPECT_FALSE(parse_map("height 2\nwidth 2\nmap\n..\n..", "t.map", d));
  EXPECT_EQ(d.format(), "t.map:1:1: error: expected 'type octile', found 'height 2'\n");
  d.clear();
  EXPECT_FALSE(parse_map("type octile\nheight 3\nwidth 2\nmap\n..\n..", "n.map", d));
  EXPECT_EQ(d.format(), "n.map:6:3: error: expected 3 rows after 'map', found 2\n");
}

TEST(MovingaiMap, AcceptsWidthBeforeHeightAndCrLf) {
  kb::Diagnostics d;
  const std::optional<GridMap> map =
      parse_map("type octile\r\nwidth 2\r\nheight 1\r\nmap\r\n.S\r\n", "m.map", d);
  ASSERT_TRUE(map) << d.format();
  EXPECT_EQ(map->width, 2);
  EXPECT_EQ(map->height, 1);
  EXPECT_TRUE(map->free(0, 0));
  EXPECT_FALSE(map->free(1, 0));
}

TEST(MovingaiMap, EmptyAndBinaryInputsAreDiagnosedNotCrashed) {
  kb::Diagnostics d;
  EXPECT_FALSE(parse_map("", "e.map", d));
  EXPECT_EQ(d.format(), "e.map:1:1: error: expected 'type octile', found an empty file\n");
  d.clear();
  std::string binary = "type octile\nheight 1\nwidth 2\nmap\n.";
  binary += '\0';
  binary += '\n';
  EXPECT_FALSE(parse_map(binary, "z.map", d));
  EXPECT_EQ(d.format(),
            "z.map:5:2: error: expected a cell ('.', 'G', '@', 'O', 'T', 'S' or 'W'), found byte 0x00\n");
}

TEST(MovingaiScen, GoodScenParsesToItsRows) {
  kb::Diagnostics d;
  const std::optional<Scenario> scen = load_scen((kDataDir / "good.scen").string(), d);
  ASSERT_TRUE(scen) << d.format();
  EXPECT_EQ(scen->version, 1);
  ASSERT_EQ(scen->agents.size(), 3u);
  const ScenarioAgent& a = scen->agents[1];
  EXPECT_EQ(a.bucket, 1);
  EXPECT_EQ(a.map, "good.map");
  EXPECT_EQ(a.map_width, 6);
  EXPECT_EQ(a.map_height, 4);
  EXPECT_EQ(a.start_x, 5);
  EXPECT_EQ(a.start_y, 0);
  EXPECT_EQ(a.goal_x, 0);
  EXPECT_EQ(a.goal_y, 3);
  EXPECT_DOUBLE_EQ(a.optimal, 5.82842712);
  EXPECT_EQ(a.position, (kb::SourcePosition{3, 1}));
  EXPECT_EQ(a.field(ScenField::start_x), (kb::SourcePosition{3, 16}));
  // The third row is space separated, after a blank line.
  EXPECT_EQ(scen->agents[2].position.line, 5u);
  EXPECT_EQ(scen->agents[2].field(ScenField::goal_y), (kb::SourcePosition{5, 22}));
  EXPECT_EQ(scen->agents[2].goal_y, 0);

  const std::optional<std::vector<ScenarioAgent>> agents = select_agents(*scen, good_map(), 2, d);
  ASSERT_TRUE(agents) << d.format();
  ASSERT_EQ(agents->size(), 2u);
  EXPECT_EQ((*agents)[1].start_x, 5);
}

TEST(MovingaiScen, WithoutVersionLineAndWithCrLf) {
  kb::Diagnostics d;
  const std::optional<Scenario> scen = load_scen((kDataDir / "noversion.scen").string(), d);
  ASSERT_TRUE(scen) << d.format();
  EXPECT_EQ(scen->version, 0);
  ASSERT_EQ(scen->agents.size(), 2u);
  EXPECT_DOUBLE_EQ(scen->agents[0].optimal, 7.0);
  EXPECT_DOUBLE_EQ(scen->agents[1].optimal, 5.82842712);
}

TEST(MovingaiScen, MoreAgentsThanRowsIsAnError) {
  kb::Diagnostics d;
  const std::optional<Scenario> scen = load_scen((kDataDir / "good.scen").string(), d);
  ASSERT_TRUE(scen);
  EXPECT_FALSE(select_agents(*scen, good_map(), 4, d));
  EXPECT_EQ(d.format(),
            scen->file + ":1:1: error: expected at most 3 agents (the rows of the file), asked for 4\n");
  d.clear();
  EXPECT_FALSE(select_agents(*scen, good_map(), 0, d));
  EXPECT_EQ(d.format(), scen->file + ":1:1: error: expected at least 1 agent, asked for 0\n");
}

TEST(MovingaiScen, MissingFileIsOneDiagnostic) {
  kb::Diagnostics d;
  EXPECT_FALSE(load_scen((kDataDir / "no-such.scen").string(), d));
  EXPECT_EQ(d.error_count(), 1u);
  EXPECT_FALSE(load_map((kDataDir / "no-such.map").string(), d));
  EXPECT_EQ(d.error_count(), 2u);
}

// Every bad_*.map / bad_*.scen / *.map under tests/mapf with a NAME.expected gives exactly those
// diagnostics; a scenario that parses is checked against good.map with all its rows as agents.
TEST(MovingaiBadInputs, EachGivesItsExpectedDiagnostics) {
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kDataDir)) {
    const std::filesystem::path path = entry.path();
    if (path.extension() != ".expected") continue;
    const std::filesystem::path input = path.parent_path() / path.stem();
    const std::string name = input.filename().string();
    ASSERT_TRUE(std::filesystem::exists(input)) << name;
    kb::Diagnostics d;
    if (input.extension() == ".map") {
      EXPECT_FALSE(parse_map(slurp(input), name, d)) << name;
    } else if (input.extension() == ".scen") {
      std::optional<Scenario> scen = parse_scen(slurp(input), name, d);
      if (scen) {
        EXPECT_FALSE(select_agents(*scen, good_map(), static_cast<int>(scen->agents.size()), d)) << name;
      }
    } else {
      EXPECT_FALSE(parse_lacam_result(slurp(input), name, d)) << name;
    }
    EXPECT_EQ(d.format(), slurp(path)) << name;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

// --- the validator ------------------------------------------------------------------------------

// good.map:            0 1 2 3 4 5
//                   0  . . . . . .
//                   1  . @ @ . T .
//                   2  . . . . . .
//                   3  G . O . . .
struct Instance {
  GridMap map = good_map();
  std::vector<Cell> starts = {{0, 0}, {0, 2}, {3, 2}, {5, 3}};
  std::vector<Cell> goals = {{3, 0}, {0, 1}, {3, 1}, {5, 3}};
  Plan plan = {
      {{0, 0}, {0, 2}, {3, 2}, {5, 3}},
      {{1, 0}, {0, 1}, {3, 2}, {5, 2}},
      {{2, 0}, {0, 1}, {3, 1}, {5, 3}},
      {{3, 0}, {0, 1}, {3, 1}, {5, 3}},
  };
};

TEST(Validator, BfsDistances) {
  const GridMap map = good_map();
  const std::vector<int> d = bfs_distances(map, {0, 0});
  EXPECT_EQ(d[map.index(0, 0)], 0);
  EXPECT_EQ(d[map.index(3, 1)], 4);
  EXPECT_EQ(d[map.index(1, 1)], -1);  // blocked
  EXPECT_EQ(d[map.index(5, 3)], 8);
  EXPECT_EQ(d[map.index(2, 2)], 4);  // around the wall: down, down, right, right
  // Stopped at a cell: its distance and every nearer one's are the full search's, the farthest unsearched.
  const std::vector<int> near = bfs_distances(map, {0, 0}, Cell{2, 2});
  EXPECT_EQ(near[map.index(2, 2)], 4);
  EXPECT_EQ(near[map.index(0, 0)], 0);
  EXPECT_EQ(near[map.index(5, 3)], -1);
  for (std::size_t c = 0; c < d.size(); ++c)
    if (d[c] >= 0 && d[c] < 4) EXPECT_EQ(near[c], d[c]) << "cell " << c;
  // A blocked cell to stop at stops nothing.
  EXPECT_EQ(bfs_distances(map, {0, 0}, Cell{1, 1}), d);
}

TEST(Validator, ValidPlanPassesWithItsCosts) {
  const Instance in;
  const Validation v = validate(in.map, in.starts, in.goals, in.plan);
  EXPECT_TRUE(v.valid()) << ::testing::PrintToString(v.violations);
  EXPECT_EQ(v.costs, (std::vector<long>{3, 1, 2, 2}));  // agent 3 leaves its goal and comes back at t=2
  EXPECT_EQ(v.sum_of_costs, 8);
  EXPECT_EQ(v.makespan, 3);
  EXPECT_EQ(v.lower_bounds, (std::vector<long>{3, 1, 1, 0}));
  EXPECT_EQ(v.sum_of_costs_lb, 5);
  EXPECT_EQ(v.makespan_lb, 3);
}

std::vector<std::string> violations(const Instance& in) {
  return validate(in.map, in.starts, in.goals, in.plan).violations;
}

TEST(Validator, VertexConflict) {
  Instance in;
  in.plan[1][1] = {0, 2};  // agent 1 waits
  in.plan[2][0] = {2, 0};
  in.starts[1] = {0, 2};
  in.plan[1][0] = {0, 1};  // agent 0 goes down instead ...
  in.plan[1][1] = {0, 1};  // ... onto agent 1
  in.plan[2][0] = {0, 0};
  in.plan[3][0] = {3, 0};
  const std::vector<std::string> v = violations(in);
  ASSERT_FALSE(v.empty());
  EXPECT_EQ(v[0], "agent 0 and agent 1 both on (0, 1) at t=1");
}

TEST(Validator, EdgeConflict) {
  Instance in;
  in.starts = {{0, 0}, {1, 0}};
  in.goals = {{1, 0}, {0, 0}};
  in.plan = {{{0, 0}, {1, 0}}, {{1, 0}, {0, 0}}};
  EXPECT_EQ(violations(in),
            (std::vector<std::string>{"agent 0 and agent 1 swap (0, 0) and (1, 0) between t=0 and t=1"}));
}

TEST(Validator, FollowingIsNoConflict) {
  Instance in;
  in.starts = {{0, 0}, {1, 0}};
  in.goals = {{1, 0}, {2, 0}};
  in.plan = {{{0, 0}, {1, 0}}, {{1, 0}, {2, 0}}};
  EXPECT_TRUE(violations(in).empty());
}

TEST(Validator, JumpBlockedOutsideStartAndGoal) {
  Instance in;
  in.starts = {{0, 0}, {5, 0}, {3, 2}};
  in.goals = {{2, 0}, {5, 1}, {3, 0}};
  in.plan = {
      {{0, 0}, {5, 0}, {3, 3}},
      {{2, 0}, {5, 1}, {3, 2}},
      {{2, 0}, {4, 1}, {3, 1}},
      {{2, 0}, {5, 1}, {3, 1}},
  };
  EXPECT_EQ(violations(in), (std::vector<std::string>{
                                "agent 2 is on (3, 3) at t=0, not on its start (3, 2)",
                                "agent 2 ends on (3, 1) at t=3, not on its goal (3, 0)",
                                "agent 0 jumps from (0, 0) to (2, 0) between t=0 and t=1",
                                "agent 1 is on the blocked cell (4, 1) at t=2",
                            }));
  in.plan[2][2] = {3, -1};
  const std::vector<std::string> v = violations(in);
  EXPECT_NE(std::find(v.begin(), v.end(), "agent 2 is outside the map on (3, -1) at t=2"), v.end())
      << ::testing::PrintToString(v);
}

TEST(Validator, WrongAgentCountEmptyPlanAndUnreachableGoal) {
  Instance in;
  in.plan[2].pop_back();
  EXPECT_EQ(violations(in), (std::vector<std::string>{"t=2 gives 3 cells for 4 agents"}));
  in.plan.clear();
  EXPECT_EQ(violations(in), (std::vector<std::string>{"the plan has no time steps"}));

  kb::Diagnostics d;
  const std::optional<GridMap> walled = parse_map("type octile\nheight 1\nwidth 3\nmap\n.@.\n", "w.map", d);
  ASSERT_TRUE(walled) << d.format();
  const Validation v = validate(*walled, {{0, 0}}, {{2, 0}}, {{{0, 0}}});
  EXPECT_EQ(v.violations,
            (std::vector<std::string>{"agent 0 cannot reach its goal (2, 0) from its start (0, 0)",
                                      "agent 0 ends on (0, 0) at t=0, not on its goal (2, 0)"}));
  EXPECT_EQ(v.lower_bounds, (std::vector<long>{-1}));
}

// --- LaCAM3's result format --------------------------------------------------------------------

TEST(LacamResult, WritesLacamFormat) {
  const Instance in;
  const Validation v = validate(in.map, in.starts, in.goals, in.plan);
  const LacamResult r =
      make_lacam_result("tests/mapf/good.map", "interrap", in.starts, in.goals, in.plan, v, 12.5);
  EXPECT_EQ(format_lacam_result(r),
            "agents=4\n"
            "map_file=good.map\n"
            "solver=interrap\n"
            "solved=1\n"
            "soc=8\n"
            "soc_lb=5\n"
            "makespan=3\n"
            "makespan_lb=3\n"
            "comp_time=12.5\n"
            "starts=(0,0),(0,2),(3,2),(5,3),\n"
            "goals=(3,0),(0,1),(3,1),(5,3),\n"
            "solution=\n"
            "0:(0,0),(0,2),(3,2),(5,3),\n"
            "1:(1,0),(0,1),(3,2),(5,2),\n"
            "2:(2,0),(0,1),(3,1),(5,3),\n"
            "3:(3,0),(0,1),(3,1),(5,3),\n");
}

TEST(LacamResult, RoundTripThroughTheValidator) {
  const Instance in;
  const Validation v = validate(in.map, in.starts, in.goals, in.plan);
  const LacamResult r = make_lacam_result("good.map", "interrap", in.starts, in.goals, in.plan, v, 3);
  kb::Diagnostics d;
  const std::optional<LacamResult> back = parse_lacam_result(format_lacam_result(r), "r.txt", d);
  ASSERT_TRUE(back) << d.format();
  EXPECT_EQ(back->agents, 4);
  EXPECT_EQ(back->map_file, "good.map");
  EXPECT_EQ(back->solver, "interrap");
  EXPECT_TRUE(back->solved);
  EXPECT_EQ(back->soc, 8);
  EXPECT_EQ(back->soc_lb, 5);
  EXPECT_EQ(back->makespan, 3);
  EXPECT_EQ(back->makespan_lb, 3);
  EXPECT_DOUBLE_EQ(back->comp_time_ms, 3);
  EXPECT_EQ(back->starts, in.starts);
  EXPECT_EQ(back->goals, in.goals);
  EXPECT_EQ(back->solution, in.plan);
  const Validation again = validate(in.map, back->starts, back->goals, back->solution);
  EXPECT_TRUE(again.valid());
  EXPECT_EQ(again.sum_of_costs, back->soc);
  EXPECT_EQ(format_lacam_result(*back), format_lacam_result(r));
}

TEST(LacamResult, ReadsAFileAsLacamWritesIt) {
  // With LaCAM3's sum_of_loss, seed and free-form planner message lines.
  kb::Diagnostics d;
  const std::optional<LacamResult> r = load_lacam_result((kDataDir / "lacam_sample.txt").string(), d);
  ASSERT_TRUE(r) << d.format();
  EXPECT_EQ(r->agents, 2);
  EXPECT_EQ(r->solver, "planner");
  EXPECT_DOUBLE_EQ(r->comp_time_ms, 0.25);
  ASSERT_EQ(r->extra.size(), 3u);
  EXPECT_EQ(r->extra[0], (std::pair<std::string, std::string>{"sum_of_loss", "3"}));
  ASSERT_EQ(r->solution.size(), 3u);
  const Validation v = validate(good_map(), r->starts, r->goals, r->solution);
  EXPECT_TRUE(v.valid()) << ::testing::PrintToString(v.violations);
  EXPECT_EQ(v.sum_of_costs, r->soc);
  EXPECT_EQ(v.sum_of_costs_lb, r->soc_lb);
  EXPECT_EQ(v.makespan, r->makespan);
}

// Mutated good inputs (bytes flipped, dropped, duplicated; deterministic) give diagnostics or values,
// never a crash; what parses is consistent with itself. Run it under INTERRAP_SANITIZE for the real check.
TEST(MovingaiMutations, NeverCrash) {
  const std::string inputs[] = {slurp(kDataDir / "good.map"), slurp(kDataDir / "good.scen"),
                                slurp(kDataDir / "lacam_sample.txt")};
  const char alphabet[] = ".@GTx\n\r\t 0123456789-,():=\0";
  std::uint32_t state = 12345;
  const auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return state >> 8;
  };
  for (int round = 0; round < 3000; ++round) {
    const std::size_t which = static_cast<std::size_t>(round % 3);
    std::string text = inputs[which];
    const int edits = 1 + static_cast<int>(next() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = next() % text.size();
      switch (next() % 3) {
        case 0:
          text[at] = alphabet[next() % (sizeof alphabet - 1)];
          break;
        case 1:
          text.erase(at, 1 + next() % 8);
          break;
        default:
          text.insert(at, text.substr(at, 1 + next() % 16));
      }
    }
    kb::Diagnostics d;
    if (which == 0) {
      if (const std::optional<GridMap> map = parse_map(text, "m.map", d)) {
        EXPECT_EQ(map->blocked.size(), static_cast<std::size_t>(map->width) * map->height);
      } else {
        EXPECT_TRUE(d.has_errors());
      }
    } else if (which == 1) {
      if (const std::optional<Scenario> scen = parse_scen(text, "s.scen", d)) {
        const int n = static_cast<int>(scen->agents.size());
        if (n > 0 && !select_agents(*scen, good_map(), n, d)) {
          EXPECT_TRUE(d.has_errors());
        }
      } else {
        EXPECT_TRUE(d.has_errors());
      }
    } else {
      if (const std::optional<LacamResult> r = parse_lacam_result(text, "r.txt", d)) {
        validate(good_map(), r->starts, r->goals, r->solution);
        kb::Diagnostics again;
        const std::optional<LacamResult> back =
            parse_lacam_result(format_lacam_result(*r), "again.txt", again);
        ASSERT_TRUE(back) << again.format();
        EXPECT_EQ(back->solution, r->solution);
        EXPECT_EQ(back->starts, r->starts);
      } else {
        EXPECT_TRUE(d.has_errors());
      }
    }
    for (const kb::Diagnostic& diagnostic : d.all())
      EXPECT_TRUE(diagnostic.position.known()) << diagnostic.format();
  }
}

// --- the real benchmark data ------------------------------------------------------------------------

TEST(MovingaiData, WarehouseMapAndScenarios) {
  const std::filesystem::path dir = std::filesystem::path(INTERRAP_DATA_DIR) / "mapf";
  const std::filesystem::path map_path = dir / "warehouse-10-20-10-2-1.map";
  if (!std::filesystem::exists(map_path)) GTEST_SKIP() << "no movingai data at " << dir.string();
  kb::Diagnostics d;
  const std::optional<GridMap> map = load_map(map_path.string(), d);
  ASSERT_TRUE(map) << d.format();
  EXPECT_EQ(map->width, 161);
  EXPECT_EQ(map->height, 63);
  int scenarios = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".scen") continue;
    ++scenarios;
    const std::optional<Scenario> scen = load_scen(entry.path().string(), d);
    ASSERT_TRUE(scen) << d.format();
    ASSERT_GE(scen->agents.size(), 400u) << entry.path();
    const std::optional<std::vector<ScenarioAgent>> agents = select_agents(*scen, *map, 400, d);
    ASSERT_TRUE(agents) << d.format();
    const Validation lb = lower_bounds(*map, starts_of(*agents), goals_of(*agents));
    for (std::size_t i = 0; i < agents->size(); ++i) {
      const ScenarioAgent& a = (*agents)[i];
      const long manhattan = std::abs(a.start_x - a.goal_x) + std::abs(a.start_y - a.goal_y);
      // 4-connected: at least the Manhattan distance and the 8-connected optimum of the file.
      EXPECT_GE(lb.lower_bounds[i], manhattan) << entry.path() << " agent " << i;
      EXPECT_GE(lb.lower_bounds[i] + 1e-6, a.optimal) << entry.path() << " agent " << i;
      EXPECT_LE(lb.lower_bounds[i], 2 * manhattan + 40) << entry.path() << " agent " << i;
    }
    EXPECT_GT(lb.sum_of_costs_lb, 0);
  }
  EXPECT_GE(scenarios, 1);
  // even-1, first row: (69, 39) to (139, 11), octile optimum 95.66.
  const std::optional<Scenario> even1 = load_scen((dir / "warehouse-10-20-10-2-1-even-1.scen").string(), d);
  if (even1) {
    const ScenarioAgent& a = even1->agents.at(0);
    EXPECT_EQ(a.start_x, 69);
    EXPECT_EQ(a.start_y, 39);
    EXPECT_EQ(a.goal_x, 139);
    EXPECT_EQ(a.goal_y, 11);
    const std::vector<int> dist = bfs_distances(*map, {a.start_x, a.start_y});
    const int first = dist[map->index(a.goal_x, a.goal_y)];
    EXPECT_EQ(first, 98);  // the Manhattan distance: an aisle and a corridor lead straight there
    EXPECT_EQ(lower_bounds(*map, {{a.start_x, a.start_y}}, {{a.goal_x, a.goal_y}}).sum_of_costs_lb, 98);
    RecordProperty("first_agent_lb", first);
  }
}

}  // namespace
