// Seed 001's mobile manipulator: the arm's kinematics (71), (72), the coupled platform + arm
// model (derivations section 9), the joint SMC (43)-(50), section 4's end-effector path, and
// Table 3's claim (PFSMC below SMC at the joints and the end effector).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/seeds/seed001_arm.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

const MobileManipulatorParams kArm{};

Mat3 rot_z(double a) {
  Mat3 r;
  r << std::cos(a), -std::sin(a), 0.0, std::sin(a), std::cos(a), 0.0, 0.0, 0.0, 1.0;
  return r;
}
Mat3 rot_y(double a) {
  Mat3 r;
  r << std::cos(a), 0.0, std::sin(a), 0.0, 1.0, 0.0, -std::sin(a), 0.0, std::cos(a);
  return r;
}

PlantState arm_state(const Vec3& q_m, const Vec5& zeta) {
  PlantState x = PlantState::Zero(11);
  x(0) = 0.3;
  x(1) = -0.2;
  x(2) = 0.4;
  x.segment<3>(3) = q_m;
  x.segment<5>(6) = zeta;
  return x;
}

PlantInput torques(double a, double b, double c, double d, double e) {
  PlantInput u(5);
  u << a, b, c, d, e;
  return u;
}

// ---------------------------------------------------------------------------------------------
// Kinematics

TEST(Seed001ArmKinematics, ForwardKinematicsIsTheRotationChainAndJacobianItsDerivative) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int k = 0; k < 50; ++k) {
    const Vec3 q(angle(rng), angle(rng), angle(rng));
    // Tz(l1) Rz(th1) Ry(th2) Tz(l2) Ry(th3) Tz(l3) (derivations section 9)
    const Mat3 r2 = rot_z(q(0)) * rot_y(q(1));
    const Vec3 chain = Vec3(0.0, 0.0, kArm.l_1_m) + r2 * Vec3(0.0, 0.0, kArm.l_2_m) +
                       r2 * rot_y(q(2)) * Vec3(0.0, 0.0, kArm.l_3_m);
    EXPECT_NEAR((arm_forward_kinematics(kArm, q) - chain).norm(), 0.0, 1e-15);
    Mat3 fd;
    const double h = 1e-6;
    for (int j = 0; j < 3; ++j) {
      Vec3 dq = Vec3::Zero();
      dq(j) = h;
      fd.col(j) =
          (arm_forward_kinematics(kArm, q + dq) - arm_forward_kinematics(kArm, q - dq)) / (2.0 * h);
    }
    EXPECT_NEAR((arm_jacobian(kArm, q) - fd).norm(), 0.0, 1e-9);
    const double rho = kArm.l_2_m * std::sin(q(1)) + kArm.l_3_m * std::sin(q(1) + q(2));
    EXPECT_NEAR(arm_jacobian(kArm, q).determinant(), rho * kArm.l_2_m * kArm.l_3_m * std::sin(q(2)),
                1e-12);
  }
}

TEST(Seed001ArmKinematics, InverseKinematicsRoundTripsAndRefusesTheUnreachable) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> th1(-1.5, 1.5), th2(0.1, 2.5), th3(0.1, 2.8);
  int checked = 0;
  for (int k = 0; k < 300; ++k) {
    const Vec3 q(th1(rng), th2(rng), th3(rng));
    const Vec3 p = arm_forward_kinematics(kArm, q);
    if (std::hypot(p(0), p(1)) < 1e-3) continue;
    Vec3 back;
    ASSERT_TRUE(arm_inverse_kinematics(kArm, p, back));
    EXPECT_NEAR((arm_forward_kinematics(kArm, back) - p).norm(), 0.0, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 290);
  // The printed path (x_e = 400 mm) starts 400.6 mm from the shoulder > l2 + l3 = 375 mm.
  Vec3 q = Vec3::Constant(7.0);
  EXPECT_FALSE(arm_inverse_kinematics(kArm, Vec3(0.4, -0.195, 0.13), q));
  EXPECT_EQ(q, Vec3::Constant(7.0));
  EXPECT_FALSE(arm_inverse_kinematics(kArm, Vec3(0.0, 0.0, 0.3), q));  // on the joint-1 axis
}

