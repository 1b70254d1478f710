// Motion subplans (planner/motion_planner.h) on the shipped default dock, in two parts.
//
// 1. Google Benchmark entries: the project's validity checker against a bare FCL call of the same
//    footprint on the same broad-phase manager, the segment sweep, whole plans and grid routes.
// 2. An OMPL experiment: every planner of motion_planner_names() on the same random queries between
//    floor cells (fixed seeds), through ompl::tools::Benchmark, written as OMPL's benchmark log so that
//    ompl_benchmark_statistics.py and Planner Arena read it, and summed up as a table on stdout:
//    success rate, median and 95th percentile time, time to the first solution, path length before and
//    after simplification (simplify_path, the planner's own), landmarks.
//
//   build/release/bench/planner/motion_bench                          both parts
//   build/release/bench/planner/motion_bench --log=/tmp/motion.log --queries=20 --time_limit=0.2
//   build/release/bench/planner/motion_bench --ompl=false --benchmark_filter=Check
//
// The flags before Google Benchmark's are this program's: --log (default: motion_bench.log in the
// build tree, next to the program), --queries, --time_limit (seconds per run), --planners (a comma
// list), --ompl=false (skip part 2).
#include <benchmark/benchmark.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "domains/forks/dock_floor.h"
#include "domains/khepera/khepera_robot.h"
#include "domains/scenario.h"
#include "planner/floor_geometry.h"
#include "planner/motion_planner.h"

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using interrap::domains::Cell;
using interrap::domains::Heading;
namespace domains = interrap::domains;
using namespace interrap::planner;

/// kOmplSeed: the seed of OMPL's generator for the whole program, so the log is reproducible (up to the
/// anytime planners, which stop on the clock).
constexpr std::uint32_t kOmplSeed = 20240601;
/// kQuerySeed: the seed of the random queries.
constexpr std::uint32_t kQuerySeed = 7;
/// kStates: the poses the checker benchmarks cycle through; enough to defeat the branch predictor,
/// few enough to stay in the cache.
constexpr std::size_t kStates = 1024;

struct Flags {
  std::string log = INTERRAP_MOTION_LOG;
  int queries = 100;
  double time_limit = 1.0;
  std::vector<std::string> planners;
  bool ompl = true;
};
Flags flags;

const interrap::domains::Scenario& dock() {
  static const interrap::domains::Scenario scenario = [] {
    interrap::kb::Diagnostics diagnostics;
    auto s = interrap::domains::parse_scenario(interrap::domains::default_scenario_text(), "default.yaml",
                                               diagnostics);
    if (!s) {
      std::cerr << diagnostics.format();
      std::exit(1);
    }
    return *s;
  }();
  return scenario;
}

struct Query {
  Pose start;
  Pose goal;
};

// Random pairs of distinct floor cells, each end facing a random one of the four directions.
std::vector<Query> random_queries(const MotionPlanner& planner, int count, std::uint32_t seed) {
  std::vector<Cell> floor;
  for (int y = 0; y < planner.geometry().rows(); ++y) {
    for (int x = 0; x < planner.geometry().columns(); ++x) {
      if (planner.geometry().walkable(Cell{x, y})) floor.push_back(Cell{x, y});
    }
  }
  std::mt19937 random(seed);
  std::uniform_int_distribution<std::size_t> cell(0, floor.size() - 1);
  std::uniform_int_distribution<int> heading(0, 3);
  std::vector<Query> queries;
  while (static_cast<int>(queries.size()) < count) {
    const Cell a = floor[cell(random)], b = floor[cell(random)];
    if (a == b) continue;
    queries.push_back(
        Query{planner.pose_of(a, domains::heading_angle(static_cast<Heading>(heading(random)))),
              planner.pose_of(b, domains::heading_angle(static_cast<Heading>(heading(random))))});
  }
  return queries;
}

