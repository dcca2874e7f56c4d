// Seed 002: DC-motor WMR (eq. 4-11), saturated kinematic law (39), MRAC (13)-(37), LQI (40)-(46).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/seeds/seed002_dc_motor.hpp"
#include "core/trajectory.hpp"

namespace formation {
namespace {

using seed002::DcMotorWmrParams;
using seed002::DcMotorWmrPlant;

constexpr double kDt = 1e-3;  // control period of every closed loop below (s)

PlantState state_of(std::initializer_list<double> values) {
  PlantState x(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) x(i++) = v;
  return x;
}

Catalog seed002_catalog() {
  Catalog c;
  add_seed002_kinds(c);
  return c;
}

const TrackerKind& tracker_kind(const Catalog& c, const std::string& name) {
  for (const TrackerKind& k : c.trackers) {
    if (k.name == name) return k;
  }
  throw std::runtime_error("no tracker kind " + name);
}

// A plant and a tracker built through the catalogue factories, as a scenario would.
struct Robot {
  std::unique_ptr<Plant> plant;
  std::unique_ptr<Tracker> tracker;
  ControllerState state;  // the tracker's, advanced by each compute
  PlantInput input_max;   // the motors' voltage limits (the plant applies at most these)
};

// The motors' supply, as in configs/seeds/seed002_*.yaml (assumed: the seed gives no limit, and
// its claim runs are without one; make_robot's default).
constexpr double kVoltageLimitV = 24.0;

Robot make_robot(
    const std::string& tracker_name, double perturbation,
    const std::vector<std::pair<std::string, std::vector<double>>>& tracker_values = {},
    double voltage_limit_v = 0.0) {
  const Catalog c = seed002_catalog();
  const PlantKind& pk = c.plants.at(0);
  Params plant_params = pk.defaults;
  plant_params.set("perturbation", {perturbation});
  const TrackerKind& tk = tracker_kind(c, tracker_name);
  Params params = tk.defaults;
  for (const auto& [key, value] : tracker_values) params.set(key, value);
  Robot r;
  r.plant = pk.make(PlantContext{plant_params});
  if (voltage_limit_v > 0.0) r.input_max = make_plant_input(voltage_limit_v, voltage_limit_v);
  r.tracker = tk.make(TrackerContext{params, plant_params, *r.plant, kDt, r.input_max});
  r.state = r.tracker->initial_state();
  return r;
}

// Performance indices of seed 002 Table II, per axis, of the error p_r - h.
struct LoopResult {
  Vec2 ise = Vec2::Zero();   // int e^2 dt (m^2 s)
  Vec2 iae = Vec2::Zero();   // int |e| dt (m s)
  Vec2 itae = Vec2::Zero();  // int t |e| dt (m s^2)
  Vec2 mse = Vec2::Zero();   // ise / T (m^2)
  double max_error_m = 0.0;
  double final_error_m = 0.0;
  double tail_rms_m = 0.0;  // RMS of |e| over the last quarter of the run
  PlantState final_state;
  long saturated_steps = 0;    // steps on which the tracker asked for more than the limit
  double max_applied_v = 0.0;  // the largest voltage the motors got
};

// Closed loop as the simulator runs it: the reference is the agent's virtual double integrator
// p_r' = v_r, v_r' = u, u = a_d - kp (p_r - p_d) - kv (v_r - v_d), integrated exactly with u
// held, started at the desired state (kp = 1, kv = 2). The robot starts at rest with h on the
// trajectory's start and heading theta0.
LoopResult run_loop(Robot& robot, const Trajectory& trajectory, double duration_s,
                    double theta0 = 0.0, double indices_from_s = 0.0) {
  const double kp = 1.0;
  const double kv = 2.0;
  const TrajectorySample s0 = trajectory.sample(0.0);
  Vec2 p_r = s0.p;
  Vec2 v_r = s0.v;
  PlantState x = robot.plant->initial_state(Pose2{s0.p.x(), s0.p.y(), theta0});
  const int steps = static_cast<int>(std::lround(duration_s / kDt));
  const int tail_start = steps - steps / 4;
  LoopResult r;
  double tail_sum = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    const TrajectorySample d = trajectory.sample(t);
    const Vec2 u = d.a - kp * (p_r - d.p) - kv * (v_r - d.v);
    const PlantOutput out = robot.plant->output(t, x);
    const Vec2 e = p_r - out.position;
    if (t >= indices_from_s - 1e-12) {
      r.ise += e.cwiseAbs2() * kDt;
      r.iae += e.cwiseAbs() * kDt;
      r.itae += t * e.cwiseAbs() * kDt;
      r.max_error_m = std::max(r.max_error_m, e.norm());
    }
    if (k >= tail_start) tail_sum += e.squaredNorm();
    TrackerInput in;
    in.t_s = t;
    in.dt_s = kDt;
    in.x = &x;
    in.output = out;
    in.reference = {p_r, v_r, u};
    PlantInput uc = robot.tracker->compute(in, robot.state);
    if (saturate(uc, robot.input_max)) ++r.saturated_steps;
    r.max_applied_v = std::max(r.max_applied_v, uc.cwiseAbs().maxCoeff());
    x = rk4_step(*robot.plant, t, x, uc, kDt, 1);
    p_r += v_r * kDt + 0.5 * u * kDt * kDt;
    v_r += u * kDt;
    if (!x.allFinite() || x.head(2).norm() > 1e4) {  // diverged: charge the rest of the run
      const double rest = duration_s - t;
      r.ise += Vec2::Constant(1e8 * rest);
      r.iae += Vec2::Constant(1e4 * rest);
      r.max_error_m = 1e4;
      tail_sum = 1e8 * (steps - tail_start);
      break;
    }
  }
  r.mse = r.ise / duration_s;
  r.final_error_m = (p_r - robot.plant->output(duration_s, x).position).norm();
  r.tail_rms_m = std::sqrt(tail_sum / (steps - tail_start));
  r.final_state = x;
  return r;
}

void print(const char* name, const LoopResult& r) {
  std::printf("  %-26s ISE %.3e %.3e  IAE %.3e %.3e  ITAE %.3e %.3e  MSE %.3e %.3e  max %.3e\n",
              name, r.ise(0), r.ise(1), r.iae(0), r.iae(1), r.itae(0), r.itae(1), r.mse(0),
              r.mse(1), r.max_error_m);
}

// ---------------------------------------------------------------------------------------------
// Plant, eq. (4)-(11)

TEST(Seed002Plant, SectionVMatrices) {
  const DcMotorWmrParams p;
  const Mat2 m = seed002::mass_matrix(p);
  EXPECT_NEAR(m(0, 0), 38.0, 1e-12);    // 36 + 2
  EXPECT_NEAR(m(1, 1), 19.995, 1e-12);  // 15.625 + 0.005 + 3.24 + 1.125
  EXPECT_EQ(m(0, 1), 0.0);
  const Mat2 f = seed002::damping_matrix(p, 2.0);
  EXPECT_NEAR(f(0, 0), 2.0 * 2.59 / 0.0225, 1e-9);  // 230.2 N s/m
  EXPECT_NEAR(f(1, 1), 129.5, 1e-9);                // 2 K2 b^2 / r^2
  EXPECT_NEAR(f(0, 1), 36.0 * 0.3 * 2.0, 1e-12);    // m_c d w, P_c behind P_o
  EXPECT_NEAR(f(1, 0), -21.6, 1e-12);
  const Mat2 b = seed002::input_matrix(p);
  EXPECT_NEAR(b(0, 0), 48.0, 1e-12);
  EXPECT_NEAR(b(1, 1), -36.0, 1e-12);
  const Mat2 b_inv = b.inverse();
  EXPECT_NEAR(b_inv(0, 0), 0.0104167, 1e-7);
  EXPECT_NEAR(b_inv(0, 1), 0.0138889, 1e-7);
  EXPECT_NEAR(b_inv(1, 1), -0.0138889, 1e-7);
}

TEST(Seed002Plant, OutputIsPointAheadAndItsVelocity) {
  const DcMotorWmrPlant plant{DcMotorWmrParams{}};
  const PlantState x0 = plant.initial_state(Pose2{1.0, -2.0, 0.7});
  const PlantOutput o0 = plant.output(0.0, x0);
  EXPECT_NEAR(o0.position.x(), 1.0, 1e-12);
  EXPECT_NEAR(o0.position.y(), -2.0, 1e-12);
  EXPECT_NEAR(o0.heading_rad, 0.7, 1e-12);
  EXPECT_NEAR(std::hypot(x0(0) - 1.0, x0(1) + 2.0), 0.3, 1e-12);  // P_o a = 0.3 m behind h
  EXPECT_EQ(x0(3), 0.0);
  // Output velocity vs a second-order forward difference of the output position along RK4 steps.
  const PlantState x = state_of({0.5, 0.2, 0.4, 1.3, -0.8});
  PlantInput u(2);
  u << 30.0, 10.0;
  const double h = 1e-6;
  const PlantState x1 = rk4_step(plant, 0.0, x, u, h, 1);
  const PlantState x2 = rk4_step(plant, h, x1, u, h, 1);
  const Vec2 fd = (-3.0 * plant.output(0.0, x).position + 4.0 * plant.output(h, x1).position -
                   plant.output(2.0 * h, x2).position) /
                  (2.0 * h);
  EXPECT_NEAR((fd - plant.output(0.0, x).velocity).norm(), 0.0, 2e-9);  // measured 2.0e-10
}

TEST(Seed002Plant, PerturbationScalesMassAndDampingNotMotorGain) {
  DcMotorWmrParams nominal;
  DcMotorWmrParams perturbed;
  perturbed.perturbation = 0.3;
  const DcMotorWmrPlant pn(nominal), pp(perturbed);
  PlantInput u(2);
  u << 12.0, -4.0;
  PlantInput zero(2);
  zero << 0.0, 0.0;
  // At rest only K1 Bbar u / Mbar acts: the perturbed plant accelerates 1.3 times slower.
  const PlantState rest = state_of({0.0, 0.0, 0.3, 0.0, 0.0});
  const PlantState dn = pn.derivative(0.0, rest, u);
  const PlantState dp = pp.derivative(0.0, rest, u);
  EXPECT_NEAR(dn(3), (48.0 * 8.0) / 38.0, 1e-12);     // (K1/r)(uR + uL)/m
  EXPECT_NEAR(dn(4), (36.0 * 16.0) / 19.995, 1e-12);  // (K1 b/r)(uR - uL)/I
  EXPECT_NEAR(dp(3) * 1.3, dn(3), 1e-12);
  EXPECT_NEAR(dp(4) * 1.3, dn(4), 1e-12);
  // Unforced, Mbar^-1 Fbar is unchanged: the same deceleration.
  const PlantState moving = state_of({0.0, 0.0, 0.3, 2.0, 0.5});
  const PlantState fn = pn.derivative(0.0, moving, zero);
  const PlantState fp = pp.derivative(0.0, moving, zero);
  EXPECT_NEAR(fn(3), -(230.2222222 * 2.0 + 10.8 * 0.5 * 0.5) / 38.0, 1e-6);
  EXPECT_NEAR(fp(3), fn(3), 1e-12);
  EXPECT_NEAR(fp(4), fn(4), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Kinematic law, eq. (39)

TEST(Seed002Kinematic, PointVelocityIsTheCommand) {
  const DcMotorWmrPlant plant{DcMotorWmrParams{}};
  seed002::KinematicGains g;
  g.m_1ps = Vec2(10.0, 7.0);
  g.n_mps = Vec2(4.0, 2.5);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-3.0, 3.0);
  double worst = 0.0;
  for (int i = 0; i < 50; ++i) {
    PlantState x = state_of({uni(rng), uni(rng), uni(rng), 0.0, 0.0});
    const TrackingReference ref{Vec2(uni(rng), uni(rng)), Vec2(uni(rng), uni(rng)), Vec2::Zero()};
    const seed002::VelocityCommand cmd = seed002::kinematic_law(g, 0.3, x, ref);
    x(3) = cmd.velocity(0);
    x(4) = cmd.velocity(1);
    const PlantOutput out = plant.output(0.0, x);
    const Vec2 err = ref.p - out.position;
    // x~' = p_r' - h' = -n tanh(m x~/n), per axis
    const Vec2 err_rate = ref.v - out.velocity;
    const Vec2 expected(-g.n_mps(0) * std::tanh(g.m_1ps(0) * err(0) / g.n_mps(0)),
                        -g.n_mps(1) * std::tanh(g.m_1ps(1) * err(1) / g.n_mps(1)));
    worst = std::max(worst, (err_rate - expected).norm());
  }
  EXPECT_LT(worst, 1e-12);
}

// With v = v_d exactly, each error axis obeys x~' = -n tanh(m x~/n), solved in closed form by
// sinh(m x~(t)/n) = sinh(m x~(0)/n) e^{-m t}, for a moving reference too.
class KinematicClosedLoop final : public Plant {
 public:
  KinematicClosedLoop(seed002::KinematicGains g, const Trajectory& ref) : g_(g), ref_(ref) {}
  const char* model_name() const override { return "kinematic_closed_loop"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override { return {}; }
  std::vector<std::string> input_names() const override { return {}; }
  PlantState initial_state(const Pose2&) const override { return PlantState::Zero(5); }
  PlantState derivative(double t, const PlantState& x, const PlantInput&) const override {
    const TrajectorySample s = ref_.sample(t);
    const seed002::VelocityCommand c = seed002::kinematic_law(g_, 0.3, x, {s.p, s.v, s.a});
    PlantState dx = PlantState::Zero(5);
    dx << c.velocity(0) * std::cos(x(2)), c.velocity(0) * std::sin(x(2)), c.velocity(1), 0.0, 0.0;
    return dx;
  }
  PlantOutput output(double, const PlantState& x) const override {
    PlantOutput o;
    o.position = Vec2(x(0) + 0.3 * std::cos(x(2)), x(1) + 0.3 * std::sin(x(2)));
    return o;
  }

 private:
  seed002::KinematicGains g_;
  const Trajectory& ref_;
};

TEST(Seed002Kinematic, ErrorFollowsClosedFormSolution) {
  seed002::KinematicGains g;  // m = 10, n = 4 (section V)
  const CircleTrajectory circle(Vec2(0.0, 0.0), 2.0, 0.4, 0.0);
  const KinematicClosedLoop loop(g, circle);
  PlantState x = state_of({0.5, -1.0, 1.0, 0.0, 0.0});
  PlantInput none(2);
  none << 0.0, 0.0;
  const Vec2 e0 = circle.sample(0.0).p - loop.output(0.0, x).position;  // (1.34, 0.75) m
  double worst = 0.0;
  for (int k = 1; k <= 1000; ++k) {  // 1 s
    x = rk4_step(loop, (k - 1) * 1e-3, x, none, 1e-3, 10);
    const double t = k * 1e-3;
    const Vec2 e = circle.sample(t).p - loop.output(t, x).position;
    for (int i = 0; i < 2; ++i) {
      const double predicted =
          g.n_mps(i) / g.m_1ps(i) *
          std::asinh(std::sinh(g.m_1ps(i) * e0(i) / g.n_mps(i)) * std::exp(-g.m_1ps(i) * t));
      worst = std::max(worst, std::abs(e(i) - predicted));
    }
  }
  EXPECT_LT(worst, 1e-9);  // measured 4.1e-15
  EXPECT_GT(e0.norm(), 1.0);
}

TEST(Seed002Kinematic, RateIsTheTimeDerivative) {
  // v_d' along q' = G v and the reference's own motion, vs a central difference.
  seed002::KinematicGains g;
  const double a = 0.3;
  const Vec2 v(1.2, -0.7);
  const Vec2 p0(1.0, 0.4), vr(0.8, -0.3), ar(0.5, 0.9);
  auto state_at = [&](double t) {  // unicycle with constant v, exact
    const double th = 0.3 + v(1) * t;
    const double r = v(0) / v(1);
    return state_of(
        {r * (std::sin(th) - std::sin(0.3)), -r * (std::cos(th) - std::cos(0.3)), th, v(0), v(1)});
  };
  auto ref_at = [&](double t) {
    return TrackingReference{p0 + vr * t + 0.5 * ar * t * t, vr + ar * t, ar};
  };
  const double h = 1e-5;
  const Vec2 fd = (seed002::kinematic_law(g, a, state_at(h), ref_at(h)).velocity -
                   seed002::kinematic_law(g, a, state_at(-h), ref_at(-h)).velocity) /
                  (2.0 * h);
  const Vec2 rate = seed002::kinematic_law(g, a, state_at(0.0), ref_at(0.0)).rate;
  EXPECT_NEAR((fd - rate).norm(), 0.0, 1e-6 * rate.norm());  // measured 2.5e-9 of 6.37
  EXPECT_GT(rate.norm(), 1.0);
}

// ---------------------------------------------------------------------------------------------
// MRAC, eq. (13)-(37)

TEST(Seed002Mrac, IdealGainsAndLyapunovDerivative) {
  std::mt19937 rng(7);
  std::normal_distribution<double> nrm(0.0, 1.0);
  std::uniform_real_distribution<double> pos(0.5, 2.0);
  const double a = 100.0;
  const double b = 100.0;
  double worst_ideal = 0.0;
  double worst_lyap = 0.0;
  double worst_error_eq = 0.0;
  for (int i = 0; i < 20; ++i) {
    Mat2 m_u = Vec2(pos(rng), pos(rng)).asDiagonal();  // M_k^-1 Mbar: diagonal, positive
    Mat2 f_u;
    f_u << nrm(rng), nrm(rng), nrm(rng), nrm(rng);
    const Mat2 k = Vec2(100.0 * pos(rng), 100.0 * pos(rng)).asDiagonal();
    const seed002::MracGains ideal = seed002::mrac_ideal_gains(m_u, f_u, k);
    const seed002::MracErrorMatrices at_ideal =
        seed002::mrac_error_matrices(m_u, f_u, k, ideal.theta, ideal.theta_r);
    worst_ideal = std::max({worst_ideal, at_ideal.c_e.norm(), at_ideal.d_e.norm()});

    Mat2 theta, theta_r;
    theta << nrm(rng), nrm(rng), nrm(rng), nrm(rng);
    theta_r << nrm(rng), nrm(rng), nrm(rng), nrm(rng);
    const seed002::MracErrorMatrices em = seed002::mrac_error_matrices(m_u, f_u, k, theta, theta_r);
    const Vec2 e(nrm(rng), nrm(rng)), x(nrm(rng), nrm(rng)), u_ref(nrm(rng), nrm(rng));
    // e' from its definition: reference model (18) minus plant (14) under the law (22)-(24).
    const Vec2 x_d = e + x;
    const Vec2 u_b = -k * x + u_ref + theta * x + theta_r * u_ref;
    const Vec2 e_dot = (-k * x_d + u_ref) - m_u.inverse() * (-f_u * x + u_b);
    worst_error_eq =
        std::max(worst_error_eq, (e_dot - (-k * e + em.c_e * x + em.d_e * u_ref)).norm());
    // (28)-(37): Q = I, P = (2K)^-1, adaptation (30), slowly varying plant.
    const Mat2 p = (2.0 * k).inverse();
    const Vec2 w_e = p * e;
    const Mat2 c_dot = -m_u.inverse() * (a * w_e * x.transpose());
    const Mat2 d_dot = -m_u.inverse() * (b * w_e * u_ref.transpose());
    const double l_dot = e.dot(p * e_dot) + (em.c_e.transpose() * m_u * c_dot).trace() / a +
                         (em.d_e.transpose() * m_u * d_dot).trace() / b;
    worst_lyap = std::max(worst_lyap, std::abs(l_dot + 0.5 * e.squaredNorm()));
  }
  EXPECT_LT(worst_ideal, 1e-10);     // measured 3.2e-14
  EXPECT_LT(worst_error_eq, 1e-10);  // measured 1.0e-13
  EXPECT_LT(worst_lyap, 1e-10);      // measured 4.4e-16
}

// Velocity loop on the +30 % plant, straight line at 1 m/s from rest, K = 100 (K dt = 0.1).
struct VelocityLoopResult {
  double max_model_error = 0.0;   // max |x_d - v| over the run
  double tail_model_error = 0.0;  // max |x_d - v| over the last second
};

VelocityLoopResult run_velocity_loop(bool ideal, double adaptation_gain) {
  DcMotorWmrParams nominal;
  DcMotorWmrParams perturbed;
  perturbed.perturbation = 0.3;
  const DcMotorWmrPlant plant(perturbed);
  seed002::MracParams mp;
  mp.k_ref_1ps = Vec2(100.0, 100.0);
  mp.gain_theta = adaptation_gain;
  mp.gain_theta_r = adaptation_gain;
  const seed002::MracTracker tracker(nominal, mp);
  seed002::MracState state = tracker.initial();
  if (ideal) {
    // M_u = M_k^-1 Mbar = 1.3 I, F_u = M_k^-1 (1.3 Fbar - F_k) = 0.3 M_k^-1 F_k (w = 0 here)
    const Mat2 m_u = 1.3 * Mat2::Identity();
    const Mat2 f_u =
        0.3 * seed002::mass_matrix(nominal).inverse() * seed002::damping_matrix(nominal, 0.0);
    state.gains = seed002::mrac_ideal_gains(m_u, f_u, mp.k_ref_1ps.asDiagonal());
  }
  const LineTrajectory line(Vec2(0.0, 0.0), Vec2(1.0, 0.0));
  PlantState x = plant.initial_state(Pose2{0.0, 0.0, 0.0});
  VelocityLoopResult r;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * kDt;
    const TrajectorySample s = line.sample(t);
    TrackerInput in;
    in.t_s = t;
    in.dt_s = kDt;
    in.x = &x;
    in.output = plant.output(t, x);
    in.reference = {s.p, s.v, s.a};
    const Vec2 x_d = state.x_d;
    const PlantInput u = tracker.step(in, state);
    if (k > 0) {  // x_d starts at the measured velocity inside the first compute
      const double err = (x_d - Vec2(x(3), x(4))).norm();
      r.max_model_error = std::max(r.max_model_error, err);
      if (t >= 2.0) r.tail_model_error = std::max(r.tail_model_error, err);
    }
    x = rk4_step(plant, t, x, u, kDt, 1);
  }
  return r;
}

TEST(Seed002Mrac, VelocityFollowsReferenceModel) {
  const VelocityLoopResult ideal = run_velocity_loop(true, 0.0);
  const VelocityLoopResult none = run_velocity_loop(false, 0.0);
  const VelocityLoopResult adaptive = run_velocity_loop(false, 100.0);
  std::printf(
      "  velocity loop +30 %%: max |x_d - v| ideal %.3e, Theta = 0 %.3e, adaptive %.3e; "
      "last s: %.3e %.3e %.3e\n",
      ideal.max_model_error, none.max_model_error, adaptive.max_model_error, ideal.tail_model_error,
      none.tail_model_error, adaptive.tail_model_error);
  // Frozen ideal gains: the plant is the reference model up to the intra-step damping.
  EXPECT_LT(ideal.max_model_error, 5e-3);      // measured 1.3e-3 (the start from rest)
  EXPECT_LT(ideal.tail_model_error, 1e-9);     // measured 7.3e-14
  EXPECT_GT(none.tail_model_error, 5e-3);      // measured 1.8e-2: Theta = 0 leaves an offset
  EXPECT_LT(adaptive.tail_model_error, 1e-6);  // measured 1.6e-12: adapted from zero
}

// ---------------------------------------------------------------------------------------------
// LQI, eq. (40)-(46)

TEST(Seed002Lqi, StepWithoutOffsetOnPerturbedPlant) {
  // Kinematic gain 2 keeps the cascade stable (see PaperGainsCascadeUnstable).
  Robot r = make_robot("lqi", 0.3, {{"m_1ps", {2.0, 2.0}}});
  const LineTrajectory line(Vec2(0.0, 0.0), Vec2(1.0, 0.0));
  const LoopResult res = run_loop(r, line, 20.0);
  EXPECT_GT(res.max_error_m, 0.1);             // measured 0.23 m: starts from rest
  EXPECT_LT(res.final_error_m, 1e-6);          // measured 3.1e-13 m
  EXPECT_NEAR(res.final_state(3), 1.0, 1e-9);  // v -> v_d = 1 m/s, no offset
  // At steady state 1.3 Fbar v = M_k u + F_k v, so u = 0.3 (2 K2/r^2)/m v and
  // K_r int(v_d - v) = K_x v + u: int = (9 + 0.3 * 230.22/38)/40 = 0.27044 m.
  EXPECT_NEAR(r.state.get<seed002::LqiState>().integral(0),
              (9.0 + 0.3 * 2.0 * 2.59 / 0.0225 / 38.0) / 40.0,
              1e-6);  // 0.2704386
}

TEST(Seed002Lqi, PaperGainsCascadeUnstable) {
  // Longitudinal channel on a straight line, v_d = V + m x~: with the loop v'' + K_x v' + K_r v
  // = K_r v_d the characteristic polynomial is s^3 + K_x s^2 + K_r s + K_r m, Hurwitz iff
  // K_x > m. The paper's K_x = 9 < m = 10: unstable, a limit cycle bounded by the tanh.
  const LineTrajectory line(Vec2(0.0, 0.0), Vec2(1.0, 0.0));
  Robot paper = make_robot("lqi", 0.0);
  const LoopResult unstable = run_loop(paper, line, 20.0);
  Robot below = make_robot("lqi", 0.0, {{"m_1ps", {5.0, 5.0}}});
  const LoopResult stable = run_loop(below, line, 20.0);
  std::printf("  LQI straight line, tail RMS: m = 10 %.3e m, m = 5 %.3e m\n", unstable.tail_rms_m,
              stable.tail_rms_m);
  EXPECT_GT(unstable.tail_rms_m, 0.05);  // measured 0.20 m, oscillating
  EXPECT_LT(stable.tail_rms_m, 1e-4);    // measured 1.5e-7 m
}

// ---------------------------------------------------------------------------------------------
// Seed 002 claim (Table II): square 30 m, 3 m/s, one lap (40 s), 1 ms

struct SquareRuns {
  LoopResult mrac;         // paper: K = 1000 1/s, a = b = 100
  LoopResult mrac_k100;    // K = 100 1/s (K dt = 0.1)
  LoopResult mrac_frozen;  // K = 1000, a = b = 0: Theta = Theta_r = 0 throughout
  LoopResult lqi_paper;    // K_x = 9, K_r = 40
  LoopResult lqi_fast;     // K_x = 56.57, K_r = 1600
};

SquareRuns run_square(double perturbation, double voltage_limit_v = 0.0,
                      double indices_from_s = 0.0) {
  const auto square = make_square_trajectory(Vec2(15.0, 15.0), 30.0, 3.0);
  // LQI through the Q_y/R route: K_r = sqrt(Q_y/R), K_x = sqrt(2 K_r). Q_y/R = 1600 gives the
  // paper's 40 / 8.94; Q_y/R = 2.56e6 gives K_r = 1600, K_x = 56.57, a stable cascade.
  const double k_x_fast = std::sqrt(3200.0);
  SquareRuns runs;
  auto run = [&](const std::string& kind,
                 const std::vector<std::pair<std::string, std::vector<double>>>& values) {
    Robot robot = make_robot(kind, perturbation, values, voltage_limit_v);
    return run_loop(robot, *square, 40.0, 0.0, indices_from_s);
  };
  runs.mrac = run("mrac", {});
  runs.mrac_k100 = run("mrac", {{"k_ref_1ps", {100.0, 100.0}}});
  runs.mrac_frozen = run("mrac", {{"gain_theta", {0.0}}, {"gain_theta_r", {0.0}}});
  runs.lqi_paper = run("lqi", {});
  runs.lqi_fast = run("lqi", {{"k_r_1ps2", {1600.0, 1600.0}}, {"k_x_1ps", {k_x_fast, k_x_fast}}});
  return runs;
}

const SquareRuns& square_runs(bool perturbed) {
  static const SquareRuns nominal = run_square(0.0);
  static const SquareRuns thirty = run_square(0.3);
  return perturbed ? thirty : nominal;
}

void print(const char* title, const SquareRuns& r) {
  std::printf("  %s, per axis [x, y], T = 40 s:\n", title);
  print("MRAC (K 1000)", r.mrac);
  print("MRAC (K 100)", r.mrac_k100);
  print("MRAC (K 1000, no adaptation)", r.mrac_frozen);
  print("LQI (K_x 9, K_r 40)", r.lqi_paper);
  print("LQI (K_x 56.6, K_r 1600)", r.lqi_fast);
}

TEST(Seed002Claim, MracBeatsLqiUnderThirtyPercentPerturbation) {
  const SquareRuns& r = square_runs(true);
  print("+30 % perturbation", r);
  for (int i = 0; i < 2; ++i) {
    // measured MRAC ISE [1.2e-7, 3.5e-12] m^2 s, IAE [1.5e-4, 2.6e-6] m s
    EXPECT_LT(r.mrac.ise(i), 1e-2 * r.lqi_fast.ise(i));   // LQI fast [1.0e-3, 1.2e-4]
    EXPECT_LT(r.mrac.iae(i), 0.1 * r.lqi_fast.iae(i));    // LQI fast [3.4e-2, 2.3e-2]
    EXPECT_LT(r.mrac.ise(i), 1e-3 * r.lqi_paper.ise(i));  // LQI paper [1.0e4, 1.6e4]
    EXPECT_LT(r.mrac.iae(i), 0.1 * r.lqi_paper.iae(i));   // LQI paper [4.2e2, 6.1e2]
    // measured MRAC K = 100: ISE [3.7e-5, 4.1e-10], IAE [2.9e-3, 2.5e-5]
    EXPECT_LT(r.mrac_k100.ise(i), 0.2 * r.lqi_fast.ise(i));
    EXPECT_LT(r.mrac_k100.iae(i), 0.5 * r.lqi_fast.iae(i));
    // adaptation matters: without it ISE [6.6e-6, 6.2e-6], IAE [1.2e-2, 1.1e-2]
    EXPECT_LT(r.mrac.ise(i), 0.1 * r.mrac_frozen.ise(i));
    EXPECT_LT(r.mrac.iae(i), 0.1 * r.mrac_frozen.iae(i));
  }
  EXPECT_LT(r.mrac.max_error_m, 0.01);      // measured 2.2e-3 m (start from rest)
  EXPECT_GT(r.lqi_paper.max_error_m, 5.0);  // measured 42 m: spins off at the first corner
}

TEST(Seed002Claim, PerturbationDegradesLqiMoreThanMrac) {
  const SquareRuns& n = square_runs(false);
  const SquareRuns& p = square_runs(true);
  const double mrac_ratio = p.mrac.ise.sum() / n.mrac.ise.sum();
  const double lqi_ratio = p.lqi_fast.ise.sum() / n.lqi_fast.ise.sum();
  std::printf("  ISE(+30 %%) / ISE(nominal): MRAC %.4f, MRAC K 100 %.4f, LQI fast %.4f\n",
              mrac_ratio, p.mrac_k100.ise.sum() / n.mrac_k100.ise.sum(), lqi_ratio);
  EXPECT_LT(mrac_ratio, 1.1);  // measured 1.05
  EXPECT_GT(lqi_ratio, 1.1);   // measured 1.16
  EXPECT_LT(mrac_ratio, lqi_ratio);
}

// Within the motors' 24 V (configs/seeds/seed002_*.yaml). Started from rest on a 3 m/s square,
// MRAC asks for 1.2 kV and the LQI for 95 V; limited, both robots lag in the first second
// (max error about 0.11 m, the same for every variant, set by the voltage, not the law), so
// the indices are taken from t = 2 s. There Table II's ranking holds as without a limit, the
// anti-windup keeps the adaptation and the integral from winding up, and the motors never get
// more than 24 V.
TEST(Seed002Claim, WithinTwentyFourVoltsMracStillBeatsLqiAfterTheStart) {
  const SquareRuns r = run_square(0.3, kVoltageLimitV, 2.0);
  print("+30 % perturbation, 24 V, indices from t = 2 s", r);
  for (const LoopResult* run : {&r.mrac, &r.mrac_k100, &r.lqi_fast}) {
    EXPECT_LE(run->max_applied_v, kVoltageLimitV);
    EXPECT_GT(run->saturated_steps, 0);     // the start saturates
    EXPECT_LT(run->saturated_steps, 2000);  // and little else (of 40 000 steps)
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(r.mrac.ise(i), 1e-2 * r.lqi_fast.ise(i));
    EXPECT_LT(r.mrac.iae(i), 0.1 * r.lqi_fast.iae(i));
    EXPECT_LT(r.mrac.ise(i), 0.1 * r.mrac_frozen.ise(i));  // adaptation still matters
  }
  EXPECT_LT(r.mrac.max_error_m, 0.01);
}

TEST(Seed002Claim, NominalPlantBothTrack) {
  const SquareRuns& r = square_runs(false);
  print("nominal", r);
  const double mrac_rms = std::sqrt(r.mrac.mse.sum());
  const double lqi_rms = std::sqrt(r.lqi_fast.mse.sum());
  std::printf("  RMS |e|: MRAC %.3e m, LQI fast %.3e m; final |e| %.3e, %.3e m\n", mrac_rms,
              lqi_rms, r.mrac.final_error_m, r.lqi_fast.final_error_m);
  EXPECT_LT(r.mrac.max_error_m, 0.01);        // measured 1.5e-3 m (start from rest)
  EXPECT_LT(mrac_rms, 1e-3);                  // measured 5.2e-5 m
  EXPECT_LT(r.mrac.final_error_m, 1e-6);      // measured 7.9e-11 m
  EXPECT_LT(r.lqi_fast.max_error_m, 0.3);     // measured 0.098 m (at the corners)
  EXPECT_LT(lqi_rms, 0.02);                   // measured 5.0e-3 m
  EXPECT_LT(r.lqi_fast.final_error_m, 1e-3);  // measured 4.2e-6 m
  EXPECT_GT(r.lqi_paper.max_error_m, 5.0);    // measured 50 m: the paper's LQI gains do not track
}

// ---------------------------------------------------------------------------------------------
// Catalogue

TEST(Seed002Catalog, TrackersIgnorePerturbationAndCheckPeriod) {
  Robot nominal = make_robot("mrac", 0.0);
  Robot perturbed = make_robot("mrac", 0.3);
  const PlantState x = state_of({0.1, 0.2, 0.3, 0.5, 0.1});
  TrackerInput in;
  in.dt_s = kDt;
  in.x = &x;
  in.output = nominal.plant->output(0.0, x);
  in.reference = {Vec2(1.0, 1.0), Vec2(0.5, 0.2), Vec2(0.1, 0.0)};
  const PlantInput un = nominal.tracker->compute(in, nominal.state);
  const PlantInput up = perturbed.tracker->compute(in, perturbed.state);
  EXPECT_EQ((un - up).norm(), 0.0);
  EXPECT_GT(un.norm(), 1.0);

  const Catalog c = seed002_catalog();
  const PlantKind& pk = c.plants.at(0);
  EXPECT_EQ(pk.name, "dc_motor_wmr");
  const Params& plant_params = pk.defaults;
  const TrackerKind& mrac = tracker_kind(c, "mrac");
  const Params& params = mrac.defaults;  // K = 1000 1/s
  const std::unique_ptr<Plant> plant = pk.make(PlantContext{plant_params});
  EXPECT_NO_THROW(mrac.make(TrackerContext{params, plant_params, *plant, 1.9e-3}));
  EXPECT_THROW(mrac.make(TrackerContext{params, plant_params, *plant, 2e-3}),
               std::invalid_argument);
}

}  // namespace
}  // namespace formation
