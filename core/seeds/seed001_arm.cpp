#include "core/seeds/seed001_arm.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"

namespace formation {
namespace {

constexpr double kJacobianStep = 1e-6;  // central difference of J along q_md' (rad)

/// The joint motion that puts the end effector at p (robot frame, in reach) with velocity
/// p_dot and acceleration p_ddot: q_md = IK(p), q_md' = J^-1 p', q_md'' = J^-1 (p'' - J' q_md')
/// (derivations section 9), J' q_md' by a central difference of J along q_md'.
JointReference ik_reference(const MobileManipulatorParams& arm, const Vec3& p, const Vec3& p_dot,
                            const Vec3& p_ddot);

double mobile_mass_kg(const MobileManipulatorParams& p) {
  // seed 001 eq. (32), derivations section 4: m_v = m_p + 2 m_w + 2 I_w / r^2
  return p.m_p_kg + 2.0 * p.m_w_kg + 2.0 * p.I_w_kgm2 / (p.r_m * p.r_m);
}

double mobile_inertia_kgm2(const MobileManipulatorParams& p) {
  // seed 001 eq. (32): I_v = I_z + 2 I_zw + 2 d^2 (m_w + I_w / r^2)
  return p.I_z_kgm2 + 2.0 * p.I_zw_kgm2 +
         2.0 * p.d_m * p.d_m * (p.m_w_kg + p.I_w_kgm2 / (p.r_m * p.r_m));
}

std::string vec3_text(const Vec3& v) {
  return "[" + std::to_string(v(0)) + ", " + std::to_string(v(1)) + ", " + std::to_string(v(2)) +
         "]";
}

}  // namespace

ArmTerms arm_terms(const MobileManipulatorParams& p, const Vec3& q_m) {
  const double s2 = std::sin(q_m(1)), c2 = std::cos(q_m(1));
  const double s3 = std::sin(q_m(2)), c3 = std::cos(q_m(2));
  const double s23 = std::sin(q_m(1) + q_m(2)), c23 = std::cos(q_m(1) + q_m(2));
  const double m2 = p.m_2_kg, m3 = p.m_3_kg, r2 = p.r_2_m, r3 = p.r_3_m, l2 = p.l_2_m;
  const double rho3 = l2 * s2 + r3 * s23;  // horizontal reach of link 3's CoM
  ArmTerms t;
  // derivations section 9, "Arm quantities"
  t.a = m2 * r2 * s2 + m3 * rho3;
  t.b2 = m2 * r2 * c2 + m3 * (l2 * c2 + r3 * c23);
  t.b3 = m3 * r3 * c23;
  t.m11 = p.I_z0_kgm2 + m2 * r2 * r2 * s2 * s2 + m3 * rho3 * rho3 + p.I_t2_kgm2 * s2 * s2 +
          p.I_a2_kgm2 * c2 * c2 + p.I_t3_kgm2 * s23 * s23 + p.I_a3_kgm2 * c23 * c23;
  t.m11_2 = 2.0 * (m2 * r2 * r2 + p.I_t2_kgm2 - p.I_a2_kgm2) * s2 * c2 +
            2.0 * m3 * rho3 * (l2 * c2 + r3 * c23) + 2.0 * (p.I_t3_kgm2 - p.I_a3_kgm2) * s23 * c23;
  t.m11_3 = 2.0 * m3 * rho3 * r3 * c23 + 2.0 * (p.I_t3_kgm2 - p.I_a3_kgm2) * s23 * c23;
  t.m22 = m2 * r2 * r2 + p.I_t2_kgm2 + m3 * (l2 * l2 + r3 * r3 + 2.0 * l2 * r3 * c3) + p.I_t3_kgm2;
  t.m23 = m3 * (r3 * r3 + l2 * r3 * c3) + p.I_t3_kgm2;
  t.m33 = m3 * r3 * r3 + p.I_t3_kgm2;
  t.h = m3 * l2 * r3 * s3;
  return t;
}

Vec3 arm_forward_kinematics(const MobileManipulatorParams& p, const Vec3& q_m) {
  const double rho = p.l_2_m * std::sin(q_m(1)) + p.l_3_m * std::sin(q_m(1) + q_m(2));
  // seed 001 eq. (71)
  return Vec3(rho * std::cos(q_m(0)), rho * std::sin(q_m(0)),
              p.l_1_m + p.l_2_m * std::cos(q_m(1)) + p.l_3_m * std::cos(q_m(1) + q_m(2)));
}

Mat3 arm_jacobian(const MobileManipulatorParams& p, const Vec3& q_m) {
  const double s1 = std::sin(q_m(0)), c1 = std::cos(q_m(0));
  const double s23 = std::sin(q_m(1) + q_m(2)), c23 = std::cos(q_m(1) + q_m(2));
  const double rho = p.l_2_m * std::sin(q_m(1)) + p.l_3_m * s23;
  const double rho2 = p.l_2_m * std::cos(q_m(1)) + p.l_3_m * c23;
  Mat3 j;
  j << -rho * s1, rho2 * c1, p.l_3_m * c23 * c1,  //
      rho * c1, rho2 * s1, p.l_3_m * c23 * s1,    //
      0.0, -rho, -p.l_3_m * s23;
  return j;
}

bool arm_inverse_kinematics(const MobileManipulatorParams& p, const Vec3& p_e, Vec3& q_m) {
  // seed 001 eq. (72) as corrected in derivations section 9
  const double rho = std::hypot(p_e(0), p_e(1));
  const double h = p_e(2) - p.l_1_m;
  const double dist = std::hypot(rho, h);
  if (!(rho > 0.0) || !(dist > 0.0)) return false;
  const double k = (dist * dist + p.l_2_m * p.l_2_m - p.l_3_m * p.l_3_m) / (2.0 * p.l_2_m * dist);
  if (!(std::abs(k) <= 1.0)) return false;
  const double th1 = std::atan2(p_e(1), p_e(0));
  const double beta = std::atan2(h, rho);
  const double th2 = std::asin(k) - beta;  // min(th2', th2''): the upper arm nearer the vertical
  const double th23 = std::atan2(rho - p.l_2_m * std::sin(th2), h - p.l_2_m * std::cos(th2));
  q_m = Vec3(th1, th2, th23 - th2);
  return true;
}

Vec3 arm_gravity(const MobileManipulatorParams& p, const Vec3& q_m) {
  // seed 001 eq. (40), G_m in the joint convention of (2), (71) (derivations section 9)
  const ArmTerms t = arm_terms(p, q_m);
  return Vec3(0.0, -p.g_mps2 * t.a, -p.g_mps2 * p.m_3_kg * p.r_3_m * std::sin(q_m(1) + q_m(2)));
}

// ---------------------------------------------------------------------------------------------
// Plant

MobileManipulatorPlant::MobileManipulatorPlant(const MobileManipulatorParams& params)
    : params_(params) {
  params_.m_3_kg *= params.m_3_factor;  // seed 001 section 4.1's heavier link 3
  params_.I_t3_kgm2 *= params.m_3_factor;
  params_.I_a3_kgm2 *= params.m_3_factor;
  params_.m_3_factor = 1.0;
  if (!arm_inverse_kinematics(params_, params_.initial_ee_m, initial_q_m_)) {
    throw std::invalid_argument(
        "mobile_manipulator: initial_ee_m " + vec3_text(params_.initial_ee_m) +
        " m is out of the arm's reach (distance from the shoulder within [l_2 - l_3, l_2 + l_3] "
        "= [" +
        std::to_string(params_.l_2_m - params_.l_3_m) + ", " +
        std::to_string(params_.l_2_m + params_.l_3_m) + "] m, and off the joint-1 axis)");
  }
}

std::vector<std::string> MobileManipulatorPlant::state_names() const {
  return {"x_m",     "y_m",         "phi_rad",       "th1_rad",       "th2_rad",      "th3_rad",
          "v_l_mps", "omega_radps", "th1_dot_radps", "th2_dot_radps", "th3_dot_radps"};
}

std::vector<std::string> MobileManipulatorPlant::input_names() const {
  return {"tau_r_Nm", "tau_l_Nm", "tau_1_Nm", "tau_2_Nm", "tau_3_Nm"};
}

PlantState MobileManipulatorPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(11);
  x(0) = pose.x;
  x(1) = pose.y;
  if (params_.end_effector_output) {  // the end effector (the controlled point) at the pose
    const double c = std::cos(pose.theta), s = std::sin(pose.theta);
    const Vec3 p_e = arm_forward_kinematics(params_, initial_q_m_);
    x(0) -= c * p_e(0) - s * p_e(1);
    x(1) -= s * p_e(0) + c * p_e(1);
  }
  x(2) = pose.theta;
  x.segment<3>(3) = initial_q_m_;
  return x;
}