TEST(Seed001ArmPath, SectionFourPathIsReachableAtXe250mmAndNotAtTheprinted400mm) {
  EndEffectorPathParams path;
  // derivations section 9: th1 in [-0.66, 0.66], th2 in [0.68, 1.50], th3 in [1.21, 1.85] rad
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (int k = 0; k <= 2000; ++k) {
    Vec3 q;
    ASSERT_TRUE(arm_inverse_kinematics(kArm, end_effector_path(path, 0.01 * k), q));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  EXPECT_NEAR(lo(0), -0.66, 0.01);
  EXPECT_NEAR(hi(0), 0.66, 0.01);
  EXPECT_NEAR(lo(1), 0.68, 0.01);
  EXPECT_NEAR(hi(1), 1.50, 0.01);
  EXPECT_NEAR(lo(2), 1.21, 0.01);
  EXPECT_NEAR(hi(2), 1.85, 0.01);
  // Printed numbers, in SI: y_e = -0.195 + 0.0195 t, z_e = 0.13 - 0.12 sin(16 (y_e + 0.195)).
  const Vec3 p7 = end_effector_path(path, 7.0);
  EXPECT_NEAR(p7(1), -0.195 + 0.1365, 1e-15);
  EXPECT_NEAR(p7(2), 0.13 - 0.12 * std::sin(16.0 * 0.1365), 1e-15);
  EXPECT_EQ(end_effector_path(path, 25.0), end_effector_path(path, 20.0));  // held at its end

  EndEffectorPathParams printed = path;
  printed.x_m = 0.4;
  MobileManipulatorSmcParams params;
  params.path = printed;
  EXPECT_THROW(MobileManipulatorTracker("mm_pfsmc", params, kArm), std::invalid_argument);
}

TEST(Seed001ArmPath, JointReferenceRatesAreTheIkDifferentiated) {
  MobileManipulatorSmcParams params;
  const MobileManipulatorTracker tracker("mm_pfsmc", params, kArm);
  const auto ik = [&](double t) {
    Vec3 q;
    EXPECT_TRUE(arm_inverse_kinematics(kArm, end_effector_path(params.path, t), q));
    return q;
  };
  for (const double t : {0.5, 6.3, 13.7, 19.5}) {
    const JointReference r = tracker.joint_reference(t);
    EXPECT_NEAR((arm_forward_kinematics(kArm, r.q) - end_effector_path(params.path, t)).norm(), 0.0,
                1e-14);
    // The derivations' script: central differences of the IK, h = 1e-4 s.
    const double h = 1e-4;
    const Vec3 q_dot = (ik(t + h) - ik(t - h)) / (2.0 * h);
    const Vec3 q_ddot = (ik(t + h) - 2.0 * ik(t) + ik(t - h)) / (h * h);
    EXPECT_NEAR((r.q_dot - q_dot).norm(), 0.0, 1e-8) << t;
    EXPECT_NEAR((r.q_ddot - q_ddot).norm(), 0.0, 1e-4) << t;
  }
  // At rest before the path and once it ends; at t = 0 the path's own (one-sided) rates.
  EXPECT_EQ(tracker.joint_reference(-1.0).q_dot, Vec3::Zero());
  EXPECT_EQ(tracker.joint_reference(20.0).q_dot, Vec3::Zero());
  EXPECT_NEAR((tracker.joint_reference(0.0).q_dot - tracker.joint_reference(1e-9).q_dot).norm(),
              0.0, 1e-7);
}

// ---------------------------------------------------------------------------------------------
// Coupled model

TEST(Seed001ArmModel, MassMatrixSymmetricPositiveDefiniteAndIndependentOfThePose) {
  const MobileManipulatorPlant plant(kArm);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.1, 3.1);
  for (int k = 0; k < 50; ++k) {
    const Vec3 q(angle(rng), angle(rng), angle(rng));
    const Mat5 h = plant.mass_matrix(q);
    EXPECT_EQ((h - h.transpose()).norm(), 0.0);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat5>(h).eigenvalues().minCoeff(), 0.0);
  }
  // Arm folded vertical (th2 = th3 = 0): a = 0, the platform sees m_v + m2 + m3 = 7.740 kg and
  // I_v + I_z0 = 0.2383 kg m^2 (derivations sections 4, 9).
  const Mat5 up = plant.mass_matrix(Vec3(0.3, 0.0, 0.0));
  EXPECT_NEAR(up(0, 0), 7.740, 5e-4);
  EXPECT_NEAR(up(1, 1), 0.2382 + 1e-4, 5e-5);
  EXPECT_NEAR(up(0, 1), 0.0, 1e-15);
}

