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

class AgentController {
 public:
  /// params.kp is this agent's pinning gain. in_weights[k] = a_ij for in_neighbours[k].
  AgentController(ConsensusParams params, Vec2 offset_m, bool rotate_formation,
                  std::shared_ptr<const Tracker> tracker);
  /// Copies share the tracker: trackers are immutable (compute is const).
  AgentController(const AgentController&) = default;

  /// Desired state of this robot for a leader state, eq. (39).
  DesiredState desired(const LeaderState& leader) const { return desired_state(leader, offset_, rotate_); }

  /// The consensus state is the robot's measured controlled point (seed 000 eq. 29, 38: after
  /// feedback linearisation the robot itself is the integrator the consensus law drives).
  AgentShared share(const LeaderState& leader, const PlantOutput& output) const;

  /// Consensus command u_i (eq. 25 or 31) from this agent's shared state and its
  /// in-neighbours' terms.
  Vec2 consensus_command(const AgentShared& self, std::span<const NeighbourTerm> neighbours) const;

  /// Plant input for the command.
  PlantInput plant_input(double t_s, const PlantState& x, const Vec2& command) const;

  const ConsensusParams& params() const { return params_; }
  const Vec2& offset() const { return offset_; }

 private:
  ConsensusParams params_;
  Vec2 offset_;
  bool rotate_;
  std::shared_ptr<const Tracker> tracker_;  // shared by copies; immutable
};

}  // namespace formation
