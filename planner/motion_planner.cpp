#include "planner/motion_planner.h"

#include <ompl/base/ScopedState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/samplers/informed/RejectionInfSampler.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Time.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>

namespace interrap::planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

constexpr std::array<std::string_view, 5> kPlannerNames{"RRTConnect", "PRMstar", "RRTstar", "BITstar",
                                                        "KPIECE1"};
/// kSimplifyRounds: rounds of random shortcuts in simplify_path. On paths of a few dozen
/// vertices the third round rarely finds anything the first two missed.
constexpr int kSimplifyRounds = 5;

Pose pose_of_state(const ob::State* state) {
  const auto* s = state->as<ob::SE2StateSpace::StateType>();
  return Pose{s->getX(), s->getY(), s->getYaw()};
}

void set_state(ob::State* state, const Pose& pose) {
  auto* s = state->as<ob::SE2StateSpace::StateType>();
  s->setXY(pose.x, pose.y);
  s->setYaw(pose.theta);
}

// The heading difference from a to b the shorter way round, in (-pi, pi].
double angle_between(double a, double b) {
  double d = std::remainder(b - a, 2 * std::numbers::pi);
  if (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
  return d;
}

// How far the footprint point farthest from the centre moves per radian of turn, in metres: a square's
// corner; nothing of a circle moves when it turns.
double turning_reach(const Footprint& f) {
  return f.shape == Footprint::Shape::square ? f.half_size * std::numbers::sqrt2 : 0.0;
}

double sweep_step(const Footprint& f) {
  return kSweepStepFraction * f.half_size;
}

fcl::Matrix3d rotation_z(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  fcl::Matrix3d r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}

// Path length, whose informed samplers reject by the objective's own heuristics. OMPL's direct informed
// sampler for path length bounds only the R^2 part of an SE2 state, while BIT*'s lower bound on a
// solution includes the heading term: on a cluttered floor it rejects nearly every sample of BIT*'s first
// batch, and BIT* samples until the batch is full without looking at the termination condition.
class PathLength final : public ob::PathLengthOptimizationObjective {
 public:
  using ob::PathLengthOptimizationObjective::PathLengthOptimizationObjective;
  ob::InformedSamplerPtr allocInformedStateSampler(const ob::ProblemDefinitionPtr& problem,
                                                   unsigned int max_calls) const override {
    return std::make_shared<ob::RejectionInfSampler>(problem, max_calls);
  }
};

// OMPL says "random number generation already started" as an error whenever the seed is set again;
// here setting it again is the point, so the message is silenced.
void seed_ompl(std::uint32_t seed) {
  const ompl::msg::LogLevel level = ompl::msg::getLogLevel();
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed == 0 ? 1 : seed);  // OMPL refuses 0
  ompl::msg::setLogLevel(level);
}

// A uniform sampler of SE2 states (and Dubins and Reeds-Shepp states, which are SE2 states) whose
// generator is seeded by the query: OMPL's default samplers take their seeds from the process-wide
// generator, which depends on everything made before.
class SeededSE2Sampler final : public ob::StateSampler {
 public:
  SeededSE2Sampler(const ob::StateSpace* space, std::uint32_t seed) : ob::StateSampler(space) {
    rng_.setLocalSeed(seed);
    bounds_ = space->as<ob::SE2StateSpace>()->getBounds();
  }
  void sampleUniform(ob::State* state) override {
    auto* s = state->as<ob::SE2StateSpace::StateType>();
    s->setXY(rng_.uniformReal(bounds_.low[0], bounds_.high[0]),
             rng_.uniformReal(bounds_.low[1], bounds_.high[1]));
    s->setYaw(rng_.uniformReal(-std::numbers::pi, std::numbers::pi));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    auto* s = state->as<ob::SE2StateSpace::StateType>();
    const auto* n = near->as<ob::SE2StateSpace::StateType>();
    s->setXY(std::clamp(n->getX() + rng_.uniformReal(-distance, distance), bounds_.low[0], bounds_.high[0]),
             std::clamp(n->getY() + rng_.uniformReal(-distance, distance), bounds_.low[1], bounds_.high[1]));
    s->setYaw(std::remainder(n->getYaw() + rng_.uniformReal(-distance, distance), 2 * std::numbers::pi));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override {
    auto* s = state->as<ob::SE2StateSpace::StateType>();
    const auto* m = mean->as<ob::SE2StateSpace::StateType>();
    s->setXY(std::clamp(rng_.gaussian(m->getX(), stdDev), bounds_.low[0], bounds_.high[0]),
             std::clamp(rng_.gaussian(m->getY(), stdDev), bounds_.low[1], bounds_.high[1]));
    s->setYaw(std::remainder(rng_.gaussian(m->getYaw(), stdDev), 2 * std::numbers::pi));
  }

 private:
  ob::RealVectorBounds bounds_{2};
};

// RRTConnect with its own generator seeded and trees searched linearly (see MotionOptions::local_seed).
class SeededRRTConnect final : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
    tStart_ = std::make_shared<ompl::NearestNeighborsLinear<Motion*>>();
    tGoal_ = std::make_shared<ompl::NearestNeighborsLinear<Motion*>>();
  }
};