// OMPL's headings are in [-pi, pi), the KHEPERA world's in (-pi, pi]: west is -pi here.
void set_pose(const ob::StateSpace& space, ob::State* state, const Pose& pose) {
  auto* s = state->as<ob::SE2StateSpace::StateType>();
  s->setXY(pose.x, pose.y);
  s->setYaw(pose.theta);
  space.enforceBounds(state);
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double rank = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank)), hi = static_cast<std::size_t>(std::ceil(rank));
  return values[lo] + (values[hi] - values[lo]) * (rank - static_cast<double>(lo));
}

double mean(const std::vector<double>& values) {
  if (values.empty()) return std::nan("");
  double sum = 0.0;
  for (double v : values)
    sum += v;
  return sum / static_cast<double>(values.size());
}

std::optional<double> property(const ompl::tools::Benchmark::RunProperties& run, const std::string& key) {
  auto it = run.find(key);
  if (it == run.end() || it->second.empty()) return std::nullopt;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// --- Part 1: the OMPL experiment ---------------------------------------------------------------------

// A value for the log, with all the digits a double needs (std::to_string keeps six decimals).
std::string text(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

bool stops_at_first_solution(const std::string& planner) {
  return planner == "RRTConnect" || planner == "KPIECE1";
}

int run_experiment() {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  const MotionOptions options;
  const std::shared_ptr<og::SimpleSetup> setup = planner.make_setup(options);
  const ob::SpaceInformationPtr& si = setup->getSpaceInformation();
  const auto& checker = static_cast<const FootprintChecker&>(*si->getStateValidityChecker());
  const std::vector<Query> queries = random_queries(planner, flags.queries, kQuerySeed);

  ob::ScopedState<> start(si->getStateSpace()), goal(si->getStateSpace());
  auto pose_query = [&](std::size_t i) {
    set_pose(*si->getStateSpace(), start.get(), queries[i].start);
    set_pose(*si->getStateSpace(), goal.get(), queries[i].goal);
    setup->setStartAndGoalStates(start, goal);
  };
  pose_query(0);

  std::ostringstream name;
  name << "interrap default dock, " << queries.size() << " random floor-cell queries, SE2, KHEPERA disc";
  ompl::tools::Benchmark experiment(*setup, name.str());
  std::vector<std::string> names = flags.planners;
  if (names.empty()) {
    for (std::string_view n : motion_planner_names())
      names.emplace_back(n);
  }
  for (const std::string& n : names) {
    ob::PlannerPtr p = MotionPlanner::make_planner(n, si);
    if (!p) {
      std::cerr << "motion_bench: unknown planner '" << n << "'\n";
      return 1;
    }
    experiment.addPlanner(p);
  }

  // Run j of every planner solves query j: the switch event rewinds, the pre-run event poses the next.
  std::size_t next = 0;
  ompl::time::point run_start;
  std::optional<double> first_solution;
  experiment.setPlannerSwitchEvent([&](const ob::PlannerPtr&) { next = 0; });
  experiment.setPreRunEvent([&](const ob::PlannerPtr&) {
    pose_query(next++ % queries.size());
    first_solution.reset();
    setup->getProblemDefinition()->setIntermediateSolutionCallback(
        [&](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost) {
          if (!first_solution) first_solution = ompl::time::seconds(ompl::time::now() - run_start);
        });
    run_start = ompl::time::now();
  });
  experiment.setPostRunEvent([&](const ob::PlannerPtr& p, ompl::tools::Benchmark::RunProperties& run) {
    const ob::ProblemDefinitionPtr& problem = setup->getProblemDefinition();
    if (!problem->hasExactSolution()) return;
    // The planners that stop at their first solution report none on the way: their time is it.
    // PRMstar reports none either, and its time is its whole budget: its first solution is unknown.
    const std::optional<double> time = property(run, "time REAL");
    if (!first_solution && time && stops_at_first_solution(p->getName())) first_solution = *time;
    if (first_solution) run["first solution time REAL"] = text(*first_solution);
    og::PathGeometric path(*problem->getSolutionPath()->as<og::PathGeometric>());
    const ompl::time::point begin = ompl::time::now();
    simplify_path(path, ob::timedPlannerTerminationCondition(options.simplify_time_limit));
    const double seconds = ompl::time::seconds(ompl::time::now() - begin);
    const std::optional<std::vector<Pose>> landmarks = landmarks_of(path, checker);
    run["simplification time REAL"] = text(seconds);
    run["simplified solution length REAL"] = text(path.length());
    run["simplified solution segments INTEGER"] = std::to_string(path.getStateCount() - 1);
    run["landmarks INTEGER"] = std::to_string(landmarks ? landmarks->size() : 0);
    run["landmarks free BOOLEAN"] = landmarks ? "1" : "0";
  });

  // No .console file in the working directory (saveConsoleOutput off); OMPL's own simplification off,
  // the post-run event applies the project's.
  ompl::tools::Benchmark::Request request(flags.time_limit, 4096.0, static_cast<unsigned>(queries.size()));
  // No progress samples: OMPL 1.5.2 reads BIT*'s vertex count from its collector thread while BIT*
  // changes its (not thread-safe) nearest-neighbour structure, and crashes within a few hundred runs.
  // A period longer than a run samples nothing.
  request.timeBetweenUpdates = 2 * flags.time_limit + 1.0;
  request.displayProgress = false;
  request.saveConsoleOutput = false;
  request.simplify = false;
  std::cerr << "motion_bench: " << names.size() << " planners x " << queries.size() << " queries, "
            << flags.time_limit << " s each at most\n";
  experiment.benchmark(request);
  if (!experiment.saveResultsToFile(flags.log.c_str())) {
    std::cerr << "motion_bench: cannot write the log to " << flags.log << "\n";
    return 1;
  }
  std::cerr << "motion_bench: OMPL benchmark log written to " << flags.log << "\n";

  std::printf(
      "\n| Planner | Solved | Median time (ms) | 95th pct time (ms) | Median first solution (ms) | "
      "Mean length raw | Mean length simplified | Median landmarks |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& p : experiment.getRecordedExperimentData().planners) {
    std::vector<double> times, firsts, raw, simplified, landmarks;
    int solved = 0;
    for (const auto& run : p.runs) {
      if (auto t = property(run, "time REAL")) times.push_back(*t * 1e3);
      const bool ok = property(run, "solved BOOLEAN").value_or(0) != 0;
      if (!ok) continue;
      ++solved;
      if (auto v = property(run, "first solution time REAL")) firsts.push_back(*v * 1e3);
      if (auto v = property(run, "solution length REAL")) raw.push_back(*v);
      if (auto v = property(run, "simplified solution length REAL")) simplified.push_back(*v);
      if (auto v = property(run, "landmarks INTEGER")) landmarks.push_back(*v);
    }
    char first[32] = "n/a";
    if (!firsts.empty()) std::snprintf(first, sizeof first, "%.3f", percentile(firsts, 0.5));
    std::printf("| %s | %d/%zu | %.3f | %.3f | %s | %.3f | %.3f | %.0f |\n", p.name.c_str(), solved,
                p.runs.size(), percentile(times, 0.5), percentile(times, 0.95), first, mean(raw),
                mean(simplified), percentile(landmarks, 0.5));
  }
  std::printf("\n");
  std::fflush(stdout);
  return 0;
}

// --- Part 2: Google Benchmark ------------------------------------------------------------------------

struct CollideData {
  fcl::CollisionRequestd request;
  bool hit = false;
};

bool bare_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto& d = *static_cast<CollideData*>(data);
  fcl::CollisionResultd result;
  if (fcl::collide(a, b, d.request, result) > 0) d.hit = true;
  return d.hit;
}

std::vector<Pose> random_poses(const FloorGeometry& geometry, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> x(0.0, geometry.width()), y(0.0, geometry.height()),
      theta(-3.14159, 3.14159);
  std::vector<Pose> poses(kStates);
  for (Pose& p : poses)
    p = Pose{x(random), y(random), theta(random)};
  return poses;
}

// The project's checker through OMPL's interface. A planner checks the state it has just sampled or
// interpolated, so each check here first writes the next pose into one state, as a sampler would;
// with `scattered`, the checks read 1,024 states allocated one by one instead (OMPL allocates an SE2
// state in five pieces), which adds the cache misses of reading cold states.
void validity_check(benchmark::State& state, Footprint footprint, bool scattered) {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  MotionOptions options;
  options.footprint = footprint;
  const auto setup = planner.make_setup(options);
  const ob::StateValidityChecker& checker = *setup->getStateValidityChecker();
  const ob::StateSpacePtr& space = setup->getStateSpace();
  const std::vector<Pose> poses = random_poses(planner.geometry(), 1);
  std::vector<ob::State*> states;
  for (const Pose& p : poses) {
    states.push_back(space->allocState());
    set_pose(*space, states.back(), p);
  }
  ob::State* probe = space->allocState();
  auto* se2 = probe->as<ob::SE2StateSpace::StateType>();
  std::size_t i = 0, valid = 0;
  for (auto _ : state) {
    if (scattered) {
      valid += checker.isValid(states[i]);
    } else {
      se2->setXY(poses[i].x, poses[i].y);
      se2->setYaw(poses[i].theta);
      valid += checker.isValid(probe);
    }
    i = (i + 1) % kStates;
  }
  state.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(state.iterations());
  space->freeState(probe);
  for (ob::State* s : states)
    space->freeState(s);
}

void bare_fcl_check(benchmark::State& state, Footprint footprint) {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  fcl::BroadPhaseCollisionManagerd& manager = planner.geometry().manager();
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  if (footprint.shape == Footprint::Shape::circle) {
    shape = std::make_shared<fcl::Sphered>(footprint.half_size);
  } else {
    shape =
        std::make_shared<fcl::Boxd>(2 * footprint.half_size, 2 * footprint.half_size, kFootprintThickness);
  }
  fcl::CollisionObjectd object(shape, fcl::Transform3d::Identity());
  const std::vector<Pose> poses = random_poses(planner.geometry(), 1);
  const bool turns = footprint.shape == Footprint::Shape::square;
  std::size_t i = 0, valid = 0;
  for (auto _ : state) {
    const Pose& p = poses[i];
    if (turns) {
      const double c = std::cos(p.theta), s = std::sin(p.theta);
      fcl::Matrix3d r;
      r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
      object.setTransform(r, fcl::Vector3d(p.x, p.y, 0.0));
    } else {
      object.setTranslation(fcl::Vector3d(p.x, p.y, 0.0));
    }
    object.computeAABB();
    CollideData data;
    manager.collide(&object, &data, bare_callback);
    valid += !data.hit;
    i = (i + 1) % kStates;
  }
  state.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(state.iterations());
}

void BM_ValidityCheck(benchmark::State& state) {
  validity_check(state, Footprint::circle(domains::khepera::kRobotRadius), false);
}
void BM_ValidityCheckScattered(benchmark::State& state) {
  validity_check(state, Footprint::circle(domains::khepera::kRobotRadius), true);
}
void BM_BareFclCheck(benchmark::State& state) {
  bare_fcl_check(state, Footprint::circle(domains::khepera::kRobotRadius));
}
void BM_ValidityCheckForklift(benchmark::State& state) {
  validity_check(state, Footprint::cell_square(dock().cell_size), false);
}
void BM_BareFclCheckForklift(benchmark::State& state) {
  bare_fcl_check(state, Footprint::cell_square(dock().cell_size));
}
BENCHMARK(BM_ValidityCheck);
BENCHMARK(BM_ValidityCheckScattered);
BENCHMARK(BM_BareFclCheck);
BENCHMARK(BM_ValidityCheckForklift);
BENCHMARK(BM_BareFclCheckForklift);

// The exact sweep of the disc along segments of up to half a metre that start on free floor.
void BM_SegmentSweep(benchmark::State& state) {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  const auto setup = planner.make_setup(MotionOptions{});
  const auto& checker = static_cast<const FootprintChecker&>(*setup->getStateValidityChecker());
  std::vector<std::pair<Pose, Pose>> segments;
  std::mt19937 random(3);
  std::uniform_real_distribution<double> offset(-0.25, 0.25);
  for (const Pose& p : random_poses(planner.geometry(), 2)) {
    if (checker.free(p)) segments.emplace_back(p, Pose{p.x + offset(random), p.y + offset(random), p.theta});
  }
  std::size_t i = 0, free = 0;
  for (auto _ : state) {
    free += checker.segment_free_after(segments[i].first, segments[i].second);
    i = (i + 1) % segments.size();
  }
  state.counters["free_fraction"] = static_cast<double>(free) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SegmentSweep);

// One whole motion subplan as MotionPlanner::plan runs it: setup, planning, simplification, landmarks.
void BM_Plan(benchmark::State& state, const std::string& planner_name, MotionSpace space) {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  const std::vector<Query> queries = random_queries(planner, 100, kQuerySeed);
  MotionOptions options;
  options.planner = planner_name;
  options.space = space;
  std::size_t i = 0, solved = 0, runs = 0;
  for (auto _ : state) {
    options.seed = static_cast<std::uint32_t>(1 + i);
    const MotionResult r = planner.plan(queries[i].start, queries[i].goal, options);
    solved += static_cast<bool>(r);
    ++runs;
    i = (i + 1) % queries.size();
  }
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(runs);
}
BENCHMARK_CAPTURE(BM_Plan, RRTConnect_SE2, std::string("RRTConnect"), MotionSpace::se2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, RRTConnect_ReedsShepp, std::string("RRTConnect"), MotionSpace::reeds_shepp)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, KPIECE1_SE2, std::string("KPIECE1"), MotionSpace::se2)
    ->Unit(benchmark::kMicrosecond);