TEST(Seed001ArmModel, YawRowFeelsTheJointOneReactionAndGravityIsHeldByG) {
  const MobileManipulatorPlant plant(kArm);
  const double i_v =
      0.2 + 2.0 * kArm.I_zw_kgm2 +
      2.0 * kArm.d_m * kArm.d_m * (kArm.m_w_kg + kArm.I_w_kgm2 / (kArm.r_m * kArm.r_m));
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    Vec5 zeta;
    zeta << n(rng), n(rng), n(rng), n(rng), n(rng);
    const PlantState x = arm_state(Vec3(n(rng), 1.0 + 0.3 * n(rng), 1.5 + 0.3 * n(rng)), zeta);
    const PlantInput u = torques(n(rng), n(rng), n(rng), n(rng), n(rng));
    const PlantState dx = plant.derivative(0.0, x, u);
    // derivations section 9: I_v omega' = d (tau_r - tau_l) / r - tau_1
    EXPECT_NEAR(i_v * dx(7), kArm.d_m * (u(0) - u(1)) / kArm.r_m - u(2), 1e-12);
    EXPECT_NEAR(dx(0), zeta(0) * std::cos(x(2)), 1e-15);
    EXPECT_NEAR(dx(5), zeta(4), 0.0);
  }
  // At rest, joint torques G_m hold the arm: no acceleration anywhere.
  const Vec3 q(0.2, 1.1, 1.4);
  const Vec3 g = arm_gravity(kArm, q);
  EXPECT_LT(g(1), -1.0);  // leaning out: gravity pulls th2 outwards (negative holding torque)
  const PlantState dx =
      plant.derivative(0.0, arm_state(q, Vec5::Zero()), torques(0.0, 0.0, g(0), g(1), g(2)));
  EXPECT_NEAR(dx.tail<5>().norm(), 0.0, 1e-12);
}

TEST(Seed001ArmModel, UnforcedMotionConservesEnergyAndCouplesBothWays) {
  const MobileManipulatorPlant plant(kArm);
  Vec5 zeta;
  zeta << 0.2, 0.5, -0.8, 0.6, -1.0;
  PlantState x = arm_state(Vec3(0.1, 1.0, 1.2), zeta);
  const double e0 = plant.energy_J(x);
  const PlantInput zero = PlantInput::Zero(5);
  double v_min = 1e9, v_max = -1e9;
  for (int k = 0; k < 20000; ++k) {
    x = rk4_step(plant, k * 1e-4, x, zero, 1e-4, 1);
    v_min = std::min(v_min, x(6));
    v_max = std::max(v_max, x(6));
  }
  EXPECT_NEAR(plant.energy_J(x), e0, 1e-9 * std::abs(e0));
  EXPECT_GT(v_max - v_min, 0.05);  // the arm swinging moves the platform (arm -> platform)
  // Platform -> arm: accelerating the platform with the arm at rest and held against gravity
  // drives joint 2 (the b2 c1 v' term).
  const Vec3 q(0.0, 1.0, 1.2);
  const Vec3 g = arm_gravity(kArm, q);
  const PlantState dx =
      plant.derivative(0.0, arm_state(q, Vec5::Zero()), torques(1.0, 1.0, g(0), g(1), g(2)));
  EXPECT_GT(dx(6), 0.1);
  EXPECT_GT(std::abs(dx(9)), 0.1);
}