class SeededSimplifier final : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

// A termination condition that fires after `n` evaluations: RRTConnect evaluates it once per iteration.
ob::PlannerTerminationCondition iteration_condition(std::uint32_t n) {
  auto count = std::make_shared<std::uint32_t>(0);
  return ob::PlannerTerminationCondition([count, n] { return ++*count > n; });
}

}  // namespace

// --- FootprintChecker --------------------------------------------------------------------------------

FootprintChecker::FootprintChecker(ob::SpaceInformation* si, const FloorGeometry& geometry,
                                   Footprint footprint)
    : ob::StateValidityChecker(si), geometry_(&geometry), footprint_(footprint) {
  assert(footprint_.half_size > 0.0 && "a footprint has a positive size");
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  if (footprint_.shape == Footprint::Shape::circle) {
    shape = std::make_shared<fcl::Sphered>(footprint_.half_size);
  } else {
    shape =
        std::make_shared<fcl::Boxd>(2 * footprint_.half_size, 2 * footprint_.half_size, kFootprintThickness);
  }
  body_ = std::make_unique<fcl::CollisionObjectd>(shape, fcl::Transform3d::Identity());
  sweep_box_ =
      std::make_shared<fcl::Boxd>(footprint_.half_size, 2 * footprint_.half_size, kFootprintThickness);
  sweep_ = std::make_unique<fcl::CollisionObjectd>(sweep_box_, fcl::Transform3d::Identity());
  specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::EXACT;
}

FootprintChecker::FootprintChecker(const ob::SpaceInformationPtr& si, const FloorGeometry& geometry,
                                   Footprint footprint)
    : FootprintChecker(si.get(), geometry, footprint) {}

bool FootprintChecker::isValid(const ob::State* state) const {
  const auto* s = state->as<ob::SE2StateSpace::StateType>();
  if (footprint_.shape == Footprint::Shape::circle) {
    body_->setTranslation(fcl::Vector3d(s->getX(), s->getY(), 0.0));
  } else {
    body_->setTransform(rotation_z(s->getYaw()), fcl::Vector3d(s->getX(), s->getY(), 0.0));
  }
  body_->computeAABB();
  return !geometry_->collides(*body_);
}

double FootprintChecker::clearance(const ob::State* state) const {
  const auto* s = state->as<ob::SE2StateSpace::StateType>();
  body_->setTransform(rotation_z(s->getYaw()), fcl::Vector3d(s->getX(), s->getY(), 0.0));
  body_->computeAABB();
  return geometry_->distance(*body_);
}

bool FootprintChecker::free(const Pose& pose) const {
  if (footprint_.shape == Footprint::Shape::circle) {
    body_->setTranslation(fcl::Vector3d(pose.x, pose.y, 0.0));
  } else {
    body_->setTransform(rotation_z(pose.theta), fcl::Vector3d(pose.x, pose.y, 0.0));
  }
  body_->computeAABB();
  return !geometry_->collides(*body_);
}

bool FootprintChecker::rectangle_free(const Pose& from, const Pose& to) const {
  const double dx = to.x - from.x, dy = to.y - from.y;
  const double length = std::hypot(dx, dy);
  if (length < 1e-12) return true;
  sweep_box_->side = fcl::Vector3d(length, 2 * footprint_.half_size, kFootprintThickness);
  sweep_box_->computeLocalAABB();
  sweep_->setTransform(rotation_z(std::atan2(dy, dx)),
                       fcl::Vector3d((from.x + to.x) / 2, (from.y + to.y) / 2, 0.0));
  sweep_->computeAABB();
  return !geometry_->collides(*sweep_);
}

