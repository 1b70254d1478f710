#include "planner/floor_geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace interrap::planner {

namespace {

struct CollideQuery {
  const fcl::CollisionObjectd* query = nullptr;
  const SkipObject* skip = nullptr;
  fcl::CollisionRequestd request;
  bool hit = false;
};

bool collide_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto& q = *static_cast<CollideQuery*>(data);
  if (q.skip != nullptr && (*q.skip)(*(a == q.query ? b : a))) return false;
  fcl::CollisionResultd result;
  if (fcl::collide(a, b, q.request, result) > 0) q.hit = true;
  return q.hit;
}

struct DistanceQuery {
  const fcl::CollisionObjectd* query = nullptr;
  const SkipObject* skip = nullptr;
  fcl::DistanceRequestd request;
  double best = std::numeric_limits<double>::infinity();
};

bool distance_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data, double& dist) {
  auto& q = *static_cast<DistanceQuery*>(data);
  if (q.skip != nullptr && (*q.skip)(*(a == q.query ? b : a))) return false;
  fcl::DistanceResultd result;
  fcl::distance(a, b, q.request, result);
  q.best = std::min(q.best, std::max(0.0, result.min_distance));
  dist = q.best;
  return q.best <= 0.0;
}

bool collides_with(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object,
                   const SkipObject* skip) {
  CollideQuery q;
  q.query = &object;
  q.skip = skip;
  manager.collide(&object, &q, collide_callback);
  return q.hit;
}

double distance_to(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object,
                   const SkipObject* skip) {
  DistanceQuery q;
  q.query = &object;
  q.skip = skip;
  manager.distance(&object, &q, distance_callback);
  return q.best;
}

}  // namespace

bool collides(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object) {
  return collides_with(manager, object, nullptr);
}
bool collides(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object, SkipObject skip) {
  return collides_with(manager, object, &skip);
}
double nearest_distance(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object) {
  return distance_to(manager, object, nullptr);
}
double nearest_distance(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object,
                        SkipObject skip) {
  return distance_to(manager, object, &skip);
}

FloorGeometry::FloorGeometry(const FloorMap& map)
    : columns_(std::max(0, map.columns)),
      rows_(std::max(0, map.rows)),
      cell_size_(map.cell_size),
      manager_(std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>()) {
  assert(cell_size_ > 0.0 && "a floor map has a positive cell size");
  const int w = columns_, h = rows_;
  const double cs = cell_size_;
  blocked_.assign(static_cast<std::size_t>(w) * h, 0);
  for (const FixedObstacle& o : map.obstacles) {
    add_box(o.box, ObstacleKind::fixed, 0, o.label);
    mark_cells(o.box, 1);
  }
  // Static cells count once, however many boxes cover them.
  for (std::uint32_t& b : blocked_)
    b = b > 0 ? 1 : 0;
  // The floor's edge, one cell thick all around: the footprint of a robot at the edge of the floor must
  // not reach past it.
  add_box(FloorBox{-cs, -cs, (w + 1) * cs, 0.0}, ObstacleKind::boundary, 0);
  add_box(FloorBox{-cs, h * cs, (w + 1) * cs, (h + 1) * cs}, ObstacleKind::boundary, 0);
  add_box(FloorBox{-cs, 0.0, 0.0, h * cs}, ObstacleKind::boundary, 0);
  add_box(FloorBox{w * cs, 0.0, (w + 1) * cs, h * cs}, ObstacleKind::boundary, 0);
  static_count_ = objects_.size();

  std::vector<fcl::CollisionObjectd*> all;
  all.reserve(objects_.size());
  for (auto& o : objects_)
    all.push_back(o.get());
  manager_->registerObjects(all);
  manager_->setup();
}

FloorGeometry::~FloorGeometry() = default;

void FloorGeometry::add_box(const FloorBox& box, ObstacleKind kind, std::uint32_t id, std::uint32_t label) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = Eigen::Vector3d((box.min_x + box.max_x) / 2, (box.min_y + box.max_y) / 2, 0.0);
  auto shape = std::make_shared<fcl::Boxd>(box.max_x - box.min_x, box.max_y - box.min_y, kBoxHeight);
  objects_.push_back(std::make_unique<fcl::CollisionObjectd>(shape, tf));
  boxes_.push_back(Obstacle{box, kind, id, label});
}

void FloorGeometry::mark_cells(const FloorBox& box, int delta) {
  // The cells whose open square overlaps the box's open rectangle: a box that only touches a cell's
  // edge leaves it walkable. kCellTolerance keeps a box built from cell corners (0.1 * 3 is not 0.3)
  // from reaching into the next cell.
  constexpr double kCellTolerance = 1e-9;
  const int x0 = std::max(0, static_cast<int>(std::floor(box.min_x / cell_size_ + kCellTolerance)));
  const int y0 = std::max(0, static_cast<int>(std::floor(box.min_y / cell_size_ + kCellTolerance)));
  const int x1 = std::min(columns_, static_cast<int>(std::ceil(box.max_x / cell_size_ - kCellTolerance)));
  const int y1 = std::min(rows_, static_cast<int>(std::ceil(box.max_y / cell_size_ - kCellTolerance)));
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      std::uint32_t& b = blocked_[index(Cell{x, y})];
      b = static_cast<std::uint32_t>(static_cast<std::int64_t>(b) + delta);
    }
  }
}

std::vector<Obstacle> FloorGeometry::obstacles() const {
  return boxes_;
}

ObstacleId FloorGeometry::add_obstacle(const FloorBox& box) {
  assert(box.min_x < box.max_x && box.min_y < box.max_y && "an obstacle box has a positive area");
  const ObstacleId id = next_id_++;
  add_box(box, ObstacleKind::added, id);
  mark_cells(box, 1);
  manager_->registerObject(objects_.back().get());
  ++revision_;
  return id;
}

ObstacleId FloorGeometry::block_cell(Cell cell) {
  const double cs = cell_size_;
  return add_obstacle(FloorBox{cell.x * cs, cell.y * cs, (cell.x + 1) * cs, (cell.y + 1) * cs});
}

bool FloorGeometry::remove_obstacle(ObstacleId id) {
  if (id == 0) return false;
  for (std::size_t i = static_count_; i < boxes_.size(); ++i) {
    if (boxes_[i].id != id) continue;
    manager_->unregisterObject(objects_[i].get());
    mark_cells(boxes_[i].box, -1);
    objects_.erase(objects_.begin() + static_cast<std::ptrdiff_t>(i));
    boxes_.erase(boxes_.begin() + static_cast<std::ptrdiff_t>(i));
    ++revision_;
    return true;
  }
  return false;
}

void FloorGeometry::clear_obstacles() {
  if (added_count() == 0) return;
  for (std::size_t i = static_count_; i < boxes_.size(); ++i) {
    manager_->unregisterObject(objects_[i].get());
    mark_cells(boxes_[i].box, -1);
  }
  objects_.resize(static_count_);
  boxes_.resize(static_count_);
  ++revision_;
}

bool FloorGeometry::collides(fcl::CollisionObjectd& object) const {
  return planner::collides(*manager_, object);
}

double FloorGeometry::distance(fcl::CollisionObjectd& object) const {
  return nearest_distance(*manager_, object);
}

Cell FloorGeometry::cell_at(double x, double y) const {
  return Cell{static_cast<int>(std::floor(x / cell_size_)), static_cast<int>(std::floor(y / cell_size_))};
}

}  // namespace interrap::planner
