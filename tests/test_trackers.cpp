#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/control/tracker.hpp"
#include "core/model/plants.hpp"

namespace formation {
namespace {

PlantInput compute(const Tracker& tracker, double t_s, const PlantState& x, const Vec2& command) {
  TrackerInput in;
  in.t_s = t_s;
  in.x = &x;
  in.command = command;
  ControllerState state = tracker.initial_state();
  EXPECT_TRUE(state.empty()) << tracker.type_name() << " is stateless";
  return tracker.compute(in, state);
}

PlantState state_of(std::initializer_list<double> values) {
  PlantState x(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) x(i++) = v;
  return x;
}

DynamicWmrParams wmr_params() { return {10.0, 0.6, 0.1, 0.2, 0.05}; }

// p_G'' of the dynamic WMR from (13) and the state derivative:
// p'' = Theta' e_h + Theta Omega e_n + a Omega' e_n - a Omega^2 e_h.
Vec2 wmr_acceleration(const DynamicWmrPlant& plant, const PlantState& x, const PlantInput& u) {
  const PlantState d = plant.derivative(0.0, x, u);
  const double a = plant.params().a_m;
  const Vec2 e_h(std::cos(x(2)), std::sin(x(2)));
  const Vec2 e_n(-e_h(1), e_h(0));
  return (d(3) - a * x(4) * x(4)) * e_h + (x(3) * x(4) + a * d(4)) * e_n;
}

// p'' by a second-order forward difference of the output velocity along RK4 steps with the
// input held: independent of any formula for p''.
Vec2 finite_difference_acceleration(const Plant& plant, double t, const PlantState& x,
                                    const PlantInput& u, double h) {
  const PlantState x1 = rk4_step(plant, t, x, u, h, 1);
  const PlantState x2 = rk4_step(plant, t + h, x1, u, h, 1);
  const Vec2 v0 = plant.output(t, x).velocity;
  const Vec2 v1 = plant.output(t + h, x1).velocity;
  const Vec2 v2 = plant.output(t + 2.0 * h, x2).velocity;
  return (-3.0 * v0 + 4.0 * v1 - v2) / (2.0 * h);
}

TEST(DirectTracker, CommandIsInput) {
  DirectTracker tracker;
  const PlantInput u = compute(tracker, 0.0, state_of({1.0, 2.0}), Vec2(0.3, -0.7));
  ASSERT_EQ(u.size(), 2);
  EXPECT_EQ(u(0), 0.3);
  EXPECT_EQ(u(1), -0.7);
}

// ---------------------------------------------------------------------------------------------
// Kinematic FL, eq. (28)

TEST(KinematicFlTracker, HandCaseAtQuarterTurn) {
  KinematicFlTracker tracker({0.1});
  // theta = pi/2: a command along +x is sideways, so Theta = 0 and Omega = -u_x/a.
  const PlantInput v = compute(tracker, 0.0, state_of({0.0, 0.0, kPi / 2.0}), Vec2(1.0, 0.0));
  EXPECT_NEAR(v(0), 0.0, 1e-15);
  EXPECT_NEAR(v(1), -10.0, 1e-14);
  const PlantInput w = compute(tracker, 0.0, state_of({0.0, 0.0, kPi / 2.0}), Vec2(0.0, 0.5));
  EXPECT_NEAR(w(0), 0.5, 1e-15);
  EXPECT_NEAR(w(1), 0.0, 1e-15);
}

TEST(KinematicFlTracker, OutputVelocityEqualsCommand) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-3.0, 3.0);
  for (double a : {0.1, -0.2, 0.05}) {
    const UnicyclePlant plant({a});
    KinematicFlTracker tracker({a});
    for (int i = 0; i < 20; ++i) {
      const PlantState x = state_of({uni(rng), uni(rng), uni(rng)});
      const Vec2 command(uni(rng), uni(rng));
      const PlantState d = plant.derivative(0.0, x, compute(tracker, 0.0, x, command));
      EXPECT_NEAR(d(0), command(0), 1e-13);
      EXPECT_NEAR(d(1), command(1), 1e-13);
    }
  }
}

