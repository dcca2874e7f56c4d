// Seed 003 section 6.2: the roller-racer in quasi-velocities (51)-(53a) and the partial feedback
// linearising heading law on (54) (derivations section 10, script s003_roller_racer.py).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/seeds/seed003_roller_racer.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

constexpr double kDt = 1e-3;

PlantInput torque(double tau) {
  PlantInput u(1);
  u << tau;
  return u;
}

PlantState state_of(double x, double y, double theta, double phi, double w1, double w2) {
  PlantState s(6);
  s << x, y, theta, phi, w1, w2;
  return s;
}

Vec2 e_of(double a) { return Vec2(std::cos(a), std::sin(a)); }
Vec2 n_of(double a) { return Vec2(-std::sin(a), std::cos(a)); }

// psi' from the geometry alone (derivations section 10): P2 = P1 + l1 e(theta) + l2 e(psi) has
// no side speed, n(psi).P2' = 0, with P1' = w1 e(theta) (51) and theta' = w2.
double psi_rate(const RollerRacerParams& p, const PlantState& x) {
  const double theta = x(2);
  const double psi = theta + x(3);
  const Vec2 rest = x(4) * e_of(theta) + p.l1_m * x(5) * n_of(theta);
  return -n_of(psi).dot(rest) / p.l2_m;
}

// Kinetic energy from the bodies' velocities, not from M(phi): each platform's mass at its
// axle midpoint and its yaw inertia about it.
double kinetic_energy(const RollerRacerParams& p, const PlantState& x) {
  const double theta = x(2);
  const double psi = theta + x(3);
  const double psi_dot = psi_rate(p, x);
  const Vec2 v1 = x(4) * e_of(theta);
  const Vec2 v2 = v1 + p.l1_m * x(5) * n_of(theta) + p.l2_m * psi_dot * n_of(psi);
  return 0.5 * p.m1_kg * v1.squaredNorm() + 0.5 * p.I1_kgm2 * x(5) * x(5) +
         0.5 * p.m2_kg * v2.squaredNorm() + 0.5 * p.I2_kgm2 * psi_dot * psi_dot;
}

struct LoopStep {
  double t_s;
  PlantState x;  // the state the tracker saw
  double tau_Nm;
};

// The closed loop of a control period: tracker.compute on the sampled state, input held (ZOH)
// over dt, one RK4 step; the same as `formation sim` at substeps 1.
void run_loop(const RollerRacerPlant& plant, const RollerRacerPflTracker& tracker, PlantState& x,
              double duration_s, const std::function<void(const LoopStep&)>& log) {
  ControllerState state = tracker.initial_state();
  const long steps = std::lround(duration_s / kDt);
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * kDt;
    TrackerInput in;
    in.t_s = t;
    in.dt_s = kDt;
    in.x = &x;
    in.output = plant.output(t, x);
    const PlantInput u = tracker.compute(in, state);
    log(LoopStep{t, x, u(0)});
    x = rk4_step(plant, t, x, u, kDt, 1);
  }
}

RollerRacerParams racer(double l2_m) {
  RollerRacerParams p;  // the derivations' numbers
  p.l2_m = l2_m;
  p.initial_speed_mps = 1.0;
  p.initial_phi_rad = 0.05;
  return p;
}

struct CircleFit {
  Vec2 centre = Vec2::Zero();
  double radius_m = 0.0;
  double residual_m = 0.0;  // max | |p - c| - R |
};

// Least squares x^2 + y^2 = 2 cx x + 2 cy y + c (Kasa fit).
CircleFit fit_circle(const std::vector<Vec2>& points) {
  Eigen::MatrixXd a(static_cast<int>(points.size()), 3);
  Eigen::VectorXd b(static_cast<int>(points.size()));
  for (int i = 0; i < a.rows(); ++i) {
    a.row(i) << 2.0 * points[i].x(), 2.0 * points[i].y(), 1.0;
    b(i) = points[i].squaredNorm();
  }
  const Eigen::Vector3d s = a.colPivHouseholderQr().solve(b);
  CircleFit fit;
  fit.centre = s.head<2>();
  fit.radius_m = std::sqrt(s(2) + fit.centre.squaredNorm());
  for (const Vec2& p : points) {
    fit.residual_m = std::max(fit.residual_m, std::abs((p - fit.centre).norm() - fit.radius_m));
  }
  return fit;
}

