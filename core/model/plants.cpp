#include "core/model/plants.hpp"

#include <Eigen/LU>
#include <cmath>

namespace formation {
namespace {

PlantState zero_state(int n) { return PlantState::Zero(n); }

// The derivations' J = [[0, 1], [-1, 0]] (section 2, B = beta omega J); it is -quarter_turn().
Mat2 derivations_j() {
  Mat2 j;
  j << 0.0, 1.0, -1.0, 0.0;
  return j;
}

struct SlipKinematics {
  Vec2 p_dot;    // actual velocity of G (m/s), slip included
  double omega;  // actual yaw rate (rad/s)
};

// seed 000 eq. (3)-(4), shared by derivative() and output() so both report the same p'.
SlipKinematics slip_kinematics(const SlipWmrParams& p, double theta, const Vec2& wheel_rate,
                               const Vec2& gamma_rate, double eta_rate) {
  const double r = p.r_m;
  const double b = p.b_m;
  const double delta =
      r * (wheel_rate(0) + wheel_rate(1)) / 2.0 + (gamma_rate(0) + gamma_rate(1)) / 2.0;
  const double omega =
      r * (wheel_rate(0) - wheel_rate(1)) / (2.0 * b) + (gamma_rate(0) - gamma_rate(1)) / (2.0 * b);
  const double lateral = p.a_m * omega + eta_rate;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  return {Vec2(delta * c - lateral * s, delta * s + lateral * c), omega};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Single integrator

std::vector<std::string> SingleIntegratorPlant::state_names() const { return {"x_m", "y_m"}; }

std::vector<std::string> SingleIntegratorPlant::input_names() const { return {"vx_mps", "vy_mps"}; }

PlantState SingleIntegratorPlant::initial_state(const Pose2& pose) const {
  PlantState x = zero_state(2);
  x << pose.x, pose.y;
  return x;
}

PlantState SingleIntegratorPlant::derivative(double /*t_s*/, const PlantState& /*x*/,
                                             const PlantInput& u) const {
  // seed 000 eq. (24)
  PlantState dx = zero_state(2);
  dx << u(0), u(1);
  return dx;
}

PlantOutput SingleIntegratorPlant::output(double /*t_s*/, const PlantState& x) const {
  // The velocity is the input, which the output does not see: reported as zero.
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Double integrator

std::vector<std::string> DoubleIntegratorPlant::state_names() const {
  return {"x_m", "y_m", "vx_mps", "vy_mps"};
}

std::vector<std::string> DoubleIntegratorPlant::input_names() const {
  return {"ax_mps2", "ay_mps2"};
}

PlantState DoubleIntegratorPlant::initial_state(const Pose2& pose) const {
  PlantState x = zero_state(4);
  x(0) = pose.x;
  x(1) = pose.y;
  return x;
}

PlantState DoubleIntegratorPlant::derivative(double /*t_s*/, const PlantState& x,
                                             const PlantInput& u) const {
  // seed 000 eq. (30)
  PlantState dx = zero_state(4);
  dx << x(2), x(3), u(0), u(1);
  return dx;
}

PlantOutput DoubleIntegratorPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = Vec2(x(2), x(3));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Kinematic unicycle

std::vector<std::string> UnicyclePlant::state_names() const { return {"x_m", "y_m", "theta_rad"}; }

std::vector<std::string> UnicyclePlant::input_names() const { return {"Theta_mps", "Omega_radps"}; }

PlantState UnicyclePlant::initial_state(const Pose2& pose) const {
  PlantState x = zero_state(3);
  x << pose.x, pose.y, pose.theta;
  return x;
}

PlantState UnicyclePlant::derivative(double /*t_s*/, const PlantState& x,
                                     const PlantInput& u) const {
  // seed 000 eq. (2)/(13): q' = S0 v0
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = params_.a_m;
  PlantState dx = zero_state(3);
  dx << u(0) * c - a * u(1) * s, u(0) * s + a * u(1) * c, u(1);
  return dx;
}

PlantOutput UnicyclePlant::output(double /*t_s*/, const PlantState& x) const {
  // The velocity depends on the input [Theta, Omega], which the output does not see: reported
  // as zero, as for the single integrator.
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Dynamic WMR without slip

std::vector<std::string> DynamicWmrPlant::state_names() const {
  return {"x_m", "y_m", "theta_rad", "Theta_mps", "Omega_radps"};
}

std::vector<std::string> DynamicWmrPlant::input_names() const { return {"tauR_Nm", "tauL_Nm"}; }

PlantState DynamicWmrPlant::initial_state(const Pose2& pose) const {
  PlantState x = zero_state(5);
  x(0) = pose.x;
  x(1) = pose.y;
  x(2) = pose.theta;
  return x;
}

PlantState DynamicWmrPlant::derivative(double /*t_s*/, const PlantState& x,
                                       const PlantInput& u) const {
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double theta_v = x(3);
  const double omega = x(4);
  const double m = params_.m_G_kg;
  const double a = params_.a_m;
  const double b = params_.b_m;
  const double r = params_.r_m;
  // I_G + m_G a^2, not the printed I_G + m_G a (derivations section 1, form (33)).
  const double inertia_m = params_.I_G_kgm2 + m * a * a;
  const double tau_sum = u(0) + u(1);
  const double tau_diff = u(0) - u(1);
  PlantState dx = zero_state(5);
  // seed 000 eq. (13): q' = S0 v0
  dx(0) = theta_v * c - a * omega * s;
  dx(1) = theta_v * s + a * omega * c;
  dx(2) = omega;
  // seed 000 eq. (33): v0' = B v0 + N tau
  dx(3) = a * omega * omega + tau_sum / (m * r);
  dx(4) = (-m * a * omega * theta_v + b * tau_diff / r) / inertia_m;
  return dx;
}

PlantOutput DynamicWmrPlant::output(double /*t_s*/, const PlantState& x) const {
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = params_.a_m;
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = Vec2(x(3) * c - a * x(4) * s, x(3) * s + a * x(4) * c);
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// WMR with wheel slip

SlipWmrMatrices slip_wmr_matrices(const SlipWmrParams& p, double omega_radps) {
  // Table of derivations section 2 (seed 000 eq. (23) corrected).
  const double r = p.r_m;
  const double a = p.a_m;
  const double b = p.b_m;
  const double mg = p.m_G_kg;
  const double yaw_inertia = p.I_G_kgm2 + 2.0 * p.I_D_kgm2;
  const double a2_b2 = a * a / (b * b);
  const double r_4b2 = r / (4.0 * b * b);

  const double m11 =
      mg * r * r / 4.0 * (1.0 + a2_b2) + r * r_4b2 * yaw_inertia + p.m_W_kg * r * r + p.I_W_kgm2;
  const double m12 = mg * r * r / 4.0 * (1.0 - a2_b2) - r * r_4b2 * yaw_inertia;
  const double q1 = mg * r / 4.0 * (1.0 + a2_b2) + r_4b2 * yaw_inertia + p.m_W_kg * r;
  const double q2 = mg * r / 4.0 * (1.0 - a2_b2) - r_4b2 * yaw_inertia;
  const double beta = mg * a * r * r / (2.0 * b);

  SlipWmrMatrices out;
  out.M << m11, m12, m12, m11;
  out.B = beta * omega_radps * derivations_j();
  out.D = out.B / r;  // the D gamma' term missing in the seed's (23)
  out.Q << q1, q2, q2, q1;
  // Exact rigid-body value, recommended over the literal S1^T Mbar S3' (which lacks 2 m_W).
  out.C = Vec2::Constant(-(r / 2.0) * (mg + 2.0 * p.m_W_kg) * omega_radps);
  out.G = Vec2(1.0, -1.0) * (mg * a * r / (2.0 * b));
  return out;
}

std::vector<std::string> SlipWmrPlant::state_names() const {
  return {"x_m", "y_m", "theta_rad", "phiR_dot_radps", "phiL_dot_radps"};
}

std::vector<std::string> SlipWmrPlant::input_names() const { return {"tauR_Nm", "tauL_Nm"}; }

PlantState SlipWmrPlant::initial_state(const Pose2& pose) const {
  PlantState x = zero_state(5);
  x(0) = pose.x;
  x(1) = pose.y;
  x(2) = pose.theta;
  return x;
}

PlantState SlipWmrPlant::derivative(double t_s, const PlantState& x, const PlantInput& u) const {
  const Vec2 v(x(3), x(4));
  const SignalSample g_r = signals_.gamma_rate_right.eval(t_s);
  const SignalSample g_l = signals_.gamma_rate_left.eval(t_s);
  const SignalSample eta = signals_.eta_rate.eval(t_s);
  const Vec2 gamma_rate(g_r.value, g_l.value);
  const Vec2 gamma_acc(g_r.rate, g_l.rate);
  const Vec2 tau_d(signals_.torque_disturbance_right.eval(t_s).value,
                   signals_.torque_disturbance_left.eval(t_s).value);

  const SlipKinematics k = slip_kinematics(params_, x(2), v, gamma_rate, eta.value);
  // The matrices take the actual yaw rate, slip included (derivations section 2, table).
  const SlipWmrMatrices m = slip_wmr_matrices(params_, k.omega);
  const Vec2 tau(u(0), u(1));
  // seed 000 eq. (23) as corrected, solved for v'
  const Vec2 rhs =
      tau - m.B * v - m.D * gamma_rate - m.Q * gamma_acc - m.C * eta.value - m.G * eta.rate - tau_d;
  const Vec2 v_dot = m.M.inverse() * rhs;

  PlantState dx = zero_state(5);
  dx << k.p_dot(0), k.p_dot(1), k.omega, v_dot(0), v_dot(1);
  return dx;
}

PlantOutput SlipWmrPlant::output(double t_s, const PlantState& x) const {
  const Vec2 gamma_rate(signals_.gamma_rate_right.eval(t_s).value,
                        signals_.gamma_rate_left.eval(t_s).value);
  const SlipKinematics k = slip_kinematics(params_, x(2), Vec2(x(3), x(4)), gamma_rate,
                                           signals_.eta_rate.eval(t_s).value);
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = k.p_dot;  // the actual p', slip included, as a sensor would see it
  out.heading_rad = x(2);
  return out;
}

}  // namespace formation
