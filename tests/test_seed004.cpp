// Seed 004: Pioneer model (1)-(3), FL + SMC (14), FL + SMC + FLNN (21)-(37).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "core/catalog.hpp"
#include "core/random.hpp"
#include "core/seeds/seed004_pioneer.hpp"
#include "core/trajectory.hpp"

namespace formation {
namespace {

constexpr double kTh5Table = -0.003818;

PlantInput input_of(const Vec2& u) {
  PlantInput in(2);
  in << u(0), u(1);
  return in;
}

// A state with bounded random entries, drawn from core/random.hpp.
PlantState random_state(std::uint64_t index) {
  const double ranges[5] = {3.0, 3.0, kPi, 1.0, 2.0};
  PlantState x(5);
  for (int i = 0; i < 5; ++i) x(i) = ranges[i] * (2.0 * random_uniform(4, i, index) - 1.0);
  return x;
}

Vec2 random_vec2(std::uint64_t stream, std::uint64_t index, double scale) {
  return scale * Vec2(random_normal(4, stream, 2 * index), random_normal(4, stream, 2 * index + 1));
}

PioneerParams no_payload(const PioneerModel& model) {
  PioneerParams p;
  p.model = model;
  p.payload_theta_scale = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  return p;
}

// y'' = d/dt (velocity of h) by a central difference along the flow x' = f(x, u): independent of
// the Lie-derivative formulas (error O(h^2)).
Vec2 flow_acceleration(const PioneerPlant& plant, const PlantState& x, const Vec2& u, double h) {
  const PlantState xd = plant.derivative(0.0, x, input_of(u));
  const PlantState xp = x + h * xd;
  const PlantState xm = x - h * xd;
  return (plant.output(0.0, xp).velocity - plant.output(0.0, xm).velocity) / (2.0 * h);
}

// ---------------------------------------------------------------------------------------------
// Closed loop on the hexagon, the reference produced by the agent's double-integrator filter
// (p_r' = v_r, v_r' = a_d - kp (p_r - p_d) - kv (v_r - v_d), kp = 1, kv = 2, exact ZOH update),
// starting at the desired state: it rounds the hexagon's corners so y_ref'' stays bounded.

struct LoopResult {
  double mse_before_on = 0.0;  // mean |e|^2 over [0, on) (m^2)
  double mse_after_on = 0.0;   // over [on, T)
  double mse_late = 0.0;       // over the second half of [on, T)
  double max_w_norm = 0.0;     // Frobenius norms of the FLNN weights, max over the run
  double max_W_norm = 0.0;
  double max_w_norm_early = 0.0;  // over [on, late) and [late, T), late = middle of [on, T)
  double max_W_norm_early = 0.0;
  double max_w_norm_late = 0.0;
  double max_W_norm_late = 0.0;
  PlantState x_end;
  std::vector<Vec2> path;  // output position every step
};

struct LoopSetup {
  double dt_s = 0.01;
  double duration_s = 150.0;
  double on_s = 75.0;  // window split (and the FLNN's switch-on time)
  Pose2 initial{0.0, 0.0, 0.0};
  double radius_m = 2.0;
  double speed_mps = 0.2;
};

LoopResult run_hexagon(const PioneerPlant& plant, const Tracker& tracker, const LoopSetup& setup,
                       bool nn = false) {
  ControllerState state = tracker.initial_state();
  const auto hexagon = make_hexagon_trajectory(Vec2::Zero(), setup.radius_m, setup.speed_mps);
  const TrajectorySample start = hexagon->sample(0.0);
  Vec2 p_r = start.p;
  Vec2 v_r = start.v;
  PlantState x = plant.initial_state(setup.initial);
  const int steps = static_cast<int>(std::lround(setup.duration_s / setup.dt_s));
  const double late_s = setup.on_s + 0.5 * (setup.duration_s - setup.on_s);
  LoopResult r;
  double sum_before = 0.0, sum_after = 0.0, sum_late = 0.0;
  int n_before = 0, n_after = 0, n_late = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * setup.dt_s;
    const TrajectorySample d = hexagon->sample(t);
    const Vec2 u_r = d.a - 1.0 * (p_r - d.p) - 2.0 * (v_r - d.v);
    TrackerInput in;
    in.t_s = t;
    in.dt_s = setup.dt_s;
    in.x = &x;
    in.output = plant.output(t, x);
    in.reference = TrackingReference{p_r, v_r, u_r};
    const PlantInput u = tracker.compute(in, state);

    const double e2 = (in.output.position - p_r).squaredNorm();
    r.path.push_back(in.output.position);
    if (t < setup.on_s) {
      sum_before += e2;
      ++n_before;
    } else {
      sum_after += e2;
      ++n_after;
    }
    if (t >= late_s) {
      sum_late += e2;
      ++n_late;
    }
    if (nn) {
      const FlnnWeights& weights = state.get<FlSmcNnState>().weights;
      const double wn = weights.w.norm();
      const double Wn = weights.W.norm();
      r.max_w_norm = std::max(r.max_w_norm, wn);
      r.max_W_norm = std::max(r.max_W_norm, Wn);
      if (t >= late_s) {
        r.max_w_norm_late = std::max(r.max_w_norm_late, wn);
        r.max_W_norm_late = std::max(r.max_W_norm_late, Wn);
      } else if (t >= setup.on_s) {
        r.max_w_norm_early = std::max(r.max_w_norm_early, wn);
        r.max_W_norm_early = std::max(r.max_W_norm_early, Wn);
      }
    }
    x = rk4_step(plant, t, x, u, setup.dt_s, 1);
    p_r += v_r * setup.dt_s + 0.5 * u_r * setup.dt_s * setup.dt_s;
    v_r += u_r * setup.dt_s;
  }
  r.mse_before_on = n_before > 0 ? sum_before / n_before : 0.0;
  r.mse_after_on = n_after > 0 ? sum_after / n_after : 0.0;
  r.mse_late = n_late > 0 ? sum_late / n_late : 0.0;
  r.x_end = x;
  return r;
}

// max |h_a - h_b| (m) over the steps from `from` on
double max_path_difference(const LoopResult& a, const LoopResult& b, std::size_t from = 0) {
  double d = 0.0;
  for (std::size_t k = from; k < a.path.size(); ++k)
    d = std::max(d, (a.path[k] - b.path[k]).norm());
  return d;
}

// ---------------------------------------------------------------------------------------------
// Model and Lie derivatives

TEST(Seed004Model, LieDerivativesAndDecouplingMatrixMatchFiniteDifferences) {
  const PioneerModel model;
  const PioneerPlant plant(no_payload(model));
  double worst_lf2h = 0.0, worst_b = 0.0, worst_det = 0.0;
  for (std::uint64_t k = 0; k < 50; ++k) {
    const PlantState x = random_state(k);
    const Vec2 u = random_vec2(7, k, 1.0);
    const PioneerLieTerms terms = pioneer_lie_terms(model, x);
    const double h = 1e-5;
    // L_f^2 h = y''(u = 0); B e_j = y''(e_j) - y''(0) (y'' is affine in u).
    const Vec2 a0 = flow_acceleration(plant, x, Vec2::Zero(), h);
    worst_lf2h = std::max(worst_lf2h, (a0 - terms.lf2h).norm());
    Mat2 b_fd;
    b_fd.col(0) = flow_acceleration(plant, x, Vec2(1.0, 0.0), h) - a0;
    b_fd.col(1) = flow_acceleration(plant, x, Vec2(0.0, 1.0), h) - a0;
    worst_b = std::max(worst_b, (b_fd - terms.b).norm());
    worst_lf2h = std::max(worst_lf2h,
                          (flow_acceleration(plant, x, u, h) - (terms.lf2h + terms.b * u)).norm());
    const double det_expected = model.a_m / (model.theta[0] * model.theta[1]);
    worst_det = std::max(worst_det, std::abs(terms.b.determinant() - det_expected));
  }
  EXPECT_LT(worst_lf2h, 1e-7);  // measured 1.7e-9 m/s^2 (finite-difference error)
  EXPECT_LT(worst_b, 1e-7);     // measured 6.7e-10
  EXPECT_LT(worst_det, 1e-12);  // measured 4.4e-16
}

TEST(Seed004Model, PrintedLf2h2WouldBeWrong) {
  // The seed's L_f^2 h2 (x5 (x4 sin + a x5 cos) and "+th5/th2 x5 x3") against the flow.
  const PioneerModel model;
  const PioneerPlant plant(no_payload(model));
  const auto& th = model.theta;
  const double a = model.a_m;
  double worst_printed = 0.0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const PlantState x = random_state(k);
    const double c = std::cos(x(2)), s = std::sin(x(2));
    const double printed = x(4) * (x(3) * s + x(4) * a * c) +
                           (th[2] / th[0] * x(4) * x(4) - th[3] / th[0] * x(3)) * s +
                           (th[4] / th[1] * x(4) * x(2) - th[5] / th[1] * x(4)) * a * c;
    const double fd = flow_acceleration(plant, x, Vec2::Zero(), 1e-5)(1);
    worst_printed = std::max(worst_printed, std::abs(printed - fd));
  }
  EXPECT_GT(worst_printed, 0.1);  // measured 2.3 m/s^2: the printed form is wrong
}

