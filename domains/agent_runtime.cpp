#include "domains/agent_runtime.h"

#include <utility>

#include "domains/forks_problem.h"

namespace interrap::domains {

// The WIF an agent sees: the robot's interface (perception and action), and the agent's communication:
// the inbox the network fills and the post office its messages leave by. For a planning forklift the
// abstraction interface (ForksAbstraction) is layered on the robot's perception.
class AgentRuntime::Interface final : public reactor::LayeredWorldInterface {
 public:
  Interface(reactor::WorldInterface& lower, std::vector<kb::Term>& inbox,
            std::function<void(const kb::Term&)> post)
      : LayeredWorldInterface(lower), inbox_(inbox), post_(std::move(post)) {}
  void perceive(kb::FactBase& world) override {
    lower().perceive(world);
    if (abstraction != nullptr) abstraction->perceive(world, inbox_);
  }
  std::vector<kb::Term> receive() override { return std::exchange(inbox_, {}); }
  /// Messages to other agents, `tell(Receiver, Content)`, go through the post office.
  void send(const kb::Term& message) override { post_(message); }

  /// The abstraction interface of a planning forklift, run after perception with the inbox; not owned.
  ForksAbstraction* abstraction = nullptr;

 private:
  std::vector<kb::Term>& inbox_;
  std::function<void(const kb::Term&)> post_;
};

AgentRuntime::AgentRuntime(const Scenario& scenario, const reactor::PatternLibrary& library,
                           const RunOptions& options, std::size_t index, reactor::WorldInterface& lower,
                           std::vector<kb::Term>& inbox, std::function<void(const kb::Term&)> post,
                           reactor::TraceSink* trace)
    : id_(scenario.forklifts[index].id), wif_(std::make_unique<Interface>(lower, inbox, std::move(post))) {
  reactor::BehaviourOptions bbc_options;
  bbc_options.trace = trace;
  bbc_options.agent = id_;
  seed_knowledge(scenario);
  const reactor::PatternLibrary* own = &library;
  if (options.layers) {
    // A planning agent: its own library, which its PBC extends, and the abstraction interface.
    library_ = std::make_unique<reactor::PatternLibrary>(library);
    own = library_.get();
    abstraction_ = std::make_unique<ForksAbstraction>(scenario, id_);
    abstraction_->seed(blackboard_.behaviour_view().world());
    blackboard_.behaviour_view().world().begin_cycle();
    wif_->abstraction = abstraction_.get();
  }
  bbc_ = std::make_unique<reactor::BehaviourComponent>(
      *own, blackboard_.behaviour_view(), *wif_,
      options.selection ? options.selection() : std::make_unique<reactor::StaticPrioritySelection>(),
      bbc_options);
  if (options.layers) {
    context_ = std::make_unique<AgentContext>(
        AgentContext{id_, index, scenario, options.world, blackboard_, *bbc_, *library_});
    layers_ = options.layers(*context_);
  }
}

AgentRuntime::~AgentRuntime() = default;

void AgentRuntime::cycle(double now) {
  bbc_->run_cycle();
  if (!layers_) return;
  for (const kb::Term& m : bbc_->received_messages())
    layers_->receive(m);
  layers_->after_cycle(now);
}

// What every forklift knows of the dock before it starts: its name and where the places are, with the
// floor fields from which each place can be served.
void AgentRuntime::seed_knowledge(const Scenario& scenario) {
  kb::FactBase& wm = blackboard_.behaviour_view().world();
  wm.assert_fact(kb::Term::compound("me", {kb::Term::symbol(id_)}));
  auto place = [&](const std::string& id, Cell c) {
    wm.assert_fact(
        kb::Term::compound("place", {kb::Term::symbol(id), kb::Term::integer(c.x), kb::Term::integer(c.y)}));
    for (int d = 0; d < 4; ++d) {
      const Heading h = static_cast<Heading>(d);
      // The access field lies opposite h: standing there and heading h faces the place.
      const Cell from = domains::step(c, turned_left(turned_left(h)));
      if (!scenario.inside(from) || scenario.is_wall(from) || scenario.shelf_at(from) ||
          scenario.truck_at(from))
        continue;
      wm.assert_fact(
          kb::Term::compound("access", {kb::Term::symbol(id), kb::Term::integer(from.x),
                                        kb::Term::integer(from.y), kb::Term::symbol(to_string(h))}));
    }
  };
  for (int d = 0; d < 4; ++d) {
    const Heading h = static_cast<Heading>(d);
    wm.assert_fact(kb::Term::compound(
        "clockwise", {kb::Term::symbol(to_string(h)), kb::Term::symbol(to_string(turned_right(h)))}));
  }
  for (const Shelf& s : scenario.shelves)
    place(s.id, s.cell);
  for (const Truck& t : scenario.trucks)
    place(t.id, t.bay);
  wm.begin_cycle();
}

LocalAgentHost::LocalAgentHost(const Scenario& scenario, const reactor::PatternLibrary& library,
                               const RunOptions& options, AgentPort& port)
    : runtime_(scenario, library, options, port.index, *port.robot, port.inbox, port.post,
               port.trace != nullptr ? port.trace : options.trace) {}

bool LocalAgentHost::run_cycle(double now) {
  runtime_.cycle(now);
  return true;
}

std::uint64_t LocalAgentHost::reactor_successes() const {
  return runtime_.bbc().reactor_successes();
}

std::string LocalAgentHost::last_selected() const {
  return runtime_.bbc().last_selected();
}

bool LocalAgentHost::has_layers() const {
  return runtime_.layers() != nullptr;
}

std::vector<std::pair<std::string, double>> LocalAgentHost::counters() const {
  return runtime_.layers() ? runtime_.layers()->counters() : std::vector<std::pair<std::string, double>>{};
}

std::vector<double> LocalAgentHost::motion_query_seconds() const {
  return runtime_.layers() ? runtime_.layers()->motion_query_seconds() : std::vector<double>{};
}

}  // namespace interrap::domains
