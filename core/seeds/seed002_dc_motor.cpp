#include "core/seeds/seed002_dc_motor.hpp"

#include <Eigen/LU>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace formation::seed002 {
namespace {

// Velocity of h = P_o + a [c, s] for the body velocity [v_b, w_b].
Vec2 point_velocity(double theta, double a, const Vec2& v) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  return Vec2(v(0) * c - a * v(1) * s, v(0) * s + a * v(1) * c);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters and model matrices

DcMotorWmrParams nominal(DcMotorWmrParams p) {
  p.perturbation = 0.0;
  return p;
}

Mat2 mass_matrix(const DcMotorWmrParams& p) {
  // seed 002 eq. (10): Mbar = G^T M G = diag(m, I), m = m_c + 2 m_w,
  // I = I_c + 2 I_m + m_c d^2 + 2 m_w b^2
  const double m = p.m_c_kg + 2.0 * p.m_w_kg;
  const double inertia =
      p.I_c_kgm2 + 2.0 * p.I_m_kgm2 + p.m_c_kg * p.d_m * p.d_m + 2.0 * p.m_w_kg * p.b_m * p.b_m;
  Mat2 out;
  out << m, 0.0, 0.0, inertia;
  return out;
}

Mat2 damping_matrix(const DcMotorWmrParams& p, double omega_radps) {
  // seed 002 eq. (10): Fbar = G^T M G' + G^T F G + K2 Bbar W
  //   = [[2 K2/r^2, m_c d w], [-m_c d w, 2 K2 b^2/r^2]]  (P_c behind P_o)
  const double coriolis = p.m_c_kg * p.d_m * omega_radps;
  const double k2_r2 = p.K2_Nms / (p.r_m * p.r_m);
  Mat2 out;
  out << 2.0 * k2_r2, coriolis, -coriolis, 2.0 * k2_r2 * p.b_m * p.b_m;
  return out;
}

Mat2 input_matrix(const DcMotorWmrParams& p) {
  // seed 002 eq. (9)-(10): K1 Bbar, Bbar = G^T B = (1/r) [[1, 1], [b, -b]]
  const double k = p.K1_NmpV / p.r_m;
  Mat2 out;
  out << k, k, k * p.b_m, -k * p.b_m;
  return out;
}

PlantInput motor_voltages(const DcMotorWmrParams& nominal, const Vec2& accel, const Vec2& v) {
  const Vec2 u_b = mass_matrix(nominal) * accel + damping_matrix(nominal, v(1)) * v;
  return make_plant_input(input_matrix(nominal).inverse() * u_b);
}

// ---------------------------------------------------------------------------------------------
// Plant

std::vector<std::string> DcMotorWmrPlant::state_names() const {
  return {"x_m", "y_m", "theta_rad", "v_mps", "omega_radps"};
}

std::vector<std::string> DcMotorWmrPlant::input_names() const { return {"uR_V", "uL_V"}; }

PlantState DcMotorWmrPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(5);
  x(0) = pose.x - params_.a_m * std::cos(pose.theta);
  x(1) = pose.y - params_.a_m * std::sin(pose.theta);
  x(2) = pose.theta;
  return x;
}

PlantState DcMotorWmrPlant::derivative(double /*t_s*/, const PlantState& x,
                                       const PlantInput& u) const {
  const Vec2 v(x(3), x(4));
  const double scale = 1.0 + params_.perturbation;
  // seed 002 eq. (9)/(11): Mbar v' + Fbar v = K1 Bbar u_c, Mbar and Fbar perturbed
  const Vec2 rhs =
      input_matrix(params_) * Vec2(u(0), u(1)) - scale * damping_matrix(params_, v(1)) * v;
  const Mat2 mass = scale * mass_matrix(params_);  // diagonal
  PlantState dx = PlantState::Zero(5);
  // seed 002 eq. (1): q' = G v
  dx(0) = v(0) * std::cos(x(2));
  dx(1) = v(0) * std::sin(x(2));
  dx(2) = v(1);
  dx(3) = rhs(0) / mass(0, 0);
  dx(4) = rhs(1) / mass(1, 1);
  return dx;
}

