// Seed 000 section 4C: ADP + disturbance observer tracking on the slip WMR (derivations
// section 3). Theory oracles (observer decay, ARE weights computed here independently of the
// critic code, the error system (47) against the plant) and single-robot closed loops against
// the "traditional method" (SlipWmrFlTracker, dynamic FL of the slip-free model).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/catalog.hpp"
#include "core/seeds/seed000_adp.hpp"
#include "core/trajectory.hpp"

namespace formation {
namespace {

using Mat4 = Eigen::Matrix4d;

// ---------------------------------------------------------------------------------------------
// Helpers

// Linear error system (48) with a constant E: x' = f(x) + g_u u + g_d d.
AdpErrorState error_system_rate(double lambda, const Mat2& e, const AdpErrorState& x, const Vec2& u,
                                const Vec2& d) {
  AdpErrorState r = adp_drift(lambda, e, x);
  r.tail<2>() += u + d;
  return r;
}

AdpErrorState rk4_error_system(double lambda, const Mat2& e, const AdpErrorState& x, const Vec2& u,
                               const Vec2& d, double dt, int substeps) {
  AdpErrorState xs = x;
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    const AdpErrorState k1 = error_system_rate(lambda, e, xs, u, d);
    const AdpErrorState k2 = error_system_rate(lambda, e, xs + 0.5 * h * k1, u, d);
    const AdpErrorState k3 = error_system_rate(lambda, e, xs + 0.5 * h * k2, u, d);
    const AdpErrorState k4 = error_system_rate(lambda, e, xs + h * k3, u, d);
    xs += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return xs;
}

// Runs the observer as AdpDobTracker does (dhat(0) = 0, one update per sample) on the error
// system with a constant disturbance d and u_new = u_r - dhat held over each step. Returns
// |d - dhat| at the samples.
std::vector<double> observer_errors(double l, double dt, int steps, const Mat2& e, const Vec2& d,
                                    int substeps) {
  const double lambda = 1.0;
  AdpDobParams params;
  const AdpWeights w = adp_are_weights_lambda1();
  AdpErrorState x;
  x << 0.4, -0.3, 0.2, 0.1;
  DobSample dob;
  std::vector<double> errors;
  for (int k = 0; k <= steps; ++k) {
    const Vec2 x2 = x.tail<2>();
    const Vec2 drift = adp_drift(lambda, e, x).tail<2>();
    const Vec2 z = k == 0 ? Vec2(-l * x2) : dob_next_z(l, dt, dob, x2, drift);
    const Vec2 dhat = dob_estimate(l, z, x2);
    errors.push_back((d - dhat).norm());
    const Vec2 u_new = adp_policy(params, w, x) - dhat;
    dob = {z, x2, drift, u_new};
    x = rk4_error_system(lambda, e, x, u_new, d, dt, substeps);
  }
  return errors;
}

// Independent ARE solution for the E = 0 error system (derivations section 3) by
// Newton-Kleinman: from the stabilising K0 = [0, I] (u = -x2), solve the Lyapunov equation
// A_k^T P + P A_k + Q + K^T R K = 0 with A_k = A - B K (vectorised, 16 x 16 LU), then
// K = R^-1 B^T P; quadratic convergence. Checks the ARE residual.
Mat4 are_solution(double lambda, const Eigen::Vector4d& q, const Vec2& r) {
  Mat4 a = Mat4::Zero();
  a.topLeftCorner<2, 2>() = -lambda * Mat2::Identity();
  a.topRightCorner<2, 2>() = Mat2::Identity();
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b.bottomRows<2>() = Mat2::Identity();
  const Mat2 r_mat = r.asDiagonal();
  const Mat4 q_mat = q.asDiagonal();
  Eigen::Matrix<double, 2, 4> k = b.transpose();
  Mat4 p = Mat4::Zero();
  const Mat4 eye = Mat4::Identity();
  for (int iter = 0; iter < 50; ++iter) {
    const Mat4 ak = a - b * k;
    Eigen::Matrix<double, 16, 16> lyap;  // vec(Ak^T P + P Ak) = (I (x) Ak^T + Ak^T (x) I) vec(P)
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        lyap.block<4, 4>(4 * i, 4 * j) = eye(i, j) * ak.transpose() + ak(j, i) * eye;
      }
    }
    const Mat4 rhs = -(q_mat + k.transpose() * r_mat * k);
    const Eigen::Matrix<double, 16, 1> vec_p =
        lyap.fullPivLu().solve(Eigen::Map<const Eigen::Matrix<double, 16, 1>>(rhs.data()));
    p = Eigen::Map<const Mat4>(vec_p.data());
    p = 0.5 * (p + p.transpose());
    k = r_mat.inverse() * b.transpose() * p;
  }
  const Mat4 residual =
      a.transpose() * p + p * a - p * b * r_mat.inverse() * b.transpose() * p + q_mat;
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-10);
  return p;
}