bool FootprintChecker::segment_free_after(const Pose& from, const Pose& to) const {
  if (footprint_.shape == Footprint::Shape::circle) {
    // A disc swept along a segment covers its two end discs and the rectangle between them.
    return free(to) && rectangle_free(from, to);
  }
  const double turn = angle_between(from.theta, to.theta);
  const double travel = std::hypot(to.x - from.x, to.y - from.y) + std::abs(turn) * turning_reach(footprint_);
  const int n = std::max(1, static_cast<int>(std::ceil(travel / sweep_step(footprint_))));
  for (int k = 1; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    const Pose p{from.x + (to.x - from.x) * t, from.y + (to.y - from.y) * t, from.theta + turn * t};
    if (!free(p)) return false;
  }
  return true;
}

bool FootprintChecker::segment_free(const Pose& from, const Pose& to) const {
  return free(from) && segment_free_after(from, to);
}

// --- FootprintMotionValidator ------------------------------------------------------------------------

FootprintMotionValidator::FootprintMotionValidator(ob::SpaceInformation* si, const FootprintChecker& checker,
                                                   double turning_radius)
    : ob::MotionValidator(si), turning_radius_(turning_radius), checker_(&checker) {
  assert(turning_radius >= 0.0);
  dubins_ = dynamic_cast<const ob::DubinsStateSpace*>(si->getStateSpace().get());
  reeds_shepp_ = dynamic_cast<const ob::ReedsSheppStateSpace*>(si->getStateSpace().get());
  exact_ = turning_radius_ == 0.0 && checker.footprint().shape == Footprint::Shape::circle;
}

unsigned FootprintMotionValidator::steps(const ob::State* s1, const ob::State* s2) const {
  const Footprint& f = checker_->footprint();
  double travel = 0.0;
  if (turning_radius_ > 0.0) {
    // A curve of length L at turning radius rho turns by at most L / rho.
    travel = si_->distance(s1, s2) * (1.0 + turning_reach(f) / turning_radius_);
  } else {
    const Pose a = pose_of_state(s1), b = pose_of_state(s2);
    travel = std::hypot(b.x - a.x, b.y - a.y) + std::abs(angle_between(a.theta, b.theta)) * turning_reach(f);
  }
  return std::max(1u, static_cast<unsigned>(std::ceil(travel / sweep_step(f))));
}

template <class Visit>
unsigned FootprintMotionValidator::walk(const ob::State* s1, const ob::State* s2, unsigned n,
                                        Visit&& visit) const {
  const ob::StateSpace& space = *si_->getStateSpace();
  ob::State* previous = si_->cloneState(s1);
  ob::State* probe = si_->allocState();
  bool first = true;
  ob::DubinsStateSpace::DubinsPath dubins_path;
  ob::ReedsSheppStateSpace::ReedsSheppPath reeds_shepp_path;
  unsigned k = 1;
  for (; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    if (dubins_ != nullptr) {
      dubins_->interpolate(s1, s2, t, first, dubins_path, probe);
    } else if (reeds_shepp_ != nullptr) {
      reeds_shepp_->interpolate(s1, s2, t, first, reeds_shepp_path, probe);
    } else {
      space.interpolate(s1, s2, t, probe);
    }
    if (!visit(previous, probe)) break;
    space.copyState(previous, probe);
  }
  si_->freeState(previous);
  si_->freeState(probe);
  return k;
}

bool FootprintMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  bool ok = true;
  if (exact_) {
    ok = checker_->segment_free_after(pose_of_state(s1), pose_of_state(s2));
  } else {
    const unsigned n = steps(s1, s2);
    ok = walk(s1, s2, n, [&](const ob::State*, const ob::State* s) { return checker_->isValid(s); }) > n;
  }
  if (ok) {
    ++valid_;
  } else {
    ++invalid_;
  }
  return ok;
}

bool FootprintMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                           std::pair<ob::State*, double>& last_valid) const {
  if (exact_ && checker_->segment_free_after(pose_of_state(s1), pose_of_state(s2))) {
    ++valid_;
    return true;
  }
  // The last state before the first blocked step is the last valid one.
  const unsigned n = steps(s1, s2);
  const unsigned k = walk(s1, s2, n, [&](const ob::State* previous, const ob::State* s) {
    const bool ok = exact_ ? checker_->segment_free_after(pose_of_state(previous), pose_of_state(s))
                           : checker_->isValid(s);
    if (!ok && last_valid.first != nullptr) si_->copyState(last_valid.first, previous);
    return ok;
  });
  if (k > n) {
    ++valid_;
    return true;
  }
  last_valid.second = static_cast<double>(k - 1) / n;
  ++invalid_;
  return false;
}

