#include "domains/world.h"

#include "domains/grid/grid_world.h"
#include "domains/khepera/khepera_interface.h"
#include "domains/khepera/khepera_world.h"

namespace interrap::domains {

std::string_view to_string(WorldKind w) {
  return w == WorldKind::grid ? "grid" : "khepera";
}

namespace {

// The FORKS grid: forklifts on the centres of fields, a step a second.
class Grid final : public World {
 public:
  explicit Grid(const Scenario& scenario) : dock_(scenario), world_(scenario, dock_) {}
  double time() const override { return world_.time(); }
  void step() override { world_.step(); }
  reactor::WorldInterface& interface(std::size_t i) override { return world_.interface(i); }
  void set_synchronous(bool on) override { world_.set_synchronous(on); }
  void prepare_cycles() override { world_.prepare_cycles(); }
  void apply_actions() override { world_.apply_actions(); }
  DockState& dock() override { return dock_; }
  Cell cell_of(std::size_t i) const override { return world_.position(i); }
  Heading heading_of(std::size_t i) const override { return world_.heading(i); }
  planner::Pose pose_in_cells(std::size_t i) const override {
    const Cell c = world_.position(i);
    return planner::Pose{c.x + 0.5, c.y + 0.5, heading_angle(world_.heading(i))};
  }
  const RobotCollisions& collisions(std::size_t i) const override { return world_.collisions(i); }
  std::uint64_t collision_count() const override { return world_.blocked_moves(); }
  std::uint64_t blocked_moves() const override { return world_.blocked_moves(); }
  std::uint64_t blocked_moves(std::size_t i) const override { return world_.blocked_moves(i); }
  const std::vector<CollisionEvent>& step_collisions() const override { return world_.step_collisions(); }

 private:
  DockState dock_;
  grid::GridWorld world_;
};

// KHEPERA robots on Box2D, each with its world interface over its hardware interface.
class Khepera final : public World {
 public:
  explicit Khepera(const Scenario& scenario) : scenario_(scenario), world_(scenario) {
    for (std::size_t i = 0; i < scenario.forklifts.size(); ++i)
      interfaces_.push_back(std::make_unique<khepera::KheperaInterface>(world_, i));
  }
  double time() const override { return world_.time(); }
  void step() override {
    world_.step();
    for (auto& wif : interfaces_)
      wif->step();
  }
  reactor::WorldInterface& interface(std::size_t i) override { return *interfaces_[i]; }
  void set_synchronous(bool on) override {
    for (auto& wif : interfaces_)
      wif->set_synchronous(on);
  }
  void apply_actions() override {
    for (auto& wif : interfaces_)
      wif->apply_actions();
  }
  void apply_fault(const Fault& fault) override { domains::apply_fault(fault, world_); }
  DockState& dock() override { return world_.dock(); }
  Cell cell_of(std::size_t i) const override { return world_.cell_of(i); }
  Heading heading_of(std::size_t i) const override { return world_.heading_of(i); }
  planner::Pose pose_in_cells(std::size_t i) const override {
    const double cell = scenario_.cell_size;
    return planner::Pose{world_.x(i) / cell, world_.y(i) / cell, world_.theta(i)};
  }
  const RobotCollisions& collisions(std::size_t i) const override { return world_.attribution(i); }
  std::uint64_t collision_count() const override {
    return world_.robot_robot_collisions() + world_.robot_static_collisions();
  }
  const std::vector<CollisionEvent>& step_collisions() const override { return world_.step_collisions(); }
  std::uint64_t uncaused_collisions() const override { return world_.uncaused_collisions(); }

 private:
  const Scenario& scenario_;
  khepera::KheperaWorld world_;
  std::vector<std::unique_ptr<khepera::KheperaInterface>> interfaces_;
};

}  // namespace

std::unique_ptr<World> make_world(WorldKind kind, const Scenario& scenario) {
  if (kind == WorldKind::grid) return std::make_unique<Grid>(scenario);
  return std::make_unique<Khepera>(scenario);
}

}  // namespace interrap::domains
