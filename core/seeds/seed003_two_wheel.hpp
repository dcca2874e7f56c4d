#pragma once
/// Seed 003 (control-oriented dynamic modelling of wheeled mobile systems, section 6.1): the
/// 2-wheeled robot's control model (49), the programmed motion x^2 + y^2 = c0 + c1 t of the
/// reference block (48) and the computed-torque tracker (50). Implemented from
/// ../shared/derivations/README.md, section 6 (corrected last line of (48): I_phi w4' = 0).

#include <Eigen/Core>
#include <mutex>
#include <vector>

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/trajectory.hpp"

namespace formation {

/// Physical parameters of the 2-wheeled robot. The seed gives none: the defaults are the
/// derivations' assumptions m = 2 kg, r = 0.1 m, I_theta = m r^2/2, I_phi = m r^2/4 (disk wheel).
/// The payload is a point mass on the vertical axis through the wheel centre, added at
/// payload_time_s: it raises the rolling inertia by payload r^2 and leaves I_phi unchanged. The
/// tracker does not know it.
struct TwoWheelParams {
  double m_kg = 2.0;
  double r_m = 0.1;
  double I_theta_kgm2 = 0.01;
  double I_phi_kgm2 = 0.005;
  double payload_kg = 0.0;
  double payload_time_s = 0.0;
  void fields(FieldVisitor& v) {
    v.number("m_kg", m_kg, {0.0, 1e6, true},
             "body mass (kg); not in seed 003: assumed 2 kg (derivations section 6)");
    v.number("r_m", r_m, {0.0, 100.0, true},
             "wheel radius (m), eq. (46b); not in seed 003: assumed 0.1 m");
    v.number("I_theta_kgm2", I_theta_kgm2, {0.0, 1e6},
             "wheel inertia about its axle (kg m^2), eq. (49); assumed m r^2/2");
    v.number("I_phi_kgm2", I_phi_kgm2, {0.0, 1e6, true},
             "inertia about the vertical axis (kg m^2), eq. (49); assumed m r^2/4");
    v.number("payload_kg", payload_kg, {0.0, 1e6},
             "point mass added on the vertical axis at payload_time_s (kg), unknown to the "
             "tracker: rolling inertia + payload r^2");
    v.number("payload_time_s", payload_time_s, {0.0, 1e7}, "time the payload is added (s)");
  }
};

/// m r^2 + I_theta (kg m^2) without the payload: the factor of w3' in seed 003 eq. (49).
double nominal_rolling_inertia(const TwoWheelParams& p);
/// The same as the simulated robot has it at time t (payload included from payload_time_s on).
double rolling_inertia_at(const TwoWheelParams& p, double t_s);

/// Seed 003 eq. (49): x' = r w3 cos phi, y' = r w3 sin phi, theta' = w3, phi' = w4,
/// (m r^2 + I_theta) w3' = tau3, I_phi w4' = tau4. State [x, y, theta, phi, w3, w4]
/// (m, m, rad, rad, rad/s, rad/s): theta = rolling angle of the wheel, phi = heading; input
/// [tau3, tau4] (N m). Output: the wheel's contact point (x, y), its velocity r w3 (cos, sin)
/// and heading phi. initial_state puts the contact point at (pose.x, pose.y), phi = pose.theta,
/// theta = 0, at rest.
class TwoWheelPlant final : public Plant {
 public:
  explicit TwoWheelPlant(const TwoWheelParams& params) : params_(params) {}
  const TwoWheelParams& params() const { return params_; }
  const char* model_name() const override { return "two_wheel"; }
  int state_dim() const override { return 6; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  TwoWheelParams params_;
};

/// Programme of seed 003 eq. (46a) with varphi(t) = c0 + c1 t (the seed: c0 = 1 m^2,
/// c1 = 0.2 m^2/s), stabilised as Phi' + alpha Phi = 0, and the heading of the reference block
/// phi_p = phi_p0 + w4p0 t (the derivations' corrected last line of (48), I_phi w4p' = 0). The
/// start is on the circle, sqrt(c0) (cos, sin)(start_angle); theta_p(0) = 0. r_m is the wheel
/// radius the programme is written with (it must be the robot's): the Cartesian motion does
/// not depend on it, theta_p and w3p do. Defaults: the derivations' simulation (alpha = 1,
/// start (1, 0), phi_p0 = pi/4, w4p0 = 0.05 rad/s).
struct ProgrammedMotionParams {
  double r_m = 0.1;
  double alpha_1ps = 1.0;
  double c0_m2 = 1.0;
  double c1_m2ps = 0.2;
  double start_angle_rad = 0.0;
  double phi_p0_rad = kPi / 4.0;
  double w4p0_radps = 0.05;
  double grid_step_s = 0.01;  // internal RK4 grid of the block (48)
  void fields(FieldVisitor& v) {
    v.number("r_m", r_m, {0.0, 100.0, true},
             "wheel radius of the programme (m), eq. (48); must equal the robot's r_m");
    v.number("alpha_1ps", alpha_1ps, {0.0, 1e3},
             "constraint stabilisation Phi' + alpha Phi = 0 (1/s), seed 003 section 6.1");
    v.number("c0_m2", c0_m2, {0.0, 1e6, true}, "varphi(0) (m^2), eq. (46a); seed 003: 1");
    v.number("c1_m2ps", c1_m2ps, {0.0, 1e6, true}, "varphi' (m^2/s), eq. (46a); seed 003: 0.2");
    v.number("start_angle_rad", start_angle_rad, {-1e3, 1e3},
             "start sqrt(c0) (cos, sin)(angle) on the circle (rad); derivations: 0");
    v.number("phi_p0_rad", phi_p0_rad, {-1e3, 1e3},
             "initial programmed heading (rad), within pi/2 of start_angle_rad; derivations: pi/4");
    v.number("w4p0_radps", w4p0_radps, {-1e3, 1e3},
             "programmed heading rate (rad/s), constant (corrected (48)); derivations: 0.05");
    v.number("grid_step_s", grid_step_s, {0.0, 0.1, true},
             "internal RK4 step of the reference block (s)");
  }
};

/// The programmed variables of the reference block at one time.
struct ProgrammedState {
  Vec2 p = Vec2::Zero();  // (x_p, y_p) (m)
  double theta_p = 0.0;   // rolling angle (rad)
  double phi_p = 0.0;     // heading (rad), not wrapped
  double w3p = 0.0;       // theta_p' (rad/s)
  double w4p = 0.0;       // phi_p' (rad/s)
  double w3p_rate = 0.0;  // w3p' (rad/s^2), derivations section 6
  double D_m = 0.0;       // x_p cos phi_p + y_p sin phi_p (singular at 0)
  double Phi_m2 = 0.0;    // x_p^2 + y_p^2 - (c0 + c1 t)
};

/// Reference block (48) integrated with RK4 on a fixed grid k h from t = 0: the grid is cached
/// and extended on demand, and sample(t) is one RK4 step of t - k h from the grid point below
/// t, so any order of queries gives the same numbers. Thread-safe (the cache is locked).
/// p, v, a, jerk are analytic functions of the block state: v = r w3p (cos, sin)(phi_p), a and
/// jerk from w3p', w3p'' and w4p (w4p' = 0). t < 0 is treated as 0. The cache holds every grid
/// state up to the latest time queried (24 bytes a step: 2.4 MB per 1000 s at 0.01 s).
class ProgrammedMotionTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument for non-finite or out-of-range parameters, or a start with
  /// D(0) <= 0 (|phi_p0 - start_angle| must be below pi/2).
  explicit ProgrammedMotionTrajectory(const ProgrammedMotionParams& params);
  const ProgrammedMotionParams& params() const { return params_; }
  TrajectorySample sample(double t_s) const override;
  ProgrammedState programmed(double t_s) const;

