#pragma once
/// One agent's per-step computation: consensus layer + tracking controller. The in-process
/// simulator and the distributed agent process both call exactly this code.

#include <memory>
#include <span>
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
  /// shared state and its in-neighbours' terms.
  Vec2 consensus_command(const AgentShared& self, std::span<const NeighbourTerm> neighbours) const;

  /// Plant input for the command; advances the tracker's state and the virtual reference by
  /// one step of dt_s. Call once per step, after share().
  PlantInput plant_input(double t_s, double dt_s, const PlantState& x, const PlantOutput& output,
                         const Vec2& command);

  bool follows_reference() const { return tracker_->follows_reference(); }
  const ConsensusParams& params() const { return params_; }
  const Vec2& offset() const { return offset_; }
  const Tracker& tracker() const { return *tracker_; }

 private:
  ConsensusParams params_;
  std::shared_ptr<const ConsensusLaw> law_;
  Vec2 offset_;
  bool rotate_;
  std::unique_ptr<Tracker> tracker_;
  bool reference_started_ = false;
  Vec2 reference_p_ = Vec2::Zero();  // p_ri (m)
  Vec2 reference_v_ = Vec2::Zero();  // v_ri (m/s)
};

}  // namespace formation