// --- Names -------------------------------------------------------------------------------------------

std::string_view to_string(MotionSpace space) {
  switch (space) {
    case MotionSpace::se2:
      return "SE2";
    case MotionSpace::dubins:
      return "Dubins";
    case MotionSpace::reeds_shepp:
      return "Reeds-Shepp";
  }
  return "?";
}

std::span<const std::string_view> motion_planner_names() {
  return kPlannerNames;
}

std::string_view MotionStatus::name() const {
  switch (code_) {
    case exact_solution:
      return "exact solution";
    case approximate_solution:
      return "approximate solution";
    case timeout:
      return "timeout";
    case invalid_start:
      return "invalid start";
    case invalid_goal:
      return "invalid goal";
    case unknown_planner:
      return "unknown planner";
    case invalid_options:
      return "invalid options";
    case landmarks_blocked:
      return "landmarks blocked";
    case crash:
      return "crash";
  }
  return "?";
}

// --- Paths and landmarks -----------------------------------------------------------------------------

double planar_length(std::span<const Pose> poses) {
  double length = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    length += std::hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
  return length;
}

namespace {

// Keeps from each kept vertex the farthest following vertex that the motion validator connects to it,
// trying them in order; deterministic, and never longer (the triangle inequality of the metric).
bool greedy_reduce(og::PathGeometric& path) {
  std::vector<ob::State*>& states = path.getStates();
  if (states.size() < 3) return false;
  const ob::SpaceInformationPtr& si = path.getSpaceInformation();
  std::vector<ob::State*> kept{states.front()};
  std::size_t i = 0;
  while (i + 1 < states.size()) {
    std::size_t j = i + 1;
    while (j + 1 < states.size() && si->checkMotion(states[i], states[j + 1]))
      ++j;
    for (std::size_t r = i + 1; r < j; ++r)
      si->freeState(states[r]);
    kept.push_back(states[j]);
    i = j;
  }
  const bool changed = kept.size() != states.size();
  states = std::move(kept);
  return changed;
}

std::vector<Pose> poses_of(const og::PathGeometric& path) {
  std::vector<Pose> poses;
  poses.reserve(path.getStateCount());
  for (std::size_t i = 0; i < path.getStateCount(); ++i)
    poses.push_back(pose_of_state(path.getState(static_cast<unsigned>(i))));
  return poses;
}

// On SE2 with a disc, no heading decides a state's validity: the headings of the inner vertices are the
// planner's random samples and only add turning to the path's length. Spreads the net turn from start
// to goal over the distance travelled instead. False when nothing changed.
bool spread_headings(og::PathGeometric& path) {
  const ob::SpaceInformationPtr& si = path.getSpaceInformation();
  const auto* checker = dynamic_cast<const FootprintChecker*>(si->getStateValidityChecker().get());
  const ob::StateSpace* space = si->getStateSpace().get();
  if (checker == nullptr || checker->footprint().shape != Footprint::Shape::circle ||
      dynamic_cast<const ob::DubinsStateSpace*>(space) != nullptr ||
      dynamic_cast<const ob::ReedsSheppStateSpace*>(space) != nullptr)
    return false;
  const std::size_t n = path.getStateCount();
  if (n < 3) return false;
  const std::vector<Pose> poses = poses_of(path);
  const double total = planar_length(poses);
  if (total <= 0.0) return false;
  const double turn = angle_between(poses.front().theta, poses.back().theta);
  double travelled = 0.0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    travelled += std::hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
    ob::State* s = path.getState(static_cast<unsigned>(i));
    s->as<ob::SE2StateSpace::StateType>()->setYaw(poses.front().theta + turn * travelled / total);
    space->enforceBounds(s);
  }
  return true;
}

bool add_segment(const ob::State* a, const ob::State* b, int depth, const FootprintChecker& checker,
                 const ob::SpaceInformationPtr& si, std::vector<Pose>& out) {
  if (checker.segment_free_after(pose_of_state(a), pose_of_state(b))) {
    out.push_back(pose_of_state(b));
    return true;
  }
  if (depth >= kMaxLandmarkSubdivisions) return false;
  ob::State* middle = si->allocState();
  si->getStateSpace()->interpolate(a, b, 0.5, middle);
  const bool ok = checker.isValid(middle) && add_segment(a, middle, depth + 1, checker, si, out) &&
                  add_segment(middle, b, depth + 1, checker, si, out);
  si->freeState(middle);
  return ok;
}

}  // namespace