// ---------------------------------------------------------------------------------------------
// Plant (53), (53a)

TEST(Seed003RollerRacerPlant, DerivativeMatchesTheDerivationScript) {
  // Reference numbers: rr_model / rr_terms of s003_roller_racer.py (numpy) at two states.
  struct Case {
    double l2, d1, d2, tau;
    PlantState x;
    std::vector<double> rhs;
    double f2, b2;
  };
  const std::vector<Case> cases = {
      {-0.1,
       0.0,
       0.0,
       0.07,
       state_of(0.3, -0.2, 0.4, 0.3, 0.8, -0.5),
       {0.7368487952023082, 0.31153467384692046, -0.5, -3.297166386979125, -0.1816606494745488,
        -2.789887407590712},
       -4.164841751973631,
       19.64220491975598},
      {0.1,
       0.3,
       0.02,
       -0.2,
       state_of(1.0, 2.0, -1.1, -0.7, 1.3, 0.4),
       {0.5896749578532505, -1.158569568079866, 0.4, -9.692640558831368, 0.5919975232021057,
        -13.0437852273834},
       -19.979630620759117,
       -34.67922696687859},
  };
  for (const Case& c : cases) {
    RollerRacerParams p;
    p.l2_m = c.l2;
    p.d1_kgps = c.d1;
    p.d2_kgm2ps = c.d2;
    const RollerRacerPlant plant(p);
    const PlantState dx = plant.derivative(0.0, c.x, torque(c.tau));
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(dx(i), c.rhs[i], 1e-13 * (1.0 + std::abs(c.rhs[i]))) << "l2 " << c.l2 << " " << i;
    }
    const RollerRacerTerms t = roller_racer_terms(p, c.x(3), c.x(4), c.x(5));
    EXPECT_NEAR(t.f2, c.f2, 1e-12);
    EXPECT_NEAR(t.b2, c.b2, 1e-12);
    // (54): w2' = f2 + b2 tau is the second row of the solved (53).
    EXPECT_NEAR(t.f2 + t.b2 * c.tau, dx(5), 1e-12);
  }
}

TEST(Seed003RollerRacerPlant, PowerBalanceAndSecondAxleConstraint) {
  // Independent of M, C, E: the kinetic energy from the bodies' velocities must change as
  // d/dt T = tau phi' - d1 w1^2 - d2 w2^2 (the joint's power minus the damping), and the plant's
  // phi' must keep the second axle from slipping sideways. Random states, inputs, both l2 signs.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double worst_power = 0.0, worst_constraint = 0.0, typical_power = 0.0;
  for (int n = 0; n < 200; ++n) {
    RollerRacerParams p;
    p.l2_m = (n % 2 == 0 ? -1.0 : 1.0) * (0.05 + 0.2 * std::abs(uni(rng)));
    p.m2_kg = 0.5 + 0.4 * uni(rng);
    p.I2_kgm2 = 0.005 + 0.004 * uni(rng);
    p.d1_kgps = 0.3 * std::abs(uni(rng));
    p.d2_kgm2ps = 0.05 * std::abs(uni(rng));
    const RollerRacerPlant plant(p);
    const PlantState x =
        state_of(uni(rng), uni(rng), 3.0 * uni(rng), 3.0 * uni(rng), 1.5 * uni(rng), uni(rng));
    const double tau = 0.5 * uni(rng);
    const PlantState dx = plant.derivative(0.0, x, torque(tau));
    worst_constraint = std::max(worst_constraint, std::abs(dx(3) - (psi_rate(p, x) - x(5))));
    const double h = 1e-6;
    const double rate = (kinetic_energy(p, x + h * dx) - kinetic_energy(p, x - h * dx)) / (2 * h);
    const double power = tau * dx(3) - p.d1_kgps * x(4) * x(4) - p.d2_kgm2ps * x(5) * x(5);
    worst_power = std::max(worst_power, std::abs(rate - power));
    typical_power = std::max(typical_power, std::abs(power));
  }
  std::printf(
      "200 states: max |dT/dt - (tau phi' - w^T D w)| = %.2e W (of %.2f), max |phi' - "
      "(psi' - theta')| = %.2e rad/s\n",
      worst_power, typical_power, worst_constraint);
  EXPECT_LT(worst_constraint, 1e-12);  // measured 7.1e-15
  EXPECT_LT(worst_power, 1e-7);        // measured 1.1e-9 W (central difference, h = 1e-6)
  EXPECT_GT(typical_power, 0.1);       // the check is not vacuous
}