Mat5 MobileManipulatorPlant::mass_matrix(const Vec3& q_m) const {
  const MobileManipulatorParams& p = params_;
  const ArmTerms t = arm_terms(p, q_m);
  const double c1 = std::cos(q_m(0));
  const double a_y = t.a * std::sin(q_m(0));
  const double m_t = mobile_mass_kg(p) + p.m_2_kg + p.m_3_kg;
  Mat5 h;
  // derivations section 9, reduced coupled model: H = S^T M S
  h << m_t, -a_y, -a_y, t.b2 * c1, t.b3 * c1,                 //
      -a_y, mobile_inertia_kgm2(p) + t.m11, t.m11, 0.0, 0.0,  //
      -a_y, t.m11, t.m11, 0.0, 0.0,                           //
      t.b2 * c1, 0.0, 0.0, t.m22, t.m23,                      //
      t.b3 * c1, 0.0, 0.0, t.m23, t.m33;
  return h;
}

Vec5 MobileManipulatorPlant::bias(const Vec3& q_m, const Vec5& z) const {
  const MobileManipulatorParams& p = params_;
  const ArmTerms t = arm_terms(p, q_m);
  const double s1 = std::sin(q_m(0)), c1 = std::cos(q_m(0));
  const double s2 = std::sin(q_m(1));
  const double s23 = std::sin(q_m(1) + q_m(2));
  const double v = z(0), w = z(1), d1 = z(2), d2 = z(3), d3 = z(4);
  const double om = w + d1;                    // Om = omega + th1'
  const double a_dot = t.b2 * d2 + t.b3 * d3;  // a'
  const double kappa = -(p.m_2_kg * p.r_2_m + p.m_3_kg * p.l_2_m) * s2 * d2 * d2 -
                       p.m_3_kg * p.r_3_m * s23 * (d2 + d3) * (d2 + d3);
  const double m11_dot = t.m11_2 * d2 + t.m11_3 * d3;
  const double a_x = t.a * c1;
  Vec5 n;
  // derivations section 9, n(q_m, zeta)
  n << -2.0 * a_dot * s1 * om - t.a * c1 * om * om + c1 * kappa,                       //
      m11_dot * om + v * w * a_x,                                                      //
      m11_dot * om + v * w * a_x,                                                      //
      -t.h * (2.0 * d2 * d3 + d3 * d3) - 0.5 * t.m11_2 * om * om + t.b2 * v * w * s1,  //
      t.h * d2 * d2 - 0.5 * t.m11_3 * om * om + t.b3 * v * w * s1;
  return n;
}

