// Seed 001: mobile platform (30)-(32), outer SMC (29) / Kanayama (22), inner SMC (35)-(39),
// the "linear and rotary" command, and the paper's claim (Table 2: PFSMC below SMC).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/seeds/seed001_platform.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

constexpr double kHalfPi = 1.5707963267948966;

Catalog seed001_catalog() {
  Catalog c;
  add_seed001_kinds(c);
  return c;
}

const TrackerKind& tracker_kind(const Catalog& c, const std::string& name) {
  for (const TrackerKind& k : c.trackers) {
    if (k.name == name) return k;
  }
  throw std::runtime_error("no tracker kind " + name);
}

PlantState state(double x, double y, double phi, double v, double omega) {
  PlantState s(5);
  s << x, y, phi, v, omega;
  return s;
}

PlantInput torque(double tau_r, double tau_l) {
  PlantInput u(2);
  u << tau_r, tau_l;
  return u;
}

// The claim setup: 4x link-3 mass (0.5 -> 2.0 kg, seed 001 section 4.1) carried 0.3 m ahead of C
// from 5 s on, and the derivations' check disturbance F'_dv = [0.1 + 0.05 sin t, 0.005 cos 0.5t]
// standing in for the arm's coupling.
Params claim_plant_values(const Catalog& c) {
  Params v = c.plants.at(0).defaults;
  v.set("payload_kg", {1.5});
  v.set("payload_at_s", {5.0});
  v.set("payload_offset_m", {0.3, 0.0});
  v.set("disturbance_force_N", {0.1, 0.05, 1.0, 0.0});
  v.set("disturbance_torque_Nm", {0.0, 0.005, 0.5, kHalfPi});
  return v;
}

// Line 1 m, half turn of radius 0.5 m, straight back; 0.1 m/s after a 2 s smooth start.
LineArcParams claim_path() {
  LineArcParams p;
  p.speed_mps = 0.1;
  p.ramp_s = 2.0;
  p.line_m = 1.0;
  p.radius_m = 0.5;
  p.turn_rad = kPi;
  return p;
}

struct RunResult {
  double rms_x_m = 0.0;
  double rms_y_m = 0.0;
  double rms_phi_rad = 0.0;
  double final_y_m = 0.0;
  double rms_torque_step_Nm = 0.0;  // RMS of |tau_k - tau_{k-1}|: chattering
};

// One robot following the raw trajectory (it is C1 in velocity, so no consensus smoothing is
// needed): sample -> TrackingReference -> tracker -> rk4_step. Errors at each step end.
RunResult run_closed_loop(const std::string& tracker_name, const Params& plant_values,
                          const Trajectory& path, const Pose2& start, double duration_s,
                          double dt_s) {
  const Catalog c = seed001_catalog();
  const std::unique_ptr<Plant> plant = c.plants.at(0).make(PlantContext{plant_values});
  const TrackerKind& kind = tracker_kind(c, tracker_name);
  const std::unique_ptr<Tracker> tracker =
      kind.make(TrackerContext{kind.defaults, plant_values, *plant, dt_s});

  PlantState x = plant->initial_state(start);
  const int steps = static_cast<int>(std::lround(duration_s / dt_s));
  ControllerState tracker_state = tracker->initial_state();
  double heading_hold = start.theta;
  double sx = 0.0, sy = 0.0, sphi = 0.0, sdtau = 0.0;
  PlantInput u_prev = PlantInput::Zero(2);
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt_s;
    const TrajectorySample s = path.sample(t);
    TrackerInput in;
    in.t_s = t;
    in.dt_s = dt_s;
    in.x = &x;
    in.output = plant->output(t, x);
    in.reference = TrackingReference{s.p, s.v, s.a};
    const PlantInput u = tracker->compute(in, tracker_state);
    if (k > 0) sdtau += (u - u_prev).squaredNorm();
    u_prev = u;
    x = rk4_step(*plant, t, x, u, dt_s, 1);

    const TrajectorySample s1 = path.sample(t + dt_s);
    const ReferencePose pose =
        reference_pose(TrackingReference{s1.p, s1.v, s1.a}, heading_hold, 1e-3);
    heading_hold = pose.heading_rad;
    const double ex = x(0) - s1.p.x();
    const double ey = x(1) - s1.p.y();
    const double ephi = wrap_angle(x(2) - pose.heading_rad);
    sx += ex * ex;
    sy += ey * ey;
    sphi += ephi * ephi;
  }
  const TrajectorySample s_end = path.sample(steps * dt_s);
  RunResult r;
  r.rms_x_m = std::sqrt(sx / steps);
  r.rms_y_m = std::sqrt(sy / steps);
  r.rms_phi_rad = std::sqrt(sphi / steps);
  r.final_y_m = x(1) - s_end.p.y();
  r.rms_torque_step_Nm = std::sqrt(sdtau / steps);
  return r;
}

