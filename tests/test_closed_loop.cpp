// Closed-loop tests: every seed 000 scenario converges in `formation sim`'s engine, and the
// point-plant loops match the linear theory of the consensus laws.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

Summary run(const scenario::Scenario& sc) {
  Simulator sim(scenario::make_sim_setup(sc));
  return run_to_end(sim);
}

std::string config(const std::string& name) {
  return std::string(FORMATION_SOURCE_DIR) + "/configs/" + name + ".yaml";
}

struct SeedCase {
  const char* file;
  double final_bound_m;  // final formation and tracking error bound
};

class SeedScenario : public ::testing::TestWithParam<SeedCase> {};

TEST_P(SeedScenario, Converges) {
  const SeedCase c = GetParam();
  const scenario::Scenario sc = scenario::load_scenario(config(c.file));
  const Summary s = run(sc);
  EXPECT_EQ(s.steps, sc.steps());
  EXPECT_GT(s.max_formation_error, 0.5) << "robots must start off formation";
  EXPECT_LT(s.final_formation_error, c.final_bound_m);
  EXPECT_LT(s.final_tracking_error, c.final_bound_m);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(*s.settling_time_s, 0.5 * sc.duration_s);
}

// Bounds: line and circle converge to rounding (< 1e-6 m); on the curve the zero-order hold
// of a time-varying acceleration leaves a small O(dt) residual (about 1.4e-4 m measured).
INSTANTIATE_TEST_SUITE_P(Seed000, SeedScenario,
                         ::testing::Values(SeedCase{"seed000_triangle_line", 1e-6},
                                           SeedCase{"seed000_triangle_circle", 1e-6},
                                           SeedCase{"seed000_square_line", 1e-6},
                                           SeedCase{"seed000_square_circle", 1e-6},
                                           SeedCase{"seed000_square_curve", 1e-3},
                                           SeedCase{"default", 1e-6}),
                         [](const auto& info) { return std::string(info.param.file); });

// Without the desired-acceleration feed-forward the seed's eq. (31) lags a circling leader:
// the error settles to a nonzero constant. This is why the feed-forward is on by default.
TEST(ClosedLoop, DoubleIntegratorLawWithoutFeedForwardLagsOnTheCircle) {
  const scenario::Scenario with = scenario::load_scenario(config("seed000_square_circle"));
  const scenario::Scenario without = scenario::load_scenario(
      config("seed000_square_circle"), {"consensus.acceleration_feedforward=false"});
  const Summary a = run(with);
  const Summary b = run(without);
  EXPECT_LT(a.final_tracking_error, 1e-6);
  // Steady state of e'' + kv e' + kp e = -a_d on a circle of radius R_i, rate w:
  // |e| = |a_d| / |kp - w^2 + j kv w| with |a_d| = w^2 R_i; here R_i in {2, 4}, so |e| > 0.05 m.
  EXPECT_GT(b.final_tracking_error, 0.05);
}

