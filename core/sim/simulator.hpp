#pragma once
/// In-process runner: every robot's plant and agent and the virtual leader in one loop, with
/// in-memory links. Step k: leader state at t_k; every robot's output at t_k; every agent
/// shares its consensus state; every agent computes its command from the shares of step k;
/// every plant integrates [t_k, t_k + dt] with its input held. Lockstep DDS runs follow the
/// same order.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/control/agent.hpp"
#include "core/metrics/metrics.hpp"
#include "core/model/plant.hpp"
#include "core/sim/runtime.hpp"
#include "core/trajectory.hpp"

namespace formation {

struct RobotSetup {
  std::unique_ptr<Plant> plant;
  std::unique_ptr<AgentController> agent;
  Pose2 initial_pose;
  // Both move into the Simulator's runtimes when it is built.
  AgentRuntime::Links links;  // into agent i (neighbour links in in-neighbour order)
  LinkConfig command_link;    // agent i -> plant i
  std::unique_ptr<const SensorModel> sensor;  // null: ideal sensors; moves into the runtime
  PlantInput input_max;                       // actuator limits; empty: none
};

/// A scheduled change of link configurations, applied before step `step` is evaluated.
struct LinkEvent {
  long step = 0;
  LinkChange change;
};

struct SimSetup {
  Eigen::MatrixXd adjacency;  // a_ij: i hears j
  std::unique_ptr<Trajectory> trajectory;
  double initial_heading_rad = 0.0;  // leader heading while it stands still
  double dt_s = 0.01;
  int substeps = 1;
  long steps = 0;
  NetworkOptions network;
  std::vector<LinkEvent> link_events;
  std::vector<RobotSetup> robots;
};

struct RobotRecord {
  PlantState state;
  PlantOutput output;           // the plant's true output at t_k
  DesiredState desired;         // the true desired state at t_k (eq. 39 from the true leader)
  AgentShared shared;           // what the agent shared (from what its links delivered)
  Vec2 reference =
      Vec2::Zero();             // the point its tracker followed (AgentController::reference_point)
  Vec2 command = Vec2::Zero();  // consensus command the agent computed
  PlantInput input;             // plant input the agent computed (recorded, effort)
  PlantInput applied;           // input the plant held over [t_k, t_k + dt] after its link
};

struct StepRecord {
  long k = 0;
  double t_s = 0.0;
  LeaderState leader;
  std::vector<RobotRecord> robots;
  StepMetrics metrics;
};

/// t_k = k dt, computed by multiplication so every process gets the same bits.
inline double step_time(long k, double dt_s) { return static_cast<double>(k) * dt_s; }

class Simulator {
 public:
  explicit Simulator(SimSetup setup);

  /// Computes step k (outputs, shares, commands, metrics at t_k) and integrates to k + 1.
  /// Returns the record of step k. Precondition: !done().
  const StepRecord& step();
  /// The record of the final state (k = steps) with its would-be commands; call once done().
  const StepRecord& final_record();

  bool done() const { return k_ >= setup_.steps; }
  /// The step the next step() computes (the number of steps done).
  long next_step() const { return k_; }
  long current_step() const { return k_; }
  int robot_count() const { return static_cast<int>(setup_.robots.size()); }
  const SimSetup& setup() const { return setup_; }
  const AgentRuntime& agent_runtime(int i) const { return agents_[i]; }
  AgentRuntime& agent_runtime(int i) { return agents_[i]; }
  const PlantRuntime& plant_runtime(int i) const { return plants_[i]; }

 private:
  void evaluate();  // fills record_ for step k_ without integrating

  SimSetup setup_;
  std::vector<AgentRuntime> agents_;
  std::vector<PlantRuntime> plants_;
  std::vector<std::pair<int, int>> edges_;
  std::vector<PlantState> states_;
  std::vector<AgentShared> scratch_shares_;
  std::vector<Vec2> positions_;
  std::vector<Vec2> desired_positions_;
  std::vector<Vec2> reference_positions_;
  double last_heading_ = 0.0;
  long applied_events_through_ = -1;
  long k_ = 0;
  StepRecord record_;
};

/// Runs the simulator to its end and returns the metrics of every step and of the final state
/// (as the run directory's summary.json computes them).
Summary run_to_end(Simulator& sim);

/// What the memory of a simulation depends on (estimate_memory_bytes()).
struct SimSize {
  long robots = 0;
  long neighbour_links = 0;  // directed agent -> agent links
  /// Links of any kind (neighbour, leader, plant, command) that delay, lose or cut messages at
  /// some time of the run; the others take the perfect-link fast path and own no heap memory.
  long faulty_links = 0;
  long in_flight_steps = 0;  // the most messages a faulty link holds at once: its longest delay
  long max_age_steps = 0;    // the oldest message a faulty link's receiver uses (delay + outage)
  long steps = 0;
};

/// Estimated peak memory of `formation sim` for a simulation of this size, in bytes (a double:
/// a refused scenario may need more than 2^64): every link's StepLink and bookkeeping (a faulty
/// one with its messages in flight and its age bins), every robot's plant, controller, runtimes
/// and records, the dense n x n adjacency matrices and the per-step metrics. Output rows are
/// streamed to disk and cost nothing here.
double estimate_memory_bytes(const SimSize& size);

}  // namespace formation