PlantOutput DcMotorWmrPlant::output(double /*t_s*/, const PlantState& x) const {
  const double a = params_.a_m;
  PlantOutput out;
  out.position = Vec2(x(0) + a * std::cos(x(2)), x(1) + a * std::sin(x(2)));
  out.velocity = point_velocity(x(2), a, Vec2(x(3), x(4)));
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Kinematic law

VelocityCommand kinematic_law(const KinematicGains& gains, double a_m, const PlantState& x,
                              const TrackingReference& ref) {
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double omega = x(4);
  const Vec2 h(x(0) + a_m * c, x(1) + a_m * s);
  const Vec2 h_dot = point_velocity(x(2), a_m, Vec2(x(3), x(4)));

  // seed 002 eq. (39): u = p_r' + n tanh(m h~/n), h~ = p_r - h
  const Vec2 error = ref.p - h;
  const Vec2 arg = gains.m_1ps.cwiseProduct(error).cwiseQuotient(gains.n_mps);
  const Vec2 th(std::tanh(arg(0)), std::tanh(arg(1)));
  const Vec2 u = ref.v + gains.n_mps.cwiseProduct(th);
  // u' = p_r'' + m sech^2(m h~/n) h~'
  const Vec2 sech2(1.0 - th(0) * th(0), 1.0 - th(1) * th(1));
  const Vec2 u_dot = ref.a + gains.m_1ps.cwiseProduct(sech2).cwiseProduct(ref.v - h_dot);

  Mat2 k_inv;  // [[c, s], [-s/a, c/a]]
  k_inv << c, s, -s / a_m, c / a_m;
  Mat2 k_inv_dot;
  k_inv_dot << -s, c, -c / a_m, -s / a_m;
  k_inv_dot *= omega;

  VelocityCommand out;
  out.velocity = k_inv * u;
  out.rate = k_inv_dot * u + k_inv * u_dot;
  return out;
}

// ---------------------------------------------------------------------------------------------
// MRAC

MracErrorMatrices mrac_error_matrices(const Mat2& m_u, const Mat2& f_u, const Mat2& k,
                                      const Mat2& theta, const Mat2& theta_r) {
  // seed 002 eq. (26)-(27)
  const Mat2 m_u_inv = m_u.inverse();
  MracErrorMatrices out;
  out.c_e = m_u_inv * (f_u + k - theta) - k;
  out.d_e = Mat2::Identity() - m_u_inv * (Mat2::Identity() + theta_r);
  return out;
}

MracGains mrac_ideal_gains(const Mat2& m_u, const Mat2& f_u, const Mat2& k) {
  MracGains g;
  g.theta = f_u + k - m_u * k;
  g.theta_r = m_u - Mat2::Identity();
  return g;
}

MracTracker::MracTracker(const DcMotorWmrParams& nominal, const MracParams& params,
                         PlantInput input_max)
    : model_(nominal), params_(params), input_max_(std::move(input_max)) {}

PlantInput MracTracker::step(const TrackerInput& in, MracState& s) const {
  const PlantState& x = *in.x;
  const Vec2 v(x(3), x(4));
  const Mat2 k = params_.k_ref_1ps.asDiagonal();
  const VelocityCommand command = kinematic_law(params_.kinematic, model_.a_m, x, in.reference);
  if (!s.started) {
    s.x_d = v;
    s.started = true;
  }
  // seed 002 eq. (19): u_ref = v_d' + K v_d, so the reference model (18) follows v_d
  const Vec2 u_ref = command.rate + k * command.velocity;
  const Vec2 e = s.x_d - v;
  // seed 002 eq. (22)-(24): u_b' = u_l + u_a = (-K x + u_ref) + (Theta x + Theta_r u_ref)
  const Vec2 u_b_prime = -k * v + u_ref + s.gains.theta * v + s.gains.theta_r * u_ref;
  // u_b = M_k u_b' + F_k v (derivations section 5, in place of the text's (16))
  const PlantInput u_c = motor_voltages(model_, u_b_prime, v);

  // seed 002 eq. (28)-(30) with Q = I: P = diag(1/(2 K)), w_e = P e
  const Vec2 w_e = (0.5 * params_.k_ref_1ps.cwiseInverse()).cwiseProduct(e);
  PlantInput applied = u_c;
  if (!saturate(applied, input_max_)) {
    s.gains.theta += in.dt_s * params_.gain_theta * w_e * v.transpose();
    s.gains.theta_r += in.dt_s * params_.gain_theta_r * w_e * u_ref.transpose();
  }
  s.x_d += in.dt_s * (-k * s.x_d + u_ref);  // eq. (18), Euler: the ZOH loop's own discretisation
  return u_c;
}

// ---------------------------------------------------------------------------------------------
// LQI

LqiTracker::LqiTracker(const DcMotorWmrParams& nominal, const LqiParams& params,
                       PlantInput input_max)
    : model_(nominal), params_(params), input_max_(std::move(input_max)) {}

PlantInput LqiTracker::step(const TrackerInput& in, LqiState& s) const {
  const PlantState& x = *in.x;
  const Vec2 v(x(3), x(4));
  const VelocityCommand command = kinematic_law(params_.kinematic, model_.a_m, x, in.reference);
  // seed 002 eq. (46): u = K_r int (r - y) - K_x x, with y = x = v, r = v_d
  const Vec2 accel = params_.k_r_1ps2.cwiseProduct(s.integral) - params_.k_x_1ps.cwiseProduct(v);
  const PlantInput u_c = motor_voltages(model_, accel, v);
  PlantInput applied = u_c;
  if (saturate(applied, input_max_)) {
    // Anti-windup by conditioning (Hanus et al., Automatica 23(6), 1987): reset the integral
    // to the value whose u would have been the saturated voltages the motors apply, so it
    // never runs away from what the plant does and recovers as soon as the limit is left.
    const Vec2 u_b =
        input_matrix(model_) * Vec2(applied(0), applied(1)) - damping_matrix(model_, v(1)) * v;
    const Vec2 accel_applied = mass_matrix(model_).inverse() * u_b;
    s.integral = (accel_applied + params_.k_x_1ps.cwiseProduct(v)).cwiseQuotient(params_.k_r_1ps2);
  }
  s.integral += in.dt_s * (command.velocity - v);
  return u_c;
}

}  // namespace formation::seed002