// ---------------------------------------------------------------------------------------------
// Joint SMC

TEST(Seed001ArmSmc, TorqueIsEq47WithModelGravity) {
  JointSmcGains g;
  JointReference ref;
  ref.q = Vec3(0.1, 1.0, 1.5);
  ref.q_dot = Vec3(0.2, -0.1, 0.05);
  ref.q_ddot = Vec3(0.0, 0.3, -0.2);
  const Vec3 q = ref.q + Vec3(0.01, -0.02, 0.04);
  const Vec3 q_dot = Vec3(0.25, -0.1, 0.0);
  const Vec3 tau = joint_smc_torque(g, kArm, q, q_dot, ref);
  for (int i = 0; i < 3; ++i) {
    const double e = q(i) - ref.q(i);
    const double r = ref.q_dot(i) - g.lambda_m(i) * e;
    const double r_dot = ref.q_ddot(i) - g.lambda_m(i) * (q_dot(i) - ref.q_dot(i));
    const double s = q_dot(i) - r;
    const double expected =
        -0.2 * s + g.K_mm(i) * r_dot + g.K_cm(i) * r - 0.75 * s / (std::abs(s) + 0.1) -
        0.9 * std::copysign(std::sqrt(std::abs(s)), s) + arm_gravity(kArm, q)(i);
    EXPECT_NEAR(tau(i), expected, 1e-14) << i;
  }
}

TEST(Seed001ArmCatalog, KindsAndFiniteTimeKeys) {
  const PlantKind* plant = nullptr;
  for (const PlantKind& k : plant_kinds()) {
    if (k.name == "mobile_manipulator") plant = &k;
  }
  ASSERT_NE(plant, nullptr);
  const auto p = plant->make(PlantContext{plant->defaults});
  EXPECT_EQ(p->state_dim(), 11);
  EXPECT_EQ(p->input_dim(), 5);
  const PlantState x0 = p->initial_state(Pose2{1.0, 2.0, 0.5});
  EXPECT_NEAR((arm_forward_kinematics(kArm, x0.segment<3>(3)) - kArm.initial_ee_m).norm(), 0.0,
              1e-14);
  Params far = plant->defaults;
  far.set("initial_ee_m", {0.4, -0.195, 0.13});
  EXPECT_THROW(plant->make(PlantContext{far}), std::invalid_argument);
  int found = 0;
  for (const TrackerKind& k : tracker_kinds()) {
    if (k.name != "mm_pfsmc" && k.name != "mm_smc") continue;
    ++found;
    EXPECT_EQ(k.plants, std::vector<std::string>{"mobile_manipulator"});
    const bool finite = k.name == "mm_pfsmc";
    for (const char* key : {"k_m3", "gamma_m", "k_vo3", "k_vi3"}) {
      if (finite) {
        EXPECT_FALSE(k.defaults.numbers(key).empty()) << key;
      } else {
        EXPECT_THROW(k.defaults.numbers(key), std::invalid_argument) << key;
      }
    }
    EXPECT_EQ(k.defaults.numbers("lambda_m"), (std::vector<double>{3, 3, 1}));
  }
  EXPECT_EQ(found, 2);
}

// ---------------------------------------------------------------------------------------------
// Table 3

struct ArmRun {
  Vec3 joint_rms_rad = Vec3::Zero();
  Vec3 joint_rms_late_rad = Vec3::Zero();  // over t >= 10 s
  double ee_rms_m = 0.0;                   // |FK(q_m) - p_e(t)|, robot frame
  double platform_rms_m = 0.0;             // |C - reference|
};