TEST(Seed004Model, PayloadScalesThetaFromItsTime) {
  PioneerParams p;  // defaults: Table 1, payload [1.5, 1.5, 1.5, 1.2, 1.5, 1.2]
  p.payload_at_s = 10.0;
  const PioneerPlant plant(p);
  const PlantState x = random_state(3);
  const Vec2 u(0.3, -0.2);
  const PlantState before = plant.derivative(9.99, x, input_of(u));
  const PlantState after = plant.derivative(10.0, x, input_of(u));
  PioneerModel heavy = p.model;
  for (int i = 0; i < 6; ++i) heavy.theta[i] *= p.payload_theta_scale[i];
  EXPECT_LT((before - pioneer_derivative(p.model, x, u)).norm(), 1e-15);
  EXPECT_LT((after - pioneer_derivative(heavy, x, u)).norm(), 1e-15);
  EXPECT_GT((after - before).norm(), 1e-2);
  // the kinematics do not change with the payload
  EXPECT_LT((after.head<3>() - before.head<3>()).norm(), 1e-15);
  // initial state: h at the pose, at rest; output = h, its velocity, heading
  const PlantState x0 = plant.initial_state(Pose2{1.0, -2.0, 0.5});
  EXPECT_DOUBLE_EQ(x0(0), 1.0);
  EXPECT_DOUBLE_EQ(x0(1), -2.0);
  EXPECT_DOUBLE_EQ(x0(2), 0.5);
  EXPECT_EQ(x0(3), 0.0);
  EXPECT_EQ(x0(4), 0.0);
  const PlantOutput out = plant.output(0.0, x);
  EXPECT_LT((out.velocity - after.head<2>()).norm(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// SMC closed loop with the exact model

// sigma' along the flow and the moving reference, by central difference.
Vec2 flow_sigma_rate(const PioneerPlant& plant, const SmcGains& gains, const PlantState& x,
                     const Vec2& u, const TrackingReference& ref, double h) {
  const PlantState xd = plant.derivative(0.0, x, input_of(u));
  auto sigma_at = [&](double dt) {
    TrackingReference r;
    r.p = ref.p + dt * ref.v + 0.5 * dt * dt * ref.a;
    r.v = ref.v + dt * ref.a;
    r.a = ref.a;
    return sliding_error(plant.params().model, gains, x + dt * xd, r).sigma;
  };
  return (sigma_at(h) - sigma_at(-h)) / (2.0 * h);
}

TEST(Seed004Smc, ExactModelGivesSigmaDynamics) {
  const PioneerModel model;
  const PioneerPlant plant(no_payload(model));
  SmcGains gains;
  gains.kappa = Vec2(2.0, 3.0);
  gains.gamma = Vec2(1.0, 0.5);
  gains.kappa_sigma = Vec2(0.02, 0.05);
  const FlSmcTracker tracker(model, gains);
  ControllerState state = tracker.initial_state();
  double worst = 0.0, smallest_rate = 1e300;
  for (std::uint64_t k = 0; k < 50; ++k) {
    const PlantState x = random_state(100 + k);
    TrackerInput in;
    in.x = &x;
    in.output = plant.output(0.0, x);
    in.reference = {random_vec2(8, k, 1.0), random_vec2(9, k, 0.3), random_vec2(10, k, 0.2)};
    const PlantInput u = tracker.compute(in, state);
    const SlidingError err = sliding_error(model, gains, x, in.reference);
    const Vec2 sign(err.sigma(0) > 0 ? 1.0 : -1.0, err.sigma(1) > 0 ? 1.0 : -1.0);
    const Vec2 expected =
        -gains.kappa.cwiseProduct(err.sigma) - gains.kappa_sigma.cwiseProduct(sign);
    const Vec2 measured = flow_sigma_rate(plant, gains, x, Vec2(u(0), u(1)), in.reference, 1e-5);
    worst = std::max(worst, (measured - expected).norm());
    smallest_rate = std::min(smallest_rate, expected.norm());
  }
  EXPECT_LT(worst, 1e-7);          // measured 1.5e-9 m/s^2
  EXPECT_GT(smallest_rate, 1e-2);  // measured 0.37: the samples are not trivial
}

TEST(Seed004Smc, FlnnEstimateEntersSigmaDynamics) {
  // eq. (27) with Delta = 0: sigma' = -kappa sigma - nu_hat - kappa_sigma sign(sigma).
  const PioneerModel model;
  const PioneerPlant plant(no_payload(model));
  const SmcGains gains;
  FlnnParams nn;
  nn.on_s = 0.0;
  nn.w_init_std = 1.0;  // large enough that nu_hat is not negligible
  const FlSmcNnTracker tracker(model, gains, nn);
  FlSmcNnState state = tracker.initial();
  double worst = 0.0, largest_nu = 0.0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const PlantState x = random_state(200 + k);
    TrackerInput in;
    in.t_s = 0.01 * k;
    in.x = &x;
    in.output = plant.output(0.0, x);
    in.reference = {random_vec2(8, k, 1.0), random_vec2(9, k, 0.3), random_vec2(10, k, 0.2)};
    const PlantInput u = tracker.step(in, state);
    const Vec2 nu = state.nu_hat;
    const SlidingError err = sliding_error(model, gains, x, in.reference);
    const Vec2 sign(err.sigma(0) > 0 ? 1.0 : -1.0, err.sigma(1) > 0 ? 1.0 : -1.0);
    const Vec2 expected =
        -gains.kappa.cwiseProduct(err.sigma) - nu - gains.kappa_sigma.cwiseProduct(sign);
    const Vec2 measured = flow_sigma_rate(plant, gains, x, Vec2(u(0), u(1)), in.reference, 1e-5);
    worst = std::max(worst, (measured - expected).norm());
    largest_nu = std::max(largest_nu, nu.norm());
  }
  EXPECT_LT(worst, 1e-7);      // measured 1.0e-9 m/s^2
  EXPECT_GT(largest_nu, 0.1);  // measured 4.6 m/s^2
}

// ---------------------------------------------------------------------------------------------
// FLNN tuning laws

TEST(Seed004Flnn, TuningLawsCancelFirstOrderWeightErrors) {
  // Derivations section 7: with w~ = w - w^, W~ = W - W^, the terms of L' linear in the weight
  // errors, sigma^T [w~^T (phi^ - phi^' W^T xbar) + w^^T phi^' W~^T xbar], are cancelled by
  // -tr(w~^T Gamma^-1 w^') - tr(W~^T H^-1 W^'), leaving eta |sigma| (tr(w~^T w^) + tr(W~^T W^)).
  FlnnParams params;
  params.gamma_w = 3.0;
  params.h_gain = 1.5;
  params.eta = 0.05;
  double worst = 0.0, scale = 0.0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    FlnnParams draw = params;
    draw.seed = 50 + k;
    draw.w_init_std = 1.0;
    draw.W_init_std = 0.3;
    const FlnnWeights est = flnn_initial_weights(draw);
    draw.seed = 500 + k;
    const FlnnWeights ideal = flnn_initial_weights(draw);
    FlnnInput xbar;
    for (int i = 0; i < kFlnnInputs; ++i) xbar(i) = random_normal(11, k, i);
    const Vec2 sigma = random_vec2(12, k, 1.0);
    const FlnnWeights next = flnn_step(est, params, xbar, sigma, 1.0);
    const FlnnOutWeights w_dot = next.w - est.w;
    const FlnnInWeights W_dot = next.W - est.W;
    const Eigen::VectorXd z = est.W.transpose() * xbar;
    const Eigen::VectorXd phi = z.array().tanh().matrix();
    const Eigen::MatrixXd dphi = (1.0 - phi.array().square()).matrix().asDiagonal();
    const Eigen::MatrixXd wt = ideal.w - est.w;
    const Eigen::MatrixXd Wt = ideal.W - est.W;
    const double linear =
        sigma.dot(wt.transpose() * (phi - dphi * z)) +
        sigma.dot(Eigen::MatrixXd(est.w.transpose()) * dphi * Wt.transpose() * xbar);
    const double tuning = -(wt.transpose() * w_dot).trace() / params.gamma_w -
                          (Wt.transpose() * W_dot).trace() / params.h_gain;
    const double robust = params.eta * sigma.norm() *
                          ((wt.transpose() * est.w).trace() + (Wt.transpose() * est.W).trace());
    worst = std::max(worst, std::abs(linear + tuning - robust));
    scale = std::max(scale, std::abs(linear));
  }
  EXPECT_LT(worst, 1e-12 * std::max(1.0, scale));  // measured 2.7e-15
  EXPECT_GT(scale, 0.1);                           // measured 9.9
}

TEST(Seed004Flnn, InitialWeightsAreSeeded) {
  FlnnParams p;
  const FlnnWeights a = flnn_initial_weights(p);
  const FlnnWeights b = flnn_initial_weights(p);
  p.seed = 2;
  const FlnnWeights c = flnn_initial_weights(p);
  ASSERT_EQ(a.w.rows(), 5);
  ASSERT_EQ(a.W.cols(), 5);
  EXPECT_EQ((a.w - b.w).norm() + (a.W - b.W).norm(), 0.0);
  EXPECT_GT((a.W - c.W).norm(), 0.1);  // measured 1.15
  // std 0.1 over 60 entries: Frobenius norm near 0.1 sqrt(60) = 0.77; measured 0.845
  EXPECT_NEAR(a.W.norm(), 0.77, 0.3);
}

// ---------------------------------------------------------------------------------------------
// Closed loops on the hexagon (radius 2 m, 0.2 m/s; robot starts at rest at the origin, 2 m
// from the reference)

TEST(Seed004Theta5, SignChangesTrajectoryVeryLittle) {
  // th5 = -0.003818 (seed 004 Table 1) or +0.003818 (public Pioneer simulators). dt = 2 ms as in
  // the derivations' check.
  PioneerModel minus;
  minus.theta[4] = kTh5Table;
  PioneerModel plus = minus;
  plus.theta[4] = -kTh5Table;
  LoopSetup setup;
  setup.dt_s = 0.002;
  FlSmcTracker tr_minus(minus, SmcGains{});
  FlSmcTracker tr_plus(plus, SmcGains{});
  FlSmcTracker tr_mismatch(minus, SmcGains{});  // model -0.003818, robot +0.003818
  const LoopResult r_minus = run_hexagon(PioneerPlant(no_payload(minus)), tr_minus, setup);
  const LoopResult r_plus = run_hexagon(PioneerPlant(no_payload(plus)), tr_plus, setup);
  const LoopResult r_mismatch = run_hexagon(PioneerPlant(no_payload(plus)), tr_mismatch, setup);
  const auto from_20s = static_cast<std::size_t>(std::lround(20.0 / setup.dt_s));
  // Model = robot, either sign: in continuous time h follows the same sigma dynamics whatever
  // theta is; what is left is the sampling effect (measured 3.9e-7 m; 5.0e-5 m at dt = 10 ms).
  EXPECT_LT(max_path_difference(r_minus, r_plus), 1e-5);
  // Robot +, model -: measured 2.24e-4 m over the run (during the 2 m start transient, where
  // |w| is large), 2.24e-5 m from 20 s on (4.1e-5 m at dt = 10 ms).
  EXPECT_LT(max_path_difference(r_minus, r_mismatch), 1e-3);
  EXPECT_LT(max_path_difference(r_minus, r_mismatch, from_20s), 1e-4);
  // the exact model tracks the filtered reference either way: RMS after 75 s measured 6.4e-6 m
  EXPECT_LT(std::sqrt(r_minus.mse_after_on), 1e-4);
  EXPECT_LT(std::sqrt(r_plus.mse_after_on), 1e-4);
}

TEST(Seed004Pioneer3dx, PlantAcceptsAlternativeTheta) {
  Catalog catalog;
  add_seed004_kinds(catalog);
  ASSERT_EQ(catalog.plants.size(), 1u);
  ASSERT_EQ(catalog.trackers.size(), 2u);
  const PlantKind& kind = catalog.plants[0];
  ASSERT_EQ(kind.name, "pioneer");
  Params plant_params = kind.defaults;
  plant_params.set("theta", {kPioneer3dxTheta.begin(), kPioneer3dxTheta.end()});
  plant_params.set("payload_theta_scale", {1.0, 1.0, 1.0, 1.0, 1.0, 1.0});
  const std::unique_ptr<Plant> plant = kind.make(PlantContext{plant_params});
  const auto* pioneer = dynamic_cast<const PioneerPlant*>(plant.get());
  ASSERT_NE(pioneer, nullptr);
  EXPECT_EQ(pioneer->theta_at(100.0)[4], 0.00263);
  EXPECT_EQ(pioneer->theta_at(100.0)[0], 0.2604);

  const TrackerKind& smc_kind = catalog.trackers[0];
  ASSERT_EQ(smc_kind.name, "fl_smc");
  const TrackerContext ctx{smc_kind.defaults, plant_params, *plant, 0.01};
  const std::unique_ptr<Tracker> tracker = smc_kind.make(ctx);
  EXPECT_TRUE(tracker->follows_reference());
  LoopSetup setup;
  setup.duration_s = 60.0;
  setup.on_s = 20.0;
  const LoopResult r = run_hexagon(*pioneer, *tracker, setup);
  EXPECT_LT(std::sqrt(r.mse_after_on), 1e-3);  // exact model: RMS after 20 s measured 2.8e-5 m

  // A non-positive th1 is refused at setup.
  plant_params.set("theta", {0.0, 0.25, 0.0, 1.0, 0.0, 1.0});
  EXPECT_THROW(kind.make(PlantContext{plant_params}), std::invalid_argument);
}

TEST(Seed004Flnn, PayloadMseLowerAfterSwitchOnThanFlSmc) {
  // The paper's claim (section 7.1, Fig. 6, 8): with added payload (whole run), FL + SMC + FLNN
  // switched on at 75 s has a lower mean square error after 75 s than FL + SMC on the same run.
  const PioneerParams params;  // Table 1, payload [1.5, 1.5, 1.5, 1.2, 1.5, 1.2] from t = 0
  const PioneerPlant plant(params);
  const LoopSetup setup;  // dt 10 ms, 150 s, window split at 75 s
  FlSmcTracker smc(params.model, SmcGains{});
  const FlnnParams nn;  // m = 5, Gamma_w = 20, H = 2, eta = 0.01, seed 1, on at 75 s
  FlSmcNnTracker smc_nn(params.model, SmcGains{}, nn);
  const LoopResult r_smc = run_hexagon(plant, smc, setup);
  const LoopResult r_nn = run_hexagon(plant, smc_nn, setup, true);
  // Identical before the switch (MSE over [0, 75 s) 5.93e-2 m^2, the 2 m start included).
  EXPECT_EQ(r_smc.mse_before_on, r_nn.mse_before_on);
  // MSE over [75, 150 s): FL + SMC 2.79e-3 m^2 (RMS 5.3 cm), FL + SMC + FLNN 2.89e-4 m^2
  // (RMS 1.7 cm, switch-on transient included): ratio 0.10.
  EXPECT_GT(r_smc.mse_after_on, 1e-3);
  EXPECT_LT(r_nn.mse_after_on, 0.3 * r_smc.mse_after_on);
  // over [112.5, 150 s): 2.78e-3 against 1.55e-4 m^2, ratio 0.056
  EXPECT_LT(r_nn.mse_late, 0.2 * r_smc.mse_late);
  // max Frobenius norms over the run: |w| 0.317, |W| 0.903 (initially 0.024, 0.845)
  EXPECT_LT(r_nn.max_w_norm, 2.0);
  EXPECT_LT(r_nn.max_W_norm, 3.0);
}

// seed 004 eq. (1)-(2)'s disturbances delta_r, delta_v, delta_omega: each enters its state's rate
// exactly, delta_r also the velocity of h, and absent ones change nothing.
TEST(Seed004Model, DisturbanceTermsEnterTheirRates) {
  const PioneerParams params;
  PioneerDisturbance d;
  d.r1 = Signal::constant(0.01);
  d.r2 = Signal::constant(-0.02);
  d.v = Signal::sinusoid(0.0, 0.05, 0.5, 0.0);
  d.w = Signal::constant(0.03);
  const PioneerPlant plain(params);
  const PioneerPlant disturbed(params, d);
  PlantState x(5);
  x << 0.3, -0.4, 0.6, 0.25, -0.1;
  const PlantInput u = input_of(Vec2(0.2, 0.1));
  const double t = 0.5;  // sin(2 pi 0.5 0.5) = 1: delta_v = 0.05
  const PlantState diff = disturbed.derivative(t, x, u) - plain.derivative(t, x, u);
  EXPECT_NEAR(diff(0), 0.01, 1e-15);
  EXPECT_NEAR(diff(1), -0.02, 1e-15);
  EXPECT_EQ(diff(2), 0.0);
  EXPECT_NEAR(diff(3), 0.05, 1e-15);
  EXPECT_NEAR(diff(4), 0.03, 1e-15);
  const Vec2 dv = disturbed.output(t, x).velocity - plain.output(t, x).velocity;
  EXPECT_NEAR(dv(0), 0.01, 1e-15);
  EXPECT_NEAR(dv(1), -0.02, 1e-15);
  EXPECT_EQ(PioneerPlant(params, PioneerDisturbance{}).derivative(t, x, u),
            plain.derivative(t, x, u));
}

// With the payload and bounded disturbances on v' and w' (0.05 m/s^2 and 0.05 rad/s^2
// sinusoids), the FLNN still lowers the error after it is switched on (the SMC alone leaves the
// disturbance's effect through its boundary layer).
TEST(Seed004Flnn, DisturbedPlantFlnnStillLowersTheError) {
  const PioneerParams params;
  PioneerDisturbance d;
  d.v = Signal::sinusoid(0.0, 0.05, 0.05, 0.0);
  d.w = Signal::sinusoid(0.0, 0.05, 0.08, 1.0);
  const PioneerPlant plant(params, d);
  const LoopSetup setup;
  FlSmcTracker smc(params.model, SmcGains{});
  FlSmcNnTracker smc_nn(params.model, SmcGains{}, FlnnParams{});
  const LoopResult r_smc = run_hexagon(plant, smc, setup);
  const LoopResult r_nn = run_hexagon(plant, smc_nn, setup, true);
  std::printf("disturbed, MSE over [75, 150 s): FL + SMC %.3e, FLNN %.3e m^2 (ratio %.3f)\n",
              r_smc.mse_after_on, r_nn.mse_after_on, r_nn.mse_after_on / r_smc.mse_after_on);
  EXPECT_GT(r_smc.mse_after_on, 3e-3);  // measured 3.38e-3 m^2 (2.79e-3 undisturbed)
  EXPECT_LT(r_nn.mse_after_on, 0.3 * r_smc.mse_after_on);  // measured 5.37e-4 m^2, ratio 0.16
  EXPECT_LT(r_nn.max_W_norm, 3.0);
}

TEST(Seed004Flnn, ClaimHoldsForTenInitialWeightSeeds) {
  const PioneerParams params;
  const PioneerPlant plant(params);
  const LoopSetup setup;
  FlSmcTracker smc(params.model, SmcGains{});
  const double mse_smc = run_hexagon(plant, smc, setup).mse_after_on;  // 2.79e-3 m^2
  double worst_ratio = 0.0, worst_w = 0.0, worst_W = 0.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    FlnnParams nn;
    nn.seed = seed;
    FlSmcNnTracker smc_nn(params.model, SmcGains{}, nn);
    const LoopResult r = run_hexagon(plant, smc_nn, setup, true);
    worst_ratio = std::max(worst_ratio, r.mse_after_on / mse_smc);
    worst_w = std::max(worst_w, r.max_w_norm);
    worst_W = std::max(worst_W, r.max_W_norm);
  }
  // measured: MSE after 75 s 1.26e-4 .. 5.20e-4 m^2, worst ratio 0.19; |w| <= 0.365, |W| <= 0.903
  EXPECT_LT(worst_ratio, 0.4);
  EXPECT_LT(worst_w, 2.0);
  EXPECT_LT(worst_W, 3.0);
}

TEST(Seed004Flnn, WeightsStayBoundedOnALongRun) {
  const PioneerParams params;
  const PioneerPlant plant(params);
  LoopSetup setup;
  setup.duration_s = 1000.0;
  const FlnnParams nn;
  FlSmcNnTracker smc_nn(params.model, SmcGains{}, nn);
  const LoopResult r = run_hexagon(plant, smc_nn, setup, true);
  // measured max |w| 0.355, |W| 0.907 over 1000 s
  EXPECT_LT(r.max_w_norm, 2.0);
  EXPECT_LT(r.max_W_norm, 3.0);
  // no drift: max over [537.5, 1000 s) |w| 0.355, |W| 0.889 against [75, 537.5 s) 0.332, 0.907
  EXPECT_LT(r.max_w_norm_late, 1.2 * r.max_w_norm_early);
  EXPECT_LT(r.max_W_norm_late, 1.2 * r.max_W_norm_early);
  // RMS error over [537.5, 1000 s) 6.0e-3 m (FL + SMC alone: 5.3e-2 m)
  EXPECT_LT(std::sqrt(r.mse_late), 2e-2);
}

}  // namespace
}  // namespace formation