// Double-integrator points, ring of 4. Sampled with a held input, the stacked errors follow
// x+ = x + dt v + dt^2/2 u, v+ = v + dt u, u = -(kp I + L) x - kv v exactly (RK4 is exact
// for a double integrator with constant input), and the continuous law
// e'' = -kv e' - (kp I + L) e to O(dt). Check both at t = 5 s.
TEST(ClosedLoop, DoubleIntegratorPointsMatchTheModalSolution) {
  const std::string yaml = R"(
time: {dt_s: 0.001, duration_s: 5}
robots:
  count: 4
  plant: {model: double_integrator}
  initial: [{x: 1, y: 0}, {x: -0.5, y: 0}, {x: 2, y: 0}, {x: 0, y: 0}]
graph: {topology: ring}
formation: {shape: explicit, offsets: [[0, 0], [0, 0], [0, 0], [0, 0]]}
leader: {trajectory: line, start_m: [0, 0], velocity_mps: [0, 0]}
consensus: {order: double, kp: 0.5, kv: 1.5}
)";
  const scenario::Scenario sc = scenario::parse_scenario(yaml, "inline.yaml");
  Simulator sim(scenario::make_sim_setup(sc));
  while (!sim.done()) sim.step();
  const StepRecord& f = sim.final_record();

  Eigen::MatrixXd m = laplacian(sc.adjacency);
  m.diagonal().array() += 0.5;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  Eigen::VectorXd x0(4);
  x0 << 1.0, -0.5, 2.0, 0.0;
  const Eigen::VectorXd z0 = es.eigenvectors().transpose() * x0;
  Eigen::VectorXd z(4);
  const double t = 5.0;
  const double kv = 1.5;
  for (int k = 0; k < 4; ++k) {
    // z'' + kv z' + lambda z = 0, z(0) = z0, z'(0) = 0
    const double lambda = es.eigenvalues()(k);
    const double disc = kv * kv - 4.0 * lambda;
    if (disc < 0) {
      const double sigma = -kv / 2.0;
      const double w = std::sqrt(-disc) / 2.0;
      z(k) = z0(k) * std::exp(sigma * t) * (std::cos(w * t) - sigma / w * std::sin(w * t));
    } else {
      const double r1 = (-kv + std::sqrt(disc)) / 2.0;
      const double r2 = (-kv - std::sqrt(disc)) / 2.0;
      z(k) = z0(k) * (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r2 - r1);
    }
  }
  const Eigen::VectorXd x = es.eigenvectors() * z;

  Eigen::VectorXd xd = x0;
  Eigen::VectorXd vd = Eigen::VectorXd::Zero(4);
  const double dt = sc.dt_s;
  for (long k = 0; k < sc.steps(); ++k) {
    const Eigen::VectorXd u = -m * xd - kv * vd;
    xd += dt * vd + 0.5 * dt * dt * u;
    vd += dt * u;
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(f.robots[i].output.position.x(), xd(i), 1e-12) << "robot " << i;
    EXPECT_NEAR(f.robots[i].output.position.x(), x(i), 2e-4) << "robot " << i;
    EXPECT_NEAR(f.robots[i].output.position.y(), 0.0, 1e-15);
  }
}

// The slip WMR driven by the slip-blind dynamic FL: with no slip it converges; with slip and a
// torque disturbance the error stays bounded but does not vanish (what ADP + DOB of seed 000
// is for, issue 5).
TEST(ClosedLoop, SlipWmrWithFeedbackLinearisation) {
  const std::string base = R"(
time: {dt_s: 0.01, duration_s: 30, substeps: 2}
robots:
  count: 4
  plant: {model: slip_wmr}
  initial: {layout: circle, radius_m: 0.5, centre_m: [0, 1]}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: curve}
consensus: {order: double, kp: 1.0, kv: 2.0}
)";
  const Summary clean = run(scenario::parse_scenario(base, "slip.yaml"));
  EXPECT_LT(clean.final_formation_error, 1e-3);
  const Summary slipping = run(scenario::parse_scenario(
      base, "slip.yaml",
      {"robots.plant.slip.gamma_rate_right_mps={kind: sinusoid, amplitude: 0.03, frequency_hz: 0.3}",
       "robots.plant.slip.eta_rate_mps={kind: random, rms: 0.02, max_frequency_hz: 0.5}",
       "robots.plant.slip.torque_left_Nm=0.05"}));
  EXPECT_GT(slipping.final_tracking_error, 10.0 * clean.final_tracking_error);
  EXPECT_LT(slipping.max_tracking_error, clean.max_tracking_error + 1.0);  // bounded
  EXPECT_GT(slipping.rms_tracking_error, clean.rms_tracking_error);
}


// --- the seeds' controllers in formations (scenario layer, per-robot trackers) -----------------