// W* of the basis x_i x_j (i <= j): P_ii on squares, 2 P_ij on cross terms.
AdpWeights weights_of(const Mat4& p) {
  AdpWeights w;
  int k = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i; j < 4; ++j) w(k++) = i == j ? p(i, i) : 2.0 * p(i, j);
  }
  return w;
}

// The derivations' recipe: x(0) = [1, -1, 0.5, 0.5], W(0) = 0, alpha1 = 30, alpha2 = 0.5,
// probing of unit amplitude for t < 350 s, 400 s at dt = 5 ms (default). x by RK4 with the input
// held, W by one Euler step per sample as in AdpDobTracker. Returns false if x diverged.
bool learn_on_linear_system(const AdpDobParams& params, double duration_s, AdpWeights& w,
                            double dt = 0.005) {
  AdpErrorState x;
  x << 1.0, -1.0, 0.5, 0.5;
  w = params.initial_weights;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const AdpErrorState f = adp_drift(params.lambda_1ps, Mat2::Zero(), x);
    const Vec2 u = adp_policy(params, w, x) +
                   adp_probing_signal(params.probe_amplitude_mps2, params.probe_end_s, t);
    w += dt * adp_weight_rate(params, w, x, f);
    x = rk4_error_system(params.lambda_1ps, Mat2::Zero(), x, u, Vec2::Zero(), dt, 1);
    if (!x.allFinite() || x.norm() > 1e6) return false;
  }
  return true;
}

// Slip and disturbance of the derivations' closed-loop check (section 3): gamma' = 0.03 [sin 2t,
// cos 1.5t] m/s, eta' = 0.02 sin 1.2t m/s, tau_d = 0.02 [sin 0.5t, cos 0.4t] N m.
SlipSignals derivations_slip() {
  const double hz = 1.0 / (2.0 * kPi);  // rad/s -> Hz
  SlipSignals s;
  s.gamma_rate_right = Signal::sinusoid(0.0, 0.03, 2.0 * hz, 0.0);
  s.gamma_rate_left = Signal::sinusoid(0.0, 0.03, 1.5 * hz, kPi / 2.0);
  s.eta_rate = Signal::sinusoid(0.0, 0.02, 1.2 * hz, 0.0);
  s.torque_disturbance_right = Signal::sinusoid(0.0, 0.02, 0.5 * hz, 0.0);
  s.torque_disturbance_left = Signal::sinusoid(0.0, 0.02, 0.4 * hz, kPi / 2.0);
  return s;
}

struct LoopResult {
  double rms_m = 0.0;    // RMS of |p - p_d| from rms_from_s (default: the second half)
  double final_m = 0.0;  // |p - p_d| at the end
  AdpWeights weights = AdpWeights::Zero();
};

enum class Method { kAdpDob, kFeedbackLinearisation };