// ---------------------------------------------------------------------------------------------
// Plant

TEST(Seed001Platform, MassAndInertiaFromTable1AndAssumptions) {
  const PlatformParams p;
  // derivations section 4: m_v = 6.740 kg (+ 1 kg arm), I_v = 0.2382 kg m^2
  EXPECT_NEAR(platform_mass_kg(p), 7.740, 5e-4);
  EXPECT_NEAR(platform_inertia_kgm2(p), 0.2382, 5e-5);
  const Mat2 b_inv = platform_input_matrix_inverse(p.r_m, p.d_m);
  EXPECT_NEAR(b_inv(0, 0), 0.0375, 1e-9);
  EXPECT_NEAR(b_inv(0, 1), 0.2586, 5e-5);
  EXPECT_NEAR(b_inv(1, 1), -0.2586, 5e-5);
  EXPECT_NEAR((platform_input_matrix(p.r_m, p.d_m) * b_inv - Mat2::Identity()).norm(), 0.0, 1e-12);
}

TEST(Seed001Platform, TorquesAccelerateAsEq32) {
  const PlatformPlant plant{PlatformParams{}};
  const PlantState x = state(1.0, 2.0, 0.4, 0.0, 0.0);
  // Common torque 1 N m per wheel: v' = 2 / (r m_v) = 2 / (0.075 * 7.740) = 3.445 m/s^2.
  const PlantState d1 = plant.derivative(0.0, x, torque(1.0, 1.0));
  EXPECT_NEAR(d1(3), 3.445, 1e-3);
  EXPECT_NEAR(d1(4), 0.0, 1e-12);
  // Differential: omega' = 2 d / (r I_v) = 0.29 / (0.075 * 0.2382) = 16.23 rad/s^2.
  const PlantState d2 = plant.derivative(0.0, x, torque(1.0, -1.0));
  EXPECT_NEAR(d2(3), 0.0, 1e-12);
  EXPECT_NEAR(d2(4), 16.23, 0.01);
}

TEST(Seed001Platform, ZeroTorqueConservesSpeedAndEnergy) {
  // Payload at C: v and omega stay constant, C moves on a circle of radius v/omega.
  PlatformParams at_c;
  at_c.payload_kg = 1.5;
  const PlatformPlant plant_c(at_c);
  PlantState x = state(0.0, 0.0, 0.0, 0.2, 0.5);
  for (int k = 0; k < 10000; ++k) x = rk4_step(plant_c, k * 1e-3, x, torque(0.0, 0.0), 1e-3, 1);
  EXPECT_NEAR(x(3), 0.2, 1e-12);
  EXPECT_NEAR(x(4), 0.5, 1e-12);
  EXPECT_NEAR(x(2), 5.0, 1e-9);
  // Centre of the circle (0, 0.4): the distance from it stays 0.4 m.
  EXPECT_NEAR(std::hypot(x(0), x(1) - 0.4), 0.4, 1e-9);

  // Payload off C: v and omega exchange momentum, the kinetic energy stays.
  PlatformParams off_c;
  off_c.payload_kg = 1.5;
  off_c.payload_offset_m = Vec2(0.3, 0.1);
  off_c.payload_I_kgm2 = 0.01;
  const PlatformPlant plant_off(off_c);
  PlantState y = state(0.0, 0.0, 0.0, 0.2, 0.5);
  const double e0 = plant_off.kinetic_energy_J(0.0, y);
  double v_min = 1e9, v_max = -1e9;
  for (int k = 0; k < 10000; ++k) {
    y = rk4_step(plant_off, k * 1e-3, y, torque(0.0, 0.0), 1e-3, 1);
    v_min = std::min(v_min, y(3));
    v_max = std::max(v_max, y(3));
  }
  EXPECT_NEAR(plant_off.kinetic_energy_J(10.0, y), e0, 1e-10 * e0);
  EXPECT_GT(v_max - v_min, 5e-3);  // the coupling is active (measured: v varies by 0.019 m/s)
}

