#include "scenario/build.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/catalog.hpp"
#include "core/graph.hpp"

namespace formation::scenario {

std::unique_ptr<Plant> make_plant(const Scenario& sc, int robot) {
  const PlantConfig& p = sc.plant_of(robot);
  return find_plant_kind(p.model)->make(PlantContext{p.params, sc.seed, robot});
}

PlantInput make_input_max(const Scenario& sc, int robot) {
  const std::vector<double>& max = sc.plant_of(robot).input_max;
  if (max.empty()) return PlantInput();
  const int inputs = make_plant(sc, robot)->input_dim();
  if (max.size() != 1 && static_cast<int>(max.size()) != inputs) {
    throw std::invalid_argument(
        "robot " + std::to_string(robot) + ": plant " + sc.plant_of(robot).model + " has " +
        std::to_string(inputs) + " inputs; robots.plant.input_max has " +
        std::to_string(max.size()) + " numbers (give one, or one per input)");
  }
  PlantInput out(inputs);
  for (int j = 0; j < inputs; ++j)
    out(j) = max.size() == 1 ? max[0] : max[static_cast<std::size_t>(j)];
  return out;
}

std::unique_ptr<Tracker> make_tracker(const Scenario& sc, int robot) {
  const PlantConfig& plant = sc.plant_of(robot);
  const TrackerConfig& tracker = sc.tracker_of(robot);
  const std::unique_ptr<Plant> p = make_plant(sc, robot);
  const TrackerKind& kind = *find_tracker_kind(tracker.type);
  std::unique_ptr<Tracker> t = kind.make(
      TrackerContext{tracker.params, plant.params, *p, sc.dt_s, make_input_max(sc, robot)});
  // The reader chose the consensus order from the kind's declaration; the object must agree
  // (a plugin or Python kind that declares one thing and builds another).
  if (!t) throw std::invalid_argument("tracker kind " + kind.name + ": the factory returned none");
  if (t->follows_reference() != kind.follows_reference) {
    throw std::invalid_argument("tracker kind " + kind.name + " declares follows_reference = " +
                                (kind.follows_reference ? "true" : "false") +
                                ", but the tracker it makes says the opposite");
  }
  return t;
}

std::unique_ptr<AgentController> make_agent(const Scenario& sc, int robot) {
  ConsensusParams params = sc.consensus;
  params.kp = sc.pinning()(robot);
  std::shared_ptr<const ConsensusLaw> law =
      find_consensus_law_kind(sc.consensus_law)->make(sc.consensus_law_params);
  return std::make_unique<AgentController>(params, sc.offsets.at(robot), sc.rotate_with_leader,
                                           make_tracker(sc, robot), std::move(law));
}

std::unique_ptr<Trajectory> make_trajectory(const LeaderConfig& l) {
  return find_trajectory_kind(l.trajectory)->make(l.params);
}

namespace {

LinkConfig kind_default(const Scenario& sc, const std::string& kind) {
  return sc.network.applies(kind) ? sc.network.defaults.to_link_config() : LinkConfig{};
}

const LinkOverride* find_override(const Scenario& sc, const std::string& kind, long from, long to) {
  for (const LinkOverride& o : sc.network.links) {
    if (o.kind == kind && o.to == to && (kind != "neighbour" || o.from == from)) return &o;
  }
  return nullptr;
}

}  // namespace

AgentRuntime::Links make_agent_links(const Scenario& sc, int i) {
  AgentRuntime::Links links;
  const LinkOverride* o = find_override(sc, "leader", -1, i);
  links.leader = o ? o->fault.to_link_config() : kind_default(sc, "leader");
  o = find_override(sc, "plant", -1, i);
  links.plant = o ? o->fault.to_link_config() : kind_default(sc, "plant");
  for (int j : in_neighbours(sc.adjacency, i)) {
    if (j == i) continue;
    o = find_override(sc, "neighbour", j, i);
    LinkConfig c = o ? o->fault.to_link_config() : kind_default(sc, "neighbour");
    // A partition cuts every link between its robots and the others (both ways) for a window.
    for (const Partition& p : sc.network.partitions) {
      const bool in_i = std::find(p.robots.begin(), p.robots.end(), i) != p.robots.end();
      const bool in_j = std::find(p.robots.begin(), p.robots.end(), j) != p.robots.end();
      if (in_i != in_j) c.outages.push_back({p.start_s, p.end_s});
    }
    links.neighbours.push_back(c);
  }
  return links;
}

LinkConfig make_command_link(const Scenario& sc, int i) {
  const LinkOverride* o = find_override(sc, "command", -1, i);
  return o ? o->fault.to_link_config() : kind_default(sc, "command");
}

NetworkOptions make_network_options(const Scenario& sc) {
  NetworkOptions n;
  n.seed = sc.seed;
  n.dt_s = sc.dt_s;
  n.symmetric_delay = sc.network.symmetric_delay;
  n.on_loss = sc.network.on_loss == "drop" ? LossPolicy::kDrop : LossPolicy::kHold;
  n.symmetric_links = sc.network.symmetric_links;
  return n;
}

LinkChange make_link_change(const FaultCommand& command) {
  return [command](const std::string& kind, int from, int to, const LinkConfig& current) -> std::optional<LinkConfig> {
    if (!command.selects(kind, from, to)) return std::nullopt;
    return command.apply(current);
  };
}

std::vector<LinkEvent> make_link_events(const Scenario& sc) {
  std::vector<LinkEvent> events;
  for (const FaultEvent& f : sc.faults) {
    if (!f.link) continue;
    events.push_back({std::lround(f.at_s / sc.dt_s), make_link_change(*f.link)});
  }
  return events;
}

std::unique_ptr<const SensorModel> make_sensor(const Scenario& sc, int robot) {
  if (sc.sensors.is_ideal()) return nullptr;
  return std::make_unique<const SensorModel>(make_plant(sc, robot), sc.sensors, sc.seed, robot);
}

bool agents_see_truth(const Scenario& sc) {
  if (!sc.sensors.is_ideal()) return false;
  const NetworkConfig& n = sc.network;
  const bool defaults_perfect = n.defaults.to_link_config().is_perfect();
  if (!defaults_perfect && (n.applies("leader") || n.applies("plant"))) return false;
  for (const LinkOverride& o : n.links) {
    if ((o.kind == "leader" || o.kind == "plant") && !o.fault.to_link_config().is_perfect()) return false;
  }
  for (const FaultEvent& f : sc.faults) {
    if (f.link && (f.link->kind == "leader" || f.link->kind == "plant" || f.link->kind == "all")) return false;
  }
  return true;
}

SimSetup make_sim_setup(const Scenario& sc) {
  SimSetup s;
  s.adjacency = sc.adjacency;
  s.trajectory = make_trajectory(sc.leader);
  s.initial_heading_rad = sc.leader.initial_heading_rad;
  s.dt_s = sc.dt_s;
  s.substeps = static_cast<int>(sc.substeps);
  s.steps = sc.steps();
  s.network = make_network_options(sc);
  s.link_events = make_link_events(sc);
  for (int i = 0; i < sc.robot_count; ++i) {
    RobotSetup r;
    r.plant = make_plant(sc, i);
    r.agent = make_agent(sc, i);
    r.initial_pose = sc.initial_poses.at(i);
    r.links = make_agent_links(sc, i);
    r.command_link = make_command_link(sc, i);
    r.sensor = make_sensor(sc, i);
    r.input_max = make_input_max(sc, i);
    s.robots.push_back(std::move(r));
  }
  return s;
}

}  // namespace formation::scenario