// One robot pinned to the trajectory. ADP: the reference is the agent's virtual double
// integrator (seed 000 eq. 30) driven by u = a_d - kp (p_r - p_d) - kv (v_r - v_d), kp = 1,
// kv = 2, started at the desired state and integrated exactly per step. FL: the same law on the
// robot's measured point (how the consensus layer drives command trackers).
LoopResult run_loop(Method method, const Trajectory& traj, const SlipSignals& signals,
                    const AdpDobParams& params, const Pose2& start, double duration_s,
                    double rms_from_s = -1.0) {
  const double dt = 0.01;
  if (rms_from_s < 0.0) rms_from_s = duration_s / 2.0;
  const double kp = 1.0;
  const double kv = 2.0;
  const SlipWmrParams model;
  const SlipWmrPlant plant(model, signals);
  const AdpDobTracker adp(model, params);
  AdpDobState adp_state = adp.initial();
  const SlipWmrFlTracker fl(model);
  ControllerState fl_state;  // stateless
  PlantState x = plant.initial_state(start);
  const TrajectorySample s0 = traj.sample(0.0);
  Vec2 p_r = s0.p;
  Vec2 v_r = s0.v;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  const int rms_from = static_cast<int>(std::lround(rms_from_s / dt));
  double sum_sq = 0.0;
  int count = 0;
  LoopResult result;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    const TrajectorySample s = traj.sample(t);
    const PlantOutput out = plant.output(t, x);
    const double e = (out.position - s.p).norm();
    if (k >= rms_from) {
      sum_sq += e * e;
      ++count;
    }
    result.final_m = e;
    if (k == steps) break;
    TrackerInput in;
    in.t_s = t;
    in.dt_s = dt;
    in.x = &x;
    in.output = out;
    PlantInput tau;
    const Vec2 u_ref = s.a - kp * (p_r - s.p) - kv * (v_r - s.v);
    if (method == Method::kAdpDob) {
      in.command = u_ref;
      in.reference = {p_r, v_r, u_ref};
      tau = adp.step(in, adp_state);
    } else {
      in.command = s.a - kp * (out.position - s.p) - kv * (out.velocity - s.v);
      tau = fl.compute(in, fl_state);
    }
    x = rk4_step(plant, t, x, tau, dt, 2);
    p_r += v_r * dt + 0.5 * u_ref * dt * dt;
    v_r += u_ref * dt;
  }
  result.rms_m = std::sqrt(sum_sq / count);
  result.weights = adp_state.weights;
  return result;
}

AdpDobParams with_observer_gain(double l) {
  AdpDobParams p;
  p.observer_gain_1ps = l;
  return p;
}

// Seed 000 circle x = 3 sin(pi t/6), y = 3 cos(pi t/6) (1.57 m/s); the robot starts 0.28 m off.
const CircleTrajectory kSeedCircle(Vec2::Zero(), 3.0, -kPi / 6.0, kPi / 2.0);
const Pose2 kCircleStart{0.2, 2.8, 0.0};
// Seed 000 curve x = -t, y = sin(0.5 t) + 0.5 t + 1: starts at (0, 1) heading 3 pi/4.
const Pose2 kCurveStart{0.2, 0.8, 2.0};

// ---------------------------------------------------------------------------------------------
// Observer (50)-(51)

TEST(Seed000AdpObserver, ConstantDisturbanceErrorDecaysAsExpMinusLt) {
  // E = 0 and u_new held over each step: the sampled observer is exact there, so
  // |d - dhat(t)| = |d| exp(-l t) at the samples up to rounding (checked while l t <= 10).
  const Vec2 d(0.7, -0.4);
  const double dt = 0.01;
  for (double l : {3.0, 30.0, 100.0}) {
    const std::vector<double> err = observer_errors(l, dt, 100, Mat2::Zero(), d, 1);
    EXPECT_NEAR(err[0], d.norm(), 1e-12);  // dhat(0) = 0
    for (int k : {1, 3, 10, 30, 100}) {
      if (l * k * dt > 10.0) continue;
      const double expected = d.norm() * std::exp(-l * k * dt);
      // measured |ratio - 1| <= 2.8e-11 (l = 100, t = 0.1 s, where exp(-l t) = 4.5e-5)
      EXPECT_NEAR(err[k] / expected, 1.0, 1e-8) << "l = " << l << ", t = " << k * dt;
    }
  }
}

