#include "core/seeds/seed000_adp.hpp"

#include <Eigen/LU>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"

namespace formation {
namespace {

// Basis index pairs (i, j), i <= j, in the order of AdpWeights.
constexpr std::array<std::array<int, 2>, kAdpBasisSize> kBasisPairs = {
    {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 1}, {1, 2}, {1, 3}, {2, 2}, {2, 3}, {3, 3}}};

// P1 of eq. (5): S = R(theta) P1 maps wheel speeds [phiR', phiL'] to p' (slip-free part).
Mat2 wheel_to_body(const SlipWmrParams& m) {
  const double r = m.r_m;
  const double k = m.a_m * r / (2.0 * m.b_m);
  Mat2 p1;
  p1 << r / 2.0, r / 2.0, k, -k;
  return p1;
}

// Nominal yaw rate from the wheel speeds (the slip part of omega is unknown to the tracker).
double nominal_yaw_rate(const SlipWmrParams& m, const PlantState& x) {
  return m.r_m * (x(3) - x(4)) / (2.0 * m.b_m);
}

Vec2 policy_from_gradient(const AdpDobParams& params, const AdpBasisGradient& grad,
                          const AdpWeights& w) {
  // g_u^T (d phi/dx)^T W: the x2 rows of the value gradient.
  const Eigen::Vector4d value_gradient = grad.transpose() * w;
  return -0.5 * value_gradient.tail<2>().cwiseQuotient(params.r_weights);
}

}  // namespace

AdpWeights adp_are_weights_lambda1() {
  AdpWeights w;
  w << 0.476489, 0.0, 0.433691, 0.0, 0.476489, 0.0, 0.433691, 1.197368, 0.0, 1.197368;
  return w;
}

AdpErrorState adp_error_state(double lambda_1ps, const Vec2& p, const Vec2& p_dot, const Vec2& p_r,
                              const Vec2& v_r) {
  // seed 000 eq. (41), (47)
  const Vec2 e = p - p_r;
  AdpErrorState x;
  x << e, (p_dot - v_r) + lambda_1ps * e;
  return x;
}

Mat2 adp_drift_matrix(const SlipWmrParams& model, double theta_rad, double omega_radps) {
  // seed 000 eq. (47): E = E1 S^-1, E1 = -S M^-1 B
  const Mat2 s = rotation(theta_rad) * wheel_to_body(model);
  const SlipWmrMatrices m = slip_wmr_matrices(model, omega_radps);
  return -s * m.M.inverse() * m.B * s.inverse();
}

AdpErrorState adp_drift(double lambda_1ps, const Mat2& e_matrix, const AdpErrorState& x) {
  // seed 000 eq. (48)
  const Vec2 x1 = x.head<2>();
  const Vec2 x2 = x.tail<2>();
  AdpErrorState f;
  f << x2 - lambda_1ps * x1, e_matrix * (x2 - lambda_1ps * x1);
  return f;
}

AdpBasisGradient adp_basis_gradient(const AdpErrorState& x) {
  AdpBasisGradient g = AdpBasisGradient::Zero();
  for (int k = 0; k < kAdpBasisSize; ++k) {
    const int i = kBasisPairs[k][0];
    const int j = kBasisPairs[k][1];
    g(k, i) += x(j);
    g(k, j) += x(i);
  }
  return g;
}

Vec2 adp_policy(const AdpDobParams& params, const AdpWeights& w, const AdpErrorState& x) {
  // seed 000 eq. (58)
  return policy_from_gradient(params, adp_basis_gradient(x), w);
}

AdpWeights adp_weight_rate(const AdpDobParams& params, const AdpWeights& w, const AdpErrorState& x,
                           const AdpErrorState& drift) {
  const AdpBasisGradient grad = adp_basis_gradient(x);
  const Vec2 u_r = policy_from_gradient(params, grad, w);
  AdpErrorState x_dot = drift;  // f + g_u u_r, the undisturbed model (52)
  x_dot.tail<2>() += u_r;
  const AdpWeights sigma = grad * x_dot;
  // seed 000 eq. (61): HJB residual; Q(x) of the text is x^T Q x
  const double cost =
      x.dot(params.q_weights.cwiseProduct(x)) + u_r.dot(params.r_weights.cwiseProduct(u_r));
  const double residual = w.dot(sigma) + cost;
  const double norm = sigma.squaredNorm() + 1.0;
  // Normalised-gradient critic tuning (Vamvoudakis & Lewis 2010): gradient of e_H^2/2 (62).
  AdpWeights rate = -params.alpha1 * sigma / (norm * norm) * residual;
  // Stabilising term (Dierks & Jagannathan 2010), on while L_s = x^T x/2 does not decrease.
  if (x.dot(x_dot) >= 0.0) {
    AdpErrorState control_direction = AdpErrorState::Zero();  // g_u R^-1 g_u^T x
    control_direction.tail<2>() = x.tail<2>().cwiseQuotient(params.r_weights);
    rate += 0.5 * params.alpha2 * grad * control_direction;
  }
  return rate;
}

Vec2 adp_probing_signal(double amplitude, double end_s, double t_s) {
  if (!(t_s < end_s) || amplitude == 0.0) return Vec2::Zero();
  static constexpr std::array<std::array<double, 4>, 2> kRate = {
      {{1.0, 3.1, 7.3, 0.47}, {1.7, 2.3, 5.9, 0.71}}};
  static constexpr std::array<std::array<double, 4>, 2> kPhase = {
      {{0.0, 1.0, 2.0, 0.5}, {0.3, 1.9, 0.7, 2.2}}};
  Vec2 n = Vec2::Zero();
  for (int c = 0; c < 2; ++c) {
    for (int k = 0; k < 4; ++k) n(c) += std::sin(kRate[c][k] * t_s + kPhase[c][k]);
  }
  return amplitude * n;
}