bool simplify_path(og::PathGeometric& path, const ob::PlannerTerminationCondition& ptc,
                   std::optional<std::uint32_t> local_seed) {
  if (path.getStateCount() < 3) return false;
  bool changed = spread_headings(path);
  changed = greedy_reduce(path) || changed;
  std::unique_ptr<og::PathSimplifier> simplifier =
      local_seed ? std::make_unique<SeededSimplifier>(path.getSpaceInformation(), *local_seed)
                 : std::make_unique<og::PathSimplifier>(path.getSpaceInformation());
  for (int round = 0; round < kSimplifyRounds && !ptc && path.getStateCount() > 2; ++round) {
    bool improved = simplifier->shortcutPath(path);
    improved = simplifier->reduceVertices(path) || improved;
    changed = changed || improved;
    if (!improved) break;
  }
  changed = greedy_reduce(path) || changed;
  spread_headings(path);
  return changed;
}

std::optional<std::vector<Pose>> landmarks_of(const og::PathGeometric& path,
                                              const FootprintChecker& checker) {
  const std::size_t n = path.getStateCount();
  if (n == 0 || !checker.isValid(path.getState(0))) return std::nullopt;
  std::vector<Pose> landmarks{pose_of_state(path.getState(0))};
  for (unsigned i = 1; i < n; ++i) {
    if (!add_segment(path.getState(i - 1), path.getState(i), 0, checker, path.getSpaceInformation(),
                     landmarks))
      return std::nullopt;
  }
  return landmarks;
}

// --- Grid routes -------------------------------------------------------------------------------------

bool straight_walkable(const FloorGeometry& geometry, Cell a, Cell b) {
  if (a.x != b.x && a.y != b.y) return false;
  const int dx = (b.x > a.x) - (b.x < a.x), dy = (b.y > a.y) - (b.y < a.y);
  for (Cell c = a;; c = Cell{c.x + dx, c.y + dy}) {
    if (!geometry.walkable(c)) return false;
    if (c == b) return true;
  }
}

std::vector<Cell> grid_landmarks(const FloorGeometry& geometry, std::span<const Cell> path) {
  if (path.empty()) return {};
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (!geometry.walkable(path[i])) return {};
    if (i > 0 && std::abs(path[i].x - path[i - 1].x) + std::abs(path[i].y - path[i - 1].y) != 1) return {};
  }
  std::vector<Cell> landmarks{path.front()};
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const bool turns = (path[i].x - path[i - 1].x) != (path[i + 1].x - path[i].x) ||
                       (path[i].y - path[i - 1].y) != (path[i + 1].y - path[i].y);
    if (turns) landmarks.push_back(path[i]);
  }
  if (path.size() > 1) landmarks.push_back(path.back());
  return landmarks;
}