 private:
  using BlockState = Eigen::Vector3d;  // [x_p, y_p, theta_p]
  BlockState block_derivative(double t_s, const BlockState& q) const;
  BlockState rk4(double t_s, const BlockState& q, double h_s) const;
  BlockState block_at(double t_s) const;
  double heading_at(double t_s) const { return params_.phi_p0_rad + params_.w4p0_radps * t_s; }

  ProgrammedMotionParams params_;
  mutable std::mutex mutex_;
  mutable std::vector<BlockState> grid_;  // grid_[k] = block state at k grid_step_s
};

/// Joint-space reference of the computed-torque law: programmed rolling and heading angles,
/// their rates and accelerations.
struct JointReference {
  double theta_p = 0.0;   // rad
  double phi_p = 0.0;     // rad
  double w3p = 0.0;       // rad/s
  double w4p = 0.0;       // rad/s
  double w3p_rate = 0.0;  // rad/s^2
  double w4p_rate = 0.0;  // rad/s^2
};

/// Gains of seed 003 eq. (50) (the paper: sigma1 = sigma2 = 20 1/s), the rolling-angle offset
/// theta_p(0) - theta(0) the tracker starts its programme with (0: at the robot's angle), and
/// the speed below which the reference heading is held.
struct ComputedTorqueParams {
  double sigma1_1ps = 20.0;
  double sigma2_1ps = 20.0;
  double theta_p0_offset_rad = 0.0;
  double min_speed_mps = 1e-3;
  void fields(FieldVisitor& v) {
    v.number("sigma1_1ps", sigma1_1ps, {0.0, 1e4, true},
             "rolling-angle convergence rate sigma1 (1/s), eq. (50); seed 003: 20");
    v.number("sigma2_1ps", sigma2_1ps, {0.0, 1e4, true},
             "heading convergence rate sigma2 (1/s), eq. (50); seed 003: 20");
    v.number("theta_p0_offset_rad", theta_p0_offset_rad, {-1e6, 1e6},
             "initial rolling-angle error theta_p(0) - theta(0) (rad) the programme starts with");
    v.number("min_speed_mps", min_speed_mps, {0.0, 1e3, true},
             "reference speed (m/s) below which its heading is held and w3p', w4p are 0");
  }
};

/// Seed 003 eq. (50): tau3 = (m r^2 + I_theta) u3, tau4 = I_phi u4 with
/// u3 = w3p' + 2 sigma1 (w3p - w3) + sigma1^2 (theta_p - theta),
/// u4 = w4p' + 2 sigma2 (w4p - w4) + sigma2^2 wrap(phi_p - phi). model: the nominal plant.
PlantInput computed_torque(const ComputedTorqueParams& gains, const TwoWheelParams& model,
                           const JointReference& ref, const PlantState& x);

/// Computed torque (50) following a Cartesian reference (p, v, a): phi_p = heading of v,
/// w3p = |v|/r, w3p' = |v|'/r, w4p = heading rate (v x a)/|v|^2, w4p' by backward difference
/// of w4p over one control period (0 at the first step and after a held heading), theta_p =
/// the integral of w3p over the steps (trapezoidal, w3p' held), starting at the robot's theta
/// plus theta_p0_offset at the first call.
/// State: the programme's rolling angle for the current step, the held reference heading and
/// the previous step's heading rate (for w4p' by backward difference).
struct ComputedTorqueState {
  bool started = false;
  bool heading_rate_valid = false;  // w4p_prev comes from a moving reference
  double theta_p = 0.0;             // programme rolling angle at the current step
  double phi_p = 0.0;               // the last reference heading (held while not moving)
  double w4p_prev = 0.0;
  void fields(StateVisitor& v) {
    v.flag("started", started);
    v.flag("heading_rate_valid", heading_rate_valid);
    v.scalar("theta_p", theta_p);
    v.scalar("phi_p", phi_p);
    v.scalar("w4p_prev", w4p_prev);
  }
};

class ComputedTorqueTracker final : public StatefulTracker<ComputedTorqueState> {
 public:
  ComputedTorqueTracker(const ComputedTorqueParams& gains, const TwoWheelParams& model)
      : gains_(gains), model_(model) {}
  const char* type_name() const override { return "computed_torque"; }
  bool follows_reference() const override { return true; }
  PlantInput step(const TrackerInput& in, ComputedTorqueState& state) const override;
  /// The joint reference step() uses for this input and state (state unchanged); moving: the
  /// reference is faster than min_speed_mps.
  JointReference joint_reference(const TrackerInput& in, const ComputedTorqueState& state,
                                 bool* moving = nullptr) const;

 private:
  ComputedTorqueParams gains_;
  TwoWheelParams model_;
};

}  // namespace formation
