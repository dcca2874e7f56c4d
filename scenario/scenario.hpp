#pragma once
/// A whole experiment, typed and validated. The schema, with units and defaults, is documented
/// once in configs/README.md.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/control/consensus.hpp"
#include "core/formation.hpp"
#include "core/model/sensor.hpp"
#include "core/network/link_model.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "scenario/fault.hpp"
#include "scenario/yaml_reader.hpp"

namespace formation::scenario {

/// robots.plant: a plant kind of the catalogue (core/catalog.hpp) and its parameters.
struct PlantConfig {
  std::string model;
  Params params;
  /// Actuator limits |u_j| <= input_max_j in the plant's input units; one number for every
  /// input, one per input, or none (empty).
  std::vector<double> input_max;
};

/// robots.tracker: a tracker kind of the catalogue and its parameters.
struct TrackerConfig {
  std::string type;
  Params params;
};

/// robots.per_robot: a robot with its own plant and/or tracker.
struct RobotOverride {
  long robot = 0;
  std::optional<PlantConfig> plant;
  std::optional<TrackerConfig> tracker;
};

/// leader: a trajectory kind of the catalogue and its parameters.
struct LeaderConfig {
  std::string trajectory;
  Params params;
  double initial_heading_rad = 0.0;  // heading while the leader stands still
};

/// Fault model of one link (or the default of a kind of link), as configured.
struct LinkFaultConfig {
  double delay_s = 0.0;
  std::string jitter = "none";  // none | uniform | normal | exponential
  double jitter_s = 0.0;
  std::string loss = "none";    // none | bernoulli | gilbert_elliott
  double loss_p = 0.0;
  double ge_p_fail = 0.0;
  double ge_p_recover = 1.0;
  double ge_loss_good = 0.0;
  double ge_loss_bad = 1.0;
  bool reorder = true;
  std::vector<TimeWindow> outages;
  LinkConfig to_link_config() const;
};

/// A per-link override: kind neighbour (from -> to), or leader / plant / command of `to`.
struct LinkOverride {
  std::string kind = "neighbour";  // neighbour | leader | plant | command
  long from = -1;
  long to = 0;
  LinkFaultConfig fault;
};

struct Partition {
  std::vector<long> robots;
  double start_s = 0.0;
  double end_s = 0.0;
};

struct NetworkConfig {
  LinkFaultConfig defaults;
  std::vector<std::string> applies_to = {"neighbour", "leader", "plant", "command"};
  bool symmetric_delay = false;
  /// Both directions of an undirected edge lose (and delay) the same messages: one random
  /// stream per edge instead of per direction.
  bool symmetric_links = false;
  std::string on_loss = "hold";  // hold | drop
  std::vector<LinkOverride> links;
  std::vector<Partition> partitions;
  bool applies(const std::string& kind) const;
};

/// A scheduled fault: a link change (in sim, lockstep and realtime), or a process action
/// (kill / restart an agent or plant; `formation run --mode realtime` only).
struct FaultEvent {
  double at_s = 0.0;
  std::optional<FaultCommand> link;
  std::string action;   // "" | kill | restart
  std::string process;  // agent<i> | plant<i>
  /// restart of an agent: the new process starts from the last controller state its
  /// predecessor logged (output.controller_state_every), not from the initial state.
  bool restore_state = false;
};

/// One host of a run spread over several machines (scenario key hosts).
struct Host {
  std::string name;
  std::string address;  // its IPv4 address on the network the run uses
  std::vector<std::string>
      runs;  // the processes it runs: launcher, monitor, leader, plant<i>, agent<i>
};

struct Scenario {
  std::string file;  // where it was read from
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  /// Shared libraries that add kinds (core/plugin.hpp), absolute paths, loaded in this order
  /// before anything else is read (a relative path in the file is relative to the file).
  std::vector<std::string> plugins;

  double dt_s = 0.01;
  double duration_s = 0.0;
  long substeps = 1;

  long robot_count = 0;
  PlantConfig plant;      // every robot's, unless per_robot says otherwise
  TrackerConfig tracker;  // every robot's, unless per_robot says otherwise
  std::vector<RobotOverride> per_robot;
  SensorConfig sensors;  // every robot's (robots.sensors); ideal by default
  const PlantConfig& plant_of(long robot) const;
  const TrackerConfig& tracker_of(long robot) const;
  std::vector<Pose2> initial_poses;
  std::string initial_layout = "list";  // list | circle | line (how the poses were given)
  double initial_radius_m = 0.0;        // circle layout
  double initial_spacing_m = 0.0;       // line layout
  Vec2 initial_centre_m = Vec2::Zero();
  double initial_heading_rad = 0.0;

  std::string topology;  // complete | ring | path | star | explicit
  bool directed = false;
  Eigen::MatrixXd adjacency;     // resolved
  std::vector<long> pinned;      // agents that hear the leader (all by default)
  bool pinned_all = true;

  std::string shape;    // a ShapeKind: triangle | square | polygon | line | explicit | ...
  Params shape_params;  // that kind's (radius_m, spacing_m, offsets)
  bool rotate_with_leader = true;
  std::vector<Vec2> offsets;  // resolved

  LeaderConfig leader;
  ConsensusParams consensus;             // the common parameters of every law
  std::string consensus_law = "linear";  // a ConsensusLawKind
  Params consensus_law_params;           // that kind's own
  NetworkConfig network;
  std::vector<FaultEvent> faults;
  bool has_process_faults() const;

  /// Realtime mode (formation run --mode realtime): input older than stale_timeout_s is stale.
  /// A stale neighbour is held (use its last state), dropped (its term leaves the sum) or halts
  /// the robot; a stale plant state or command always halts the robot (zero command).
  double stale_timeout_s = 0.05;
  std::string stale_neighbour = "hold";  // hold | drop | halt

  std::string output_dir = "runs";
  long output_every = 1;
  /// controller_state.csv: every agent's explicit state (virtual reference, law, tracker) after
  /// steps k with k % every = 0; 0 writes none.
  long controller_state_every = 0;
  long plant_state_every = 0;
  /// security.enabled: DDS Security on every participant of a `formation run`, with the
  /// identities of security.dir (absolute; given relative to the scenario file's directory).
  bool security_enabled = false;
  std::string security_dir;
  /// dds.naming: "formation" (topics formation/..., keyed types, the run's partition) or "ros2"
  /// (ROS 2's topic and type names, unkeyed, no partition; dds/participant.hpp).
  std::string dds_naming = "formation";
  /// hosts: where `formation run` places its processes (docs/deployment.md, "Several hosts").
  /// Empty: every process on the launcher's host.
  std::vector<Host> hosts;
  /// The index in `hosts` of the host that runs `process` (launcher, monitor, leader, plant<i>,
  /// agent<i>); -1 without hosts.
  int host_of(const std::string& process) const;

  long steps() const;  // round(duration / dt)
  /// Pinning gain of every agent: kp if pinned, else 0.
  Eigen::VectorXd pinning() const;
};

/// Reads and validates a scenario file, applying `--set` overrides first. Throws ScenarioError
/// with file:line:column, key path and what is accepted.
Scenario load_scenario(const std::string& file, const std::vector<std::string>& overrides = {});

/// Same from YAML text (file is used in messages only).
Scenario parse_scenario(const std::string& yaml_text, const std::string& file,
                        const std::vector<std::string>& overrides = {});

/// The fully resolved scenario as YAML: every key with its value, defaults filled in. Loading
/// this text gives the same Scenario.
std::string to_yaml(const Scenario& scenario);

}  // namespace formation::scenario