GridRoute grid_route(const FloorGeometry& geometry, Cell from, Cell to) {
  GridRoute route;
  if (!geometry.walkable(from) || !geometry.walkable(to)) return route;
  const int w = geometry.columns(), h = geometry.rows();
  const std::size_t cells = static_cast<std::size_t>(w) * h;
  // A search state is a cell and the direction the route entered it by (4: the start, no direction).
  // The cost counts steps first and turns second: a step weighs more than any number of turns.
  constexpr int kDirections = 5;
  constexpr std::array<Cell, 4> kMoves{Cell{0, 1}, Cell{1, 0}, Cell{0, -1}, Cell{-1, 0}};
  const std::int64_t step_cost = static_cast<std::int64_t>(cells) + 1;
  auto state_of = [&](Cell c, int d) { return (static_cast<std::size_t>(c.y) * w + c.x) * kDirections + d; };
  auto heuristic = [&](Cell c) { return (std::abs(c.x - to.x) + std::abs(c.y - to.y)) * step_cost; };
  std::vector<std::int64_t> cost(cells * kDirections, std::numeric_limits<std::int64_t>::max());
  std::vector<std::size_t> parent(cells * kDirections, std::numeric_limits<std::size_t>::max());
  using Entry = std::pair<std::int64_t, std::size_t>;  // (cost + heuristic, state)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const std::size_t start = state_of(from, 4);
  cost[start] = 0;
  open.emplace(heuristic(from), start);
  std::size_t goal = std::numeric_limits<std::size_t>::max();
  while (!open.empty()) {
    const auto [f, s] = open.top();
    open.pop();
    const std::size_t index = s / kDirections;
    const int d = static_cast<int>(s % kDirections);
    const Cell c{static_cast<int>(index % w), static_cast<int>(index / w)};
    if (f - heuristic(c) > cost[s]) continue;  // a stale entry
    if (c == to) {
      goal = s;
      break;
    }
    for (int m = 0; m < 4; ++m) {
      const Cell n{c.x + kMoves[m].x, c.y + kMoves[m].y};
      if (!geometry.walkable(n)) continue;
      const std::int64_t next = cost[s] + step_cost + (d != 4 && d != m ? 1 : 0);
      const std::size_t ns = state_of(n, m);
      if (next < cost[ns]) {
        cost[ns] = next;
        parent[ns] = s;
        open.emplace(next + heuristic(n), ns);
      }
    }
  }
  if (goal == std::numeric_limits<std::size_t>::max()) return route;
  for (std::size_t s = goal; s != std::numeric_limits<std::size_t>::max(); s = parent[s]) {
    const std::size_t index = s / kDirections;
    route.cells.push_back(Cell{static_cast<int>(index % w), static_cast<int>(index / w)});
  }
  std::reverse(route.cells.begin(), route.cells.end());
  route.landmarks = grid_landmarks(geometry, route.cells);
  return route;
}

// --- MotionPlanner -----------------------------------------------------------------------------------

MotionPlanner::MotionPlanner(const FloorMap& map) : geometry_(map) {}

Pose MotionPlanner::pose_of(Cell cell, double theta) const {
  const auto centre = geometry_.centre_of(cell);
  return Pose{centre[0], centre[1], theta};
}

namespace {

bool options_valid(const MotionOptions& o) {
  const bool radius_ok = !o.turning_radius || (std::isfinite(*o.turning_radius) && *o.turning_radius > 0.0);
  return std::isfinite(o.time_limit) && o.time_limit > 0.0 && std::isfinite(o.simplify_time_limit) &&
         o.simplify_time_limit >= 0.0 && radius_ok && std::isfinite(o.footprint.half_size) &&
         o.footprint.half_size > 0.0;
}

}  // namespace

std::shared_ptr<og::SimpleSetup> MotionPlanner::make_setup(const MotionOptions& options) const {
  if (!options_valid(options)) return nullptr;
  const double radius = options.turning_radius.value_or(geometry_.cell_size() / 2);
  std::shared_ptr<ob::SE2StateSpace> space;
  switch (options.space) {
    case MotionSpace::se2:
      space = std::make_shared<ob::SE2StateSpace>();
      break;
    case MotionSpace::dubins:
      space = std::make_shared<ob::DubinsStateSpace>(radius);
      break;
    case MotionSpace::reeds_shepp:
      space = std::make_shared<ob::ReedsSheppStateSpace>(radius);
      break;
  }
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, 0.0);
  bounds.setLow(1, 0.0);
  bounds.setHigh(0, geometry_.width());
  bounds.setHigh(1, geometry_.height());
  space->setBounds(bounds);
  auto setup = std::make_shared<og::SimpleSetup>(space);
  const ob::SpaceInformationPtr& si = setup->getSpaceInformation();
  auto checker = std::make_shared<FootprintChecker>(si.get(), geometry_, options.footprint);
  si->setStateValidityChecker(checker);
  si->setMotionValidator(std::make_shared<FootprintMotionValidator>(
      si.get(), *checker, options.space == MotionSpace::se2 ? 0.0 : radius));
  setup->setOptimizationObjective(std::make_shared<PathLength>(si));
  return setup;
}