// configs/seeds/seed001_arm_<tracker>.yaml through the scenario reader and the simulator.
ArmRun run_config(const std::string& name, const std::vector<std::string>& sets = {}) {
  const scenario::Scenario sc = scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/seeds/" + name + ".yaml", sets);
  Simulator sim(scenario::make_sim_setup(sc));
  const MobileManipulatorSmcParams defaults;
  Vec3 sq = Vec3::Zero(), sq_late = Vec3::Zero();
  double se = 0.0, sp = 0.0;
  long n = 0, n_late = 0;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    const PlantState& x = r.robots[0].state;
    Vec3 q_d;
    const Vec3 p_d = end_effector_path(defaults.path, r.t_s);
    arm_inverse_kinematics(kArm, p_d, q_d);
    sq += (x.segment<3>(3) - q_d).cwiseAbs2();
    if (r.t_s >= 10.0) {
      sq_late += (x.segment<3>(3) - q_d).cwiseAbs2();
      ++n_late;
    }
    se += (arm_forward_kinematics(kArm, x.segment<3>(3)) - p_d).squaredNorm();
    sp += (r.robots[0].output.position - r.leader.p).squaredNorm();
    ++n;
  }
  ArmRun a;
  a.joint_rms_rad = (sq / n).cwiseSqrt();
  a.joint_rms_late_rad = (sq_late / std::max(n_late, 1L)).cwiseSqrt();
  a.ee_rms_m = std::sqrt(se / n);
  a.platform_rms_m = std::sqrt(sp / n);
  return a;
}

TEST(Seed001ArmClaim, Table3PfsmcBelowSmcAtTheJointsAndTheEndEffector) {
  const ArmRun smc = run_config("seed001_arm_smc");
  const ArmRun pfsmc = run_config("seed001_arm_pfsmc");
  const Vec3 reduction = Vec3::Ones() - pfsmc.joint_rms_rad.cwiseQuotient(smc.joint_rms_rad);
  const double ee_reduction = 1.0 - pfsmc.ee_rms_m / smc.ee_rms_m;
  std::printf(
      "joint RMS smc [%.2e, %.2e, %.2e] rad, pfsmc [%.2e, %.2e, %.2e] rad, reduction "
      "[%.0f, %.0f, %.0f] %%, mean %.0f %%; EE RMS smc %.2e m, pfsmc %.2e m, reduction %.0f %%; "
      "platform RMS smc %.2e m, pfsmc %.2e m\n",
      smc.joint_rms_rad(0), smc.joint_rms_rad(1), smc.joint_rms_rad(2), pfsmc.joint_rms_rad(0),
      pfsmc.joint_rms_rad(1), pfsmc.joint_rms_rad(2), 100 * reduction(0), 100 * reduction(1),
      100 * reduction(2), 100 * reduction.mean(), smc.ee_rms_m, pfsmc.ee_rms_m, 100 * ee_reduction,
      smc.platform_rms_m, pfsmc.platform_rms_m);
  // Seed 001 Table 3 (experiment; the table's numbers are missing from the text): "the RMS
  // error in the PFSMC system is averagely 52 % smaller". Tolerance: see docs/controllers.md.
  // measured: joint RMS smc [2.69e-4, 6.74e-4, 1.87e-3] rad, pfsmc [1.73e-4, 1.48e-4, 9.94e-4]
  // rad, reduction [36, 78, 47] %, mean 54 %; end effector 2.87e-4 m / 1.34e-4 m, 53 %
  // (derivations section 9, explicit Euler: 36 / 78 / 47 %, 2.9e-4 / 1.4e-4 m).
  EXPECT_GT(reduction.minCoeff(), 0.0);  // lower on every joint
  EXPECT_NEAR(reduction.mean(), 0.52, 0.05);
  EXPECT_NEAR(ee_reduction, 0.52, 0.05);
  EXPECT_LT(pfsmc.ee_rms_m, 1e-3);
  EXPECT_LT(pfsmc.platform_rms_m, smc.platform_rms_m);  // measured 2.1e-5 m vs 8.9e-5 m
}