Vec5 MobileManipulatorPlant::gravity(const Vec3& q_m) const {
  Vec5 g = Vec5::Zero();
  g.tail<3>() = arm_gravity(params_, q_m);
  return g;
}

PlantState MobileManipulatorPlant::derivative(double /*t_s*/, const PlantState& x,
                                              const PlantInput& u) const {
  const MobileManipulatorParams& p = params_;
  const Vec3 q_m = x.segment<3>(3);
  const Vec5 zeta = x.segment<5>(6);
  Vec5 force;
  // B'_v tau_v of seed 001 eq. (32) for the platform rows, B_m = I for the joints
  force << (u(0) + u(1)) / p.r_m, p.d_m * (u(0) - u(1)) / p.r_m, u(2), u(3), u(4);
  const Vec5 zeta_dot =
      mass_matrix(q_m).partialPivLu().solve(force - bias(q_m, zeta) - gravity(q_m));
  const double phi = x(2);
  PlantState dx(11);
  // seed 001 eq. (15): q_v' = J_v(phi) v; joint angles integrate their rates
  dx << zeta(0) * std::cos(phi), zeta(0) * std::sin(phi), zeta(1), zeta(2), zeta(3), zeta(4),
      zeta_dot;
  return dx;
}

PlantOutput MobileManipulatorPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  if (params_.end_effector_output) {
    out.position = end_effector_world(x).head<2>();
    out.velocity = end_effector_world_velocity(x).head<2>();
  } else {
    out.position = Vec2(x(0), x(1));
    out.velocity = x(6) * Vec2(std::cos(x(2)), std::sin(x(2)));
  }
  out.heading_rad = x(2);
  return out;
}