/// RMS over [from_s, end] of the formation and tracking errors (m), stepping the simulator.
struct WindowRms {
  double formation_m = 0.0;
  double tracking_m = 0.0;
  Summary summary;
};
WindowRms window_rms(Simulator& sim, double from_s) {
  double f2 = 0.0, t2 = 0.0;
  long n = 0;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    if (r.t_s < from_s) continue;
    f2 += r.metrics.formation_rms_m * r.metrics.formation_rms_m;
    t2 += r.metrics.tracking_rms_m * r.metrics.tracking_rms_m;
    ++n;
  }
  WindowRms w;
  w.formation_m = std::sqrt(f2 / static_cast<double>(n));
  w.tracking_m = std::sqrt(t2 / static_cast<double>(n));
  return w;
}

WindowRms window_rms(const scenario::Scenario& sc, double from_s) {
  Simulator sim(scenario::make_sim_setup(sc));
  return window_rms(sim, from_s);
}

const std::vector<std::string> kNoSlip = {
    "robots.plant.slip.gamma_rate_right_mps=0", "robots.plant.slip.gamma_rate_left_mps=0",
    "robots.plant.slip.eta_rate_mps=0", "robots.plant.slip.torque_right_Nm=0",
    "robots.plant.slip.torque_left_Nm=0"};

// Seed 000 section 5B's comparison: square formation on the curve, slip WMRs under wheel slip
// and external disturbance. ADP + DOB (eq. 41-61) against the "traditional" dynamic FL
// (eq. 37) on the nominal model. The ADP critic learns online from zero weights, probed for
// 60 s (seed000_adp_slip.yaml); compared after learning, over 80-120 s. Measured: formation
// 1.12 mm vs 5.45 mm, tracking 1.83 mm vs 38.2 mm.
TEST(SeedFormation, LearnedAdpDobBeatsDynamicFlUnderSlipOnTheCurve) {
  WindowRms adp, fl;
  {
    Simulator sim(
        scenario::make_sim_setup(scenario::load_scenario(config("seeds/seed000_adp_slip"))));
    adp = window_rms(sim, 80.0);
  }
  fl = window_rms(scenario::load_scenario(config("seeds/seed000_fl_slip")), 80.0);
  std::printf("80-120 s: formation rms adp %.4g m, fl %.4g m; tracking rms adp %.4g m, fl %.4g m\n",
              adp.formation_m, fl.formation_m, adp.tracking_m, fl.tracking_m);
  EXPECT_LT(adp.formation_m, 0.5 * fl.formation_m) << adp.formation_m << " vs " << fl.formation_m;
  EXPECT_LT(adp.tracking_m, 0.1 * fl.tracking_m) << adp.tracking_m << " vs " << fl.tracking_m;
  EXPECT_LT(adp.tracking_m, 5e-3);
  EXPECT_GT(fl.tracking_m, 0.02);  // slip really hurts the uncompensated FL
}

// Where the learned weights settle (every robot, at 120 s), against the Riccati weights of the
// linear error system (lambda = 1, Q = I, R = I; the pretrained variant's start). Measured
// 0.30-0.39 relative distance. They differ because the closed loop is not that system: the
// drift E(theta, omega) of eq. (47) is not zero on the curve, slip and the observer's lag enter
// the regression, and the curve (mostly along -x) excites e_x more than e_y: the e_x^2 weight
// settles at 0.85-1.0 (Riccati 0.476), the e_y^2 weight at 0.20-0.25.
TEST(SeedFormation, LearnedCriticWeightsSettleNearButNotAtTheRiccatiWeights) {
  Simulator sim(
      scenario::make_sim_setup(scenario::load_scenario(config("seeds/seed000_adp_slip"))));
  (void)window_rms(sim, 0.0);
  const std::vector<double> riccati = {0.476489, 0.0,      0.433691, 0.0, 0.476489,
                                       0.0,      0.433691, 1.197368, 0.0, 1.197368};
  for (int i = 0; i < sim.robot_count(); ++i) {
    const AgentController& agent = sim.agent_runtime(i).agent();
    const std::vector<std::string> names = agent.state_names();
    std::vector<double> values;
    agent.append_state_values(values);
    std::vector<double> w(10, 0.0);
    int found = 0;
    for (std::size_t k = 0; k < names.size(); ++k) {
      for (int j = 0; j < 10; ++j) {
        if (names[k] == "tracker.critic_w[" + std::to_string(j) + "]") {
          w[j] = values[k];
          ++found;
        }
      }
    }
    ASSERT_EQ(found, 10);
    double d2 = 0.0, r2 = 0.0;
    for (int j = 0; j < 10; ++j) {
      d2 += (w[j] - riccati[j]) * (w[j] - riccati[j]);
      r2 += riccati[j] * riccati[j];
    }
    const double rel = std::sqrt(d2 / r2);
    std::printf(
        "robot %d: critic weights %.3f from the Riccati weights (relative), e_x^2 %.3f, e_y^2 "
        "%.3f\n",
        i, rel, w[0], w[4]);
    EXPECT_GT(rel, 0.1) << "robot " << i;  // learned, not the Riccati weights
    EXPECT_LT(rel, 0.5) << "robot " << i;
    EXPECT_GT(w[0], 1.5 * riccati[0]) << "robot " << i;  // e_x excited more
    EXPECT_LT(w[4], 0.7 * riccati[4]) << "robot " << i;
  }
}

