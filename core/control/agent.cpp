#include "core/control/agent.hpp"

#include <stdexcept>

namespace formation {

AgentController::AgentController(ConsensusParams params, Vec2 offset_m, bool rotate_formation,
                                 std::unique_ptr<Tracker> tracker,
                                 std::shared_ptr<const ConsensusLaw> law)
    : params_(params),
      law_(law ? std::move(law) : std::make_shared<const LinearConsensusLaw>()),
      offset_(offset_m),
      rotate_(rotate_formation),
      tracker_(std::move(tracker)) {
  if (!tracker_) throw std::invalid_argument("AgentController needs a tracker");
  if (!(params_.kp >= 0.0) || !(params_.kv >= 0.0)) {
    throw std::invalid_argument("consensus gains must be >= 0 (kp = " + std::to_string(params_.kp) +
                                ", kv = " + std::to_string(params_.kv) + ")");
  }
  if (tracker_->follows_reference() && params_.order != ConsensusOrder::kDouble) {
    throw std::invalid_argument(
        std::string("tracker ") + tracker_->type_name() +
        " follows a double-integrator reference: it needs consensus order double");
  }
}

AgentShared AgentController::share(const LeaderState& leader, const PlantOutput& output) {
  AgentShared s;
  s.desired = desired_state(leader, offset_, rotate_);
  if (!tracker_->follows_reference()) {
    s.p = output.position;
    s.v = output.velocity;
    return s;
  }
  if (!reference_started_) {
    const bool at_desired = params_.reference_start == ReferenceStart::kDesired;
    reference_p_ = at_desired ? s.desired.p : output.position;
    reference_v_ = at_desired ? s.desired.v : output.velocity;
    reference_started_ = true;
  }
  s.p = reference_p_;
  s.v = reference_v_;
  return s;
}

Vec2 AgentController::consensus_command(const AgentShared& self,
                                        std::span<const NeighbourTerm> neighbours) const {
  ConsensusSelf c;
  c.p = self.p;
  c.v = self.v;
  c.desired = self.desired;
  return law_->input(params_, c, neighbours);
}

PlantInput AgentController::plant_input(double t_s, double dt_s, const PlantState& x,
                                        const PlantOutput& output, const Vec2& command) {
  TrackerInput in;
  in.t_s = t_s;
  in.dt_s = dt_s;
  in.x = &x;
  in.output = output;
  in.command = command;
  in.reference = {reference_p_, reference_v_, command};
  const PlantInput u = tracker_->compute(in);
  if (tracker_->follows_reference()) {
    // seed 000 eq. (30), exact over the step with u_i held.
    reference_p_ += reference_v_ * dt_s + 0.5 * command * dt_s * dt_s;
    reference_v_ += command * dt_s;
  }
  return u;
}

}  // namespace formation