double MobileManipulatorPlant::energy_J(const PlantState& x) const {
  const MobileManipulatorParams& p = params_;
  const Vec3 q_m = x.segment<3>(3);
  const Vec5 zeta = x.segment<5>(6);
  const double c2 = std::cos(q_m(1)), c23 = std::cos(q_m(1) + q_m(2));
  const double potential = p.g_mps2 * (p.m_2_kg * (p.l_1_m + p.r_2_m * c2) +
                                       p.m_3_kg * (p.l_1_m + p.l_2_m * c2 + p.r_3_m * c23));
  return 0.5 * zeta.dot(mass_matrix(q_m) * zeta) + potential;
}

Vec3 MobileManipulatorPlant::end_effector_world(const PlantState& x) const {
  const Vec3 p_e = arm_forward_kinematics(params_, x.segment<3>(3));
  const double c = std::cos(x(2)), s = std::sin(x(2));
  return Vec3(x(0) + c * p_e(0) - s * p_e(1), x(1) + s * p_e(0) + c * p_e(1), p_e(2));
}

Vec3 MobileManipulatorPlant::end_effector_world_velocity(const PlantState& x) const {
  const Vec3 q_m = x.segment<3>(3);
  const Vec3 p_e = arm_forward_kinematics(params_, q_m);
  const Vec3 v_e = arm_jacobian(params_, q_m) * x.segment<3>(8);  // robot frame
  const double c = std::cos(x(2)), s = std::sin(x(2)), w = x(7);
  // d/dt (p_C + R(phi) p_e) = v_l (c, s) + omega J R p_e + R v_e
  return Vec3(x(6) * c - w * (s * p_e(0) + c * p_e(1)) + c * v_e(0) - s * v_e(1),
              x(6) * s + w * (c * p_e(0) - s * p_e(1)) + s * v_e(0) + c * v_e(1), v_e(2));
}

// ---------------------------------------------------------------------------------------------
// Path and joint SMC

Vec3 end_effector_path(const EndEffectorPathParams& path, double t_s) {
  const double t = std::clamp(t_s, 0.0, path.duration_s);
  const double travelled = path.y_rate_mps * t;
  // seed 001 section 4 (printed in mm): y_e = -195 + 19.5 t, z_e = 130 - 120 sin(0.016 (y_e + 195))
  return Vec3(path.x_m, path.y_start_m + travelled,
              path.z_mid_m - path.z_amplitude_m * std::sin(path.z_wavenumber_radpm * travelled));
}

EndEffectorRates end_effector_path_rates(const EndEffectorPathParams& path, double t_s) {
  EndEffectorRates r;
  if (t_s < 0.0 || t_s >= path.duration_s) return r;           // at rest before and after the path
  const double w = path.z_wavenumber_radpm * path.y_rate_mps;  // rad/s
  r.v = Vec3(0.0, path.y_rate_mps, -path.z_amplitude_m * w * std::cos(w * t_s));
  r.a = Vec3(0.0, 0.0, path.z_amplitude_m * w * w * std::sin(w * t_s));
  return r;
}

Vec3 joint_smc_torque(const JointSmcGains& g, const MobileManipulatorParams& model, const Vec3& q_m,
                      const Vec3& q_m_dot, const JointReference& ref) {
  const Vec3 e = q_m - ref.q;                             // seed 001 eq. (43)
  const Vec3 r = ref.q_dot - g.lambda_m.cwiseProduct(e);  // eq. (44)
  const Vec3 r_dot = ref.q_ddot - g.lambda_m.cwiseProduct(q_m_dot - ref.q_dot);
  const Vec3 s = q_m_dot - r;  // eq. (45)
  Vec3 tau;
  for (int i = 0; i < 3; ++i) {
    // eq. (47)-(50), signed feed-forward (derivations section 9)
    tau(i) = -g.k_m1 * s(i) + g.K_mm(i) * r_dot(i) + g.K_cm(i) * r(i) + g.K_fm(i) -
             g.k_m2 * s(i) / (std::abs(s(i)) + g.eps_m) - g.k_m3 * sig_pow(s(i), g.gamma_m);
  }
  // Model-based gravity in place of the constant K_gm (derivations section 9: the paper's
  // K_gm3 = 4.91 N m is 19x the largest joint-3 gravity torque on the path).
  return tau + arm_gravity(model, q_m);
}