void BM_GridRoute(benchmark::State& state) {
  MotionPlanner planner(domains::dock_floor_map(dock()));
  std::vector<std::pair<Cell, Cell>> pairs;
  for (const Query& q : random_queries(planner, 100, kQuerySeed)) {
    pairs.emplace_back(planner.geometry().cell_at(q.start.x, q.start.y),
                       planner.geometry().cell_at(q.goal.x, q.goal.y));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(planner.plan_grid(pairs[i].first, pairs[i].second));
    i = (i + 1) % pairs.size();
  }
}
BENCHMARK(BM_GridRoute)->Unit(benchmark::kMicrosecond);

// Takes this program's flags out of argv; false on a malformed one.
bool own_flags(int& argc, char** argv) {
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const std::string& flag) -> std::optional<std::string> {
      if (arg.rfind(flag + "=", 0) == 0) return arg.substr(flag.size() + 1);
      return std::nullopt;
    };
    try {
      if (auto v = value("--log")) {
        flags.log = *v;
      } else if (auto v = value("--queries")) {
        flags.queries = std::stoi(*v);
        if (flags.queries < 1) throw std::invalid_argument("queries");
      } else if (auto v = value("--time_limit")) {
        flags.time_limit = std::stod(*v);
        if (!(flags.time_limit > 0.0)) throw std::invalid_argument("time_limit");
      } else if (auto v = value("--planners")) {
        std::stringstream list(*v);
        for (std::string name; std::getline(list, name, ',');)
          flags.planners.push_back(name);
      } else if (auto v = value("--ompl")) {
        flags.ompl = *v != "false";
      } else {
        argv[kept++] = argv[i];
      }
    } catch (const std::exception&) {
      std::cerr << "motion_bench: malformed flag '" << arg << "'\n";
      return false;
    }
  }
  argc = kept;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (!own_flags(argc, argv)) return 1;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  ompl::RNG::setSeed(kOmplSeed);
  // Google Benchmark first: after the experiment the heap is fragmented by a few hundred planner runs,
  // and the OMPL states the checker benchmark reads lie scattered over it.
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return flags.ompl ? run_experiment() : 0;
}