// The racer driven by tau(t) = 0.02 sin 2t, evaluated at every RK4 stage (not held).
class SinusoidallyDrivenRacer final : public Plant {
 public:
  explicit SinusoidallyDrivenRacer(const RollerRacerParams& p) : racer_(p) {}
  const char* model_name() const override { return "driven_roller_racer"; }
  int state_dim() const override { return 6; }
  int input_dim() const override { return 1; }
  std::vector<std::string> state_names() const override { return racer_.state_names(); }
  std::vector<std::string> input_names() const override { return racer_.input_names(); }
  PlantState initial_state(const Pose2& pose) const override { return racer_.initial_state(pose); }
  PlantState derivative(double t_s, const PlantState& x, const PlantInput&) const override {
    return racer_.derivative(t_s, x, torque(0.02 * std::sin(2.0 * t_s)));
  }
  PlantOutput output(double t_s, const PlantState& x) const override {
    return racer_.output(t_s, x);
  }

 private:
  RollerRacerPlant racer_;
};

TEST(Seed003RollerRacerPlant, OpenLoopEqualsLagrangeDae) {
  // The script's index-1 DAE (Lagrange with two multipliers on the full q = (x, y, theta, psi),
  // DOP853 at rtol 1e-12) from theta = 0, phi = 0.2, w1 = 1, w2 = 0.1, tau = 0.02 sin 2t, at
  // 10 s, against the quasi-velocity model integrated by RK4 at dt = 1 ms.
  const SinusoidallyDrivenRacer plant{RollerRacerParams{}};  // l2 = -0.1
  PlantState x = state_of(0.0, 0.0, 0.0, 0.2, 1.0, 0.1);
  for (long k = 0; k < 10000; ++k) {
    x = rk4_step(plant, static_cast<double>(k) * kDt, x, torque(0.0), kDt, 1);
  }
  const double dae[6] = {9.956690076656917,     0.028937408124720624, -0.1628334456252299,
                         -0.039596805385205575, 1.00356010093036,     -0.1540523073916379};
  double worst = 0.0;
  for (int i = 0; i < 6; ++i) worst = std::max(worst, std::abs(x(i) - dae[i]));
  std::printf("open loop 10 s against the Lagrange DAE: max |difference| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-9);  // measured 2.4e-12 (derivations: the two forms agree to 3e-12 m)
}

TEST(Seed003RollerRacerPlant, NamesInitialStateOutput) {
  const RollerRacerPlant plant(racer(-0.1));
  EXPECT_EQ(plant.state_dim(), 6);
  EXPECT_EQ(plant.input_dim(), 1);
  EXPECT_EQ(plant.state_names(),
            (std::vector<std::string>{"x_m", "y_m", "theta_rad", "phi_rad", "w1_mps", "w2_radps"}));
  EXPECT_EQ(plant.input_names(), std::vector<std::string>{"tau_Nm"});
  const PlantState x0 = plant.initial_state(Pose2{1.5, -2.0, 0.7});
  EXPECT_EQ(x0, state_of(1.5, -2.0, 0.7, 0.05, 1.0, 0.0));
  const PlantOutput out = plant.output(0.0, x0);
  EXPECT_EQ(out.position, Vec2(1.5, -2.0));
  EXPECT_NEAR((out.velocity - Vec2(std::cos(0.7), std::sin(0.7))).norm(), 0.0, 1e-15);
  EXPECT_EQ(out.heading_rad, 0.7);
  // The output velocity is P1' of the dynamics.
  const PlantState dx = plant.derivative(0.0, x0, torque(0.1));
  EXPECT_EQ(out.velocity, Vec2(dx(0), dx(1)));
  EXPECT_THROW(RollerRacerPlant{racer(0.0)}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Partial feedback linearisation on (54)

TEST(Seed003RollerRacerPfl, TorqueMakesW2RateTheCommand) {
  // tau = (u - f2)/b2 with the corrected f2, b2: the plant's own w2' (from solving (53)) is u.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  RollerRacerPflParams gains;
  double worst = 0.0;
  int checked = 0;
  for (int n = 0; n < 200; ++n) {
    RollerRacerParams p;
    p.l2_m = n % 2 == 0 ? -0.1 : 0.1;
    p.d1_kgps = 0.2;
    p.d2_kgm2ps = 0.01;
    const RollerRacerPlant plant(p);
    const RollerRacerPflTracker tracker(gains, p);
    const PlantState x =
        state_of(0.0, 0.0, 2.0 * uni(rng), 3.0 * uni(rng), 1.5 * uni(rng), uni(rng));
    if (std::abs(roller_racer_terms(p, x(3), x(4), x(5)).b2) < gains.b2_min_1pkgm2) continue;
    const double t = 10.0 * std::abs(uni(rng));
    TrackerInput in;
    in.t_s = t;
    in.x = &x;
    ControllerState none;
    const PlantInput u = tracker.compute(in, none);
    const double commanded = tracker.commanded_w2_rate(t, x);
    worst = std::max(
        worst, std::abs(plant.derivative(t, x, u)(5) - commanded) / (1.0 + std::abs(commanded)));
    ++checked;
  }
  std::printf("%d states: max |w2' - u| / (1 + |u|) = %.2e\n", checked, worst);
  EXPECT_GT(checked, 150);
  EXPECT_LT(worst, 1e-12);  // measured 3.5e-15
}

TEST(Seed003RollerRacerPfl, HeadingProgrammeAndSingularGain) {
  RollerRacerPflParams g;  // t1 = 5 s, rate 0.2 rad/s
  EXPECT_EQ(heading_programme(g, 4.999).theta_rad, 0.0);
  EXPECT_EQ(heading_programme(g, 4.999).rate_radps, 0.0);
  EXPECT_NEAR(heading_programme(g, 15.0).theta_rad, 2.0, 1e-15);
  EXPECT_EQ(heading_programme(g, 15.0).rate_radps, 0.2);
  EXPECT_EQ(heading_programme(g, 15.0).acceleration_radps2, 0.0);

  // l2 = -l1: at phi = 0 the second axle sits under P1, E = 0 and b2 = 0 exactly. The tracker
  // divides by b2_min instead: finite torque (u - f2) / b2_min.
  RollerRacerParams p;
  p.l2_m = -p.l1_m;
  const RollerRacerTerms t = roller_racer_terms(p, 0.0, 1.0, 0.1);
  EXPECT_EQ(t.b2, 0.0);
  const RollerRacerPflTracker tracker(g, p);
  const PlantState x = state_of(0.0, 0.0, 0.3, 0.0, 1.0, 0.1);
  TrackerInput in;
  in.t_s = 7.0;
  in.x = &x;
  ControllerState none;
  const double tau = tracker.compute(in, none)(0);
  EXPECT_TRUE(std::isfinite(tau));
  EXPECT_DOUBLE_EQ(tau, (tracker.commanded_w2_rate(7.0, x) - t.f2) / g.b2_min_1pkgm2);
  // Just below the bound, on the negative side: b2_min with b2's sign.
  const PlantState x_neg = state_of(0.0, 0.0, 0.3, 0.0, 1.0, 0.1);
  p.l2_m = -p.l1_m * 1.001;
  const RollerRacerTerms t_neg = roller_racer_terms(p, 0.0, 1.0, 0.1);
  ASSERT_LT(t_neg.b2, 0.0);
  ASSERT_GT(t_neg.b2, -g.b2_min_1pkgm2);
  const RollerRacerPflTracker tracker_neg(g, p);
  in.x = &x_neg;
  EXPECT_DOUBLE_EQ(tracker_neg.compute(in, none)(0),
                   (tracker_neg.commanded_w2_rate(7.0, x_neg) - t_neg.f2) / -g.b2_min_1pkgm2);
}

struct ClosedLoop {
  double heading_error_late_rad = 0.0;  // max |theta - theta_d| for t >= 40 s
  double tau_late_Nm = 0.0;             // max |tau| for t >= 40 s
  double tau_peak_Nm = 0.0;
  double phi_at_0_3_s = 0.0;
  PlantState end;
  CircleFit circle;  // of P1 over 40 s <= t <= duration
};

ClosedLoop run_closed_loop(double l2_m, double sigma_1ps, double duration_s) {
  const RollerRacerParams p = racer(l2_m);
  const RollerRacerPlant plant(p);
  RollerRacerPflParams gains;
  gains.sigma_1ps = sigma_1ps;
  const RollerRacerPflTracker tracker(gains, p);
  PlantState x = plant.initial_state(Pose2{});
  ClosedLoop out;
  std::vector<Vec2> late;
  run_loop(plant, tracker, x, duration_s, [&](const LoopStep& s) {
    out.tau_peak_Nm = std::max(out.tau_peak_Nm, std::abs(s.tau_Nm));
    if (std::abs(s.t_s - 0.3) < 0.5 * kDt) out.phi_at_0_3_s = s.x(3);
    if (s.t_s >= 40.0 - 0.5 * kDt) {
      out.heading_error_late_rad = std::max(
          out.heading_error_late_rad, std::abs(s.x(2) - heading_programme(gains, s.t_s).theta_rad));
      out.tau_late_Nm = std::max(out.tau_late_Nm, std::abs(s.tau_Nm));
      late.push_back(s.x.head<2>());
    }
  });
  out.end = x;
  if (late.size() > 3) out.circle = fit_circle(late);
  return out;
}

TEST(Seed003RollerRacerPfl, TrailingAxleSettlesOnACircle) {
  // Derivations section 10 (l2 = -0.1 m, sigma = 2, t1 = 5 s, start w1 = 1 m/s, phi = 0.05):
  // theta tracks theta_d = 0.2 (t - 5), w2 -> 0.2, P1 on a circle of radius w1/w2 = 4.995 m,
  // tau -> 0. configs/seeds/seed003_roller_racer.yaml.
  const ClosedLoop r = run_closed_loop(-0.1, 2.0, 60.0);
  const double w1 = r.end(4), w2 = r.end(5), phi = r.end(3);
  const double steady = w1 * std::sin(phi) - w2 * (-0.1 + 0.3 * std::cos(phi));
  std::printf(
      "trailing, 60 s: max |theta - theta_d| (t >= 40 s) %.2e rad; w1 %.6f m/s, w2 - 0.2 %.2e "
      "rad/s, "
      "phi %.6f rad; circle R %.6f m (w1/w2 %.6f), centre (%.6f, %.6f), residual %.2e m; "
      "tau late %.2e N m, peak %.4f N m; phi' = 0 residual %.2e; phi(0.3 s) %.3e\n",
      r.heading_error_late_rad, w1, w2 - 0.2, phi, r.circle.radius_m, w1 / w2, r.circle.centre.x(),
      r.circle.centre.y(), r.circle.residual_m, r.tau_late_Nm, r.tau_peak_Nm, steady,
      r.phi_at_0_3_s);
  EXPECT_LT(r.heading_error_late_rad, 1e-9);      // measured 5.4e-13 (derivations: 4e-15, RK45)
  EXPECT_NEAR(w2, 0.2, 1e-9);                     // measured 0.2 + 4.2e-13
  EXPECT_NEAR(r.circle.radius_m, w1 / w2, 1e-6);  // measured equal to 1e-12
  EXPECT_LT(r.circle.residual_m, 1e-6);           // measured 6.2e-13 m
  EXPECT_NEAR(r.circle.radius_m, 4.995, 1e-3);    // derivations 4.995 m; measured 4.99529
  EXPECT_NEAR(w1, 0.9991, 1e-4);                  // derivations 0.9991 m/s; measured 0.999059
  EXPECT_NEAR(phi, 0.0400, 1e-4);                 // derivations 0.0400 rad; measured 0.040000
  EXPECT_LT(std::abs(steady), 1e-9);         // phi' = 0: w1 sin phi = w2 (l2 + l1 cos phi); 6.9e-17
  EXPECT_LT(r.tau_late_Nm, 1e-9);            // measured 1.8e-14 N m (derivations: 1e-11)
  EXPECT_NEAR(r.tau_peak_Nm, 0.038, 0.002);  // derivations 0.038 N m; measured 0.0380
  // Before t1 the heading is held and phi' ~ (w1/l2) sin(phi): the joint straightens at rate
  // |w1/l2| = 10 1/s: phi(t) = 2 atan(tan(phi0/2) exp(-10 t)) for w1 = 1 m/s.
  const double straightening = 2.0 * std::atan(std::tan(0.025) * std::exp(-10.0 * 0.3));
  EXPECT_NEAR(r.phi_at_0_3_s, straightening, 0.05 * straightening);  // measured 1.5 % off
}

TEST(Seed003RollerRacerPfl, FasterGainGivesTheSameCircle) {
  // sigma = 20, the value of section 6.1: derivations R = 4.997 m (against 4.995 at sigma = 2).
  const ClosedLoop fast = run_closed_loop(-0.1, 20.0, 45.0);
  std::printf("sigma = 20: R %.4f m, w1/w2 %.4f\n", fast.circle.radius_m,
              fast.end(4) / fast.end(5));
  EXPECT_NEAR(fast.circle.radius_m, fast.end(4) / fast.end(5), 1e-6);
  EXPECT_NEAR(fast.circle.radius_m, 4.997, 0.01);  // measured 4.9969
}

TEST(Seed003RollerRacerPfl, LeadingAxleJointFolds) {
  // l2 = +0.1 m with the same forward motion: w1 l2 > 0, phi' ~ (w1/l2) sin(phi) grows at
  // 10 1/s. For w1 = 1 m/s, |phi| would reach 1.4 rad at (l2/w1) ln(tan(0.7)/tan(0.025)) =
  // 0.352 s; derivations (RK45): 0.34 s. The law still holds the heading.
  const RollerRacerParams p = racer(0.1);
  const RollerRacerPlant plant(p);
  const RollerRacerPflTracker tracker(RollerRacerPflParams{}, p);
  PlantState x = plant.initial_state(Pose2{});
  double fold_s = -1.0, heading_before_t1 = 0.0, unfolded_late = 0.0;
  run_loop(plant, tracker, x, 20.0, [&](const LoopStep& s) {
    if (fold_s < 0.0 && std::abs(s.x(3)) >= 1.4) fold_s = s.t_s;
    if (s.t_s < 5.0) heading_before_t1 = std::max(heading_before_t1, std::abs(s.x(2)));
    if (s.t_s >= 2.0) unfolded_late = std::max(unfolded_late, std::abs(s.x(3) - kPi));
  });
  const double oracle = 0.1 * std::log(std::tan(0.7) / std::tan(0.025));
  std::printf(
      "leading: |phi| = 1.4 rad at %.3f s (w1 = 1 oracle %.3f s); max |theta| before t1 %.4f rad; "
      "max |phi - pi| from 2 s %.4f rad; at 20 s w1 %.4f m/s, w2 %.6f rad/s\n",
      fold_s, oracle, heading_before_t1, unfolded_late, x(4), x(5));
  EXPECT_NEAR(fold_s, 0.34, 0.02);     // measured 0.343 s (derivations 0.34 s)
  EXPECT_NEAR(fold_s, oracle, 0.03);   // w1 grows to 1.2 m/s during the fold
  EXPECT_LT(heading_before_t1, 0.03);  // measured 0.024 rad: the law holds theta, not phi
  // Platform 2 swings round until it trails the joint (phi -> pi) and stays there.
  EXPECT_LT(unfolded_late, 0.2);  // measured 0.045 rad
}

// ---------------------------------------------------------------------------------------------
// Catalogue and scenario

TEST(Seed003RollerRacerCatalog, KindsBuildFromTheirTables) {
  Catalog catalog;
  add_seed003_roller_racer_kinds(catalog);
  ASSERT_EQ(catalog.plants.size(), 1u);
  ASSERT_EQ(catalog.trackers.size(), 1u);
  const PlantKind& plant_kind = catalog.plants[0];
  const TrackerKind& tracker_kind = catalog.trackers[0];
  EXPECT_EQ(plant_kind.name, "roller_racer");
  EXPECT_EQ(tracker_kind.name, "roller_racer_pfl");
  EXPECT_EQ(tracker_kind.plants, std::vector<std::string>{"roller_racer"});
  // Not a reference tracker: its robot shares its measured point and runs the plant's order.
  EXPECT_FALSE(tracker_kind.follows_reference);
  EXPECT_EQ(required_order(plant_kind, tracker_kind), ConsensusOrder::kDouble);

  const RollerRacerParams plant_params = racer(-0.1);
  const auto plant = plant_kind.make(PlantContext{Params::of(plant_params)});
  EXPECT_STREQ(plant->model_name(), "roller_racer");
  const RollerRacerPflParams gains;
  const auto tracker =
      tracker_kind.make(TrackerContext{Params::of(gains), Params::of(plant_params), *plant, kDt});
  EXPECT_FALSE(tracker->follows_reference());
  EXPECT_TRUE(tracker->initial_state().empty());
  // The same torque as the tracker built directly, and the command is ignored.
  const RollerRacerPflTracker direct(gains, plant_params);
  const PlantState x = state_of(0.0, 0.0, 0.1, 0.2, 0.9, 0.05);
  TrackerInput in;
  in.t_s = 6.0;
  in.x = &x;
  ControllerState none;
  const PlantInput expected = direct.compute(in, none);
  in.command = Vec2(3.0, -4.0);
  in.reference = TrackingReference{Vec2(1.0, 1.0), Vec2(0.5, 0.0), Vec2(0.0, 1.0)};
  EXPECT_EQ(tracker->compute(in, none), expected);
  EXPECT_THROW(plant_kind.make(PlantContext{Params::of(racer(0.0))}), std::invalid_argument);
}

TEST(Seed003RollerRacerScenario, ConfigRunsTheClaim) {
  // configs/seeds/seed003_roller_racer.yaml through the scenario reader and the simulator: the
  // hand loop above, and its leader is the circle and phase P1 settles on.
  const scenario::Scenario sc = scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/seeds/seed003_roller_racer.yaml", {});
  Simulator sim(scenario::make_sim_setup(sc));
  const RollerRacerParams p = racer(-0.1);
  const RollerRacerPlant plant(p);
  const RollerRacerPflTracker tracker(RollerRacerPflParams{}, p);
  PlantState x = plant.initial_state(Pose2{});
  double gap = 0.0, tracking_late = 0.0;
  run_loop(plant, tracker, x, 60.0, [&](const LoopStep& s) {
    const StepRecord& r = sim.step();
    gap = std::max({gap, (r.robots[0].state - s.x).cwiseAbs().maxCoeff(),
                    std::abs(r.robots[0].input(0) - s.tau_Nm)});
    if (s.t_s >= 40.0) tracking_late = std::max(tracking_late, r.metrics.tracking_max_m);
  });
  EXPECT_TRUE(sim.done());
  std::printf(
      "config: max |sim - hand loop| %.1e; max distance from the leader circle (t >= 40 s) "
      "%.2e m\n",
      gap, tracking_late);
  EXPECT_EQ(gap, 0.0);             // the same loop, bit for bit
  EXPECT_LT(tracking_late, 1e-6);  // measured 5.0e-10 m
  EXPECT_EQ(sc.consensus.order, ConsensusOrder::kDouble);
}

}  // namespace
}  // namespace formation