MobileManipulatorTracker::MobileManipulatorTracker(const char* type_name,
                                                   const MobileManipulatorSmcParams& params,
                                                   const MobileManipulatorParams& model)
    : type_name_(type_name),
      joint_(params.joint),
      path_(params.path),
      model_(model),
      ee_max_correction_m_(params.ee_max_correction_m),
      min_speed_mps_(params.outer_law == PlatformOuterLaw::kKanayama
                         ? params.kanayama.min_speed_mps
                         : params.platform.min_speed_mps),
      platform_(params.outer_law == PlatformOuterLaw::kKanayama
                    ? PlatformDualLoopTracker(type_name, PlatformOuterLaw::kKanayama,
                                              PlatformOuterSmcGains{}, params.kanayama.kanayama,
                                              params.kanayama.inner, params.kanayama.limits,
                                              model.r_m, model.d_m, min_speed_mps_)
                    : PlatformDualLoopTracker(type_name, PlatformOuterLaw::kSlidingMode,
                                              params.platform.outer, KanayamaGains{},
                                              params.platform.inner, params.platform.limits,
                                              model.r_m, model.d_m, min_speed_mps_)) {
  if (model_.end_effector_output) {
    // Setup check: the whole correction disc around home in reach (its rim, 64 points, and
    // home itself; the reachable set is a shell, so the rim and the centre bound the disc).
    const Vec3& home = model_.initial_ee_m;
    for (int k = 0; k <= 64; ++k) {
      const double a = 2.0 * kPi * k / 64.0;
      const double r = k == 64 ? 0.0 : ee_max_correction_m_;
      const Vec3 p = home + r * Vec3(std::cos(a), std::sin(a), 0.0);
      Vec3 q;
      if (!arm_inverse_kinematics(model_, p, q)) {
        throw std::invalid_argument(
            std::string(type_name) + ": with end_effector_output, the end effector must reach " +
            "every point within ee_max_correction_m = " + std::to_string(ee_max_correction_m_) +
            " m of initial_ee_m " + vec3_text(home) + " m; " + vec3_text(p) +
            " m is out of the arm's reach");
      }
    }
    return;
  }
  // Setup check: the whole path in reach (sampled every 10 ms and at its end).
  const int samples = static_cast<int>(std::ceil(path_.duration_s / 0.01));
  for (int k = 0; k <= samples; ++k) {
    const double t = std::min(k * 0.01, path_.duration_s);
    Vec3 q;
    if (!arm_inverse_kinematics(model_, end_effector_path(path_, t), q)) {
      throw std::invalid_argument(std::string(type_name) + ": the end-effector path point " +
                                  vec3_text(end_effector_path(path_, t)) + " m at t = " +
                                  std::to_string(t) + " s is out of the arm's reach");
    }
  }
}

namespace {

JointReference ik_reference(const MobileManipulatorParams& arm, const Vec3& p, const Vec3& p_dot,
                            const Vec3& p_ddot) {
  JointReference r;
  arm_inverse_kinematics(arm, p, r.q);  // in reach: the callers checked at construction
  const Eigen::PartialPivLU<Mat3> j(arm_jacobian(arm, r.q));
  r.q_dot = j.solve(p_dot);
  const double h = kJacobianStep;
  const Vec3 j_dot_q_dot =
      (arm_jacobian(arm, r.q + h * r.q_dot) - arm_jacobian(arm, r.q - h * r.q_dot)) * r.q_dot /
      (2.0 * h);
  r.q_ddot = j.solve(p_ddot - j_dot_q_dot);
  return r;
}

}  // namespace

JointReference MobileManipulatorTracker::joint_reference(double t_s) const {
  const EndEffectorRates rates = end_effector_path_rates(path_, t_s);
  return ik_reference(model_, end_effector_path(path_, t_s), rates.v, rates.a);
}

TrackingReference MobileManipulatorTracker::platform_reference(const TrackingReference& ref,
                                                               double heading_rad,
                                                               double heading_rate_radps) const {
  const double c = std::cos(heading_rad), s = std::sin(heading_rad);
  const Vec2 h = model_.initial_ee_m.head<2>();
  const Vec2 offset(c * h.x() - s * h.y(), s * h.x() + c * h.y());  // R(th_r) h_xy
  const Vec2 turn(-offset.y(), offset.x());                         // J R(th_r) h_xy
  TrackingReference p;
  p.p = ref.p - offset;
  p.v = ref.v - heading_rate_radps * turn;
  p.a = ref.a + heading_rate_radps * heading_rate_radps * offset;
  return p;
}