TEST(KinematicFlTracker, ClosedLoopConvergesExponentially) {
  // u = -k (p - p*) held over each step gives p - p* = e0 (1 - k dt)^n, up to the heading
  // turning within a step (S(th) changes while S^-1 u is held).
  const UnicyclePlant plant({0.1});
  KinematicFlTracker tracker({0.1});
  const Vec2 target(1.0, -0.5);
  const double k = 2.0;
  const double dt = 0.001;
  PlantState x = plant.initial_state({0.0, 0.0, 0.3});
  for (int step = 0; step < 1000; ++step) {
    const Vec2 p = plant.output(step * dt, x).position;
    x = rk4_step(plant, step * dt, x, compute(tracker, step * dt, x, -k * (p - target)), dt, 1);
  }
  const Vec2 e = plant.output(1.0, x).position - target;
  const Vec2 expected = -target * std::pow(1.0 - k * dt, 1000);
  EXPECT_LT((e - expected).norm(), 3e-3 * expected.norm());
}

// ---------------------------------------------------------------------------------------------
// Dynamic FL, eq. (37)

TEST(DynamicFlTracker, HandCaseAtRest) {
  DynamicFlTracker tracker(wmr_params());
  const PlantState rest = state_of({0.0, 0.0, 0.0, 0.0, 0.0});
  // u along the heading: tau_R + tau_L = r m_G u_t = 0.5, no turning torque.
  const PlantInput f = compute(tracker, 0.0, rest, Vec2(1.0, 0.0));
  EXPECT_NEAR(f(0), 0.25, 1e-15);
  EXPECT_NEAR(f(1), 0.25, 1e-15);
  // u sideways: tau_R - tau_L = (r/b)(I_G + m_G a^2) u_n / a = 0.25 * 0.7 / 0.1 = 1.75.
  const PlantInput s = compute(tracker, 0.0, rest, Vec2(0.0, 1.0));
  EXPECT_NEAR(s(0), 0.875, 1e-14);
  EXPECT_NEAR(s(1), -0.875, 1e-14);
}

TEST(DynamicFlTracker, AccelerationEqualsCommand) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  DynamicWmrParams other{7.0, 0.3, -0.15, 0.25, 0.08};
  for (const DynamicWmrParams& p : {wmr_params(), other}) {
    const DynamicWmrPlant plant(p);
    DynamicFlTracker tracker(p);
    for (int i = 0; i < 20; ++i) {
      const PlantState x = state_of({uni(rng), uni(rng), uni(rng), uni(rng), uni(rng)});
      const Vec2 command(uni(rng), uni(rng));
      const PlantInput tau = compute(tracker, 0.0, x, command);
      EXPECT_LT((wmr_acceleration(plant, x, tau) - command).norm(), 1e-12);
      EXPECT_LT((finite_difference_acceleration(plant, 0.0, x, tau, 1e-4) - command).norm(), 1e-5);
    }
  }
}

TEST(DynamicFlTracker, ClosedLoopConvergesToSetpoint) {
  // u = -k1 (p - p*) - k2 p' with k1 = 4, k2 = 4: e'' + 4 e' + 4 e = 0, a double pole at -2,
  // so from rest e(t) = e0 (1 + 2 t) exp(-2 t).
  const DynamicWmrPlant plant(wmr_params());
  DynamicFlTracker tracker(wmr_params());
  const Vec2 target(1.0, 0.5);
  const double dt = 0.001;
  PlantState x = plant.initial_state({0.0, 0.0, 0.0});
  Vec2 error_at_1s = Vec2::Zero();
  for (int step = 0; step < 10000; ++step) {
    const double t = step * dt;
    if (step == 1000) error_at_1s = plant.output(t, x).position - target;
    const PlantOutput out = plant.output(t, x);
    const Vec2 u = -4.0 * (out.position - target) - 4.0 * out.velocity;
    x = rk4_step(plant, t, x, compute(tracker, t, x, u), dt, 1);
  }
  const Vec2 expected_at_1s = -target * 3.0 * std::exp(-2.0);
  EXPECT_LT((error_at_1s - expected_at_1s).norm(), 1e-2 * expected_at_1s.norm());
  const PlantOutput final_out = plant.output(10.0, x);
  EXPECT_LT((final_out.position - target).norm(), 1e-6);
  EXPECT_LT(final_out.velocity.norm(), 1e-6);
  EXPECT_TRUE(x.allFinite());
}