Vec2 dob_estimate(double gain_1ps, const Vec2& z, const Vec2& x2) {
  // seed 000 eq. (50): dhat = z + rho(x), rho = l x2
  return z + gain_1ps * x2;
}

Vec2 dob_next_z(double gain_1ps, double dt_s, const DobSample& prev, const Vec2& x2,
                const Vec2& drift) {
  const Vec2 dhat = dob_estimate(gain_1ps, prev.z, prev.x2);
  if (!(dt_s > 0.0)) return dhat - gain_1ps * x2;  // no time elapsed: the estimate is held
  // Mean disturbance over the step: x2' = f2 + u_new + d, eq. (47)-(48).
  const Vec2 mean_d = (x2 - prev.x2) / dt_s - prev.input - 0.5 * (prev.drift + drift);
  const double decay = std::exp(-gain_1ps * dt_s);
  return decay * dhat + (1.0 - decay) * mean_d - gain_1ps * x2;
}

Vec2 adp_torque(const SlipWmrParams& model, double theta_rad, const Vec2& u_new, const Vec2& u_i) {
  // seed 000 eq. (46); S^-1 = P1^-1 R(theta)^T
  const Mat2 m = slip_wmr_matrices(model, 0.0).M;  // M does not depend on omega
  const Vec2 body = rotation(theta_rad).transpose() * (u_new + u_i);
  return m * wheel_to_body(model).inverse() * body;
}

AdpDobTracker::AdpDobTracker(const SlipWmrParams& model, const AdpDobParams& params)
    : model_(model), params_(params) {
  if (model.a_m == 0.0 || !(model.r_m > 0.0) || !(model.b_m > 0.0)) {
    throw std::invalid_argument(
        "adp_dob needs a_m != 0, r_m > 0, b_m > 0 (S must be invertible); got a_m = " +
        std::to_string(model.a_m) + ", b_m = " + std::to_string(model.b_m) +
        ", r_m = " + std::to_string(model.r_m));
  }
  if (!(params.lambda_1ps > 0.0) || !(params.observer_gain_1ps >= 0.0) ||
      !(params.r_weights.minCoeff() > 0.0)) {
    throw std::invalid_argument(
        "adp_dob needs lambda_1ps > 0, observer_gain_1ps >= 0, r_weights > 0");
  }
}

AdpDobState AdpDobTracker::initial() const {
  AdpDobState s;
  s.weights = params_.initial_weights;
  return s;
}

Vec2 AdpDobTracker::disturbance_estimate(const AdpDobState& s) const {
  return dob_estimate(params_.observer_gain_1ps, s.dob.z, s.dob.x2);
}

PlantInput AdpDobTracker::step(const TrackerInput& in, AdpDobState& s) const {
  const PlantState& state = *in.x;
  const double l = params_.observer_gain_1ps;
  const double theta = state(2);
  const TrackingReference& ref = in.reference;

  const AdpErrorState x =
      adp_error_state(params_.lambda_1ps, in.output.position, in.output.velocity, ref.p, ref.v);
  const AdpErrorState f = adp_drift(
      params_.lambda_1ps, adp_drift_matrix(model_, theta, nominal_yaw_rate(model_, state)), x);
  const Vec2 x2 = x.tail<2>();

  // Observer (50): start with dhat = 0, then advance over the step just applied.
  const Vec2 z = s.started ? dob_next_z(l, s.prev_dt_s, s.dob, x2, f.tail<2>()) : Vec2(-l * x2);
  s.started = true;
  const Vec2 dhat = dob_estimate(l, z, x2);

  // seed 000 eq. (49), (51), (58); the probing signal is added to the applied input only.
  const Vec2 u_r = adp_policy(params_, s.weights, x);
  const Vec2 u_new =
      u_r - dhat + adp_probing_signal(params_.probe_amplitude_mps2, params_.probe_end_s, in.t_s);
  const Vec2 tau = adp_torque(model_, theta, u_new, ref.a);

  // Explicit Euler over the step; a non-positive dt (never from the runners) advances nothing.
  const double dt = in.dt_s > 0.0 ? in.dt_s : 0.0;
  s.dob = {z, x2, f.tail<2>(), u_new};
  s.prev_dt_s = dt;
  s.weights += dt * adp_weight_rate(params_, s.weights, x, f);
  return make_plant_input(tau);
}

// ---------------------------------------------------------------------------------------------
// Catalogue

void add_seed000_kinds(Catalog& catalog) {
  catalog.trackers.push_back(typed_tracker_kind<AdpDobParams>(
      "adp_dob",
      "seed 000 section 4C: ADP critic (eq. 52-62) + nonlinear disturbance observer (50)-(51), "
      "torque (46), on the slip WMR",
      {"slip_wmr"},
      [](const AdpDobParams& p, const TrackerContext& ctx) -> std::unique_ptr<Tracker> {
        const auto* plant = dynamic_cast<const SlipWmrPlant*>(&ctx.plant);
        if (plant == nullptr) {
          throw std::invalid_argument(std::string("adp_dob drives slip_wmr, got plant ") +
                                      ctx.plant.model_name());
        }
        // Nominal model only: the slip signals stay inside the plant.
        return std::make_unique<AdpDobTracker>(plant->params(), p);
      }));
}

FORMATION_BUILTIN_KINDS(10, add_seed000_kinds);

}  // namespace formation
