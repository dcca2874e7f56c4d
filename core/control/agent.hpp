#pragma once
/// One agent's per-step computation: consensus layer + tracking controller. The in-process
/// simulator and the distributed agent process both call exactly this code.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/control/consensus.hpp"
#include "core/control/tracker.hpp"
#include "core/formation.hpp"

namespace formation {

/// What agent i shares with its out-neighbours at step k.
struct AgentShared {
  Vec2 p = Vec2::Zero();  // consensus position p_ri (m)
  Vec2 v = Vec2::Zero();  // consensus velocity v_ri (m/s)
  DesiredState desired;   // p_ri^d and derivatives from eq. (39)
  Vec2 formation_error() const { return p - desired.p; }
};

/// The virtual double integrator of a reference tracker (seed 000 eq. 30): p_ri, v_ri, and
/// whether it has started.
struct ReferenceState {
  bool started = false;
  Vec2 p = Vec2::Zero();  // p_ri (m)
  Vec2 v = Vec2::Zero();  // v_ri (m/s)
  void fields(StateVisitor& visitor) {
    visitor.flag("started", started);
    visitor.vector("p", p);
    visitor.vector("v", v);
  }
};

/// The consensus state of one agent, per step:
/// - command trackers (seed 000 feedback linearisation, eq. 29, 38): the robot's measured
///   controlled point is the integrator the consensus law drives, and the command goes to the
///   tracker;
/// - reference trackers (the seeds' other controllers): the agent runs a virtual double
///   integrator p_ri' = v_ri, v_ri' = u_i (seed 000 eq. 30, 40), shares (p_ri, v_ri), and the
///   tracker follows (p_ri, v_ri, u_i). It starts at the robot's point (or its desired state)
///   at the first share() and is integrated exactly over each step with u_i held.
class AgentController {
 public:
  /// params.kp is this agent's pinning gain; `law` computes u_i (null: the linear law, seed 000
  /// eq. 25 / 31). Throws std::invalid_argument for negative gains, a null tracker, or a
  /// reference tracker with single-integrator consensus.
  AgentController(ConsensusParams params, Vec2 offset_m, bool rotate_formation,
                  std::unique_ptr<Tracker> tracker,
                  std::shared_ptr<const ConsensusLaw> law = nullptr);

  /// Desired state of this robot for a leader state, eq. (39).
  DesiredState desired(const LeaderState& leader) const {
    return desired_state(leader, offset_, rotate_);
  }

  /// The consensus state to share at this step (see the class comment).
  AgentShared share(const LeaderState& leader, const PlantOutput& output);

  /// Consensus command u_i (the law's; eq. 25 or 31 for the linear one) from this agent's
  /// shared state and its in-neighbours' terms; advances the law's state. Call once per step,
  /// after share(), except on halted steps.
  Vec2 consensus_command(const AgentShared& self, std::span<const NeighbourTerm> neighbours);

  /// Plant input for the command; advances the tracker's state and the virtual reference by
  /// one step of dt_s. Call once per step, after consensus_command().
  PlantInput plant_input(double t_s, double dt_s, const PlantState& x, const PlantOutput& output,
                         const Vec2& command);

  bool follows_reference() const { return tracker_->follows_reference(); }
  /// The point this robot's tracker follows at the step that shared `s`: the virtual reference
  /// (a filtered reference tracker's s.p), else its slot p_d (raw reference, command trackers).
  Vec2 reference_point(const AgentShared& s) const {
    return follows_reference() && params_.reference == ReferenceMode::kFiltered ? s.p : s.desired.p;
  }
  const ConsensusParams& params() const { return params_; }
  const Vec2& offset() const { return offset_; }
  const Tracker& tracker() const { return *tracker_; }

  /// The agent's explicit state: the virtual reference, the law's and the tracker's.
  const ReferenceState& reference_state() const { return reference_; }
  const ControllerState& law_state() const { return law_state_; }
  const ControllerState& tracker_state() const { return tracker_state_; }
  /// Names of every number of the state, "reference.*", then "law.*", then "tracker.*"; the
  /// same for every step of a run.
  std::vector<std::string> state_names() const;
  /// The numbers, in the order of state_names() (appended to `out`).
  void append_state_values(std::vector<double>& out) const;
  /// Back to the state before the first step (what a newly started agent process has).
  void reset_state();
  /// Sets the whole state from numbers in the order of state_names() (a restarted agent given
  /// its predecessor's state). Throws std::invalid_argument on a count mismatch.
  void set_state_values(std::span<const double> values);

 private:
  ConsensusParams params_;
  std::shared_ptr<const ConsensusLaw> law_;
  Vec2 offset_;
  bool rotate_;
  std::unique_ptr<const Tracker> tracker_;
  ReferenceState reference_;
  DesiredState desired_;  // this step's, from share(), for a raw reference (not carried over)
  ControllerState law_state_;
  ControllerState tracker_state_;
};

}  // namespace formation
