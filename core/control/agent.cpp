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
  reset_state();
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
  desired_ = s.desired;
  if (!tracker_->follows_reference() || params_.reference == ReferenceMode::kRaw) {
    // A command tracker's robot is the integrator; a raw-reference robot follows its slot and
    // shares where it is.
    s.p = output.position;
    s.v = output.velocity;
    return s;
  }
  if (!reference_.started) {
    const bool at_desired = params_.reference_start == ReferenceStart::kDesired;
    reference_.p = at_desired ? s.desired.p : output.position;
    reference_.v = at_desired ? s.desired.v : output.velocity;
    reference_.started = true;
  }
  s.p = reference_.p;
  s.v = reference_.v;
  return s;
}

Vec2 AgentController::consensus_command(const AgentShared& self,
                                        std::span<const NeighbourTerm> neighbours) {
  ConsensusSelf c;
  c.p = self.p;
  c.v = self.v;
  c.desired = self.desired;
  return law_->input(params_, c, neighbours, law_state_);
}

PlantInput AgentController::plant_input(double t_s, double dt_s, const PlantState& x,
                                        const PlantOutput& output, const Vec2& command) {
  TrackerInput in;
  in.t_s = t_s;
  in.dt_s = dt_s;
  in.x = &x;
  in.output = output;
  in.command = command;
  const bool raw = params_.reference == ReferenceMode::kRaw;
  in.reference = raw ? TrackingReference{desired_.p, desired_.v, desired_.a}
                     : TrackingReference{reference_.p, reference_.v, command};
  const PlantInput u = tracker_->compute(in, tracker_state_);
  if (tracker_->follows_reference() && !raw) {
    // seed 000 eq. (30), exact over the step with u_i held.
    reference_.p += reference_.v * dt_s + 0.5 * command * dt_s * dt_s;
    reference_.v += command * dt_s;
  }
  return u;
}

std::vector<std::string> AgentController::state_names() const {
  std::vector<std::string> names = ControllerState::of(reference_).names("reference.");
  for (auto& n : law_state_.names("law.")) names.push_back(std::move(n));
  for (auto& n : tracker_state_.names("tracker.")) names.push_back(std::move(n));
  return names;
}

void AgentController::append_state_values(std::vector<double>& out) const {
  ControllerState::of(reference_).append_values(out);
  law_state_.append_values(out);
  tracker_state_.append_values(out);
}

void AgentController::reset_state() {
  reference_ = ReferenceState{};
  law_state_ = law_->initial_state();
  tracker_state_ = tracker_->initial_state();
}

void AgentController::set_state_values(std::span<const double> values) {
  ControllerState reference = ControllerState::of(reference_);
  const std::size_t r = reference.size();
  const std::size_t l = law_state_.size();
  const std::size_t t = tracker_state_.size();
  if (values.size() != r + l + t) {
    throw std::invalid_argument("agent state has " + std::to_string(r + l + t) + " numbers (" +
                                std::to_string(r) + " reference, " + std::to_string(l) + " law, " +
                                std::to_string(t) + " tracker), got " +
                                std::to_string(values.size()));
  }
  reference.assign(values.subspan(0, r));
  law_state_.assign(values.subspan(r, l));
  tracker_state_.assign(values.subspan(r + l, t));
  reference_ = reference.get<ReferenceState>();
}

}  // namespace formation
