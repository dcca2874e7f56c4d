#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "core/model/plant.hpp"
#include "core/model/plants.hpp"

namespace formation {
namespace {

// x'' = -x, state [x, x']: x(t) = cos t from [1, 0].
class HarmonicPlant final : public Plant {
 public:
  const char* model_name() const override { return "harmonic"; }
  int state_dim() const override { return 2; }
  int input_dim() const override { return 0; }
  std::vector<std::string> state_names() const override { return {"x", "v"}; }
  std::vector<std::string> input_names() const override { return {}; }
  PlantState initial_state(const Pose2&) const override { return PlantState::Zero(2); }
  PlantState derivative(double, const PlantState& x, const PlantInput&) const override {
    PlantState d(2);
    d << x(1), -x(0);
    return d;
  }
  PlantOutput output(double, const PlantState&) const override { return {}; }
};

// x' = t x: x(t) = exp(t^2 / 2) from x(0) = 1. Time-varying, so it also catches RK4 stages
// evaluated at the wrong time.
class TimeVaryingPlant final : public Plant {
 public:
  const char* model_name() const override { return "time_varying"; }
  int state_dim() const override { return 1; }
  int input_dim() const override { return 0; }
  std::vector<std::string> state_names() const override { return {"x"}; }
  std::vector<std::string> input_names() const override { return {}; }
  PlantState initial_state(const Pose2&) const override { return PlantState::Ones(1); }
  PlantState derivative(double t, const PlantState& x, const PlantInput&) const override {
    PlantState d(1);
    d << t * x(0);
    return d;
  }
  PlantOutput output(double, const PlantState&) const override { return {}; }
};

// x' = t^3: one RK4 step is Simpson's rule, exact for cubics.
class CubicPlant final : public Plant {
 public:
  const char* model_name() const override { return "cubic"; }
  int state_dim() const override { return 1; }
  int input_dim() const override { return 0; }
  std::vector<std::string> state_names() const override { return {"x"}; }
  std::vector<std::string> input_names() const override { return {}; }
  PlantState initial_state(const Pose2&) const override { return PlantState::Zero(1); }
  PlantState derivative(double t, const PlantState&, const PlantInput&) const override {
    PlantState d(1);
    d << t * t * t;
    return d;
  }
  PlantOutput output(double, const PlantState&) const override { return {}; }
};

PlantState integrate(const Plant& plant, PlantState x, const PlantInput& u, double t_end,
                     int steps) {
  const double dt = t_end / steps;
  for (int k = 0; k < steps; ++k) x = rk4_step(plant, k * dt, x, u, dt, 1);
  return x;
}

PlantInput input2(double a, double b) {
  PlantInput u(2);
  u << a, b;
  return u;
}

PlantState state_of(std::initializer_list<double> values) {
  PlantState x(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) x(i++) = v;
  return x;
}

void expect_names_match(const Plant& plant) {
  EXPECT_EQ(static_cast<int>(plant.state_names().size()), plant.state_dim());
  EXPECT_EQ(static_cast<int>(plant.input_names().size()), plant.input_dim());
}

// ---------------------------------------------------------------------------------------------
// RK4

TEST(Rk4, FourthOrderOnHarmonicOscillator) {
  const HarmonicPlant plant;
  const PlantInput none(0);
  PlantState x0(2);
  x0 << 1.0, 0.0;
  const double t_end = 2.0;
  const double e1 = std::abs(integrate(plant, x0, none, t_end, 20)(0) - std::cos(t_end));
  const double e2 = std::abs(integrate(plant, x0, none, t_end, 40)(0) - std::cos(t_end));
  EXPECT_GT(e1 / e2, 14.0);
  EXPECT_LT(e1 / e2, 18.0);
}

TEST(Rk4, FourthOrderOnTimeVaryingLinear) {
  const TimeVaryingPlant plant;
  const PlantInput none(0);
  const PlantState x0 = PlantState::Ones(1);
  const double t_end = 1.5;
  const double exact = std::exp(t_end * t_end / 2.0);
  const double e1 = std::abs(integrate(plant, x0, none, t_end, 15)(0) - exact);
  const double e2 = std::abs(integrate(plant, x0, none, t_end, 30)(0) - exact);
  EXPECT_GT(e1 / e2, 14.0);
  EXPECT_LT(e1 / e2, 18.0);
  EXPECT_LT(e2, 1e-5);
}

TEST(Rk4, OneStepIsSimpsonAndExactForCubic) {
  const CubicPlant plant;
  // int_1^3 t^3 dt = (81 - 1) / 4 = 20
  const PlantState x = rk4_step(plant, 1.0, PlantState::Zero(1), PlantInput(0), 2.0, 1);
  EXPECT_NEAR(x(0), 20.0, 1e-13);
}

TEST(Rk4, SubstepsEqualRepeatedCalls) {
  const TimeVaryingPlant plant;
  const PlantInput none(0);
  const PlantState x0 = PlantState::Constant(1, 0.7);
  const double t0 = 0.3;
  const double dt = 0.2;
  const PlantState sub = rk4_step(plant, t0, x0, none, dt, 2);
  const PlantState half = rk4_step(plant, t0, x0, none, dt / 2.0, 1);
  const PlantState two = rk4_step(plant, t0 + dt / 2.0, half, none, dt / 2.0, 1);
  EXPECT_DOUBLE_EQ(sub(0), two(0));
  // and substeps really refine: different from a single step
  EXPECT_NE(sub(0), rk4_step(plant, t0, x0, none, dt, 1)(0));
}

TEST(Rk4, InputIsHeld) {
  const DoubleIntegratorPlant plant;
  const PlantState x0 = state_of({1.0, 2.0, 0.5, -0.5});
  // p(t) = p0 + v0 t + a t^2 / 2 exactly (polynomial of degree 2)
  const PlantState x = rk4_step(plant, 0.0, x0, input2(2.0, -4.0), 0.5, 3);
  EXPECT_NEAR(x(0), 1.0 + 0.25 + 0.25, 1e-14);
  EXPECT_NEAR(x(1), 2.0 - 0.25 - 0.5, 1e-14);
  EXPECT_NEAR(x(2), 0.5 + 1.0, 1e-14);
  EXPECT_NEAR(x(3), -0.5 - 2.0, 1e-14);
}

// ---------------------------------------------------------------------------------------------
// Point plants

TEST(SingleIntegratorPlant, DerivativeIsInput) {
  const SingleIntegratorPlant plant;
  expect_names_match(plant);
  const PlantState x = plant.initial_state({3.0, -1.0, 2.0});
  ASSERT_EQ(x.size(), 2);
  EXPECT_EQ(x(0), 3.0);
  EXPECT_EQ(x(1), -1.0);
  const PlantState d = plant.derivative(0.0, x, input2(0.4, -0.2));
  EXPECT_EQ(d(0), 0.4);
  EXPECT_EQ(d(1), -0.2);
  const PlantOutput out = plant.output(0.0, x);
  EXPECT_EQ(out.position, Vec2(3.0, -1.0));
  EXPECT_EQ(out.heading_rad, 0.0);
}

TEST(DoubleIntegratorPlant, DerivativeAndOutput) {
  const DoubleIntegratorPlant plant;
  expect_names_match(plant);
  const PlantState x0 = plant.initial_state({3.0, -1.0, 2.0});
  EXPECT_EQ(x0, state_of({3.0, -1.0, 0.0, 0.0}));
  const PlantState x = state_of({1.0, 2.0, 0.3, -0.4});
  EXPECT_EQ(plant.derivative(0.0, x, input2(5.0, 6.0)), state_of({0.3, -0.4, 5.0, 6.0}));
  const PlantOutput out = plant.output(0.0, x);
  EXPECT_EQ(out.position, Vec2(1.0, 2.0));
  EXPECT_EQ(out.velocity, Vec2(0.3, -0.4));
}

// ---------------------------------------------------------------------------------------------
// Unicycle

TEST(UnicyclePlant, DerivativeAtQuarterTurn) {
  const UnicyclePlant plant({0.1});
  expect_names_match(plant);
  // theta = pi/2: heading +y, G is 0.1 m ahead, turning left moves G towards -x.
  const PlantState x = state_of({1.0, 2.0, kPi / 2.0});
  const PlantState d = plant.derivative(0.0, x, input2(2.0, 3.0));
  EXPECT_NEAR(d(0), -0.3, 1e-15);
  EXPECT_NEAR(d(1), 2.0, 1e-15);
  EXPECT_EQ(d(2), 3.0);
  const PlantOutput out = plant.output(0.0, x);
  EXPECT_EQ(out.position, Vec2(1.0, 2.0));
  EXPECT_EQ(out.heading_rad, kPi / 2.0);
}

TEST(UnicyclePlant, InitialStateAtPose) {
  const UnicyclePlant plant({0.1});
  EXPECT_EQ(plant.initial_state({1.0, 2.0, 0.5}), state_of({1.0, 2.0, 0.5}));
}

TEST(UnicyclePlant, AxleMidpointHasNoSideVelocity) {
  // seed 000 eq. (10): M = G - a e_h moves along the heading only.
  const double a = 0.1;
  const UnicyclePlant plant({a});
  const PlantState x = state_of({0.0, 0.0, 0.7});
  const PlantState d = plant.derivative(0.0, x, input2(0.8, -1.3));
  const double c = std::cos(0.7);
  const double s = std::sin(0.7);
  const Vec2 v_m = Vec2(d(0), d(1)) - a * d(2) * Vec2(-s, c);
  EXPECT_NEAR(v_m.dot(Vec2(-s, c)), 0.0, 1e-15);
  EXPECT_NEAR(v_m.dot(Vec2(c, s)), 0.8, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Dynamic WMR (derivations' parameter set: m_G = 10, I_G = 0.6, a = 0.1, b = 0.2, r = 0.05,
// so I_G + m_G a^2 = 0.7)

DynamicWmrParams wmr_params() { return {10.0, 0.6, 0.1, 0.2, 0.05}; }

TEST(DynamicWmrPlant, DerivativeByHand) {
  const DynamicWmrPlant plant(wmr_params());
  expect_names_match(plant);
  const PlantState x = state_of({0.0, 0.0, 0.0, 1.0, 2.0});
  const PlantState d = plant.derivative(0.0, x, input2(0.3, 0.1));
  EXPECT_NEAR(d(0), 1.0, 1e-15);
  EXPECT_NEAR(d(1), 0.2, 1e-15);
  EXPECT_NEAR(d(2), 2.0, 1e-15);
  // Theta' = a Omega^2 + (tau_R + tau_L)/(m_G r) = 0.4 + 0.8
  EXPECT_NEAR(d(3), 1.2, 1e-14);
  // Omega' = (-m_G a Omega Theta + b (tau_R - tau_L)/r)/0.7 = (-2 + 0.8)/0.7 = -12/7
  EXPECT_NEAR(d(4), -12.0 / 7.0, 1e-14);
}

TEST(DynamicWmrPlant, MatricesNAndB) {
  const DynamicWmrPlant plant(wmr_params());
  const PlantState x = state_of({0.3, -0.2, 1.1, 0.6, -0.9});
  const PlantState d0 = plant.derivative(0.0, x, input2(0.0, 0.0));
  const PlantState dr = plant.derivative(0.0, x, input2(1.0, 0.0));
  const PlantState dl = plant.derivative(0.0, x, input2(0.0, 1.0));
  // N = [[1/(m_G r), 1/(m_G r)], [b/(r 0.7), -b/(r 0.7)]] = [[2, 2], [40/7, -40/7]]
  EXPECT_NEAR(dr(3) - d0(3), 2.0, 1e-13);
  EXPECT_NEAR(dl(3) - d0(3), 2.0, 1e-13);
  EXPECT_NEAR(dr(4) - d0(4), 40.0 / 7.0, 1e-13);
  EXPECT_NEAR(dl(4) - d0(4), -40.0 / 7.0, 1e-13);
  // with tau = 0, v0' = B v0, B = [[0, a Omega], [-m_G a Omega/0.7, 0]]
  const double omega = -0.9;
  const double theta_v = 0.6;
  EXPECT_NEAR(d0(3), 0.1 * omega * omega, 1e-15);
  EXPECT_NEAR(d0(4), -10.0 * 0.1 * omega * theta_v / 0.7, 1e-15);
}

TEST(DynamicWmrPlant, OutputVelocityIsPositionDerivative) {
  const DynamicWmrPlant plant(wmr_params());
  const PlantState x = state_of({0.3, -0.2, 1.1, 0.6, -0.9});
  const PlantState d = plant.derivative(0.0, x, input2(0.2, 0.1));
  const PlantOutput out = plant.output(0.0, x);
  EXPECT_NEAR(out.velocity(0), d(0), 1e-15);
  EXPECT_NEAR(out.velocity(1), d(1), 1e-15);
  EXPECT_EQ(out.position, Vec2(0.3, -0.2));
  EXPECT_EQ(out.heading_rad, 1.1);
  EXPECT_EQ(plant.initial_state({1.0, 2.0, 3.0}), state_of({1.0, 2.0, 3.0, 0.0, 0.0}));
}

double wmr_kinetic_energy(const PlantState& x) {
  return 0.5 * (10.0 * x(3) * x(3) + 0.7 * x(4) * x(4));
}

// Wheel speeds E^T v0 = [(Theta + b Omega)/r, (Theta - b Omega)/r]: with Bbar skew, (16) gives
// d/dt (1/2 v0^T M v0) = v0^T E tau = tau . [phiR', phiL'].
double wmr_power(const PlantState& x, const PlantInput& tau) {
  return tau(0) * (x(3) + 0.2 * x(4)) / 0.05 + tau(1) * (x(3) - 0.2 * x(4)) / 0.05;
}

TEST(DynamicWmrPlant, KineticEnergyRateIsInputPower) {
  const DynamicWmrPlant plant(wmr_params());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  for (int i = 0; i < 20; ++i) {
    const PlantState x = state_of({uni(rng), uni(rng), uni(rng), uni(rng), uni(rng)});
    const PlantInput tau = input2(uni(rng), uni(rng));
    const PlantState d = plant.derivative(0.0, x, tau);
    const double rate = 10.0 * x(3) * d(3) + 0.7 * x(4) * d(4);
    EXPECT_NEAR(rate, wmr_power(x, tau), 1e-12 * (1.0 + std::abs(rate)));
  }
}

TEST(DynamicWmrPlant, EnergyBalanceAlongTrajectory) {
  const DynamicWmrPlant plant(wmr_params());
  PlantState x = state_of({0.0, 0.0, 0.2, 0.3, 0.5});
  const double dt = 1e-3;
  const double e0 = wmr_kinetic_energy(x);
  double work = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * dt;
    const PlantInput tau = input2(0.05 * std::sin(t), 0.04 * std::cos(2.0 * t));
    const PlantState next = rk4_step(plant, t, x, tau, dt, 1);
    // Simpson on the power with the midpoint from a half step: O(dt^5) per step.
    const PlantState mid = rk4_step(plant, t, x, tau, dt / 2.0, 1);
    work += dt / 6.0 * (wmr_power(x, tau) + 4.0 * wmr_power(mid, tau) + wmr_power(next, tau));
    x = next;
  }
  const double e1 = wmr_kinetic_energy(x);
  EXPECT_GT(std::abs(e1 - e0), 1e-3);  // the torques really did work
  EXPECT_NEAR(e1 - e0, work, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Slip WMR (default parameters: m_G = 10, I_G = 0.5, m_W = 0.5, I_W = 2.5e-3, I_D = 1.25e-3,
// a = 0.05, b = 0.15, r = 0.05)

TEST(SlipWmrMatrices, TableValues) {
  const SlipWmrMatrices m = slip_wmr_matrices(SlipWmrParams{}, 2.0);
  // m11 = 10 (6.25e-4 + 6.944e-5) + (0.0025/0.09) 0.5025 + 1.25e-3 + 2.5e-3
  EXPECT_NEAR(m.M(0, 0), 0.02465277777777778, 1e-15);
  EXPECT_NEAR(m.M(0, 1), -0.008402777777777778, 1e-15);
  EXPECT_EQ(m.M(1, 0), m.M(0, 1));
  EXPECT_EQ(m.M(1, 1), m.M(0, 0));
  // beta = m_G a r^2/(2b) = 1/240; B = beta omega [[0, 1], [-1, 0]]
  EXPECT_NEAR(m.B(0, 1), 2.0 / 240.0, 1e-16);
  EXPECT_NEAR(m.B(1, 0), -2.0 / 240.0, 1e-16);
  EXPECT_EQ(m.B(0, 0), 0.0);
  EXPECT_EQ(m.B(1, 1), 0.0);
  EXPECT_NEAR(m.D(0, 1), 2.0 / 240.0 / 0.05, 1e-15);
  EXPECT_NEAR(m.D(1, 0), -2.0 / 240.0 / 0.05, 1e-15);
  EXPECT_NEAR(m.Q(0, 0), 0.4430555555555556, 1e-15);
  EXPECT_NEAR(m.Q(0, 1), -0.16805555555555557, 1e-15);
  EXPECT_EQ(m.Q(1, 1), m.Q(0, 0));
  EXPECT_EQ(m.Q(1, 0), m.Q(0, 1));
  // C = -(r/2)(m_G + 2 m_W) omega [1, 1] = -0.025 * 11 * 2
  EXPECT_NEAR(m.C(0), -0.55, 1e-15);
  EXPECT_NEAR(m.C(1), -0.55, 1e-15);
  // G = m_G a r/(2b) [1, -1] = 1/12 [1, -1]
  EXPECT_NEAR(m.G(0), 1.0 / 12.0, 1e-15);
  EXPECT_NEAR(m.G(1), -1.0 / 12.0, 1e-15);
}

TEST(SlipWmrMatrices, MassMatrixFactorisation) {
  // Independent of m11, m12: M = T^T diag(m_a, I_a) T (derivations section 2).
  SlipWmrParams p;
  p.a_m = 0.07;
  p.b_m = 0.18;
  p.r_m = 0.06;
  p.m_W_kg = 0.8;
  const double r = p.r_m;
  const double b = p.b_m;
  Mat2 t;
  t << r / 2.0, r / 2.0, r / (2.0 * b), -r / (2.0 * b);
  const double m_a = p.m_G_kg + 2.0 * p.m_W_kg + 2.0 * p.I_W_kgm2 / (r * r);
  const double i_a = p.I_G_kgm2 + 2.0 * p.I_D_kgm2 + p.m_G_kg * p.a_m * p.a_m +
                     2.0 * b * b * (p.m_W_kg + p.I_W_kgm2 / (r * r));
  const Mat2 expected = t.transpose() * Vec2(m_a, i_a).asDiagonal() * t;
  const SlipWmrMatrices m = slip_wmr_matrices(p, -0.4);
  EXPECT_LT((m.M - expected).norm(), 1e-15);
  // M does not depend on omega; B is linear in it.
  EXPECT_EQ(slip_wmr_matrices(p, 3.0).M, m.M);
  EXPECT_LT((slip_wmr_matrices(p, -0.8).B - 2.0 * m.B).norm(), 1e-16);
  // Q = S1^T Mbar S2 differs from M = S1^T Mbar S1 only in the wheel rows: Q = (M - I_W I)/r.
  EXPECT_LT((m.Q - (m.M - p.I_W_kgm2 * Mat2::Identity()) / r).norm(), 1e-13);
}

TEST(SlipWmrPlant, KinematicsWithSlipByHand) {
  SlipWmrParams p;  // a = 0.05, b = 0.15, r = 0.05
  SlipSignals sig;
  sig.gamma_rate_right = Signal::constant(0.3);
  sig.gamma_rate_left = Signal::constant(-0.3);
  sig.eta_rate = Signal::constant(0.1);
  const SlipWmrPlant plant(p, std::move(sig));
  expect_names_match(plant);
  // phiR' = 4, phiL' = 2: delta = 0.05 * 3 = 0.15; omega = 0.05 * 2/0.3 + 0.6/0.3 = 1/3 + 2
  const PlantState x = state_of({1.0, 2.0, 0.0, 4.0, 2.0});
  const PlantState d = plant.derivative(0.5, x, input2(0.0, 0.0));
  const double omega = 1.0 / 3.0 + 2.0;
  EXPECT_NEAR(d(2), omega, 1e-14);
  EXPECT_NEAR(d(0), 0.15, 1e-15);
  EXPECT_NEAR(d(1), 0.05 * omega + 0.1, 1e-15);
  const PlantOutput out = plant.output(0.5, x);
  EXPECT_NEAR(out.velocity(0), d(0), 1e-15);
  EXPECT_NEAR(out.velocity(1), d(1), 1e-15);
  EXPECT_EQ(out.position, Vec2(1.0, 2.0));
  EXPECT_EQ(out.heading_rad, 0.0);
  EXPECT_EQ(plant.initial_state({1.0, 2.0, 0.3}), state_of({1.0, 2.0, 0.3, 0.0, 0.0}));
}

TEST(SlipWmrPlant, KinematicsRotateWithHeading) {
  SlipSignals sig;
  sig.eta_rate = Signal::constant(0.2);
  const SlipWmrPlant plant(SlipWmrParams{}, std::move(sig));
  // theta = pi/2, equal wheel speeds 2 rad/s: delta = 0.1 along +y, eta' = 0.2 along -x.
  const PlantState d =
      plant.derivative(0.0, state_of({0.0, 0.0, kPi / 2.0, 2.0, 2.0}), input2(0.0, 0.0));
  EXPECT_NEAR(d(0), -0.2, 1e-15);
  EXPECT_NEAR(d(1), 0.1, 1e-15);
  EXPECT_NEAR(d(2), 0.0, 1e-15);
}

TEST(SlipWmrPlant, DisturbanceActsAgainstTheInputTorque) {
  SlipSignals sig;
  sig.torque_disturbance_right = Signal::constant(0.02);
  sig.torque_disturbance_left = Signal::constant(-0.01);
  const SlipWmrPlant disturbed(SlipWmrParams{}, std::move(sig));
  const SlipWmrPlant clean(SlipWmrParams{}, SlipSignals{});
  const PlantState x = state_of({0.0, 0.0, 0.4, 3.0, -1.0});
  const PlantState a = disturbed.derivative(0.0, x, input2(0.1, 0.2));
  const PlantState b = clean.derivative(0.0, x, input2(0.08, 0.21));
  EXPECT_LT((a - b).norm(), 1e-14);
}

TEST(SlipWmrPlant, SlipAccelerationEntersThroughQAndG) {
  // gamma'' and eta'' are the rates of the slip-rate signals: at t = 0 a sine has value 0 and
  // rate 2 pi f A, so only Q gamma'' and G eta'' act.
  const double f = 0.5;
  SlipSignals sig;
  sig.gamma_rate_right = Signal::sinusoid(0.0, 0.1, f, 0.0);
  sig.eta_rate = Signal::sinusoid(0.0, 0.2, f, 0.0);
  const SlipWmrParams p;
  const SlipWmrPlant slipping(p, std::move(sig));
  const SlipWmrPlant clean(p, SlipSignals{});
  const PlantState x = state_of({0.0, 0.0, 0.0, 1.0, 1.0});
  const PlantState a = slipping.derivative(0.0, x, input2(0.0, 0.0));
  const PlantState b = clean.derivative(0.0, x, input2(0.0, 0.0));
  const double w = 2.0 * kPi * f;
  const SlipWmrMatrices m = slip_wmr_matrices(p, 0.0);
  const Vec2 expected = -m.M.inverse() * (m.Q * Vec2(0.1 * w, 0.0) + m.G * (0.2 * w));
  EXPECT_NEAR(a(3) - b(3), expected(0), 1e-12);
  EXPECT_NEAR(a(4) - b(4), expected(1), 1e-12);
  EXPECT_LT((a.head(3) - b.head(3)).norm(), 1e-15);
}

TEST(SlipWmrPlant, WithoutSlipEnergyRateIsInputPower) {
  // B is skew, so with zero slip d/dt (1/2 v^T M v) = v^T tau.
  const SlipWmrParams p;
  const SlipWmrPlant plant(p, SlipSignals{});
  const Mat2 m = slip_wmr_matrices(p, 0.0).M;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-5.0, 5.0);
  for (int i = 0; i < 20; ++i) {
    const PlantState x = state_of({uni(rng), uni(rng), uni(rng), uni(rng), uni(rng)});
    const PlantInput tau = input2(0.1 * uni(rng), 0.1 * uni(rng));
    const PlantState d = plant.derivative(0.0, x, tau);
    const Vec2 v = x.tail(2);
    const double rate = v.dot(m * Vec2(d.tail(2)));
    EXPECT_NEAR(rate, v.dot(Vec2(tau(0), tau(1))), 1e-12);
  }
}

TEST(SlipWmrPlant, WithoutSlipOrWheelMassEqualsDynamicWmr) {
  // With m_W = I_W = 0: M = T^T diag(m_G, I_G + 2 I_D + m_G a^2) T, T^-T B T^-1 = Bbar and
  // T^-T = E, so (23) with zero slip is exactly (16) with I_G -> I_G + 2 I_D, via v0 = T v.
  SlipWmrParams sp;
  sp.m_W_kg = 0.0;
  sp.I_W_kgm2 = 0.0;
  const SlipWmrPlant slip(sp, SlipSignals{});
  DynamicWmrParams dp{sp.m_G_kg, sp.I_G_kgm2 + 2.0 * sp.I_D_kgm2, sp.a_m, sp.b_m, sp.r_m};
  const DynamicWmrPlant wmr(dp);
  const double r = sp.r_m;
  const double b = sp.b_m;
  PlantState xs = state_of({0.5, -0.3, 0.2, 6.0, 2.0});
  PlantState xd = state_of({0.5, -0.3, 0.2, r * (6.0 + 2.0) / 2.0, r * (6.0 - 2.0) / (2.0 * b)});
  const double dt = 0.01;
  for (int k = 0; k < 500; ++k) {
    const double t = k * dt;
    const PlantInput tau = input2(0.02 * std::sin(3.0 * t), 0.015 * std::cos(t));
    xs = rk4_step(slip, t, xs, tau, dt, 1);
    xd = rk4_step(wmr, t, xd, tau, dt, 1);
  }
  EXPECT_GT(std::abs(xs(2) - 0.2), 0.1);  // it did turn
  EXPECT_LT((xs.head(3) - xd.head(3)).norm(), 1e-10);
  EXPECT_NEAR(r * (xs(3) + xs(4)) / 2.0, xd(3), 1e-10);
  EXPECT_NEAR(r * (xs(3) - xs(4)) / (2.0 * b), xd(4), 1e-10);
  const PlantOutput os = slip.output(5.0, xs);
  const PlantOutput od = wmr.output(5.0, xd);
  EXPECT_LT((os.velocity - od.velocity).norm(), 1e-10);
}

}  // namespace
}  // namespace formation