// The pretrained variant (critic at the Riccati weights, nothing learned: an LQR plus observer)
// over 15-30 s, as before the ADP learned: formation 1.00 mm vs 5.26 mm, tracking 1.70 mm vs
// 42.2 mm.
TEST(SeedFormation, PretrainedAdpDobBeatsDynamicFlUnderSlipOnTheCurve) {
  const WindowRms adp =
      window_rms(scenario::load_scenario(config("seeds/seed000_adp_slip_pretrained")), 15.0);
  const WindowRms fl = window_rms(
      scenario::load_scenario(config("seeds/seed000_fl_slip"), {"time.duration_s=30"}), 15.0);
  EXPECT_LT(adp.formation_m, 0.5 * fl.formation_m) << adp.formation_m << " vs " << fl.formation_m;
  EXPECT_LT(adp.tracking_m, 0.1 * fl.tracking_m) << adp.tracking_m << " vs " << fl.tracking_m;
  EXPECT_LT(adp.tracking_m, 5e-3);
}

// Without slip or disturbance both converge. FL is then exact (error at rounding level); the
// ADP tracker keeps a floor of about 1.7 mm: eq. (46) leaves known terms (S' v, lambda e',
// E v_r) inside d, and the first-order observer lags them by about 1/l.
TEST(SeedFormation, WithoutSlipBothConverge) {
  std::vector<std::string> no_slip = kNoSlip;
  no_slip.push_back("time.duration_s=30");
  const WindowRms adp = window_rms(
      scenario::load_scenario(config("seeds/seed000_adp_slip_pretrained"), kNoSlip), 15.0);
  const WindowRms fl =
      window_rms(scenario::load_scenario(config("seeds/seed000_fl_slip"), no_slip), 15.0);
  std::printf("no slip, 15-30 s: formation rms adp %.4g m, fl %.4g m; tracking rms adp %.4g m, fl %.4g m\n",
              adp.formation_m, fl.formation_m, adp.tracking_m, fl.tracking_m);
  EXPECT_LT(fl.tracking_m, 1e-3);
  EXPECT_LT(adp.tracking_m, 5e-3);
  EXPECT_LT(fl.formation_m, 1e-3);
  EXPECT_LT(adp.formation_m, 5e-3);
}

// Every tracker of the catalogue drives its robots to their formation slots in the mixed
// formations of configs/compare, except the outer SMC of seed 001, which by construction cannot
// correct a lateral error (J_v J_v^+ != I, derivations section 4): its robots keep the lateral
// offset they start with. Numbers (final tracking error, m) are in docs/controllers.md.
TEST(SeedFormation, MixedFormationOfFourSeedsConverges) {
  const scenario::Scenario sc = scenario::load_scenario(config("compare/10_mixed"));
  const Summary s = run(sc);
  EXPECT_GT(s.max_formation_error, 0.5);
  EXPECT_LT(s.final_formation_error, 0.01);
  EXPECT_LT(s.final_tracking_error, 0.01);
}

}  // namespace
}  // namespace formation