// As for the platform (test_seed001.cpp), the finite-time gain depends on the control period:
// the discrete sig(s)^0.5 term chatters, joint 3 (smallest inertia) first.
TEST(Seed001ArmClaim, Table3NeedsTheFastControlPeriod) {
  const ArmRun smc_05 = run_config("seed001_arm_smc", {"time.dt_s=0.0005"});
  const ArmRun pfsmc_05 = run_config("seed001_arm_pfsmc", {"time.dt_s=0.0005"});
  const ArmRun smc_1 = run_config("seed001_arm_smc", {"time.dt_s=0.001"});
  const ArmRun pfsmc_1 = run_config("seed001_arm_pfsmc", {"time.dt_s=0.001"});
  // measured at 0.5 ms: joint 3 smc 1.92e-3 rad, pfsmc 3.06e-3 rad; EE 2.90e-4 / 3.72e-4 m.
  EXPECT_GT(pfsmc_05.joint_rms_rad(2), smc_05.joint_rms_rad(2));
  EXPECT_GT(pfsmc_05.ee_rms_m, smc_05.ee_rms_m);
  // measured at 1 ms: joint 3 smc 6.82e-3 rad, pfsmc 8.32e-3 rad; EE 8.22e-4 / 9.90e-4 m.
  EXPECT_GT(pfsmc_1.joint_rms_rad(2), smc_1.joint_rms_rad(2));
  EXPECT_GT(pfsmc_1.ee_rms_m, smc_1.ee_rms_m);
  EXPECT_GT(smc_1.ee_rms_m, 2.0 * smc_05.ee_rms_m);
}

// Seed 001 section 4.1: link 3 four times as heavy (configs/seeds/seed001_arm_*_heavy.yaml,
// m_3_factor 4) with the gains and feed-forward of the nominal arm. The paper claims both laws
// still track, PFSMC better; the derivations (section 9) find joint 2 leaves the path for both
// (RMS 1.38 rad SMC, 0.96 rad PFSMC: about 3.5 N m of gravity the reaching terms cannot
// reject), and only Fig. 8(c)'s qualitative part holds: after 10 s PFSMC's joint-3 error is
// below SMC's (0.028 against 0.19 rad). Then the same 2 kg link known to the feed-forward
// (m_3_kg and I_t3 set on both): both track within 5 mrad, PFSMC lower on every joint
// (derivations, 10 s: SMC [1.3e-3, 8.1e-4, 1.4e-3], PFSMC [8.3e-4, 3.9e-4, 1.9e-4] rad).
TEST(Seed001ArmRobustness, FourTimesHeavierLinkThreeDefeatsTheNominalFeedForward) {
  const ArmRun smc = run_config("seed001_arm_smc_heavy");
  const ArmRun pfsmc = run_config("seed001_arm_pfsmc_heavy");
  std::printf(
      "heavy, nominal feed-forward: th2 RMS smc %.3f, pfsmc %.3f rad; th3 RMS after 10 s "
      "smc %.4f, pfsmc %.4f rad\n",
      smc.joint_rms_rad(1), pfsmc.joint_rms_rad(1), smc.joint_rms_late_rad(2),
      pfsmc.joint_rms_late_rad(2));
  EXPECT_GT(smc.joint_rms_rad(1), 0.3);  // joint 2 off the path (derived 1.38 / 0.96 rad)
  EXPECT_GT(pfsmc.joint_rms_rad(1), 0.3);
  EXPECT_LT(pfsmc.joint_rms_late_rad(2), 0.5 * smc.joint_rms_late_rad(2));  // Fig. 8(c)

  const std::vector<std::string> known = {"robots.plant.m_3_kg=2.0",
                                          "robots.plant.I_t3_kgm2=0.0024", "time.duration_s=10"};
  const ArmRun smc_k = run_config("seed001_arm_smc", known);
  const ArmRun pfsmc_k = run_config("seed001_arm_pfsmc", known);
  std::printf("heavy, known: joint RMS smc [%.2e, %.2e, %.2e], pfsmc [%.2e, %.2e, %.2e] rad\n",
              smc_k.joint_rms_rad(0), smc_k.joint_rms_rad(1), smc_k.joint_rms_rad(2),
              pfsmc_k.joint_rms_rad(0), pfsmc_k.joint_rms_rad(1), pfsmc_k.joint_rms_rad(2));
  EXPECT_LT(smc_k.joint_rms_rad.maxCoeff(), 5e-3);
  EXPECT_LT(pfsmc_k.joint_rms_rad.maxCoeff(), 5e-3);
  EXPECT_TRUE((pfsmc_k.joint_rms_rad.array() < smc_k.joint_rms_rad.array()).all());
}

