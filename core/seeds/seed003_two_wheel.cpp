#include "core/seeds/seed003_two_wheel.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"

namespace formation {
namespace {

void require(bool ok, const std::string& what, double value) {
  if (!ok) {
    throw std::invalid_argument("ProgrammedMotionTrajectory: " + what + " (got " +
                                std::to_string(value) + ")");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Plant

double nominal_rolling_inertia(const TwoWheelParams& p) {
  return p.m_kg * p.r_m * p.r_m + p.I_theta_kgm2;
}

double rolling_inertia_at(const TwoWheelParams& p, double t_s) {
  const double payload = t_s >= p.payload_time_s ? p.payload_kg : 0.0;
  return nominal_rolling_inertia(p) + payload * p.r_m * p.r_m;
}

std::vector<std::string> TwoWheelPlant::state_names() const {
  return {"x_m", "y_m", "theta_rad", "phi_rad", "w3_radps", "w4_radps"};
}

std::vector<std::string> TwoWheelPlant::input_names() const { return {"tau3_Nm", "tau4_Nm"}; }

PlantState TwoWheelPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(6);
  x(0) = pose.x;
  x(1) = pose.y;
  x(3) = pose.theta;
  return x;
}

PlantState TwoWheelPlant::derivative(double t_s, const PlantState& x, const PlantInput& u) const {
  // seed 003 eq. (49)
  const double r = params_.r_m;
  const double w3 = x(4);
  const double w4 = x(5);
  PlantState dx(6);
  dx << r * w3 * std::cos(x(3)), r * w3 * std::sin(x(3)), w3, w4,
      u(0) / rolling_inertia_at(params_, t_s), u(1) / params_.I_phi_kgm2;
  return dx;
}

PlantOutput TwoWheelPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = params_.r_m * x(4) * Vec2(std::cos(x(3)), std::sin(x(3)));  // (46b)
  out.heading_rad = x(3);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Programmed motion

ProgrammedMotionTrajectory::ProgrammedMotionTrajectory(const ProgrammedMotionParams& params)
    : params_(params) {
  const ProgrammedMotionParams& p = params_;
  require(std::isfinite(p.r_m) && p.r_m > 0.0, "r_m must be > 0", p.r_m);
  require(std::isfinite(p.alpha_1ps) && p.alpha_1ps >= 0.0, "alpha_1ps must be >= 0", p.alpha_1ps);
  require(std::isfinite(p.c0_m2) && p.c0_m2 > 0.0, "c0_m2 must be > 0", p.c0_m2);
  require(std::isfinite(p.c1_m2ps) && p.c1_m2ps > 0.0, "c1_m2ps must be > 0", p.c1_m2ps);
  require(std::isfinite(p.start_angle_rad), "start_angle_rad must be finite", p.start_angle_rad);
  require(std::isfinite(p.phi_p0_rad), "phi_p0_rad must be finite", p.phi_p0_rad);
  require(std::isfinite(p.w4p0_radps), "w4p0_radps must be finite", p.w4p0_radps);
  require(std::isfinite(p.grid_step_s) && p.grid_step_s > 0.0 && p.grid_step_s <= 0.1,
          "grid_step_s must be in (0, 0.1]", p.grid_step_s);
  // D(0) = sqrt(c0) cos(phi_p0 - start_angle): w3p of (48) is singular at D = 0.
  const double d0 = std::sqrt(p.c0_m2) * std::cos(p.phi_p0_rad - p.start_angle_rad);
  require(d0 > 1e-6 * std::sqrt(p.c0_m2),
          "D(0) = sqrt(c0) cos(phi_p0 - start_angle) must be > 0, i.e. |phi_p0 - start_angle| "
          "< pi/2; D(0)",
          d0);
  const double radius = std::sqrt(p.c0_m2);
  grid_.push_back(
      BlockState(radius * std::cos(p.start_angle_rad), radius * std::sin(p.start_angle_rad), 0.0));
}

ProgrammedMotionTrajectory::BlockState ProgrammedMotionTrajectory::block_derivative(
    double t_s, const BlockState& q) const {
  // seed 003 eq. (48) as corrected (derivations section 6): theta_p' = (varphi' - alpha Phi) /
  // (2 r D), varphi' = c1 (the text writes Phi'(t)); phi_p is analytic since w4p' = 0.
  const ProgrammedMotionParams& p = params_;
  const double phi = heading_at(t_s);
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  const double d = q(0) * c + q(1) * s;
  const double big_phi = q(0) * q(0) + q(1) * q(1) - (p.c0_m2 + p.c1_m2ps * t_s);
  const double w3p = (p.c1_m2ps - p.alpha_1ps * big_phi) / (2.0 * p.r_m * d);
  return BlockState(p.r_m * w3p * c, p.r_m * w3p * s, w3p);
}

ProgrammedMotionTrajectory::BlockState ProgrammedMotionTrajectory::rk4(double t_s,
                                                                       const BlockState& q,
                                                                       double h_s) const {
  const BlockState k1 = block_derivative(t_s, q);
  const BlockState k2 = block_derivative(t_s + 0.5 * h_s, q + (0.5 * h_s) * k1);
  const BlockState k3 = block_derivative(t_s + 0.5 * h_s, q + (0.5 * h_s) * k2);
  const BlockState k4 = block_derivative(t_s + h_s, q + h_s * k3);
  return q + (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

ProgrammedMotionTrajectory::BlockState ProgrammedMotionTrajectory::block_at(double t_s) const {
  const double h = params_.grid_step_s;
  const double t = std::isfinite(t_s) && t_s > 0.0 ? t_s : 0.0;
  const std::size_t k = static_cast<std::size_t>(std::floor(t / h));
  BlockState below;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    while (grid_.size() <= k) {
      const std::size_t n = grid_.size() - 1;
      // Grid times are n h (not accumulated), so the grid is the same whatever extends it.
      grid_.push_back(rk4(static_cast<double>(n) * h, grid_[n], h));
    }
    below = grid_[k];
  }
  const double t_below = static_cast<double>(k) * h;
  const double tau = t - t_below;
  return tau > 0.0 ? rk4(t_below, below, tau) : below;
}

ProgrammedState ProgrammedMotionTrajectory::programmed(double t_s) const {
  const ProgrammedMotionParams& p = params_;
  const double t = std::isfinite(t_s) && t_s > 0.0 ? t_s : 0.0;
  const BlockState q = block_at(t);
  ProgrammedState out;
  out.p = Vec2(q(0), q(1));
  out.theta_p = q(2);
  out.phi_p = heading_at(t);
  const double c = std::cos(out.phi_p);
  const double s = std::sin(out.phi_p);
  out.D_m = q(0) * c + q(1) * s;
  out.Phi_m2 = q(0) * q(0) + q(1) * q(1) - (p.c0_m2 + p.c1_m2ps * t);
  out.w3p = (p.c1_m2ps - p.alpha_1ps * out.Phi_m2) / (2.0 * p.r_m * out.D_m);
  out.w4p = p.w4p0_radps;
  // derivations section 6: w3p' = (-alpha Phi' - 2 r w3p (r w3p + N w4p)) / (2 r D),
  // N = y cos - x sin, and Phi' = 2 r w3p D - c1 = -alpha Phi identically.
  const double n = q(1) * c - q(0) * s;
  const double speed = p.r_m * out.w3p;
  const double phi_rate = -p.alpha_1ps * out.Phi_m2;
  out.w3p_rate =
      (-p.alpha_1ps * phi_rate - 2.0 * speed * (speed + n * out.w4p)) / (2.0 * p.r_m * out.D_m);
  return out;
}

TrajectorySample ProgrammedMotionTrajectory::sample(double t_s) const {
  // Speed s = r w3p along u = (cos, sin)(phi_p): v = s u, a = s' u + s w4 J u,
  // j = (s'' - s w4^2) u + 2 s' w4 J u (w4' = 0). With D' = s + N w4, N' = -w4 D,
  // Phi' = -alpha Phi: s' = (-alpha Phi' - 2 s D') / (2 D), s'' = (n' - 2 s' D') / (2 D) with
  // n' = -alpha Phi'' - 2 s' D' - 2 s D'', Phi'' = -alpha Phi', D'' = s' - w4^2 D.
  const ProgrammedMotionParams& p = params_;
  const ProgrammedState ps = programmed(t_s);
  const double alpha = p.alpha_1ps;
  const double w4 = ps.w4p;
  const double d = ps.D_m;
  const double n = ps.p.y() * std::cos(ps.phi_p) - ps.p.x() * std::sin(ps.phi_p);
  const double speed = p.r_m * ps.w3p;
  const double speed_rate = p.r_m * ps.w3p_rate;
  const double d_rate = speed + n * w4;
  const double phi_rate = -alpha * ps.Phi_m2;
  const double phi_acc = -alpha * phi_rate;
  const double d_acc = speed_rate - w4 * w4 * d;
  const double num_rate = -alpha * phi_acc - 2.0 * speed_rate * d_rate - 2.0 * speed * d_acc;
  const double speed_acc = (num_rate - 2.0 * speed_rate * d_rate) / (2.0 * d);
  const Vec2 u(std::cos(ps.phi_p), std::sin(ps.phi_p));
  const Vec2 ju(-u.y(), u.x());
  TrajectorySample out;
  out.p = ps.p;
  out.v = speed * u;
  out.a = speed_rate * u + speed * w4 * ju;
  out.j = (speed_acc - speed * w4 * w4) * u + 2.0 * speed_rate * w4 * ju;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Computed torque

PlantInput computed_torque(const ComputedTorqueParams& gains, const TwoWheelParams& model,
                           const JointReference& ref, const PlantState& x) {
  // seed 003 eq. (50)
  const double s1 = gains.sigma1_1ps;
  const double s2 = gains.sigma2_1ps;
  const double u3 = ref.w3p_rate + 2.0 * s1 * (ref.w3p - x(4)) + s1 * s1 * (ref.theta_p - x(2));
  const double u4 =
      ref.w4p_rate + 2.0 * s2 * (ref.w4p - x(5)) + s2 * s2 * wrap_angle(ref.phi_p - x(3));
  return make_plant_input(nominal_rolling_inertia(model) * u3, model.I_phi_kgm2 * u4);
}

JointReference ComputedTorqueTracker::joint_reference(const TrackerInput& in,
                                                     const ComputedTorqueState& s,
                                                     bool* moving_out) const {
  const PlantState& x = *in.x;
  const bool dt_ok = std::isfinite(in.dt_s) && in.dt_s > 0.0;
  // Before the first step: the programme starts at the robot's angle (plus the offset) and the
  // heading is held at the robot's until the reference moves.
  const double held = s.started ? s.phi_p : x(3);
  const ReferencePose pose = reference_pose(in.reference, held, gains_.min_speed_mps);
  const bool moving = pose.speed_mps >= gains_.min_speed_mps;
  if (moving_out != nullptr) *moving_out = moving;
  JointReference ref;
  ref.theta_p = s.started ? s.theta_p : x(2) + gains_.theta_p0_offset_rad;
  ref.phi_p = pose.heading_rad;
  ref.w3p = pose.speed_mps / model_.r_m;
  ref.w3p_rate = pose.speed_rate_mps2 / model_.r_m;
  ref.w4p = pose.heading_rate_radps;
  // Backward difference of w4p (the reference carries no jerk).
  ref.w4p_rate = moving && s.heading_rate_valid && dt_ok ? (ref.w4p - s.w4p_prev) / in.dt_s : 0.0;
  return ref;
}

PlantInput ComputedTorqueTracker::step(const TrackerInput& in, ComputedTorqueState& s) const {
  bool moving = false;
  const JointReference ref = joint_reference(in, s, &moving);
  const PlantInput tau = computed_torque(gains_, model_, ref, *in.x);
  // Advance the programme to the next step: w3p' held over the period (exact for linear w3p).
  const bool dt_ok = std::isfinite(in.dt_s) && in.dt_s > 0.0;
  s.theta_p = ref.theta_p + (dt_ok ? (ref.w3p + 0.5 * ref.w3p_rate * in.dt_s) * in.dt_s : 0.0);
  s.started = true;
  s.phi_p = ref.phi_p;
  s.w4p_prev = ref.w4p;
  s.heading_rate_valid = moving;
  return tau;
}

// ---------------------------------------------------------------------------------------------
// Catalogue

void add_seed003_kinds(Catalog& catalog) {
  catalog.plants.push_back(typed_plant_kind<TwoWheelParams>(
      "two_wheel",
      "seed 003 eq. (49): 2-wheeled robot (unicycle) driven by rolling and heading torques",
      [](const TwoWheelParams& p, const PlantContext&) {
        return std::make_unique<TwoWheelPlant>(p);
      }));
  catalog.trackers.push_back(typed_tracker_kind<ComputedTorqueParams>(
      "computed_torque",
      "seed 003 eq. (50): computed torque on the rolling and heading angles, sigma1 = sigma2 = 20",
      {"two_wheel"}, [](const ComputedTorqueParams& g, const TrackerContext& ctx) {
        TwoWheelParams nominal = ctx.plant_params.as<TwoWheelParams>();
        nominal.payload_kg = 0.0;  // the tracker does not know the payload
        nominal.payload_time_s = 0.0;
        return std::make_unique<ComputedTorqueTracker>(g, nominal);
      }));
  catalog.trajectories.push_back(typed_trajectory_kind<ProgrammedMotionParams>(
      "programmed_motion",
      "seed 003 eq. (46a), (48): x^2 + y^2 = c0 + c1 t, Phi' + alpha Phi = 0, phi_p = phi_p0 + "
      "w4p0 t",
      [](const ProgrammedMotionParams& p) {
        return std::make_unique<ProgrammedMotionTrajectory>(p);
      }));
}

FORMATION_BUILTIN_KINDS(40, add_seed003_kinds);

}  // namespace formation
