// Seed 003: 2-wheeled robot (49), programmed motion (46a)/(48), computed torque (50).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "core/catalog.hpp"
#include "core/seeds/seed003_two_wheel.hpp"

namespace formation {
namespace {

constexpr double kDt = 1e-3;

PlantInput torques(double tau3, double tau4) {
  PlantInput u(2);
  u << tau3, tau4;
  return u;
}

// Robot state on the programme at t = 0: the block's position and heading, w3 = w3p, w4 = w4p.
PlantState state_on_programme(const ProgrammedMotionTrajectory& prog) {
  const ProgrammedState ps = prog.programmed(0.0);
  PlantState x(6);
  x << ps.p.x(), ps.p.y(), ps.theta_p, ps.phi_p, ps.w3p, ps.w4p;
  return x;
}

struct StepLog {
  double t_s;
  PlantState x;
  JointReference ref;  // what the tracker used at this step
  PlantInput u;
};

// The closed loop of the brief: reference -> tracker.compute -> rk4_step, once per step.
// reference(t) gives the point to follow; log(step) sees the state the tracker saw.
void run_loop(const Plant& plant, const ComputedTorqueTracker& tracker, PlantState& x, double dt_s,
              int steps, const std::function<TrackingReference(double)>& reference,
              const std::function<void(const StepLog&)>& log) {
  ComputedTorqueState state = tracker.initial();
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt_s;
    TrackerInput in;
    in.t_s = t;
    in.dt_s = dt_s;
    in.x = &x;
    in.output = plant.output(t, x);
    in.reference = reference(t);
    const JointReference ref = tracker.joint_reference(in, state);
    const PlantInput u = tracker.step(in, state);
    log(StepLog{t, x, ref, u});
    x = rk4_step(plant, t, x, u, dt_s, 1);
  }
}

std::function<TrackingReference(double)> direct_reference(const Trajectory& trajectory) {
  return [&trajectory](double t) {
    const TrajectorySample s = trajectory.sample(t);
    return TrackingReference{s.p, s.v, s.a};
  };
}

double rolling_error(const StepLog& s) { return s.ref.theta_p - s.x(2); }
double heading_error(const StepLog& s) { return wrap_angle(s.ref.phi_p - s.x(3)); }

// ---------------------------------------------------------------------------------------------
// Plant

TEST(Seed003Plant, DerivativeIsControlModel49) {
  TwoWheelParams p;  // m = 2, r = 0.1, I_theta = 0.01, I_phi = 0.005
  p.payload_kg = 1.0;
  p.payload_time_s = 5.0;
  const TwoWheelPlant plant(p);
  EXPECT_EQ(plant.state_dim(), 6);
  EXPECT_EQ(plant.state_names().size(), 6u);
  EXPECT_EQ(plant.input_names().size(), 2u);
  PlantState x(6);
  x << 0.3, -0.2, 1.0, kPi / 6.0, 2.0, -0.5;
  const PlantState dx = plant.derivative(0.0, x, torques(0.6, -0.01));
  // By hand: r w3 = 0.2 m/s along 30 deg; w3' = 0.6 / (2 * 0.01 + 0.01) = 20; w4' = -0.01/0.005.
  EXPECT_NEAR(dx(0), 0.2 * std::sqrt(3.0) / 2.0, 1e-15);
  EXPECT_NEAR(dx(1), 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(dx(2), 2.0);
  EXPECT_DOUBLE_EQ(dx(3), -0.5);
  EXPECT_NEAR(dx(4), 20.0, 1e-12);
  EXPECT_NEAR(dx(5), -2.0, 1e-12);
  // Payload from 5 s: rolling inertia 0.03 + 1 * 0.01; heading inertia unchanged.
  const PlantState dx_late = plant.derivative(5.0, x, torques(0.6, -0.01));
  EXPECT_NEAR(dx_late(4), 15.0, 1e-12);
  EXPECT_NEAR(dx_late(5), -2.0, 1e-12);

  const PlantOutput out = plant.output(0.0, x);
  EXPECT_NEAR(out.velocity.x(), dx(0), 1e-15);
  EXPECT_NEAR(out.velocity.y(), dx(1), 1e-15);
  EXPECT_DOUBLE_EQ(out.heading_rad, kPi / 6.0);

  const PlantState x0 = plant.initial_state(Pose2{1.5, -2.0, 0.7});
  EXPECT_DOUBLE_EQ(x0(0), 1.5);
  EXPECT_DOUBLE_EQ(x0(1), -2.0);
  EXPECT_DOUBLE_EQ(x0(3), 0.7);
  EXPECT_DOUBLE_EQ(x0(2) + std::abs(x0(4)) + std::abs(x0(5)), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Programmed motion (reference block (48))

TEST(Seed003Programme, KeepsConstraintWithPositiveD) {
  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  double max_phi = 0.0;
  double min_d = 1e9;
  double max_heading_gap = 0.0;
  double max_speed_gap = 0.0;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * kDt;
    const ProgrammedState ps = prog.programmed(t);
    const TrajectorySample s = prog.sample(t);
    max_phi = std::max(max_phi, std::abs(s.p.squaredNorm() - (1.0 + 0.2 * t)));
    min_d = std::min(min_d, ps.D_m);
    max_heading_gap =
        std::max(max_heading_gap, std::abs(wrap_angle(std::atan2(s.v.y(), s.v.x()) - ps.phi_p)));
    max_speed_gap = std::max(max_speed_gap, std::abs(s.v.norm() - 0.1 * ps.w3p));
  }
  std::printf("programme 20 s: max|Phi| = %.3e m^2, min D = %.4f m\n", max_phi, min_d);
  EXPECT_LT(max_phi, 1e-5);           // measured 3.5e-12 (grid 0.01 s)
  EXPECT_GT(min_d, 0.5);              // measured 0.7071 (D(0) = cos(pi/4)); derivations: >= 0.71
  EXPECT_LT(max_heading_gap, 1e-12);  // v points along phi_p, |v| = r w3p
  EXPECT_LT(max_speed_gap, 1e-14);
  // phi_p = phi_p0 + w4p0 t (corrected last line of (48)).
  EXPECT_NEAR(prog.programmed(20.0).phi_p, kPi / 4.0 + 1.0, 1e-14);
}

TEST(Seed003Programme, AnalyticDerivativesMatchFiniteDifferences) {
  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  const double h = 1e-4;
  double worst_v = 0.0, worst_a = 0.0, worst_j = 0.0;
  for (double t : {0.5, 3.3, 7.77, 12.0, 19.5}) {
    const TrajectorySample m = prog.sample(t - h);
    const TrajectorySample c = prog.sample(t);
    const TrajectorySample pl = prog.sample(t + h);
    worst_v = std::max(worst_v, ((pl.p - m.p) / (2 * h) - c.v).norm());
    worst_a = std::max(worst_a, ((pl.v - m.v) / (2 * h) - c.a).norm());
    worst_j = std::max(worst_j, ((pl.a - m.a) / (2 * h) - c.j).norm());
  }
  std::printf("central differences vs analytic: v %.2e, a %.2e, j %.2e\n", worst_v, worst_a,
              worst_j);
  EXPECT_LT(worst_v, 1e-8);  // measured 6.0e-12
  EXPECT_LT(worst_a, 1e-8);  // measured 2.7e-12
  EXPECT_LT(worst_j, 1e-8);  // measured 3.0e-12
  // |a| is not tiny: the check is not vacuous.
  EXPECT_GT(prog.sample(3.3).a.norm(), 1e-3);
  EXPECT_GT(prog.sample(3.3).j.norm(), 1e-4);
}

TEST(Seed003Programme, SampleDoesNotDependOnQueryOrder) {
  const ProgrammedMotionTrajectory forward{ProgrammedMotionParams{}};
  const ProgrammedMotionTrajectory shuffled{ProgrammedMotionParams{}};
  std::vector<double> times;
  for (int k = 0; k < 400; ++k) times.push_back(0.0537 * k);  // off the grid, 0..21.4 s
  // A fixed permutation: stride 97 is coprime to 400; far times first.
  std::vector<double> order;
  for (int k = 0; k < 400; ++k) order.push_back(times[(399 - 97 * k % 400 + 400) % 400]);
  EXPECT_GT(order.front(), 20.0);
  std::vector<TrajectorySample> late;
  for (double t : order) late.push_back(shuffled.sample(t));
  for (std::size_t i = 0; i < order.size(); ++i) {
    const TrajectorySample a = forward.sample(order[i]);
    ASSERT_EQ(a.p, late[i].p) << "t = " << order[i];
    ASSERT_EQ(a.v, late[i].v);
    ASSERT_EQ(a.a, late[i].a);
    ASSERT_EQ(a.j, late[i].j);
  }
  // Re-querying an early time after the cache grew gives the same value.
  const TrajectorySample again = forward.sample(order.back());
  EXPECT_EQ(again.p, late.back().p);
}

TEST(Seed003Programme, GridIsAccurate) {
  ProgrammedMotionParams coarse;
  ProgrammedMotionParams fine;
  fine.grid_step_s = 1e-3;
  const ProgrammedMotionTrajectory a(coarse);
  const ProgrammedMotionTrajectory b(fine);
  double worst = 0.0;
  for (double t : {0.0123, 4.56, 10.005, 19.999}) {
    worst = std::max(worst, (a.sample(t).p - b.sample(t).p).norm());
    worst = std::max(worst, std::abs(a.programmed(t).theta_p - b.programmed(t).theta_p) * 0.1);
  }
  std::printf("grid 0.01 vs 0.001 s: %.2e m\n", worst);
  EXPECT_LT(worst, 1e-8);  // measured 1.3e-12
}

TEST(Seed003Programme, RejectsBadParameters) {
  ProgrammedMotionParams p;
  p.phi_p0_rad = 2.0;  // D(0) = cos(2) < 0
  EXPECT_THROW(ProgrammedMotionTrajectory{p}, std::invalid_argument);
  p = ProgrammedMotionParams{};
  p.r_m = 0.0;
  EXPECT_THROW(ProgrammedMotionTrajectory{p}, std::invalid_argument);
  p = ProgrammedMotionParams{};
  p.c1_m2ps = -0.2;
  EXPECT_THROW(ProgrammedMotionTrajectory{p}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Computed torque (50)

TEST(Seed003ComputedTorque, ErrorHasDoublePoleAtMinusSigma) {
  // Straight-line reference: w3p = |v|/r const, phi_p const, w3p' = w4p = w4p' = 0, so the
  // tracker's theta_p (w3p integrated) is exact and e'' + 2 sigma e' + sigma^2 e = 0 is the whole
  // error dynamics: e(t) = (e0 + (e0' + sigma e0) t) exp(-sigma t).
  const LineTrajectory line(Vec2(0.0, 0.0), Vec2(0.3, 0.4));  // 0.5 m/s, heading 0.9273
  const double sigma = 20.0;
  const double heading = std::atan2(0.4, 0.3);
  const TwoWheelParams model;
  const TwoWheelPlant plant(model);
  std::vector<double> deviation;  // worst rolling-angle deviation per dt
  for (double dt : {1e-3, 1e-4}) {
    ComputedTorqueParams gains;
    gains.theta_p0_offset_rad = 0.5;  // e_theta(0)
    ComputedTorqueTracker tracker(gains, model);
    PlantState x(6);
    x << 0.0, 0.0, 0.0, heading - 0.2, 3.0, -1.0;  // e_phi(0) = 0.2, e_theta' = 5 - 3, e_phi' = 1
    const double e3 = 0.5, e3d = 2.0, e4 = 0.2, e4d = 1.0;
    double worst3 = 0.0, worst4 = 0.0;
    run_loop(plant, tracker, x, dt, static_cast<int>(std::lround(1.0 / dt)), direct_reference(line),
             [&](const StepLog& s) {
               const double decay = std::exp(-sigma * s.t_s);
               worst3 = std::max(
                   worst3, std::abs(rolling_error(s) - (e3 + (e3d + sigma * e3) * s.t_s) * decay));
               worst4 = std::max(
                   worst4, std::abs(heading_error(s) - (e4 + (e4d + sigma * e4) * s.t_s) * decay));
             });
    std::printf("dt %.0e: max |e - (e0 + (e0' + s e0) t) exp(-s t)|: theta %.3e, phi %.3e\n", dt,
                worst3, worst4);
    // Sampled-data (ZOH) deviation from the continuous law is O(dt): peak error 0.5 and 0.2 rad.
    if (dt > 5e-4) {
      EXPECT_LT(worst3, 1e-2);  // measured 2.5e-3
      EXPECT_LT(worst4, 5e-3);  // measured 1.1e-3
    } else {
      EXPECT_LT(worst3, 1e-3);  // measured 2.5e-4
      EXPECT_LT(worst4, 5e-4);  // measured 1.1e-4
    }
    deviation.push_back(worst3);
  }
  // First order in dt: the deviation is the sampling, not the law.
  EXPECT_NEAR(deviation[0] / deviation[1], 10.0, 1.0);  // measured 10.03
}

TEST(Seed003ComputedTorque, ConvergesFromHeadingAndRollingError) {
  // The paper's claim: sigma = 20 drives the joint errors to zero. Start on the programme
  // (position and joint rates) with heading error 0.2 rad and rolling error 0.5 rad.
  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  const TwoWheelParams model;
  const TwoWheelPlant plant(model);
  ComputedTorqueParams gains;
  gains.theta_p0_offset_rad = 0.5;
  ComputedTorqueTracker tracker(gains, model);
  PlantState x = state_on_programme(prog);
  x(3) -= 0.2;
  double after_half = 0.0, after_one = 0.0, theta_p_gap = 0.0;
  run_loop(plant, tracker, x, kDt, 20000, direct_reference(prog), [&](const StepLog& s) {
    const double e = std::max(std::abs(rolling_error(s)), std::abs(heading_error(s)));
    if (s.t_s >= 0.5) after_half = std::max(after_half, e);  // 10 / sigma
    if (s.t_s >= 1.0) after_one = std::max(after_one, e);    // 20 / sigma
    theta_p_gap =
        std::max(theta_p_gap, std::abs(s.ref.theta_p - 0.5 - prog.programmed(s.t_s).theta_p));
  });
  const ProgrammedState end = prog.programmed(20.0);
  const double offset = (x.head<2>() - end.p).norm();
  const double phi_robot = x.head<2>().squaredNorm() - 5.0;
  std::printf(
      "errors 0.2/0.5 rad: max joint error t>=0.5 s %.3e, t>=1 s %.3e; |theta_p - "
      "programme| %.2e; at 20 s |p - p_p| = %.4f m, Phi = %.4f m^2\n",
      after_half, after_one, theta_p_gap, offset, phi_robot);
  EXPECT_LT(after_half, 1e-3);   // measured 2.6e-4 (continuous: 0.5 * 11 e^-10 = 2.5e-4)
  EXPECT_LT(after_one, 1e-6);    // measured 1.0e-7 (continuous: 2.2e-8)
  EXPECT_LT(theta_p_gap, 1e-6);  // measured 3.7e-8: the tracker's theta_p is the programme's
  // Joint-space tracking: the Cartesian offset made during the transient persists
  // (derivations section 6: 0.05 m, Phi = 0.22 m^2).
  EXPECT_GT(offset, 0.02);              // measured 0.0501 m
  EXPECT_GT(std::abs(phi_robot), 0.1);  // measured 0.2232 m^2
}

TEST(Seed003ComputedTorque, StaysOnProgrammeFromExactStart) {
  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  const TwoWheelParams model;
  const TwoWheelPlant plant(model);
  ComputedTorqueTracker tracker(ComputedTorqueParams{}, model);
  PlantState x = state_on_programme(prog);
  double max_phi = 0.0, max_joint = 0.0, max_gap = 0.0;
  run_loop(plant, tracker, x, kDt, 20000, direct_reference(prog), [&](const StepLog& s) {
    max_phi = std::max(max_phi, std::abs(s.x.head<2>().squaredNorm() - (1.0 + 0.2 * s.t_s)));
    max_joint = std::max({max_joint, std::abs(rolling_error(s)), std::abs(heading_error(s))});
    max_gap = std::max(max_gap, (s.x.head<2>() - prog.sample(s.t_s).p).norm());
  });
  std::printf(
      "exact start, 20 s: max |x^2+y^2-(1+0.2t)| = %.3e m^2, max joint error %.3e rad, "
      "max |p - p_p| %.3e m\n",
      max_phi, max_joint, max_gap);
  EXPECT_LT(max_phi, 1e-5);    // measured 1.7e-8 (derivations, Euler in lockstep: < 1e-5)
  EXPECT_LT(max_joint, 1e-5);  // measured 1.1e-7
  EXPECT_LT(max_gap, 1e-5);    // measured 1.2e-8
}

TEST(Seed003ComputedTorque, PayloadUnknownToTrackerStillConverges) {
  // Payload 1 kg from t = 0: the true rolling inertia is 0.04, the tracker assumes 0.03, so
  // w3' = k u3 with k = 0.75: e'' + 2 sigma k e' + sigma^2 k e = (1 - k) w3p', poles
  // -15 +- 8.66i (underdamped, not the double pole at -20), and a quasi-static error
  // e = (1/k - 1) w3p' / sigma^2 = w3p' / 1200 that the joint loop leaves.
  Catalog catalog;
  add_seed003_kinds(catalog);
  const PlantKind& plant_kind = catalog.plants.at(0);
  const TrackerKind& tracker_kind = catalog.trackers.at(0);
  TwoWheelParams plant_params;
  plant_params.payload_kg = 1.0;
  const TwoWheelParams nominal_params;
  ComputedTorqueParams tracker_params;
  tracker_params.theta_p0_offset_rad = 0.5;
  const std::unique_ptr<Plant> plant = plant_kind.make(PlantContext{Params::of(plant_params)});
  const std::unique_ptr<Plant> nominal_plant =
      plant_kind.make(PlantContext{Params::of(nominal_params)});
  auto tracker = tracker_kind.make(
      TrackerContext{Params::of(tracker_params), Params::of(plant_params), *plant, kDt});
  auto reference_tracker = tracker_kind.make(
      TrackerContext{Params::of(tracker_params), Params::of(nominal_params), *nominal_plant, kDt});
  auto* ct = dynamic_cast<ComputedTorqueTracker*>(tracker.get());
  ASSERT_NE(ct, nullptr);
  ControllerState reference_state = reference_tracker->initial_state();

  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  PlantState x = state_on_programme(prog);
  double min_error = 0.0, late = 0.0, torque_gap = 0.0, bias_gap = 0.0, bias_size = 0.0;
  run_loop(*plant, *ct, x, kDt, 5000, direct_reference(prog), [&](const StepLog& s) {
    // The same inputs through the tracker built with the nominal plant parameters.
    TrackerInput in;
    in.t_s = s.t_s;
    in.dt_s = kDt;
    in.x = &s.x;
    in.output = plant->output(s.t_s, s.x);
    in.reference = direct_reference(prog)(s.t_s);
    torque_gap =
        std::max(torque_gap, (reference_tracker->compute(in, reference_state) - s.u).norm());
    min_error = std::min(min_error, rolling_error(s));
    if (s.t_s >= 1.0) late = std::max(late, std::abs(rolling_error(s)));
    if (s.t_s >= 2.0) {
      const double bias = s.ref.w3p_rate / 1200.0;
      bias_gap = std::max(bias_gap, std::abs(rolling_error(s) - bias));
      bias_size = std::max(bias_size, std::abs(bias));
    }
  });
  std::printf(
      "payload 1 kg: min e_theta %.3e rad (overshoot), max |e_theta| t>=1 s %.3e, "
      "t>=2 s |e - w3p'/1200| %.2e of %.2e\n",
      min_error, late, bias_gap, bias_size);
  EXPECT_EQ(torque_gap, 0.0);  // the tracker ignores payload_kg
  // Overshoot, impossible at the double pole: damping ratio sqrt(k), first undershoot
  // -0.5 exp(-pi sqrt(k / (1 - k))) = -2.17e-3 rad; measured -2.205e-3.
  const double undershoot = -0.5 * std::exp(-kPi * std::sqrt(0.75 / 0.25));
  EXPECT_NEAR(min_error, undershoot, 0.1 * std::abs(undershoot));
  EXPECT_LT(late, 5e-4);                 // measured 1.2e-4
  EXPECT_LT(bias_gap, 0.1 * bias_size);  // measured 2.6e-6 of 7.9e-5
}

struct RestRun {
  double ref_gap_m = 0.0;       // max |p_r - p_d|
  double late_error_rad = 0.0;  // max joint error for t >= 1 s
  double offset_m = 0.0;        // |p - p_d| at 20 s
  double phi_m2 = 0.0;          // x^2 + y^2 - (1 + 0.2 t) at 20 s
};

// configs/seeds/seed003_computed_torque.yaml: one robot at rest at (1, 0) with heading
// pi/4 + heading_error and rolling offset theta_p(0) - theta(0); the reference is the leader
// through the agent's double integrator p_r'' = a_d - kp (p_r - p_d) - kv (v_r - v_d), kp = 1,
// kv = 2, started at the desired state, integrated exactly with u held over each step.
RestRun run_from_rest(double heading_error_rad, double rolling_offset_rad) {
  const ProgrammedMotionTrajectory prog{ProgrammedMotionParams{}};
  const TwoWheelParams model;
  const TwoWheelPlant plant(model);
  ComputedTorqueParams gains;
  gains.theta_p0_offset_rad = rolling_offset_rad;
  ComputedTorqueTracker tracker(gains, model);
  PlantState x = plant.initial_state(Pose2{1.0, 0.0, kPi / 4.0 + heading_error_rad});
  const TrajectorySample d0 = prog.sample(0.0);
  Vec2 p_r = d0.p;
  Vec2 v_r = d0.v;
  Vec2 u_r = Vec2::Zero();
  RestRun out;
  run_loop(
      plant, tracker, x, kDt, 20000,
      [&](double t) {
        const TrajectorySample d = prog.sample(t);
        u_r = d.a - 1.0 * (p_r - d.p) - 2.0 * (v_r - d.v);
        return TrackingReference{p_r, v_r, u_r};
      },
      [&](const StepLog& s) {
        out.ref_gap_m = std::max(out.ref_gap_m, (p_r - prog.sample(s.t_s).p).norm());
        if (s.t_s >= 1.0) {
          out.late_error_rad = std::max(
              {out.late_error_rad, std::abs(rolling_error(s)), std::abs(heading_error(s))});
        }
        p_r += v_r * kDt + 0.5 * kDt * kDt * u_r;
        v_r += kDt * u_r;
      });
  out.phi_m2 = x.head<2>().squaredNorm() - 5.0;
  out.offset_m = (x.head<2>() - prog.sample(20.0).p).norm();
  std::printf(
      "from rest, errors %.2f/%.2f rad: max |p_r - p_d| %.2e m, joint error t>=1 s %.2e, "
      "at 20 s |p - p_d| %.3e m, Phi %.3e m^2\n",
      heading_error_rad, rolling_offset_rad, out.ref_gap_m, out.late_error_rad, out.offset_m,
      out.phi_m2);
  return out;
}

TEST(Seed003ComputedTorque, ConsensusReferenceFromRestWithErrors) {
  const RestRun run = run_from_rest(0.2, 0.5);
  EXPECT_LT(run.ref_gap_m, 1e-5);        // measured 1.8e-6: the reference is the programme
  EXPECT_LT(run.late_error_rad, 1e-5);   // measured 5.4e-7
  EXPECT_GT(run.offset_m, 0.02);         // measured 0.0501 m: the transient's offset persists
  EXPECT_GT(std::abs(run.phi_m2), 0.1);  // measured 0.2246 m^2
}

TEST(Seed003ComputedTorque, ConsensusReferenceFromRestOnHeading) {
  // Same start at rest but on the programme's heading: the rolling lag (e' = w3p(0) = 1.41
  // rad/s) is made up along the path, and the heading transient (w4p0 = 0.05 rad/s, peak
  // e_phi ~ 1e-3 rad) happens while the robot has barely moved: the robot ends on the programme.
  const RestRun run = run_from_rest(0.0, 0.0);
  EXPECT_LT(run.late_error_rad, 1e-5);    // measured 5.6e-7
  EXPECT_LT(run.offset_m, 1e-5);          // measured 8.8e-8 m
  EXPECT_LT(std::abs(run.phi_m2), 1e-5);  // measured 3.0e-7 m^2
}

// ---------------------------------------------------------------------------------------------
// Catalogue

TEST(Seed003Catalog, KindsBuildFromTheirTables) {
  Catalog catalog;
  add_seed003_kinds(catalog);
  ASSERT_EQ(catalog.plants.size(), 1u);
  ASSERT_EQ(catalog.trackers.size(), 1u);
  ASSERT_EQ(catalog.trajectories.size(), 1u);
  EXPECT_EQ(catalog.plants[0].name, "two_wheel");
  EXPECT_EQ(catalog.trackers[0].name, "computed_torque");
  EXPECT_EQ(catalog.trackers[0].plants, std::vector<std::string>{"two_wheel"});
  EXPECT_EQ(catalog.trajectories[0].name, "programmed_motion");

  const TwoWheelParams plant_params;
  const auto plant = catalog.plants[0].make(PlantContext{Params::of(plant_params)});
  EXPECT_STREQ(plant->model_name(), "two_wheel");
  // Fallbacks are the derivations' assumptions: w3' = tau3 / (m r^2 + m r^2/2) = tau3 / 0.03.
  const PlantState dx = plant->derivative(0.0, plant->initial_state(Pose2{}), torques(0.03, 0.005));
  EXPECT_NEAR(dx(4), 1.0, 1e-12);
  EXPECT_NEAR(dx(5), 1.0, 1e-12);

  const ComputedTorqueParams tracker_params;
  const auto tracker = catalog.trackers[0].make(
      TrackerContext{Params::of(tracker_params), Params::of(plant_params), *plant, kDt});
  EXPECT_TRUE(tracker->follows_reference());
  EXPECT_STREQ(tracker->type_name(), "computed_torque");

  ProgrammedMotionParams traj_params;
  traj_params.w4p0_radps = -0.1;
  const auto traj = catalog.trajectories[0].make(Params::of(traj_params));
  ProgrammedMotionParams expected;
  expected.w4p0_radps = -0.1;
  const ProgrammedMotionTrajectory direct(expected);
  EXPECT_EQ(traj->sample(7.25).p, direct.sample(7.25).p);
  EXPECT_NE(traj->sample(7.25).p,
            ProgrammedMotionTrajectory(ProgrammedMotionParams{}).sample(7.25).p);
}

}  // namespace
}  // namespace formation