// ---------------------------------------------------------------------------------------------
// A formation of end effectors (robots.plant.end_effector_output; not in the seed)

MobileManipulatorParams end_effector_arm() {
  MobileManipulatorParams p;
  p.end_effector_output = true;
  p.initial_ee_m = Vec3(0.22, 0.0, 0.13);
  return p;
}

// The output is the end effector's world (x, y) and its velocity the time derivative of that
// (central difference along the plant's own derivative); `initial` places the end effector.
TEST(Seed001MmEndEffector, OutputIsTheEndEffectorAndItsVelocity) {
  const MobileManipulatorPlant plant(end_effector_arm());
  const PlantState x0 = plant.initial_state(Pose2{1.0, 2.0, 0.7});
  EXPECT_NEAR((plant.output(0.0, x0).position - Vec2(1.0, 2.0)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((arm_forward_kinematics(kArm, x0.segment<3>(3)) - Vec3(0.22, 0.0, 0.13)).norm(), 0.0,
              1e-14);
  EXPECT_GT((Vec2(x0(0), x0(1)) - Vec2(1.0, 2.0)).norm(), 0.2);  // C is behind it
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 q(u(rng), 0.6 + 0.3 * u(rng), 1.2 + 0.3 * u(rng));
    Vec5 zeta;
    zeta << u(rng), u(rng), u(rng), u(rng), u(rng);
    PlantState x = arm_state(q, zeta);
    x(2) = 3.0 * u(rng);
    const PlantOutput out = plant.output(0.0, x);
    EXPECT_NEAR((out.position - plant.end_effector_world(x).head<2>()).norm(), 0.0, 1e-15);
    const PlantState f = plant.derivative(0.0, x, torques(u(rng), u(rng), u(rng), u(rng), u(rng)));
    const double h = 1e-6;
    const Vec3 rate =
        (plant.end_effector_world(x + h * f) - plant.end_effector_world(x - h * f)) / (2.0 * h);
    EXPECT_NEAR((plant.end_effector_world_velocity(x) - rate).norm(), 0.0, 1e-8) << trial;
    EXPECT_NEAR((out.velocity - rate.head<2>()).norm(), 0.0, 1e-8) << trial;
    EXPECT_EQ(out.heading_rad, x(2));
  }
}

// The end-effector mode's keys: mm_kanayama_smc has Kanayama's platform keys and the joint
// finite-time ones; the path keys are refused with end_effector_output, ee_max_correction_m
// without it, and a correction disc the arm cannot reach at setup.
TEST(Seed001MmEndEffector, KeysAreCheckedAtSetup) {
  const std::string base =
      std::string(FORMATION_SOURCE_DIR) + "/configs/compare/12_mm_end_effector.yaml";
  const scenario::Scenario sc = scenario::load_scenario(base, {});
  EXPECT_EQ(sc.tracker_of(0).type, "mm_kanayama_smc");
  EXPECT_NO_THROW(scenario::make_sim_setup(sc));
  const auto rejected = [&](const std::vector<std::string>& sets, const std::string& text) {
    try {
      scenario::make_sim_setup(scenario::load_scenario(base, sets));
      ADD_FAILURE() << "accepted: " << sets.front();
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  rejected({"robots.tracker.ee_x_m=0.2"}, "ee_* path keys do not apply");
  rejected({"robots.plant.end_effector_output=false", "robots.tracker.ee_max_correction_m=0.05"},
           "ee_max_correction_m applies only with the plant's end_effector_output");
  rejected({"robots.tracker.ee_max_correction_m=0.2"}, "is out of the arm's reach");
  for (const TrackerKind& k : tracker_kinds()) {
    if (k.name != "mm_kanayama_smc") continue;
    for (const char* key : {"k_v1", "k_v2", "k_v3", "k_vi3", "k_m3", "ee_max_correction_m"})
      EXPECT_FALSE(k.defaults.numbers(key).empty()) << key;
    EXPECT_THROW(k.defaults.numbers("k_vo3"), std::invalid_argument);
  }
}

struct EndEffectorRun {
  double tracking_rms_late_m = 0.0;  // over t >= 40 s: end effectors against their slots
  double formation_rms_late_m = 0.0;
  double platform_lag_late_m = 0.0;  // RMS |C - (slot - R(heading) home)|, t >= 40 s
  double final_formation_m = 0.0;
};

EndEffectorRun run_end_effectors(const std::vector<std::string>& sets) {
  const scenario::Scenario sc = scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/compare/12_mm_end_effector.yaml", sets);
  Simulator sim(scenario::make_sim_setup(sc));
  EndEffectorRun a;
  double st = 0.0, sf = 0.0, sp = 0.0;
  long n = 0;
  const Vec2 home(0.22, 0.0);
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    a.final_formation_m = r.metrics.formation_rms_m;
    if (r.t_s < 40.0) continue;
    st += r.metrics.tracking_rms_m * r.metrics.tracking_rms_m;
    sf += r.metrics.formation_rms_m * r.metrics.formation_rms_m;
    for (const RobotRecord& robot : r.robots) {
      const double c = std::cos(robot.state(2)), s = std::sin(robot.state(2));
      const Vec2 platform_slot =
          robot.desired.p - Vec2(c * home.x() - s * home.y(), s * home.x() + c * home.y());
      sp += (Vec2(robot.state(0), robot.state(1)) - platform_slot).squaredNorm() / r.robots.size();
    }
    ++n;
  }
  a.tracking_rms_late_m = std::sqrt(st / n);
  a.formation_rms_late_m = std::sqrt(sf / n);
  a.platform_lag_late_m = std::sqrt(sp / n);
  return a;
}

// configs/compare/12_mm_end_effector.yaml: four mobile manipulators (link 3 twice as heavy,
// torque limits) whose end effectors hold the square on the circle. The arm makes up the
// platforms' tracking error: with it the end effectors are within a tenth of the error they
// have when the arm holds its home (ee_max_correction_m = 0). Measured over 40-60 s: tracking
// 1.14 mm against 12.6 mm, formation 0.28 mm against 4.6 mm; the platforms lag their own
// slots by about as much either way.
TEST(Seed001MmEndEffector, EndEffectorsHoldTheFormationTheArmMakesUpThePlatformsError) {
  const EndEffectorRun arm = run_end_effectors({});
  const EndEffectorRun rigid = run_end_effectors({"robots.tracker.ee_max_correction_m=0"});
  std::printf(
      "t >= 40 s: tracking %.3e m (arm) vs %.3e m (rigid), formation %.3e vs %.3e m, "
      "platform lag %.3e vs %.3e m\n",
      arm.tracking_rms_late_m, rigid.tracking_rms_late_m, arm.formation_rms_late_m,
      rigid.formation_rms_late_m, arm.platform_lag_late_m, rigid.platform_lag_late_m);
  EXPECT_LT(arm.tracking_rms_late_m, 0.15 * rigid.tracking_rms_late_m);
  EXPECT_LT(arm.formation_rms_late_m, 0.15 * rigid.formation_rms_late_m);
  EXPECT_LT(arm.final_formation_m, 1e-3);
  EXPECT_GT(arm.platform_lag_late_m, 3.0 * arm.tracking_rms_late_m);  // the arm, not the platform
}

}  // namespace
}  // namespace formation