// ---------------------------------------------------------------------------------------------
// Slip WMR FL (nominal, slip-free model)

// p'' of the slip-free slip WMR: p' = R(th) P1 v, so p'' = omega R J2 P1 v + R P1 v'.
Vec2 slip_free_acceleration(const SlipWmrPlant& plant, const PlantState& x, const PlantInput& u) {
  const SlipWmrParams& p = plant.params();
  const double r = p.r_m;
  const double a = p.a_m;
  const double b = p.b_m;
  Mat2 p1;
  p1 << r / 2.0, r / 2.0, a * r / (2.0 * b), -a * r / (2.0 * b);
  const PlantState d = plant.derivative(0.0, x, u);
  const Vec2 v(x(3), x(4));
  const Vec2 v_dot(d(3), d(4));
  const Mat2 rot = rotation(x(2));
  return d(2) * rot * quarter_turn() * p1 * v + rot * p1 * v_dot;
}

TEST(SlipWmrFlTracker, AccelerationEqualsCommandWithoutSlip) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  SlipWmrParams other;
  other.a_m = -0.08;
  other.m_W_kg = 1.2;
  other.I_G_kgm2 = 0.9;
  for (const SlipWmrParams& p : {SlipWmrParams{}, other}) {
    const SlipWmrPlant plant(p, SlipSignals{});
    SlipWmrFlTracker tracker(p);
    for (int i = 0; i < 20; ++i) {
      const PlantState x =
          state_of({uni(rng), uni(rng), uni(rng), 10.0 * uni(rng), 10.0 * uni(rng)});
      const Vec2 command(uni(rng), uni(rng));
      const PlantInput tau = compute(tracker, 0.0, x, command);
      EXPECT_LT((slip_free_acceleration(plant, x, tau) - command).norm(), 1e-11);
      EXPECT_LT((finite_difference_acceleration(plant, 0.0, x, tau, 1e-4) - command).norm(), 1e-5);
    }
  }
}

TEST(SlipWmrFlTracker, SlipIsNotCompensated) {
  // Lateral slip acceleration eta'' acts through G: the nominal law no longer gives p'' = u.
  SlipSignals sig;
  sig.eta_rate = Signal::sinusoid(0.0, 0.05, 1.0, 0.0);
  const SlipWmrParams p;
  const SlipWmrPlant plant(p, std::move(sig));
  SlipWmrFlTracker tracker(p);
  const PlantState x = state_of({0.0, 0.0, 0.0, 4.0, 3.0});
  const Vec2 command(0.2, 0.1);
  const Vec2 acc =
      finite_difference_acceleration(plant, 0.0, x, compute(tracker, 0.0, x, command), 1e-4);
  EXPECT_GT((acc - command).norm(), 1e-2);
}

TEST(SlipWmrFlTracker, ClosedLoopConvergesToSetpointWithoutSlip) {
  const SlipWmrParams p;
  const SlipWmrPlant plant(p, SlipSignals{});
  SlipWmrFlTracker tracker(p);
  const Vec2 target(-0.5, 0.8);
  const double dt = 0.001;
  PlantState x = plant.initial_state({0.0, 0.0, 1.0});
  for (int step = 0; step < 10000; ++step) {
    const double t = step * dt;
    const PlantOutput out = plant.output(t, x);
    const Vec2 u = -4.0 * (out.position - target) - 4.0 * out.velocity;
    x = rk4_step(plant, t, x, compute(tracker, t, x, u), dt, 1);
  }
  const PlantOutput final_out = plant.output(10.0, x);
  EXPECT_LT((final_out.position - target).norm(), 1e-6);
  EXPECT_LT(final_out.velocity.norm(), 1e-6);
}

}  // namespace
}  // namespace formation