JointReference MobileManipulatorTracker::holding_joint_reference(
    const PlantState& x, const TrackingReference& ref) const {
  const double c = std::cos(x(2)), s = std::sin(x(2)), w = x(7);
  const Vec2 d = ref.p - Vec2(x(0), x(1));
  const Vec2 home = model_.initial_ee_m.head<2>();
  Vec2 target(c * d.x() + s * d.y(), -s * d.x() + c * d.y());  // R(phi)^T (p_r - p_C)
  const Vec2 v_rel = ref.v - x(6) * Vec2(c, s);
  Vec2 rate(c * v_rel.x() + s * v_rel.y() - (-w * target.y()),
            -s * v_rel.x() + c * v_rel.y() - w * target.x());  // R^T (v_r - v_C) - omega J w
  const Vec2 correction = target - home;
  if (correction.norm() > ee_max_correction_m_) {
    target = home + (ee_max_correction_m_ / correction.norm()) * correction;
    rate.setZero();
  }
  // The disc around home is in reach (checked at construction); zero target acceleration.
  return ik_reference(model_, Vec3(target.x(), target.y(), model_.initial_ee_m.z()),
                      Vec3(rate.x(), rate.y(), 0.0), Vec3::Zero());
}

PlantInput MobileManipulatorTracker::step(const TrackerInput& in,
                                          PlatformDualLoopState& state) const {
  const PlantState& x = *in.x;
  Vec2 tau_v;
  Vec3 tau_m;
  if (model_.end_effector_output) {
    const ReferencePose pose =
        reference_pose(in.reference, state.started ? state.heading_hold_rad : x(2), min_speed_mps_);
    TrackerInput platform_in = in;
    platform_in.reference =
        platform_reference(in.reference, pose.heading_rad, pose.heading_rate_radps);
    tau_v = platform_.wheel_torques(Vec3(x(0), x(1), x(2)), Vec2(x(6), x(7)), platform_in, state);
    tau_m = joint_smc_torque(joint_, model_, x.segment<3>(3), x.segment<3>(8),
                             holding_joint_reference(x, in.reference));
  } else {
    tau_v = platform_.wheel_torques(Vec3(x(0), x(1), x(2)), Vec2(x(6), x(7)), in, state);
    tau_m =
        joint_smc_torque(joint_, model_, x.segment<3>(3), x.segment<3>(8), joint_reference(in.t_s));
  }
  PlantInput u(5);
  u << tau_v(0), tau_v(1), tau_m(0), tau_m(1), tau_m(2);
  return u;
}

// ---------------------------------------------------------------------------------------------
// Catalogue

namespace {

constexpr double kBig = 1e300;
const Bounds kPositive{0.0, kBig, true};
const Bounds kNonNegative{0.0, kBig};

}  // namespace

void MobileManipulatorParams::fields(FieldVisitor& v) {
  v.number("m_p_kg", m_p_kg, kPositive, "platform body + link 1 mass (kg), seed 001 Table 1");
  v.number("m_w_kg", m_w_kg, kNonNegative, "mass of each driving wheel (kg), seed 001 Table 1");
  v.number("d_m", d_m, kPositive, "distance from C to each wheel (m), seed 001 Table 1");
  v.number("r_m", r_m, kPositive, "wheel radius (m), seed 001 Table 1");
  v.number("I_z_kgm2", I_z_kgm2, kNonNegative,
           "body inertia about the vertical through C (kg m^2); assumed (derivations section 4)");
  v.number("I_w_kgm2", I_w_kgm2, kNonNegative,
           "wheel spin inertia (kg m^2); assumed m_w r^2 / 2 (derivations section 4)");
  v.number("I_zw_kgm2", I_zw_kgm2, kNonNegative,
           "wheel inertia about its vertical diameter (kg m^2); assumed m_w r^2 / 4");
  v.number("m_2_kg", m_2_kg, kPositive, "link 2 mass (kg), seed 001 Table 1");
  v.number("m_3_kg", m_3_kg, kPositive, "link 3 mass (kg), seed 001 Table 1");
  v.number("l_1_m", l_1_m, kNonNegative, "link 1 (column) height above C (m), seed 001 Table 1");
  v.number("l_2_m", l_2_m, kPositive, "link 2 length (m), seed 001 Table 1");
  v.number("l_3_m", l_3_m, kPositive, "link 3 length (m), seed 001 Table 1");
  v.number("r_2_m", r_2_m, kNonNegative,
           "link 2 centre of mass from joint 2 (m); assumed l_2 / 2 (derivations section 9)");
  v.number("r_3_m", r_3_m, kNonNegative,
           "link 3 centre of mass from joint 3 (m); assumed l_3 / 2 (derivations section 9)");
  v.number("I_t2_kgm2", I_t2_kgm2, kNonNegative,
           "link 2 inertia across its axis about its CoM (kg m^2); assumed m_2 l_2^2 / 12");
  v.number("I_t3_kgm2", I_t3_kgm2, kNonNegative,
           "link 3 inertia across its axis about its CoM (kg m^2); assumed m_3 l_3^2 / 12");
  v.number("I_a2_kgm2", I_a2_kgm2, kNonNegative, "link 2 inertia about its own axis (kg m^2)");
  v.number("I_a3_kgm2", I_a3_kgm2, kNonNegative, "link 3 inertia about its own axis (kg m^2)");
  v.number("I_z0_kgm2", I_z0_kgm2, kPositive,
           "link 1 inertia about the joint-1 axis (kg m^2); assumed 1e-4 (> 0 keeps M_m regular)");
  v.number("g_mps2", g_mps2, kNonNegative, "gravity (m/s^2)");
  v.vec3("initial_ee_m", initial_ee_m, Bounds::any(),
         "initial end effector in the robot frame [forward, left, up] from C (m), the arm starts "
         "at rest there (elbow branch of (72)); default: section 4's path start for x_e = 0.25 m. "
         "With end_effector_output: the arm's home, where the end effector sits when the "
         "platform is on its reference");
  v.number("m_3_factor", m_3_factor, kPositive,
           "the simulated link 3's mass and inertias are this times m_3_kg, I_t3_kgm2, "
           "I_a3_kgm2, unknown to the trackers (model mismatch); seed 001 section 4.1: 4");
  v.flag("end_effector_output", end_effector_output,
         "the controlled point is the end effector's world (x, y), not C: the formation holds "
         "the end effectors and `initial` places them (not in the seed)");
}

