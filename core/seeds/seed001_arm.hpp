#pragma once
/// Seed 001's mobile manipulator: the platform of section 4 (seed001_platform.hpp) carrying the
/// 3-link arm, coupled both ways (the reduced Lagrange model of derivations section 9), the
/// arm's forward and inverse kinematics (71), (72), the joint-space finite-time SMC (43)-(50)
/// and the end-effector path of section 4. Implemented from ../shared/derivations/README.md,
/// section 9 (joint convention of (2), (71); corrected IK; signed feed-forward; model-based
/// gravity feed-forward in place of the constant K_gm; reachable x_e = 250 mm).

#include <Eigen/Core>
#include <memory>

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/seeds/seed001_platform.hpp"

namespace formation {

using Mat3 = Eigen::Matrix3d;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

/// Physical parameters of the mobile manipulator. Table 1 of seed 001 gives m_p, m_w, d, r,
/// m_1..m_3 (m_1 is inside m_p), l_1..l_3; the inertias and the link centres of mass are
/// assumptions of derivations sections 4 and 9 (uniform slender links).
struct MobileManipulatorParams {
  double m_p_kg = 5.0;                             // body + link 1, Table 1
  double m_w_kg = 0.58;                            // each driving wheel, Table 1
  double d_m = 0.145;                              // C to each wheel, Table 1
  double r_m = 0.075;                              // wheel radius, Table 1
  double I_z_kgm2 = 0.2;                           // body about the vertical through C (assumed)
  double I_w_kgm2 = 0.5 * 0.58 * 0.075 * 0.075;    // wheel spin, m_w r^2 / 2 (assumed)
  double I_zw_kgm2 = 0.25 * 0.58 * 0.075 * 0.075;  // wheel about its diameter (assumed)
  double m_2_kg = 0.5;                             // link 2, Table 1
  double m_3_kg = 0.5;                             // link 3, Table 1
  double l_1_m = 0.110;                            // column height, Table 1
  double l_2_m = 0.255;                            // Table 1 (printed "255nm")
  double l_3_m = 0.120;                            // Table 1
  double r_2_m = 0.1275;                           // link 2's CoM from joint 2: l_2 / 2 (assumed)
  double r_3_m = 0.060;                            // link 3's CoM from joint 3: l_3 / 2 (assumed)
  double I_t2_kgm2 = 0.5 * 0.255 * 0.255 / 12.0;   // link 2 across its axis, m l^2 / 12 (assumed)
  double I_t3_kgm2 = 0.5 * 0.120 * 0.120 / 12.0;   // link 3 across its axis (assumed)
  double I_a2_kgm2 = 0.0;                          // link 2 about its axis (assumed)
  double I_a3_kgm2 = 0.0;                          // link 3 about its axis (assumed)
  double I_z0_kgm2 = 1e-4;                         // link 1 about its axis (assumed, > 0)
  double g_mps2 = 9.81;
  Vec3 initial_ee_m = Vec3(0.25, -0.195, 0.13);  // robot frame; the path's start (section 4)
  /// The controlled point (output) is the end effector's world (x, y), not C: the formation
  /// and tracking errors are the end effectors' (not in the seed).
  bool end_effector_output = false;
  /// The simulated link 3 is m_3_factor times m_3, I_t3 and I_a3 (a denser link of the same
  /// shape); trackers keep the nominal values (seed 001 section 4.1: four times the mass).
  double m_3_factor = 1.0;
  void fields(FieldVisitor& v);  // seed001_arm.cpp
};

/// The arm's configuration-dependent quantities of derivations section 9 (all of q_m only).
struct ArmTerms {
  double a = 0.0;      // first moment of links 2, 3 about the vertical through C (kg m)
  double b2 = 0.0;     // da/dth2
  double b3 = 0.0;     // da/dth3
  double m11 = 0.0;    // inertia about the joint-1 axis
  double m11_2 = 0.0;  // dM11/dth2
  double m11_3 = 0.0;  // dM11/dth3
  double m22 = 0.0;
  double m23 = 0.0;
  double m33 = 0.0;
  double h = 0.0;  // m3 l2 r3 sin th3
};
ArmTerms arm_terms(const MobileManipulatorParams& p, const Vec3& q_m);

/// Seed 001 eq. (71): end effector in the robot frame (origin C, x forward, z up), joint
/// convention of derivations section 9 (th2 from the vertical, th3 relative to link 2).
Vec3 arm_forward_kinematics(const MobileManipulatorParams& p, const Vec3& q_m);
/// d p_e / d q_m (derivations section 9); det = rho l2 l3 sin th3.
Mat3 arm_jacobian(const MobileManipulatorParams& p, const Vec3& q_m);
/// Seed 001 eq. (72), corrected (derivations section 9: K with "- l3^2", two-argument atan2,
/// the branch min(th2', th2'')). False (q_m untouched) when p_e is out of reach or on the
/// joint-1 axis.
bool arm_inverse_kinematics(const MobileManipulatorParams& p, const Vec3& p_e, Vec3& q_m);
/// G_m of (40): [0, -g a, -g m3 r3 sin(th2 + th3)] (N m).
Vec3 arm_gravity(const MobileManipulatorParams& p, const Vec3& q_m);

/// Platform + arm, reduced coupled model of derivations section 9:
///   H(q_m) zeta' + n(q_m, zeta) + G(q_m) = [(tau_r + tau_l)/r, d (tau_r - tau_l)/r, tau_m],
///   zeta = [v_l, omega, th1', th2', th3'], x' = v_l cos phi, y' = v_l sin phi, phi' = omega.
/// The arm's motion loads the platform (forward row: the arm's CoM as a moving mass; yaw row:
/// the reaction of joint 1) and the platform's motion loads the arm (F_dm).
/// State [x, y, phi, th1, th2, th3, v_l, omega, th1', th2', th3'], input
/// [tau_r, tau_l, tau_1, tau_2, tau_3] (N m). Output point: C (platform), or the end effector's
/// world (x, y) with end_effector_output (velocity: its world velocity; heading: phi).
class MobileManipulatorPlant final : public Plant {
 public:
  /// Throws std::invalid_argument if initial_ee_m is out of the arm's reach.
  explicit MobileManipulatorPlant(const MobileManipulatorParams& params);
  /// The simulated arm: link 3 scaled by m_3_factor (then 1).
  const MobileManipulatorParams& params() const { return params_; }
  const char* model_name() const override { return "mobile_manipulator"; }
  int state_dim() const override { return 11; }
  int input_dim() const override { return 5; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;
  /// H(q_m), n(q_m, zeta), G(q_m) of the reduced model.
  Mat5 mass_matrix(const Vec3& q_m) const;
  Vec5 bias(const Vec3& q_m, const Vec5& zeta) const;
  Vec5 gravity(const Vec3& q_m) const;
  /// 1/2 zeta^T H zeta + V (J), V = g (m2 (l1 + r2 c2) + m3 (l1 + l2 c2 + r3 c23)).
  double energy_J(const PlantState& x) const;
  /// End effector in the world frame (x, y; z above C's plane).
  Vec3 end_effector_world(const PlantState& x) const;
  /// Its world velocity (x, y, z): C's velocity, the platform's turn and the arm's motion.
  Vec3 end_effector_world_velocity(const PlantState& x) const;

 private:
  MobileManipulatorParams params_;
  Vec3 initial_q_m_ = Vec3::Zero();
};

// ---------------------------------------------------------------------------------------------
// End-effector path and joint reference

/// Section 4's end-effector command in the robot frame, for 0 <= t <= duration_s (then held):
/// x_e = x_m, y_e = y_start + y_rate t, z_e = z_mid - z_amplitude sin(z_wavenumber (y_e -
/// y_start)). Printed: x_e = 400 mm (out of reach, derivations section 9), y_e = -195 + 19.5 t mm,
/// z_e = 130 - 120 sin(0.016 (y_e + 195)) mm. Default x_e = 250 mm (derivations' choice).
struct EndEffectorPathParams {
  double x_m = 0.25;
  double y_start_m = -0.195;
  double y_rate_mps = 0.0195;
  double z_mid_m = 0.13;
  double z_amplitude_m = 0.12;
  double z_wavenumber_radpm = 16.0;
  double duration_s = 20.0;
};
Vec3 end_effector_path(const EndEffectorPathParams& path, double t_s);
/// Its velocity and acceleration (robot frame); zero before 0 and from duration_s on.
struct EndEffectorRates {
  Vec3 v = Vec3::Zero();
  Vec3 a = Vec3::Zero();
};
EndEffectorRates end_effector_path_rates(const EndEffectorPathParams& path, double t_s);

/// q_md = IK(p_e(t)) and its first two time derivatives: q_md' = J^-1 p_e',
/// q_md'' = J^-1 (p_e'' - J' q_md') (derivations section 9), J' q_md' by a central difference of
/// J along q_md' (step 1e-6).
struct JointReference {
  Vec3 q = Vec3::Zero();
  Vec3 q_dot = Vec3::Zero();
  Vec3 q_ddot = Vec3::Zero();
};

// ---------------------------------------------------------------------------------------------
// Joint finite-time SMC

/// Seed 001 section 4's joint gains (k_m1..3 scalars times I3; Lambda_m printed diag(3.3, 1),
/// read diag(3, 3, 1), derivations section 9). K_fm defaults to 0 (the simulated arm has no
/// joint friction; the paper's [0.057, 0.56, 0.125] is a bound on F_dm).
struct JointSmcGains {
  double k_m1 = 0.2;   // N m s/rad
  double k_m2 = 0.75;  // N m
  double k_m3 = 0.9;   // finite-time term; 0 for the plain SMC
  double eps_m = 0.1;  // rad/s
  double gamma_m = 0.5;
  Vec3 lambda_m = Vec3(3.0, 3.0, 1.0);  // 1/s
  Vec3 K_mm = Vec3(0.5, 0.5, 0.5);      // kg m^2 (diagonal)
  Vec3 K_cm = Vec3(0.0, 0.063, 0.075);  // N m s/rad (diagonal)
  Vec3 K_fm = Vec3::Zero();             // N m
};

/// Seed 001 eq. (43)-(50), reading of derivations section 9 (B_m = I):
///   e = q_m - q_md, r = q_md' - Lambda e, s = q_m' - r, r' = q_md'' - Lambda (q_m' - q_md'),
///   tau = -k_m1 s + K_mm r' + K_cm r + G_m(q_m) + K_fm - k_m2 s/(|s| + eps) - k_m3 sig(s)^gamma.
/// `model` supplies the gravity feed-forward G_m (the nominal arm).
Vec3 joint_smc_torque(const JointSmcGains& g, const MobileManipulatorParams& model, const Vec3& q_m,
                      const Vec3& q_m_dot, const JointReference& ref);

/// The parameters of mm_pfsmc / mm_smc: the platform dual loop of seed001_platform.hpp (its
/// keys), the joint SMC and the end-effector path. The finite-time keys exist for mm_pfsmc only.
struct MobileManipulatorSmcParams {
  bool finite_time = true;                                      // which kind: not a key
  PlatformOuterLaw outer_law = PlatformOuterLaw::kSlidingMode;  // which kind: not a key
  PlatformSmcParams platform;                                   // mm_smc, mm_pfsmc
  PlatformKanayamaSmcParams kanayama;                           // mm_kanayama_smc
  JointSmcGains joint;
  EndEffectorPathParams path;         // platform output only
  double ee_max_correction_m = 0.08;  // end-effector output only
  void fields(FieldVisitor& v);       // seed001_arm.cpp
};

/// Platform output: the platform follows the tracking reference with the dual-loop SMC (29) +
/// (39) (mm_kanayama_smc: (22) + (39)); the arm follows IK(p_e(t)) (section 4's end-effector
/// path in the robot frame) with the joint SMC (47)-(50). mm_smc drops every finite-time term
/// (Remark 3).
///
/// End-effector output (the plant's end_effector_output; not in the seed): the reference is
/// the end effector's. With home h = initial_ee_m (robot frame) and th_r the reference heading,
/// the platform follows p_C = p_r - R(th_r) h_xy, v_C = v_r - th_r' J R(th_r) h_xy,
/// a_C = a_r + th_r'^2 R(th_r) h_xy (the th_r'' term dropped: the reference's jerk is not
/// known). The arm puts the end effector where the platform's error leaves it: the target
/// w = R(phi)^T (p_r - p_C,measured) in the robot frame, within ee_max_correction_m of h_xy,
/// at height h_z, with w' = R(phi)^T (v_r - v_C) - omega J w (0 where the correction is
/// clamped) and zero target acceleration, through IK (72) and the joint SMC.
class MobileManipulatorTracker final : public StatefulTracker<PlatformDualLoopState> {
 public:
  /// Throws std::invalid_argument if the path (platform output) or the correction disc around
  /// home (end-effector output) leaves the arm's reach.
  MobileManipulatorTracker(const char* type_name, const MobileManipulatorSmcParams& params,
                           const MobileManipulatorParams& model);
  const char* type_name() const override { return type_name_; }
  bool follows_reference() const override { return true; }
  PlantInput step(const TrackerInput& in, PlatformDualLoopState& state) const override;
  JointReference joint_reference(double t_s) const;
  /// End-effector output: the platform's reference for the end effector's reference `ref`
  /// at reference heading th_r (rad) and heading rate (rad/s).
  TrackingReference platform_reference(const TrackingReference& ref, double heading_rad,
                                       double heading_rate_radps) const;
  /// End-effector output: the joint reference that puts the end effector at the reference
  /// point from the measured state x.
  JointReference holding_joint_reference(const PlantState& x, const TrackingReference& ref) const;

 private:
  const char* type_name_;
  JointSmcGains joint_;
  EndEffectorPathParams path_;
  MobileManipulatorParams model_;
  double ee_max_correction_m_;
  double min_speed_mps_;
  PlatformDualLoopTracker platform_;
};

}  // namespace formation
