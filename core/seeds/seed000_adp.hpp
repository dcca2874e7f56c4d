#pragma once
/// Seed 000 section 4C: ADP (critic-only adaptive optimal control) + nonlinear disturbance
/// observer tracking of the WMR with wheel slip, eq. (40)-(62). Implemented from
/// ../shared/derivations/README.md, section 3; the plant is SlipWmrPlant (section 2).

#include <Eigen/Core>

#include "core/control/tracker.hpp"
#include "core/model/plants.hpp"
#include "core/params.hpp"

namespace formation {

/// Error state x = [x1; x2] of eq. (47): x1 = e = p - p_r (m), x2 = e' + lambda e (m/s).
using AdpErrorState = Eigen::Vector4d;
/// Critic weights of the quadratic basis phi(x) = [x_i x_j, i <= j], ordered (00), (01), (02),
/// (03), (11), (12), (13), (22), (23), (33) over x = [e_x, e_y, x2_x, x2_y].
inline constexpr int kAdpBasisSize = 10;
using AdpWeights = Eigen::Matrix<double, kAdpBasisSize, 1>;
using AdpBasisGradient = Eigen::Matrix<double, kAdpBasisSize, 4>;

/// The ARE weights for lambda = 1, Q = I4, R = I2 printed in the derivations (section 3),
/// W* = [P_ii on squares, 2 P_ij on cross terms]: the weights the critic learns on the E = 0
/// error system. For any lambda > 0 they give a stabilising policy of that system.
AdpWeights adp_are_weights_lambda1();

/// Tuning of the ADP + DOB tracker. Defaults: the derivations' checked values (section 3);
/// the critic starts at the ARE weights and no probing is applied (set initial_weights to zero
/// and a probing amplitude to learn from scratch).
struct AdpDobParams {
  double lambda_1ps = 1.0;          // x2 = e' + lambda e, eq. (47)
  double observer_gain_1ps = 30.0;  // l of the DOB, rho(x) = l x2: dhat' = l (d - dhat)
  double alpha1 = 30.0;             // critic learning rate, normalised gradient term
  double alpha2 = 0.5;              // stabilising-term rate
  Eigen::Vector4d q_weights = Eigen::Vector4d::Ones();  // Q = diag(q) of the cost (53)
  Vec2 r_weights = Vec2::Ones();                        // R = diag(r)
  AdpWeights initial_weights = adp_are_weights_lambda1();
  double probe_amplitude_mps2 = 0.0;  // amplitude of each of the 4 sines per channel
  double probe_end_s = 0.0;           // probing is applied for t < probe_end_s
  void fields(FieldVisitor& v) {
    v.number("lambda_1ps", lambda_1ps, {0.0, 100.0, true},
             "lambda of x2 = e' + lambda e, 1/s (seed 000 eq. 47; derivations section 3 use 1)");
    v.number("observer_gain_1ps", observer_gain_1ps, {0.0, 1e4},
             "DOB gain l, 1/s: rho(x) = l x2, dhat' = l (d - dhat) (seed 000 eq. 50); 0 = no DOB");
    v.number(
        "alpha1", alpha1, {0.0, 1e6},
        "critic learning rate of the normalised-gradient term (update law after seed 000 eq. 62)");
    v.number("alpha2", alpha2, {0.0, 1e6},
             "rate of the stabilising term switched by Pi (update law after seed 000 eq. 62)");
    v.vector("q_weights", q_weights, {0.0, 1e6},
             "Q = diag(q) on x = [e_x, e_y, x2_x, x2_y] in the cost (53)");
    v.vector("r_weights", r_weights, {0.0, 1e6, true}, "R = diag(r) on u_r in the cost (53)");
    v.vector(
        "critic_weights_init", initial_weights, {-1e6, 1e6},
        "initial critic weights W(0) of the basis x_i x_j (i <= j) over [e_x, e_y, x2_x, x2_y]; "
        "default: the ARE weights for lambda = 1, Q = I, R = I (derivations section 3)");
    v.number(
        "probe_amplitude_mps2", probe_amplitude_mps2, {0.0, 100.0},
        "amplitude of each of the 4 probing sines per channel, m/s^2 (derivations section 3: 1)");
    v.number("probe_end_s", probe_end_s, {0.0, 1e7}, "probing for t < probe_end_s, s");
  }
};

/// Eq. (41), (47): x1 = p - p_r, x2 = (p' - v_r) + lambda x1. p' is the measured velocity of G
/// (slip included).
AdpErrorState adp_error_state(double lambda_1ps, const Vec2& p, const Vec2& p_dot, const Vec2& p_r,
                              const Vec2& v_r);

/// E = E1 S^-1 = -S M^-1 B S^-1 of eq. (47) for the slip model at heading theta and yaw rate
/// omega (rad/s), with S = R(theta) P1 of eq. (5) and M, B of eq. (23).
Mat2 adp_drift_matrix(const SlipWmrParams& model, double theta_rad, double omega_radps);

/// f(x) of eq. (48): [x2 - lambda x1; E x2 - lambda E x1].
AdpErrorState adp_drift(double lambda_1ps, const Mat2& e_matrix, const AdpErrorState& x);

/// d phi / dx (10 x 4) of the quadratic basis.
AdpBasisGradient adp_basis_gradient(const AdpErrorState& x);

/// Eq. (58): u_r = -1/2 R^-1 g_u^T (d phi/dx)^T W, g_u = [0_2; I_2].
Vec2 adp_policy(const AdpDobParams& params, const AdpWeights& w, const AdpErrorState& x);

/// Weight rate (derivations section 3, the reading of the garbled update law after (62)):
///   W' = -alpha1 sigma / (sigma^T sigma + 1)^2 e_H + Pi alpha2/2 (d phi/dx) g_u R^-1 g_u^T x,
///   sigma = (d phi/dx)(f + g_u u_r), e_H = W^T sigma + x^T Q x + u_r^T R u_r (61),
///   Pi = 1 if x^T (f + g_u u_r) >= 0 (L_s = x^T x / 2 not decreasing), else 0.
/// `drift` is f(x) (eq. 48); u_r is the policy of eq. (58) for W (the probing signal is not in
/// sigma).
AdpWeights adp_weight_rate(const AdpDobParams& params, const AdpWeights& w, const AdpErrorState& x,
                           const AdpErrorState& drift);

/// Probing signal of the derivations (section 3): per channel a sum of four sines of amplitude
/// `amplitude`, n_x: w = (1.0, 3.1, 7.3, 0.47) rad/s, phases (0, 1, 2, 0.5); n_y: w = (1.7,
/// 2.3, 5.9, 0.71) rad/s, phases (0.3, 1.9, 0.7, 2.2). Zero for t >= end_s.
Vec2 adp_probing_signal(double amplitude, double end_s, double t_s);

/// Observer (50) with rho(x) = l x2, h = [0_2, l I_2]: dhat = z + l x2,
/// z' = -l (z + l x2) - l (f2(x) + u_new), f2 the x2 rows of f (48); then dhat' = l (d - dhat).
/// Sampled form used here: over a step of dt the mean of d is
///   dbar = (x2+ - x2)/dt - u_new - (f2 + f2+)/2     (trapezoid on f2, u_new held),
/// and dhat+ = exp(-l dt) dhat + (1 - exp(-l dt)) dbar, the exact solution of dhat' = l (d -
/// dhat) for d constant over the step. It is exact for a constant d when f2 moves linearly over
/// the step, and stable for every l dt (explicit Euler of (50) would need l dt < 2).
struct DobSample {
  Vec2 z = Vec2::Zero();      // observer state z (m/s^2)
  Vec2 x2 = Vec2::Zero();     // x2 at the sample (m/s)
  Vec2 drift = Vec2::Zero();  // f2(x) at the sample (m/s^2)
  Vec2 input = Vec2::Zero();  // u_new held over the following step (m/s^2)
};
/// Estimate dhat = z + l x2 (m/s^2), eq. (50).
Vec2 dob_estimate(double gain_1ps, const Vec2& z, const Vec2& x2);
/// z at the next sample, given x2 and f2 there (see DobSample). dt <= 0 holds dhat.
Vec2 dob_next_z(double gain_1ps, double dt_s, const DobSample& prev, const Vec2& x2,
                const Vec2& drift);

/// Torque of eq. (46): tau = M S^-1 (u_new + u_i) at heading theta, so that the model (44)
/// gives S M^-1 tau - u_i = u_new (the -S M^-1 B v term stays in the error system as E x2 -
/// lambda E x1 + part of d, eq. (47)).
Vec2 adp_torque(const SlipWmrParams& model, double theta_rad, const Vec2& u_new, const Vec2& u_i);

/// The seed's proposed controller on the slip WMR: reference (p_r, v_r, u_i) = (in.reference.p,
/// .v, .a); x from the measured position and velocity of G (slip included); f(x) with E at the
/// measured heading and the nominal yaw rate r (phiR' - phiL')/(2b); u_new = u_r - dhat
/// (+ probing), eq. (49), (51); torque (46). Each compute() advances the observer to the new
/// sample (DobSample) and the critic weights by one explicit Euler step of dt: the gain of the
/// normalised-gradient term, alpha1 sigma sigma^T / (sigma^T sigma + 1)^2, is at most alpha1/4,
/// so with alpha1 = 30 Euler is stable well beyond dt = 0.01 s (the learning test converges the
/// same at 5 ms and 10 ms). Uses only the nominal model (the slip signals stay in the plant).
/// State: the critic weights W (start at params.initial_weights), the observer's last sample
/// and the step it was held over.
struct AdpDobState {
  AdpWeights weights = AdpWeights::Zero();
  DobSample dob;
  double prev_dt_s = 0.0;
  bool started = false;  // the observer has a sample
  void fields(StateVisitor& v) {
    v.vector("critic_w", weights);
    v.vector("dob_z", dob.z);
    v.vector("dob_x2", dob.x2);
    v.vector("dob_drift", dob.drift);
    v.vector("dob_input", dob.input);
    v.scalar("prev_dt_s", prev_dt_s);
    v.flag("started", started);
  }
};

class AdpDobTracker final : public StatefulTracker<AdpDobState> {
 public:
  AdpDobTracker(const SlipWmrParams& model, const AdpDobParams& params);
  const char* type_name() const override { return "adp_dob"; }
  bool follows_reference() const override { return true; }
  AdpDobState initial() const override;
  PlantInput step(const TrackerInput& in, AdpDobState& state) const override;
  /// dhat after a step that left `state` (m/s^2), eq. (50).
  Vec2 disturbance_estimate(const AdpDobState& state) const;

 private:
  SlipWmrParams model_;
  AdpDobParams params_;
};

}  // namespace formation