namespace formation {
namespace {

std::unique_ptr<Tracker> make_mrac(const seed002::MracParams& p, const TrackerContext& ctx) {
  // The sampled nominal loop is e_{k+1} = (1 - K dt) e_k: unstable for K dt >= 2.
  const double k_dt = p.k_ref_1ps.maxCoeff() * ctx.dt_s;
  if (!(k_dt < 2.0)) {
    throw std::invalid_argument("mrac: k_ref_1ps * dt_s = " + std::to_string(k_dt) +
                                " must be < 2 for the sampled reference model to be stable");
  }
  return std::make_unique<seed002::MracTracker>(
      seed002::nominal(ctx.plant_params.as<seed002::DcMotorWmrParams>()), p, ctx.input_max);
}

std::unique_ptr<Tracker> make_lqi(const seed002::LqiParams& p, const TrackerContext& ctx) {
  return std::make_unique<seed002::LqiTracker>(
      seed002::nominal(ctx.plant_params.as<seed002::DcMotorWmrParams>()), p, ctx.input_max);
}

}  // namespace

void add_seed002_kinds(Catalog& catalog) {
  catalog.plants.push_back(typed_plant_kind<seed002::DcMotorWmrParams>(
      "dc_motor_wmr",
      "seed 002 eq. (4)-(11): WMR with DC motors, input motor voltages, output point h a_m ahead "
      "of the axle midpoint",
      [](const seed002::DcMotorWmrParams& p, const PlantContext&) {
        return std::make_unique<seed002::DcMotorWmrPlant>(p);
      }));
  catalog.trackers.push_back(typed_tracker_kind<seed002::MracParams>(
      "mrac",
      "seed 002 eq. (39) + (13)-(37): saturated kinematic law and direct MRAC of the velocity loop",
      {"dc_motor_wmr"}, make_mrac));
  catalog.trackers.push_back(typed_tracker_kind<seed002::LqiParams>(
      "lqi", "seed 002 eq. (39) + (40)-(46): saturated kinematic law and LQI of the velocity loop",
      {"dc_motor_wmr"}, make_lqi));
}

FORMATION_BUILTIN_KINDS(30, add_seed002_kinds);

}  // namespace formation