void MobileManipulatorSmcParams::fields(FieldVisitor& v) {
  if (outer_law == PlatformOuterLaw::kKanayama) {
    kanayama.fields(v);
  } else {
    platform.finite_time = finite_time;
    platform.fields(v);
  }
  v.number("k_m1", joint.k_m1, kPositive,
           "joint linear gain of (47) (N m s/rad), times I3; seed 001 section 4: 0.2");
  v.number("k_m2", joint.k_m2, kNonNegative,
           "joint smoothed switching gain of (47) (N m), times I3; seed 001 section 4: 0.75");
  v.number("eps_m", joint.eps_m, kPositive,
           "boundary layer of s/(|s| + eps) in (47) (rad/s); seed 001 section 4: 0.1");
  v.vec3("lambda_m", joint.lambda_m, kPositive,
         "joint surface gain of (44) (1/s); printed diag(3.3, 1), read diag(3, 3, 1) "
         "(derivations section 9)");
  v.vec3("K_mm", joint.K_mm, kNonNegative,
         "assumed-model inertia feed-forward diag (kg m^2); seed 001 section 4: [0.5, 0.5, 0.5]");
  v.vec3("K_cm", joint.K_cm, kNonNegative,
         "assumed-model velocity feed-forward diag (N m s/rad); seed 001: [0, 0.063, 0.075]");
  v.vec3("K_fm", joint.K_fm, Bounds::any(),
         "constant joint torque feed-forward (N m); seed 001 prints [0.057, 0.56, 0.125], default "
         "0 (no joint friction simulated; derivations section 9). Gravity: model-based G_m");
  if (finite_time) {
    v.number("k_m3", joint.k_m3, kNonNegative,
             "joint finite-time gain of sig(s)^gamma in (47) (N m); seed 001 section 4: 0.9");
    v.number("gamma_m", joint.gamma_m, {0.0, 1.0, true},
             "exponent of the joint finite-time term, (0, 1]; seed 001 section 4: 0.5");
  }
  v.number("ee_max_correction_m", ee_max_correction_m, kNonNegative,
           "end_effector_output plants only: how far (m, robot frame x-y) the arm moves the end "
           "effector from its home initial_ee_m to make up the platform's tracking error");
  v.number("ee_x_m", path.x_m, Bounds::any(),
           "end-effector path x_e in the robot frame (m); printed 0.4 is out of reach, default "
           "0.25 (derivations section 9)");
  v.number("ee_y_start_m", path.y_start_m, Bounds::any(),
           "end-effector path y_e at t = 0 (m); seed 001 section 4: -0.195");
  v.number("ee_y_rate_mps", path.y_rate_mps, Bounds::any(),
           "end-effector path dy_e/dt (m/s); seed 001 section 4: 0.0195");
  v.number("ee_z_mid_m", path.z_mid_m, Bounds::any(),
           "end-effector path z_e offset above C (m); seed 001 section 4: 0.13");
  v.number("ee_z_amplitude_m", path.z_amplitude_m, Bounds::any(),
           "end-effector path z_e amplitude (m), z_e = mid - amplitude sin(k (y_e - y_start)); "
           "seed 001 section 4: 0.12");
  v.number("ee_z_wavenumber_radpm", path.z_wavenumber_radpm, Bounds::any(),
           "end-effector path wavenumber k (rad/m); seed 001 section 4: 16 (0.016 1/mm)");
  v.number("ee_duration_s", path.duration_s, kNonNegative,
           "end-effector path length in time (s), then held at its end; seed 001 section 4: 20 "
           "(the ee_* path keys: plants without end_effector_output only)");
}

