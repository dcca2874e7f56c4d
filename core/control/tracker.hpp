#pragma once
/// Tracking controllers: turn the consensus output u_i into plant inputs.

#include <memory>
#include <string>

#include "core/control/state.hpp"
#include "core/model/plants.hpp"

namespace formation {

/// The point a reference tracker follows, world frame: position (m), velocity (m/s),
/// acceleration (m/s^2). In a formation it is the agent's virtual double integrator (seed 000
/// eq. 30, p_ri' = v_ri, v_ri' = u_i) that the consensus law drives, so a = u_i.
struct TrackingReference {
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  Vec2 a = Vec2::Zero();
};

/// Everything a tracker sees at one control step.
struct TrackerInput {
  double t_s = 0.0;               // time of the step
  double dt_s = 0.01;             // control period: the input is held (ZOH) over [t, t + dt]
  const PlantState* x = nullptr;  // measured plant state (never null when compute is called)
  PlantOutput output;             // the plant's output for that state
  Vec2 command = Vec2::Zero();    // consensus command u_i
  TrackingReference reference;    // follows_reference() trackers only
};

/// A tracker maps (plant state, consensus command or reference) to a plant input. Command
/// trackers (seed 000 feedback linearisation) make the robot's controlled point the integrator
/// the consensus law drives: for single-integrator consensus the command is its desired
/// velocity (m/s), for double-integrator consensus its desired acceleration (m/s^2).
/// Reference trackers (the seeds' other controllers) follow TrackingReference instead.
///
/// A tracker is const: it holds its parameters (gains, nominal model), and everything that
/// changes from step to step (observer, adaptation, integrators, the last sample) is its
/// explicit State, owned by the caller (core/control/state.hpp). compute(in, state) returns the
/// input for this step and advances `state` over in.dt_s; it is called once per control step,
/// in step order, except on steps where the robot halts (no valid input; the agent's virtual
/// reference then holds too). One tracker object may serve every robot, each with its own
/// state from initial_state(). The (input, next state) pair is one call, not Drake's separate
/// output and update, because every seed tracker's update reuses its output's intermediate
/// quantities (sliding surface, observer sample); both come from the same const function of
/// (parameters, state, input).
class Tracker {
 public:
  virtual ~Tracker() = default;
  virtual const char* type_name() const = 0;
  virtual bool follows_reference() const { return false; }
  /// The state before the first step (empty for a stateless tracker).
  virtual ControllerState initial_state() const { return {}; }
  virtual PlantInput compute(const TrackerInput& in, ControllerState& state) const = 0;
};

/// Base of a tracker with a State struct (with fields(StateVisitor&)): initial_state() is a
/// default-constructed State unless initial() says otherwise, and step() gets it typed.
template <class State>
class StatefulTracker : public Tracker {
 public:
  using StateType = State;
  ControllerState initial_state() const override { return ControllerState::of(initial()); }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const final {
    return step(in, state.get<State>());
  }
  virtual State initial() const { return State{}; }
  virtual PlantInput step(const TrackerInput& in, State& state) const = 0;
};

/// Heading of a reference from its velocity: th_r = atan2(v_y, v_x),
/// th_r' = (v x a)/|v|^2, speed |v| and its rate (v . a)/|v|. Below min_speed_mps the heading
/// is fallback_rad and its rate 0.
struct ReferencePose {
  Vec2 p = Vec2::Zero();
  double heading_rad = 0.0;
  double heading_rate_radps = 0.0;
  double speed_mps = 0.0;
  double speed_rate_mps2 = 0.0;
};
ReferencePose reference_pose(const TrackingReference& ref, double fallback_rad,
                             double min_speed_mps = 1e-6);

/// Wraps an angle to (-pi, pi].
double wrap_angle(double rad);

/// Point plants: the command is the plant input.
class DirectTracker final : public Tracker {
 public:
  const char* type_name() const override { return "direct"; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;
};

/// Seed 000 eq. (28): v = S^-1 u, S = [[c, -a s], [s, a c]], so p_G' = u.
class KinematicFlTracker final : public Tracker {
 public:
  explicit KinematicFlTracker(const UnicycleParams& model) : model_(model) {}
  const char* type_name() const override { return "kinematic_fl"; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;

 private:
  UnicycleParams model_;
};

/// Seed 000 eq. (37), closed form (derivations section 1): tau = N^-1 S^-1 (u - (S' + S B) v),
/// so p_G'' = u exactly on the dynamic WMR.
class DynamicFlTracker final : public Tracker {
 public:
  explicit DynamicFlTracker(const DynamicWmrParams& model) : model_(model) {}
  const char* type_name() const override { return "dynamic_fl"; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;

 private:
  DynamicWmrParams model_;
};

/// Dynamic feedback linearisation of the slip WMR's nominal (slip-free) model, the seed's
/// "traditional method" on that plant: p' = S v, p'' = S' v + S M^-1 (tau - B v), so
/// tau = M S^-1 (u - S' v) + B v. Slip and disturbance are not compensated.
class SlipWmrFlTracker final : public Tracker {
 public:
  explicit SlipWmrFlTracker(const SlipWmrParams& model) : model_(model) {}
  const char* type_name() const override { return "dynamic_fl"; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;

 private:
  SlipWmrParams model_;
};

}  // namespace formation
