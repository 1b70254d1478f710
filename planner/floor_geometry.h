#pragma once
// A floor as motion planning sees it: the static obstacles an application describes (FloorMap) and the
// floor's outer boundary as FCL boxes in one broad-phase manager, obstacles added while a run goes on (a
// blocked passage, a robot broken down), and the grid of walkable cells the same boxes leave free.
//
// The floor is the plane z = 0. Every box is a prism kBoxHeight tall centred on it, so a footprint lying
// flat at z = 0 (a sphere of the robot's radius, a thin box) meets a box exactly when its outline meets
// the box's rectangle on the floor: FCL's 3-D tests answer the planar question.

#include <fcl/fcl.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "kb/function_ref.h"
#include "planner/floor.h"

namespace interrap::planner {

/// kBoxHeight: the height in metres of every box of a floor geometry. Anything taller than the
/// footprints (a 55 mm sphere, a 1 cm thin square) works; 1 m keeps footprints well inside.
inline constexpr double kBoxHeight = 1.0;

/// What a box of the geometry stands for.
enum class ObstacleKind : std::uint8_t {
  fixed,     ///< a static obstacle of the FloorMap
  boundary,  ///< one of the four boxes, one cell thick, around the floor
  added,     ///< added with add_obstacle or block_cell
};

/// One box of the geometry.
struct Obstacle {
  FloorBox box;
  ObstacleKind kind = ObstacleKind::fixed;
  std::uint32_t id = 0;     ///< the ObstacleId of an added box; 0 for the static floor
  std::uint32_t label = 0;  ///< FixedObstacle::label of a fixed box; 0 otherwise
};

/// Which objects of a broad-phase query are left out: true for one that does not count.
using SkipObject = kb::FunctionRef<bool(const fcl::CollisionObjectd&)>;

/// True when `object`, where it stands, meets an object of `manager` that `skip` keeps. The object must
/// not be registered with the manager, or `skip` must leave it out; its AABB must be up to date.
bool collides(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object);
bool collides(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object, SkipObject skip);
/// The distance in metres from `object` to the nearest object of `manager` that `skip` keeps; 0 when
/// they meet, infinity when there is none.
double nearest_distance(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object);
double nearest_distance(fcl::BroadPhaseCollisionManagerd& manager, fcl::CollisionObjectd& object,
                        SkipObject skip);

/// Names an obstacle added to a FloorGeometry; 0 is never used.
using ObstacleId = std::uint32_t;

/// The geometry of a floor, built once from a FloorMap (which it does not retain). Queries are const and
/// may run on several threads at once; adding or removing obstacles must not overlap with queries.
class FloorGeometry {
 public:
  explicit FloorGeometry(const FloorMap& map);
  ~FloorGeometry();
  FloorGeometry(const FloorGeometry&) = delete;
  FloorGeometry& operator=(const FloorGeometry&) = delete;

  /// The floor's extent east-west, in metres (columns times cell size).
  double width() const { return columns_ * cell_size_; }
  /// The floor's extent north-south, in metres.
  double height() const { return rows_ * cell_size_; }
  /// Metres per cell.
  double cell_size() const { return cell_size_; }
  int columns() const { return columns_; }
  int rows() const { return rows_; }

  /// Every box: the static floor first (the FloorMap's obstacles in its order, then the boundary), then
  /// the added obstacles in the order they were added.
  std::vector<Obstacle> obstacles() const;
  /// The number of boxes of the static floor.
  std::size_t static_count() const { return static_count_; }
  /// The number of added obstacles.
  std::size_t added_count() const { return objects_.size() - static_count_; }

  /// Adds an obstacle box that planning avoids from now on; every cell whose inside it overlaps stops
  /// being walkable. Returns its id.
  ObstacleId add_obstacle(const FloorBox& box);
  /// Adds an obstacle covering one cell (add_obstacle of the cell's square).
  ObstacleId block_cell(Cell cell);
  /// Removes an added obstacle; false when there is none with this id.
  bool remove_obstacle(ObstacleId id);
  /// Removes every added obstacle.
  void clear_obstacles();
  /// Counts the changes made by add_obstacle, block_cell, remove_obstacle and clear_obstacles.
  std::uint64_t revision() const { return revision_; }

  /// True when `object`, where it stands, meets any box. The object must not be registered with
  /// manager(); its AABB must be up to date (CollisionObject::computeAABB after moving it).
  bool collides(fcl::CollisionObjectd& object) const;
  /// The distance in metres from `object` to the nearest box; 0 when they meet.
  double distance(fcl::CollisionObjectd& object) const;
  /// The broad-phase manager over every box, static and added. Owned by the geometry.
  fcl::BroadPhaseCollisionManagerd& manager() const { return *manager_; }

  /// True for a cell inside the floor that no box, static or added, covers.
  bool walkable(Cell c) const {
    return c.x >= 0 && c.y >= 0 && c.x < columns_ && c.y < rows_ && blocked_[index(c)] == 0;
  }
  /// The centre of a cell, in metres.
  std::array<double, 2> centre_of(Cell c) const {
    return {(c.x + 0.5) * cell_size_, (c.y + 0.5) * cell_size_};
  }
  /// The cell that holds a point of the floor (possibly outside it).
  Cell cell_at(double x, double y) const;

 private:
  std::size_t index(Cell c) const { return static_cast<std::size_t>(c.y) * columns_ + c.x; }
  void add_box(const FloorBox& box, ObstacleKind kind, std::uint32_t id, std::uint32_t label = 0);
  // Adds `delta` to the blocked count of every cell whose inside `box` overlaps.
  void mark_cells(const FloorBox& box, int delta);

  int columns_ = 0;
  int rows_ = 0;
  double cell_size_ = 0.1;
  std::unique_ptr<fcl::BroadPhaseCollisionManagerd> manager_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects_;  // static first, then added
  std::vector<Obstacle> boxes_;                                  // parallel to objects_
  std::size_t static_count_ = 0;
  std::vector<std::uint32_t> blocked_;  // per cell: 1 for static, plus one per added box covering it
  ObstacleId next_id_ = 1;
  std::uint64_t revision_ = 0;
};

}  // namespace interrap::planner