TEST(Seed001Platform, PayloadAndDisturbanceActFromTheirTime) {
  PlatformParams p;
  p.payload_kg = 1.5;
  p.payload_at_s = 5.0;
  p.force_N = PlatformDisturbance{0.1, 0.05, 1.0, 0.0};
  const PlatformPlant plant(p);
  const PlantState x = state(0.0, 0.0, 0.0, 0.0, 0.0);
  // tau = 0.5 N m per wheel: B'_v tau = 13.333 N; F'_dv(0) = 0.1 N.
  const double before = plant.derivative(0.0, x, torque(0.5, 0.5))(3);
  const double after = plant.derivative(5.0, x, torque(0.5, 0.5))(3);
  EXPECT_NEAR(before, (13.3333333 - 0.1) / 7.740, 1e-4);
  EXPECT_NEAR(after, (13.3333333 - 0.1 - 0.05 * std::sin(5.0)) / 9.240, 1e-4);
  // At t = pi/2 the sinusoid adds 0.05 N.
  EXPECT_NEAR(plant.derivative(kHalfPi, x, torque(0.0, 0.0))(3), -0.15 / 7.740, 1e-6);
}

TEST(Seed001Platform, OutputIsCentreOfMassOnTheAxle) {
  const PlatformPlant plant{PlatformParams{}};
  const PlantState x0 = plant.initial_state(Pose2{1.0, -2.0, 0.7});
  EXPECT_EQ(x0.size(), 5);
  EXPECT_DOUBLE_EQ(x0(0), 1.0);
  EXPECT_DOUBLE_EQ(x0(3), 0.0);
  const PlantOutput out = plant.output(0.0, state(1.0, -2.0, kHalfPi, 0.3, 1.0));
  EXPECT_NEAR(out.position.x(), 1.0, 1e-12);
  EXPECT_NEAR(out.velocity.x(), 0.0, 1e-12);
  EXPECT_NEAR(out.velocity.y(), 0.3, 1e-12);
  EXPECT_NEAR(out.heading_rad, kHalfPi, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Control laws

TEST(Seed001Kanayama, LyapunovDecreasesAsDerived) {
  const KanayamaGains g;
  const double v_r = 0.3;
  const double omega_r = 0.2;
  const Vec3 q(0.3, -0.2, 0.5);
  const Vec3 q_r(0.0, 0.0, 0.1);
  const Vec3 e = kanayama_error(q, q_r);
  const Vec2 v_c = kanayama_command(g, e, v_r, omega_r);
  // Move robot (with v_c) and reference (with v_r, omega_r) by +-h on exact arcs in the world.
  const auto move = [](const Vec3& pose, double v, double w, double h) {
    const double phi1 = pose(2) + w * h;
    if (std::abs(w) < 1e-12) {
      return Vec3(pose(0) + v * h * std::cos(pose(2)), pose(1) + v * h * std::sin(pose(2)), phi1);
    }
    return Vec3(pose(0) + v / w * (std::sin(phi1) - std::sin(pose(2))),
                pose(1) - v / w * (std::cos(phi1) - std::cos(pose(2))), phi1);
  };
  const double h = 1e-5;
  const double v_plus =
      kanayama_lyapunov(g, kanayama_error(move(q, v_c(0), v_c(1), h), move(q_r, v_r, omega_r, h)));
  const double v_minus = kanayama_lyapunov(
      g, kanayama_error(move(q, v_c(0), v_c(1), -h), move(q_r, v_r, omega_r, -h)));
  const double v_dot = (v_plus - v_minus) / (2.0 * h);
  const double expected =
      -g.k_v1 * e(0) * e(0) - g.k_v3 / g.k_v2 * v_r * std::sin(e(2)) * std::sin(e(2));
  EXPECT_LT(expected, -0.05);  // e = (0.167, -0.252, 0.4): -2 e1^2 - 0.4 * 0.3 sin^2 0.4
  EXPECT_NEAR(v_dot, expected, 1e-8);
}

TEST(Seed001OuterSmc, PseudoInverseDropsTheLateralChannel) {
  const PlatformOuterSmcGains g;
  const Vec3 q_dot(0.1, 0.0, 0.2);  // heading 0, 0.1 m/s, turning at 0.2 rad/s
  // No error: v_vc is the reference's own [v, omega].
  const Vec2 v0 = outer_smc_command(g, 0.0, Vec3::Zero(), Vec3::Zero(), q_dot);
  EXPECT_NEAR(v0(0), 0.1, 1e-12);
  EXPECT_NEAR(v0(1), 0.2, 1e-12);
  // A purely lateral error changes nothing (derivations: J_v J_v^+ != I).
  const Vec3 lateral(0.0, 0.05, 0.0);
  const Vec2 v1 = outer_smc_command(g, 0.0, lateral, lateral, q_dot);
  EXPECT_NEAR(v1(0), 0.1, 1e-12);
  EXPECT_NEAR(v1(1), 0.2, 1e-12);
  // A longitudinal lag of 0.05 m: v_vc = 0.1 + 0.05 (0.5 + 2) + 10 * 0.05/0.15 + 4 sqrt(0.05)
  // = 4.45 m/s, far above the robot's speed: why v_vc must be saturated.
  const Vec3 behind(-0.05, 0.0, 0.0);
  const Vec2 v2 = outer_smc_command(g, 0.0, behind, behind, q_dot);
  EXPECT_NEAR(v2(0), 4.4528, 1e-3);
}

TEST(Seed001InnerSmc, TracksVelocityCommandDespitePayloadAndDisturbance) {
  PlatformParams p;
  p.payload_kg = 1.5;
  p.payload_offset_m = Vec2(0.3, 0.0);
  p.force_N = PlatformDisturbance{0.1, 0.05, 1.0, 0.0};
  p.torque_Nm = PlatformDisturbance{0.0, 0.005, 0.5, kHalfPi};
  const PlatformPlant plant(p);
  for (const bool finite_time : {false, true}) {
    PlatformInnerSmcGains g;
    if (!finite_time) g.k_vi3 = Vec2::Zero();
    const PlatformInnerSmc inner(g, p.r_m, p.d_m);
    PlatformInnerSmcState inner_state;
    PlantState x = plant.initial_state(Pose2{});
    const double dt = 1e-3;
    double max_err_v = 0.0, max_err_w = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double t = k * dt;
      const Vec2 v_vc(0.2 + 0.05 * std::sin(0.5 * t), 0.5 * std::cos(0.3 * t));
      const Vec2 tau = inner.step(Vec2(x(3), x(4)), v_vc, dt, inner_state);
      x = rk4_step(plant, t, x, torque(tau(0), tau(1)), dt, 1);
      if (t > 10.0) {
        const Vec2 target(0.2 + 0.05 * std::sin(0.5 * (t + dt)), 0.5 * std::cos(0.3 * (t + dt)));
        max_err_v = std::max(max_err_v, std::abs(x(3) - target(0)));
        max_err_w = std::max(max_err_w, std::abs(x(4) - target(1)));
      }
    }
    // measured (smc / pfsmc inner) for t > 10 s: max |v - v_vc| = 2.9e-3 / 1.7e-3 m/s,
    // max |omega - omega_vc| = 8.8e-4 / 1.3e-4 rad/s
    EXPECT_LT(max_err_v, 0.01) << "finite_time " << finite_time;
    EXPECT_LT(max_err_w, 0.02) << "finite_time " << finite_time;
  }
}

// ---------------------------------------------------------------------------------------------
// Trajectory

TEST(Seed001LineArc, ContinuousWithConsistentDerivatives) {
  const LineArcTrajectory path(claim_path());
  // Joints: ramp end 2 s; line end at sigma = 1 m, i.e. t = 11 s; arc end t = 11 + 5 pi s.
  const double t_arc_end = 11.0 + 5.0 * kPi;
  for (const double t : {2.0, 11.0, t_arc_end}) {
    EXPECT_NEAR((path.sample(t + 1e-7).p - path.sample(t - 1e-7).p).norm(), 0.0, 1e-7);
    EXPECT_NEAR((path.sample(t + 1e-7).v - path.sample(t - 1e-7).v).norm(), 0.0, 1e-6);
  }
  for (const double t : {1.0, 5.0, 15.0, 30.0}) {
    const double h = 1e-5;
    const TrajectorySample s = path.sample(t);
    const Vec2 v_fd = (path.sample(t + h).p - path.sample(t - h).p) / (2.0 * h);
    const Vec2 a_fd = (path.sample(t + h).v - path.sample(t - h).v) / (2.0 * h);
    const Vec2 j_fd = (path.sample(t + h).a - path.sample(t - h).a) / (2.0 * h);
    EXPECT_NEAR((s.v - v_fd).norm(), 0.0, 1e-8) << t;
    EXPECT_NEAR((s.a - a_fd).norm(), 0.0, 1e-6) << t;
    EXPECT_NEAR((s.j - j_fd).norm(), 0.0, 1e-4) << t;
  }
  // Mid-arc (t = 11 + 2.5 pi): on the circle about (1, 0.5), heading pi/2.
  const TrajectorySample mid = path.sample(11.0 + 2.5 * kPi);
  EXPECT_NEAR((mid.p - Vec2(1.5, 0.5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(std::atan2(mid.v.y(), mid.v.x()), kHalfPi, 1e-9);
  EXPECT_NEAR(mid.a.norm(), 0.1 * 0.1 / 0.5, 1e-9);
  // After the half turn: straight back along -x at y = 1.
  const TrajectorySample back = path.sample(t_arc_end + 10.0);
  EXPECT_NEAR((back.p - Vec2(0.0, 1.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(back.v.x(), -0.1, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Catalogue

TEST(Seed001Catalog, KindsBuildAndTrackersIgnoreThePayload) {
  const Catalog c = seed001_catalog();
  ASSERT_EQ(c.plants.size(), 1u);
  ASSERT_EQ(c.trackers.size(), 3u);
  ASSERT_EQ(c.trajectories.size(), 1u);
  EXPECT_EQ(c.plants[0].name, "platform");
  EXPECT_EQ(c.trajectories[0].name, "line_arc");
  // The finite-time terms' keys are pfsmc's only.
  for (const char* key : {"k_vo3", "gamma_vo", "k_vi3", "gamma_vi"}) {
    EXPECT_THROW(tracker_kind(c, "smc").defaults.numbers(key), std::invalid_argument) << key;
    EXPECT_FALSE(tracker_kind(c, "pfsmc").defaults.numbers(key).empty()) << key;
  }
  EXPECT_EQ(tracker_kind(c, "pfsmc").defaults.numbers("k_vo3"), (std::vector<double>{4, 4, 4}));

  // Two trackers built against plants with and without payload give the same torques.
  const Params nominal = c.plants[0].defaults;
  Params loaded = nominal;
  loaded.set("payload_kg", {3.0});
  loaded.set("disturbance_force_N", {0.5, 0.0, 0.0, 0.0});
  const std::unique_ptr<Plant> plant = c.plants[0].make(PlantContext{nominal});
  for (const TrackerKind& kind : c.trackers) {
    EXPECT_EQ(kind.plants.size(), 1u);
    auto a = kind.make(TrackerContext{kind.defaults, nominal, *plant, 1e-3});
    auto b = kind.make(TrackerContext{kind.defaults, loaded, *plant, 1e-3});
    EXPECT_TRUE(a->follows_reference());
    EXPECT_EQ(std::string(a->type_name()), kind.name);
    const PlantState x = state(0.01, -0.02, 0.1, 0.05, 0.0);
    TrackerInput in;
    in.x = &x;
    in.dt_s = 1e-3;
    in.reference = TrackingReference{Vec2(0.0, 0.0), Vec2(0.1, 0.0), Vec2(0.0, 0.0)};
    ControllerState sa = a->initial_state();
    ControllerState sb = b->initial_state();
    const PlantInput ua = a->compute(in, sa);
    const PlantInput ub = b->compute(in, sb);
    EXPECT_EQ(sa.values(), sb.values()) << kind.name;
    EXPECT_TRUE(ua.allFinite());
    EXPECT_GT(ua.norm(), 1e-3);
    EXPECT_EQ((ua - ub).norm(), 0.0) << kind.name;
  }
  const std::unique_ptr<Trajectory> t = c.trajectories[0].make(c.trajectories[0].defaults);
  EXPECT_NEAR(t->sample(100.0).p.norm(), 0.0, 10.0);  // fallbacks build a finite path
}

// ---------------------------------------------------------------------------------------------
// Closed loop

// The paper's claim (seed 001 Table 2, experiment: SMC 0.036 m / 0.007 m / 0.017 rad, FSMC
// 0.018 / 0.004 / 0.012, i.e. 50 / 57 / 71 %): on the linear and rotary command with the link-3
// mass at 4x, the finite-time variant has lower RMS x, y and heading errors.
TEST(Seed001Claim, PfsmcBeatsSmcOnLineAndRotaryWith4xPayload) {
  const Catalog c = seed001_catalog();
  const Params plant_values = claim_plant_values(c);
  const LineArcTrajectory path(claim_path());
  const RunResult smc = run_closed_loop("smc", plant_values, path, Pose2{}, 40.0, 1e-3);
  const RunResult pfsmc = run_closed_loop("pfsmc", plant_values, path, Pose2{}, 40.0, 1e-3);
  const RunResult kan = run_closed_loop("kanayama_smc", plant_values, path, Pose2{}, 40.0, 1e-3);
  // Measured against the path itself: the tracker's reference is the raw path sample, the
  // heading error is phi - atan2(path velocity) (= the path's tangent; held at 0 while the
  // speed is 0 at t = 0). measured: smc 9.95e-6 m / 4.98e-6 m / 9.26e-6 rad; pfsmc 3.48e-6 /
  // 1.87e-6 / 5.89e-6; ratios 0.35 / 0.38 / 0.64 against the paper's 0.50 / 0.57 / 0.71.
  // Absolute values are ~1e-4 of the experiment's: the simulated robot starts on the command and
  // has no sensor noise.
  EXPECT_LT(pfsmc.rms_x_m, 0.50 * smc.rms_x_m);
  EXPECT_LT(pfsmc.rms_y_m, 0.57 * smc.rms_y_m);
  EXPECT_LT(pfsmc.rms_phi_rad, 0.71 * smc.rms_phi_rad);
  EXPECT_LT(smc.rms_x_m, 1e-4);
  EXPECT_LT(smc.rms_phi_rad, 1e-4);
  // The price: the discrete sig(s)^0.5 terms chatter. measured RMS torque step: smc 0.25 N m
  // (the one-step spikes at the arc joints), pfsmc 7.8 N m.
  EXPECT_GT(pfsmc.rms_torque_step_Nm, 10.0 * smc.rms_torque_step_Nm);
  // Kanayama (22) outer loop, no integral action: measured 2.96e-4 m / 1.41e-4 m / 1.06e-4 rad.
  EXPECT_LT(kan.rms_x_m, 1e-3);
  EXPECT_LT(kan.rms_y_m, 1e-3);
  EXPECT_GT(kan.rms_x_m, smc.rms_x_m);
}

struct ConfigRms {
  Vec3 against_path = Vec3::Zero();  // x, y, heading: C - leader point, phi - leader heading
  double heading_against_reference_rad = 0.0;  // phi - atan2(v_r) of the tracker's reference
};

// configs/seeds/seed001_<tracker>.yaml through the scenario reader and the simulator. There the
// tracker follows the agent's virtual double integrator (consensus kp 1, kv 2 on the leader),
// not the raw path.
ConfigRms run_platform_config(const std::string& name, const std::vector<std::string>& sets = {}) {
  const scenario::Scenario sc = scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/seeds/" + name + ".yaml", sets);
  Simulator sim(scenario::make_sim_setup(sc));
  Vec3 sq = Vec3::Zero();
  double s_ref = 0.0, hold = 0.0;
  long n = 0;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    const RobotRecord& robot = r.robots[0];
    const Vec2 e = robot.output.position - r.leader.p;
    const double e_phi = wrap_angle(robot.output.heading_rad - r.leader.heading_rad);
    sq += Vec3(e.x() * e.x(), e.y() * e.y(), e_phi * e_phi);
    if (robot.shared.v.norm() > 1e-3) hold = std::atan2(robot.shared.v.y(), robot.shared.v.x());
    const double e_ref = wrap_angle(robot.output.heading_rad - hold);
    s_ref += e_ref * e_ref;
    ++n;
  }
  ConfigRms out;
  out.against_path = (sq / n).cwiseSqrt();
  out.heading_against_reference_rad = std::sqrt(s_ref / n);
  return out;
}

// The same claim from the configs, where the reference is the consensus integrator: x and y
// hold at the paper's ratios, the heading does not (see docs/controllers.md).
TEST(Seed001Claim, ConfigsHoldTable2HeadingOnlyOnTheRawReference) {
  const ConfigRms smc = run_platform_config("seed001_smc");
  const ConfigRms pfsmc = run_platform_config("seed001_pfsmc");
  const Vec3 ratio = pfsmc.against_path.cwiseQuotient(smc.against_path);
  const double ratio_ref = pfsmc.heading_against_reference_rad / smc.heading_against_reference_rad;
  std::printf(
      "configs: smc [%.3e m, %.3e m, %.3e rad], pfsmc [%.3e m, %.3e m, %.3e rad] against the "
      "leader; ratios %.2f / %.2f / %.2f; heading against the tracker's reference: smc %.3e, "
      "pfsmc %.3e rad, ratio %.2f\n",
      smc.against_path(0), smc.against_path(1), smc.against_path(2), pfsmc.against_path(0),
      pfsmc.against_path(1), pfsmc.against_path(2), ratio(0), ratio(1), ratio(2),
      smc.heading_against_reference_rad, pfsmc.heading_against_reference_rad, ratio_ref);
  // measured against the leader (path) pose: smc 9.74e-6 m / 5.63e-6 m / 1.94e-5 rad, pfsmc
  // 4.29e-6 / 2.66e-6 / 1.68e-5, ratios 0.44 / 0.47 / 0.87; heading against the tracker's own
  // reference heading atan2(v_r): smc 6.90e-6 rad, pfsmc 5.45e-6 rad, ratio 0.79. Paper: 0.50 /
  // 0.57 / 0.71.
  EXPECT_LT(ratio(0), 0.50);
  EXPECT_LT(ratio(1), 0.57);
  // Not the paper's 0.71. Against the leader, both also carry the integrator's heading lag
  // behind the path, common to both (pfsmc: 1.68e-5 rad against the leader, 5.45e-6 rad against
  // its reference). Against their own reference, SMC gains more from the
  // smoother reference (9.26e-6 -> 6.90e-6 rad; pfsmc 5.89e-6 -> 5.45e-6): the consensus
  // integrator smooths the curvature jumps at the arc joints that make SMC's heading error on
  // the raw path.
  EXPECT_GT(ratio(2), 0.71);
  EXPECT_LT(ratio(2), 1.0);
  EXPECT_GT(ratio_ref, 0.71);
  EXPECT_LT(ratio_ref, 1.0);

  // With consensus.reference: raw the configs' tracker follows the path itself, as the in-process
  // test above, and the heading claim holds too. measured: 0.35 / 0.38 / 0.64.
  const ConfigRms smc_raw = run_platform_config("seed001_smc", {"consensus.reference=raw"});
  const ConfigRms pfsmc_raw = run_platform_config("seed001_pfsmc", {"consensus.reference=raw"});
  const Vec3 ratio_raw = pfsmc_raw.against_path.cwiseQuotient(smc_raw.against_path);
  std::printf("configs, raw reference: ratios %.2f / %.2f / %.2f\n", ratio_raw(0), ratio_raw(1),
              ratio_raw(2));
  EXPECT_LT(ratio_raw(0), 0.50);
  EXPECT_LT(ratio_raw(1), 0.57);
  EXPECT_LT(ratio_raw(2), 0.71);
}

// The claim depends on the 1 ms control period: the discrete finite-time terms chatter with an
// amplitude ~ k_vo3^2 dt, and at 5 ms PFSMC is worse than SMC.
TEST(Seed001Claim, FiniteTimeTermsLoseAtFiveMillisecondSteps) {
  const Catalog c = seed001_catalog();
  const Params plant_values = claim_plant_values(c);
  const LineArcTrajectory path(claim_path());
  const RunResult smc = run_closed_loop("smc", plant_values, path, Pose2{}, 40.0, 5e-3);
  const RunResult pfsmc = run_closed_loop("pfsmc", plant_values, path, Pose2{}, 40.0, 5e-3);
  // measured: smc 9.92e-6 m / 5.09e-6 m / 2.96e-5 rad; pfsmc 4.22e-4 / 1.37e-3 / 2.36e-4
  EXPECT_GT(pfsmc.rms_x_m, 5.0 * smc.rms_x_m);
  EXPECT_GT(pfsmc.rms_y_m, 5.0 * smc.rms_y_m);
  EXPECT_GT(pfsmc.rms_phi_rad, 2.0 * smc.rms_phi_rad);
}

// Not the paper's setup, but worth knowing: with a small initial pose error the transient
// decides, and the finite-time terms do not help the lateral channel.
TEST(Seed001Claim, SmallInitialOffsetMixesTheResult) {
  const Catalog c = seed001_catalog();
  const Params plant_values = claim_plant_values(c);
  const LineArcTrajectory path(claim_path());
  const Pose2 start{-0.01, 0.0, 0.02};
  const RunResult smc = run_closed_loop("smc", plant_values, path, start, 40.0, 1e-3);
  const RunResult pfsmc = run_closed_loop("pfsmc", plant_values, path, start, 40.0, 1e-3);
  // measured: smc 9.62e-4 m / 2.52e-4 m / 3.03e-4 rad; pfsmc 6.47e-4 / 8.13e-4 / 2.29e-4.
  // The lateral error made during the transient stays (outer law (29)): final y error
  // smc -0.38 mm, pfsmc -1.24 mm.
  EXPECT_LT(pfsmc.rms_x_m, 0.8 * smc.rms_x_m);
  EXPECT_GT(pfsmc.rms_y_m, 2.0 * smc.rms_y_m);
  EXPECT_LT(pfsmc.rms_phi_rad, smc.rms_phi_rad);
  EXPECT_GT(std::abs(pfsmc.final_y_m), 2.0 * std::abs(smc.final_y_m));
}

// Derivations section 4: (29) cannot remove a lateral offset (J_v J_v^+ != I); Kanayama can.
TEST(Seed001Claim, OuterSmcKeepsLateralOffsetKanayamaRemovesIt) {
  const Catalog c = seed001_catalog();
  const Params plant_values = c.plants[0].defaults;
  LineArcParams straight = claim_path();
  straight.line_m = 100.0;
  const LineArcTrajectory path(straight);
  const Pose2 start{0.0, 0.05, 0.0};
  const RunResult smc = run_closed_loop("smc", plant_values, path, start, 20.0, 1e-3);
  const RunResult pfsmc = run_closed_loop("pfsmc", plant_values, path, start, 20.0, 1e-3);
  const RunResult kan = run_closed_loop("kanayama_smc", plant_values, path, start, 20.0, 1e-3);
  // measured final lateral error: smc 0.0500 m, pfsmc 0.0500 m, kanayama_smc 3.9e-5 m
  EXPECT_GT(std::abs(smc.final_y_m), 0.045);
  EXPECT_GT(std::abs(pfsmc.final_y_m), 0.045);
  EXPECT_LT(std::abs(kan.final_y_m), 0.01);
}

}  // namespace
}  // namespace formation