TEST(Seed000AdpObserver, DecayWithDriftWithinDiscretisationError) {
  // E != 0 (entries 0.5 and 0.3 1/s, the slip model's E at a yaw rate of a few rad/s): f2(x) is
  // only approximately linear over a step, so the decay is exp(-l t) up to O(dt^2) terms.
  Mat2 e;
  e << 0.0, 0.5, -0.3, 0.0;
  const Vec2 d(0.7, -0.4);
  const double l = 30.0;
  const double dt = 0.01;
  const std::vector<double> err = observer_errors(l, dt, 30, e, d, 10);
  for (int k : {5, 10, 20}) {
    const double expected = d.norm() * std::exp(-l * k * dt);
    // measured ratio - 1: 3.5e-6 (t = 0.05 s), 2.2e-5 (0.1 s), 4.7e-4 (0.2 s)
    EXPECT_NEAR(err[k] / expected, 1.0, 2e-3) << "t = " << k * dt;
  }
}

// ---------------------------------------------------------------------------------------------
// Critic (52)-(62) against the ARE

TEST(Seed000AdpCritic, IndependentAreMatchesDerivations) {
  // The derivations' scipy values (section 3): lambda = 1 p11 = 0.476489, p12 = 0.216845,
  // p22 = 1.197368; lambda = 2 p11 = 0.248372, p12 = 0.080701, p22 = 1.077684.
  const Mat4 p1 = are_solution(1.0, Eigen::Vector4d::Ones(), Vec2::Ones());
  const Mat4 p2 = are_solution(2.0, Eigen::Vector4d::Ones(), Vec2::Ones());
  EXPECT_NEAR(p1(0, 0), 0.476489, 1e-6);
  EXPECT_NEAR(p1(0, 2), 0.216845, 1e-6);
  EXPECT_NEAR(p1(2, 2), 1.197368, 1e-6);
  EXPECT_NEAR(p1(1, 3), 0.216845, 1e-6);
  EXPECT_NEAR(p1(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(p2(0, 0), 0.248372, 1e-6);
  EXPECT_NEAR(p2(0, 2), 0.080701, 1e-6);
  EXPECT_NEAR(p2(2, 2), 1.077684, 1e-6);
  EXPECT_LT((weights_of(p1) - adp_are_weights_lambda1()).norm(), 1e-5);
}

TEST(Seed000AdpCritic, LearnsAreWeightsOnLinearErrorSystem) {
  for (double lambda : {1.0, 2.0}) {
    AdpDobParams params;
    params.lambda_1ps = lambda;
    params.initial_weights = AdpWeights::Zero();
    params.probe_amplitude_mps2 = 1.0;
    params.probe_end_s = 350.0;
    AdpWeights w;
    ASSERT_TRUE(learn_on_linear_system(params, 400.0, w));
    const AdpWeights w_star = weights_of(are_solution(lambda, params.q_weights, params.r_weights));
    const double rel = (w - w_star).norm() / w_star.norm();
    // measured: 8.6e-7 (lambda = 1), 9.3e-4 (lambda = 2); derivations (RK4 on W): 9.2e-7, 9.6e-4
    EXPECT_LT(rel, 0.02) << "lambda = " << lambda;
  }
  // The Euler step of the weights is also fine at the formation's control period, 10 ms.
  AdpDobParams params;
  params.initial_weights = AdpWeights::Zero();
  params.probe_amplitude_mps2 = 1.0;
  params.probe_end_s = 350.0;
  AdpWeights w;
  ASSERT_TRUE(learn_on_linear_system(params, 400.0, w, 0.01));
  const AdpWeights w_star = adp_are_weights_lambda1();
  EXPECT_LT((w - w_star).norm() / w_star.norm(), 0.02);  // measured 8.3e-7
}

TEST(Seed000AdpCritic, NoLearningWithoutProbingOrStabilisingTerm) {
  // Derivations section 3: without probing the regressor is not persistently exciting (relative
  // error 1.1 there), and with alpha2 = 0 from W = 0 the lambda = 1 loop diverges.
  AdpDobParams no_probe;
  no_probe.initial_weights = AdpWeights::Zero();
  AdpWeights w;
  ASSERT_TRUE(learn_on_linear_system(no_probe, 100.0, w));
  const AdpWeights w_star = adp_are_weights_lambda1();
  EXPECT_GT((w - w_star).norm() / w_star.norm(), 0.3);  // measured 1.1
  AdpDobParams no_stabiliser;
  no_stabiliser.alpha2 = 0.0;
  no_stabiliser.initial_weights = AdpWeights::Zero();
  no_stabiliser.probe_amplitude_mps2 = 1.0;
  no_stabiliser.probe_end_s = 350.0;
  EXPECT_FALSE(learn_on_linear_system(no_stabiliser, 200.0, w));
}

// ---------------------------------------------------------------------------------------------
// Error system (47) and torque (46) against the plant

TEST(Seed000AdpErrorSystem, MatchesPlantWithoutSlip) {
  // Without slip d = xi2 - E xi1 = S' v + lambda (S v - v_r) + E v_r (derivations section 3):
  // x2' from a finite difference of the plant must equal E x2 - lambda E x1 + u_new + d.
  SlipWmrParams model;
  model.m_W_kg = 0.8;
  model.I_G_kgm2 = 0.7;
  const SlipWmrPlant plant(model, SlipSignals{});
  const double lambda = 1.5;
  PlantState x0(5);
  x0 << 0.3, -0.2, 0.7, 12.0, 5.0;
  const Vec2 p_r0(0.1, 0.1), v_r0(0.4, -0.2), u_i(0.3, 0.5), u_new(-0.2, 0.6);
  const Vec2 tau = adp_torque(model, x0(2), u_new, u_i);
  PlantInput u(2);
  u << tau(0), tau(1);
  auto x2_at = [&](double t, const PlantState& x) {
    const PlantOutput out = plant.output(t, x);
    const Vec2 p_r = p_r0 + v_r0 * t + 0.5 * u_i * t * t;
    const Vec2 v_r = v_r0 + u_i * t;
    return Vec2(adp_error_state(lambda, out.position, out.velocity, p_r, v_r).tail<2>());
  };
  const double h = 1e-4;
  const PlantState x1 = rk4_step(plant, 0.0, x0, u, h, 1);
  const PlantState x2 = rk4_step(plant, h, x1, u, h, 1);
  const Vec2 x2_rate =
      (-3.0 * x2_at(0.0, x0) + 4.0 * x2_at(h, x1) - x2_at(2.0 * h, x2)) / (2.0 * h);

  const double r = model.r_m, a = model.a_m, b = model.b_m;
  const double omega = r * (x0(3) - x0(4)) / (2.0 * b);
  Mat2 p1;
  p1 << r / 2.0, r / 2.0, a * r / (2.0 * b), -a * r / (2.0 * b);
  const Mat2 rot = rotation(x0(2));
  const Vec2 v(x0(3), x0(4));
  // E in the closed form of the derivations, independent of adp_drift_matrix's -S M^-1 B S^-1
  const double m_a = model.m_G_kg + 2.0 * model.m_W_kg + 2.0 * model.I_W_kgm2 / (r * r);
  const double i_a = model.I_G_kgm2 + 2.0 * model.I_D_kgm2 + model.m_G_kg * a * a +
                     2.0 * b * b * (model.m_W_kg + model.I_W_kgm2 / (r * r));
  Mat2 core;
  core << 0.0, model.m_G_kg * omega / m_a, -model.m_G_kg * a * a * omega / i_a, 0.0;
  const Mat2 e = rot * core * rot.transpose();
  EXPECT_LT((adp_drift_matrix(model, x0(2), omega) - e).norm(), 1e-12 * e.norm());

  const PlantOutput out0 = plant.output(0.0, x0);
  const AdpErrorState xs = adp_error_state(lambda, out0.position, out0.velocity, p_r0, v_r0);
  const Vec2 d = omega * rot * quarter_turn() * p1 * v + lambda * (rot * p1 * v - v_r0) + e * v_r0;
  const Vec2 predicted = adp_drift(lambda, e, xs).tail<2>() + u_new + d;
  EXPECT_LT((x2_rate - predicted).norm(), 1e-6);  // measured 2.2e-7 (finite-difference error)
  EXPECT_GT(predicted.norm(), 0.5);               // |x2'| = 1.87 m/s^2
}

// ---------------------------------------------------------------------------------------------
// Closed loop, one robot, against the traditional method

TEST(Seed000AdpClosedLoop, BeatsFeedbackLinearisationUnderSlipOnCircle) {
  // Derivations section 3 (continuous RK4 at 1 ms): 9.2 mm (l = 30), 2.8 mm (l = 100), 0.52 m
  // without the DOB. Here dt = 0.01 s, critic from the ARE weights, RMS over 20-40 s.
  const SlipSignals slip = derivations_slip();
  const LoopResult adp30 =
      run_loop(Method::kAdpDob, kSeedCircle, slip, with_observer_gain(30.0), kCircleStart, 40.0);
  const LoopResult adp100 =
      run_loop(Method::kAdpDob, kSeedCircle, slip, with_observer_gain(100.0), kCircleStart, 40.0);
  const LoopResult no_dob =
      run_loop(Method::kAdpDob, kSeedCircle, slip, with_observer_gain(0.0), kCircleStart, 40.0);
  const LoopResult fl = run_loop(Method::kFeedbackLinearisation, kSeedCircle, slip, AdpDobParams{},
                                 kCircleStart, 40.0);
  EXPECT_LT(adp30.rms_m, 0.015);               // measured 8.71 mm
  EXPECT_LT(adp100.rms_m, 0.005);              // measured 2.63 mm
  EXPECT_GT(adp30.rms_m / adp100.rms_m, 2.0);  // ~1/l: measured 3.3
  EXPECT_GT(no_dob.rms_m, 0.3);                // measured 0.508 m
  EXPECT_GT(fl.rms_m, 0.04);                   // measured 58.1 mm
  EXPECT_LT(3.0 * adp30.rms_m, fl.rms_m);      // measured ratio 6.7
}

TEST(Seed000AdpClosedLoop, BeatsFeedbackLinearisationUnderSlipOnCurve) {
  // The seed's comparison path (section 5B), single robot.
  const SeedCurveTrajectory curve;
  const SlipSignals slip = derivations_slip();
  const LoopResult adp = run_loop(Method::kAdpDob, curve, slip, AdpDobParams{}, kCurveStart, 40.0);
  const LoopResult fl =
      run_loop(Method::kFeedbackLinearisation, curve, slip, AdpDobParams{}, kCurveStart, 40.0);
  EXPECT_LT(adp.rms_m, 0.005);           // measured 1.55 mm (RMS over 20-40 s)
  EXPECT_GT(fl.rms_m, 0.02);             // measured 42.4 mm
  EXPECT_LT(5.0 * adp.rms_m, fl.rms_m);  // measured ratio 27
}

TEST(Seed000AdpClosedLoop, BothConvergeWithoutDisturbance) {
  const SlipSignals none;
  const LoopResult adp =
      run_loop(Method::kAdpDob, kSeedCircle, none, AdpDobParams{}, kCircleStart, 40.0);
  const LoopResult fl = run_loop(Method::kFeedbackLinearisation, kSeedCircle, none, AdpDobParams{},
                                 kCircleStart, 40.0);
  EXPECT_LT(fl.final_m, 1e-6);  // exact linearisation of the slip-free plant: measured 1.6e-13
  // The DOB also has to estimate the known part of d (S' v, rotating at the circle's rate): a
  // first-order lag floor ~ |d'| / l. Measured 9.0 mm at l = 30.
  EXPECT_LT(adp.final_m, 0.015);
  // On the straight seed line d settles to a constant and the ADP error goes to zero.
  const LineTrajectory line(Vec2(3.0, -2.0), Vec2(0.75, 0.5));
  const LoopResult adp_line =
      run_loop(Method::kAdpDob, line, none, AdpDobParams{}, Pose2{3.2, -2.1, 0.6}, 40.0);
  EXPECT_LT(adp_line.final_m, 1e-6);  // measured 1.7e-13
}

TEST(Seed000AdpClosedLoop, LearnsFromZeroWeightsWhileTracking) {
  // Online learning from W = 0 on the slip robot (probing amplitude 1 m/s^2 for t < 100 s):
  // the loop stays bounded and tracks once probing ends. The weights do not reach the ARE
  // weights of the E = 0 system (the plant's E, slip and DOB lag perturb the regression).
  AdpDobParams p;
  p.initial_weights = AdpWeights::Zero();
  p.probe_amplitude_mps2 = 1.0;
  p.probe_end_s = 100.0;
  const LoopResult r =
      run_loop(Method::kAdpDob, kSeedCircle, derivations_slip(), p, kCircleStart, 200.0, 120.0);
  EXPECT_LT(r.rms_m, 0.02);    // RMS over 120-200 s, measured 9.0 mm
  EXPECT_LT(r.final_m, 0.02);  // measured 10.0 mm
  const AdpWeights w_star = adp_are_weights_lambda1();
  const double rel = (r.weights - w_star).norm() / w_star.norm();
  EXPECT_LT(rel, 0.6);   // measured 0.25
  EXPECT_GT(rel, 0.05);  // not the ARE weights
}

// ---------------------------------------------------------------------------------------------
// Catalogue

TEST(Seed000AdpCatalog, AddsTheAdpDobTracker) {
  Catalog catalog;
  add_seed000_kinds(catalog);
  ASSERT_EQ(catalog.trackers.size(), 1u);
  EXPECT_TRUE(catalog.plants.empty());
  EXPECT_TRUE(catalog.trajectories.empty());
  const TrackerKind& k = catalog.trackers[0];
  EXPECT_EQ(k.name, "adp_dob");
  ASSERT_EQ(k.plants.size(), 1u);
  EXPECT_EQ(k.plants[0], "slip_wmr");

  Params params = k.defaults;
  params.set("observer_gain_1ps", {60.0});
  SlipWmrParams model;
  model.m_G_kg = 12.0;
  const SlipWmrPlant plant(model, derivations_slip());
  const std::unique_ptr<Tracker> tracker = k.make({params, Params(), plant, 0.01});
  ASSERT_TRUE(tracker);
  EXPECT_STREQ(tracker->type_name(), "adp_dob");
  EXPECT_TRUE(tracker->follows_reference());
  ControllerState state = tracker->initial_state();
  EXPECT_LT((state.get<AdpDobState>().weights - adp_are_weights_lambda1()).norm(),
            1e-12);  // the default W(0)

  // The factory's torque uses the plant's nominal model (m_G = 12 kg): compare with (46).
  PlantState x = plant.initial_state({0.0, 0.0, 0.4});
  TrackerInput in;
  in.x = &x;
  in.output = plant.output(0.0, x);
  in.reference = {Vec2(-0.1, 0.05), Vec2::Zero(), Vec2(0.2, -0.1)};
  const PlantInput tau = tracker->compute(in, state);
  AdpDobParams defaults;
  const AdpErrorState xe =
      adp_error_state(1.0, in.output.position, in.output.velocity, in.reference.p, in.reference.v);
  const Vec2 expected =
      adp_torque(model, 0.4, adp_policy(defaults, adp_are_weights_lambda1(), xe), in.reference.a);
  EXPECT_LT((Vec2(tau(0), tau(1)) - expected).norm(), 1e-12);

  const DynamicWmrPlant other(DynamicWmrParams{});
  EXPECT_THROW(k.make({params, Params(), other, 0.01}), std::invalid_argument);
}

}  // namespace
}  // namespace formation