void add_seed001_arm_kinds(Catalog& catalog) {
  catalog.plants.push_back(typed_plant_kind<MobileManipulatorParams>(
      "mobile_manipulator",
      "seed 001 mobile manipulator: platform (30)-(32) + 3-link arm (40), coupled both ways "
      "(derivations section 9), point C",
      [](const MobileManipulatorParams& p, const PlantContext&) {
        return std::make_unique<MobileManipulatorPlant>(p);
      }));
  // The trackers take the plant's parameters as their nominal model (r, d for B'_v^-1, the arm
  // for the IK and the gravity feed-forward); the platform's feed-forward K_mv, K_cv, K_dv and
  // the joints' K_mm, K_cm are their own assumed model.
  const auto kind = [](const char* name, const char* summary, bool finite_time,
                       PlatformOuterLaw outer_law) {
    TrackerKind k = typed_tracker_kind<MobileManipulatorSmcParams>(
        name, summary, {"mobile_manipulator"},
        [name](const MobileManipulatorSmcParams& p, const TrackerContext& ctx) {
          const auto& plant = ctx.plant_params.as<MobileManipulatorParams>();
          const MobileManipulatorSmcParams defaults;
          if (plant.end_effector_output) {
            const EndEffectorPathParams& a = p.path;
            const EndEffectorPathParams& b = defaults.path;
            if (a.x_m != b.x_m || a.y_start_m != b.y_start_m || a.y_rate_mps != b.y_rate_mps ||
                a.z_mid_m != b.z_mid_m || a.z_amplitude_m != b.z_amplitude_m ||
                a.z_wavenumber_radpm != b.z_wavenumber_radpm || a.duration_s != b.duration_s) {
              throw std::invalid_argument(
                  std::string(name) +
                  ": the ee_* path keys do not apply with the plant's end_effector_output (the "
                  "formation places the end effector; its height is initial_ee_m's)");
            }
          } else if (p.ee_max_correction_m != defaults.ee_max_correction_m) {
            throw std::invalid_argument(
                std::string(name) +
                ": ee_max_correction_m applies only with the plant's end_effector_output: true");
          }
          MobileManipulatorSmcParams q = p;
          if (!p.finite_time) {  // seed 001 Remark 3: the plain SMC drops the terms
            q.platform.outer.k_vo3 = Vec3::Zero();
            q.platform.inner.k_vi3 = Vec2::Zero();
            q.joint.k_m3 = 0.0;
          }
          return std::make_unique<MobileManipulatorTracker>(name, q, plant);
        });
    MobileManipulatorSmcParams defaults;
    defaults.finite_time = finite_time;
    defaults.outer_law = outer_law;
    defaults.platform.finite_time = finite_time;
    k.defaults = Params::of(defaults);
    return k;
  };
  catalog.trackers.push_back(
      kind("mm_pfsmc",
           "seed 001 mobile manipulator: platform dual-loop finite-time SMC (29) + (39), joint "
           "finite-time SMC (47)-(50) on IK (72) of section 4's end-effector path",
           true, PlatformOuterLaw::kSlidingMode));
  catalog.trackers.push_back(kind(
      "mm_smc", "seed 001 mobile manipulator: mm_pfsmc without the finite-time terms (Remark 3)",
      false, PlatformOuterLaw::kSlidingMode));
  catalog.trackers.push_back(
      kind("mm_kanayama_smc",
           "seed 001 mobile manipulator: platform as kanayama_smc ((22) + (39), removes lateral "
           "offsets), joints as mm_pfsmc",
           true, PlatformOuterLaw::kKanayama));
}

FORMATION_BUILTIN_KINDS(21, add_seed001_arm_kinds);

}  // namespace formation