ob::PlannerPtr MotionPlanner::make_planner(std::string_view name, const ob::SpaceInformationPtr& si) {
  if (name == "RRTConnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "PRMstar") return std::make_shared<og::PRMstar>(si);
  if (name == "RRTstar") return std::make_shared<og::RRTstar>(si);
  // OMPL's BIT* is k-nearest by default, and then insists on the name kBITstar.
  if (name == "BITstar") return std::make_shared<og::BITstar>(si, "kBITstar");
  if (name == "KPIECE1") return std::make_shared<og::KPIECE1>(si);
  return nullptr;
}

MotionResult MotionPlanner::plan(const Pose& start, const Pose& goal, const MotionOptions& options) {
  MotionResult result;
  result.planner = options.planner;
  if (!options_valid(options)) {
    result.status = MotionStatus::invalid_options;
    return result;
  }
  if (std::find(kPlannerNames.begin(), kPlannerNames.end(), options.planner) == kPlannerNames.end()) {
    result.status = MotionStatus::unknown_planner;
    return result;
  }
  if (options.seed) seed_ompl(*options.seed);
  const std::shared_ptr<og::SimpleSetup> setup = make_setup(options);
  const ob::SpaceInformationPtr& si = setup->getSpaceInformation();
  const auto& checker = static_cast<const FootprintChecker&>(*si->getStateValidityChecker());

  ob::ScopedState<> start_state(si->getStateSpace()), goal_state(si->getStateSpace());
  set_state(start_state.get(), start);
  set_state(goal_state.get(), goal);
  si->enforceBounds(start_state.get());  // normalises the heading
  si->enforceBounds(goal_state.get());
  auto on_floor = [&](const Pose& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta) && p.x >= 0.0 && p.y >= 0.0 &&
           p.x <= geometry_.width() && p.y <= geometry_.height();
  };
  if (!on_floor(start) || !checker.isValid(start_state.get())) {
    result.status = MotionStatus::invalid_start;
    return result;
  }
  if (!on_floor(goal) || !checker.isValid(goal_state.get())) {
    result.status = MotionStatus::invalid_goal;
    return result;
  }
  setup->setStartAndGoalStates(start_state, goal_state);
  if (options.local_seed && options.planner == "RRTConnect") {
    // Each sampler of the query gets its own seed, in the order the planner allocates them.
    auto next = std::make_shared<std::uint32_t>(*options.local_seed);
    si->getStateSpace()->setStateSamplerAllocator([next](const ob::StateSpace* space) {
      return std::make_shared<SeededSE2Sampler>(space, (*next)++ * 2654435761u + 1u);
    });
    setup->setPlanner(std::make_shared<SeededRRTConnect>(si, *options.local_seed ^ 0x9e3779b9u));
  } else {
    setup->setPlanner(make_planner(options.planner, si));
  }

  ob::PlannerStatus status;
  try {
    status = setup->solve(options.max_iterations ? iteration_condition(*options.max_iterations)
                                                 : ob::timedPlannerTerminationCondition(options.time_limit));
  } catch (const std::exception&) {
    result.status = MotionStatus::crash;
    return result;
  }
  result.planning_seconds = setup->getLastPlanComputationTime();
  switch (static_cast<ob::PlannerStatus::StatusType>(status)) {
    case ob::PlannerStatus::EXACT_SOLUTION:
      result.status = MotionStatus::exact_solution;
      break;
    case ob::PlannerStatus::APPROXIMATE_SOLUTION:
      result.status = MotionStatus::approximate_solution;
      break;
    case ob::PlannerStatus::TIMEOUT:
      result.status = MotionStatus::timeout;
      return result;
    case ob::PlannerStatus::INVALID_START:
      result.status = MotionStatus::invalid_start;
      return result;
    case ob::PlannerStatus::INVALID_GOAL:
      result.status = MotionStatus::invalid_goal;
      return result;
    default:
      result.status = MotionStatus::crash;
      return result;
  }

  og::PathGeometric path = setup->getSolutionPath();
  result.raw_path = poses_of(path);
  result.raw_length = path.length();
  if (result.status != MotionStatus::exact_solution) {
    result.path = result.raw_path;
    result.length = result.raw_length;
    return result;
  }
  if (options.simplify) {
    const ompl::time::point begin = ompl::time::now();
    simplify_path(path,
                  options.max_iterations ? ob::plannerNonTerminatingCondition()
                                         : ob::timedPlannerTerminationCondition(options.simplify_time_limit),
                  options.local_seed);
    result.simplification_seconds = ompl::time::seconds(ompl::time::now() - begin);
  }
  result.path = poses_of(path);
  result.length = path.length();
  std::optional<std::vector<Pose>> landmarks = landmarks_of(path, checker);
  if (!landmarks) {
    result.status = MotionStatus::landmarks_blocked;
    return result;
  }
  result.landmarks = std::move(*landmarks);
  return result;
}

}  // namespace interrap::planner
