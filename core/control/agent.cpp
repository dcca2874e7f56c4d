#include "core/control/agent.hpp"

#include <stdexcept>

namespace formation {

AgentController::AgentController(ConsensusParams params, Vec2 offset_m, bool rotate_formation,
                                 std::shared_ptr<const Tracker> tracker)
    : params_(params), offset_(offset_m), rotate_(rotate_formation), tracker_(std::move(tracker)) {
  if (!tracker_) throw std::invalid_argument("AgentController needs a tracker");
  if (!(params_.kp >= 0.0) || !(params_.kv >= 0.0)) {
    throw std::invalid_argument("consensus gains must be >= 0 (kp = " + std::to_string(params_.kp) +
                                ", kv = " + std::to_string(params_.kv) + ")");
  }
}

AgentShared AgentController::share(const LeaderState& leader, const PlantOutput& output) const {
  AgentShared s;
  s.p = output.position;
  s.v = output.velocity;
  s.desired = desired_state(leader, offset_, rotate_);
  return s;
}

Vec2 AgentController::consensus_command(const AgentShared& self,
                                        std::span<const NeighbourTerm> neighbours) const {
  ConsensusSelf c;
  c.p = self.p;
  c.v = self.v;
  c.desired = self.desired;
  return consensus_input(params_, c, neighbours);
}

PlantInput AgentController::plant_input(double t_s, const PlantState& x,
                                        const Vec2& command) const {
  return tracker_->compute(t_s, x, command);
}

}  // namespace formation
