#pragma once
/// Seed 001 (dual closed-loop sliding mode control of a three-wheeled mobile manipulator): the
/// mobile platform's reduced dynamics (30)-(32), the outer kinematic SMC (29), the Kanayama
/// backstepping law (22) and the inner dynamic SMC (35)-(39). Implemented from
/// ../shared/derivations/README.md, section 4 (corrected (21), signed feed-forward in (39),
/// saturated virtual velocity command).

#include <Eigen/Core>
#include <memory>

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/trajectory.hpp"

namespace formation {

/// value(t) = offset + amplitude sin(rate t + phase): one channel of the disturbance F'_dv.
struct PlatformDisturbance {
  double offset = 0.0;
  double amplitude = 0.0;
  double rate_radps = 0.0;
  double phase_rad = 0.0;
  double at(double t_s) const;
};

/// Physical parameters of the platform. Table 1 of seed 001 gives m_p, m_w, d, r; the inertias
/// are not in the seed (derivations section 4 assumptions). The arm is carried rigidly at C
/// (m_arm = m_2 + m_3, derivations section 4); its motion coupling is part of F'_dv.
/// The payload (mass at a body-frame offset from C, from payload_at_s on) and the disturbance are
/// model mismatch: the simulated plant applies them, the trackers do not know them.
struct PlatformParams {
  double m_p_kg = 5.0;                           // body, Table 1
  double m_w_kg = 0.58;                          // each driving wheel, Table 1
  double d_m = 0.145;                            // C to each wheel (half track), Table 1
  double r_m = 0.075;                            // wheel radius, Table 1
  double I_z_kgm2 = 0.2;                         // body about the vertical through C (assumed)
  double I_w_kgm2 = 0.5 * 0.58 * 0.075 * 0.075;  // wheel spin, m_w r^2 / 2 (assumed)
  double I_zw_kgm2 =
      0.25 * 0.58 * 0.075 * 0.075;  // wheel about its diameter, m_w r^2 / 4 (assumed)
  double m_arm_kg = 1.0;            // arm links carried at C (derivations section 4: m_2 + m_3)
  double payload_kg = 0.0;
  double payload_at_s = 0.0;
  Vec2 payload_offset_m = Vec2::Zero();  // body frame [forward, left] from C
  double payload_I_kgm2 = 0.0;           // payload about its own vertical axis
  PlatformDisturbance force_N;           // F'_dv(1), opposes the longitudinal force
  PlatformDisturbance torque_Nm;         // F'_dv(2), opposes the yaw torque
  void fields(FieldVisitor& v);          // seed001_platform.cpp
};

/// m_v = m_p + 2 m_w + 2 I_w / r^2 (+ m_arm) and I_v = I_z + 2 I_zw + 2 d^2 (m_w + I_w / r^2)
/// (derivations section 4, eq. (32)); without payload. Table 1 + assumptions: 7.740 kg
/// (6.740 without the arm) and 0.2382 kg m^2.
double platform_mass_kg(const PlatformParams& p);
double platform_inertia_kgm2(const PlatformParams& p);

/// B'_v = (1/r) [[1, 1], [d, -d]] maps [tau_r, tau_l] (N m) to [force (N), yaw torque (N m)];
/// its inverse (r/2) [[1, 1/d], [1, -1/d]] is the B_v^-1 of eq. (39).
Mat2 platform_input_matrix(double r_m, double d_m);
Mat2 platform_input_matrix_inverse(double r_m, double d_m);

/// Seed 001 eq. (32), M'_v v' + C'_v v + F'_dv = B'_v tau_v, with C'_v = 0 and M'_v = diag(m_v,
/// I_v) (derivations section 4). With a payload m_e at body offset (a, b) from C (t >=
/// payload_at_s), the rigid-body terms of the shifted mass are added (Boltzmann-Hamel on the
/// same quasi-velocities):
///   [[m_v + m_e, -m_e b], [-m_e b, I_v + I_e + m_e (a^2 + b^2)]] v' + m_e a omega [-omega, v_l]
///     + F'_dv = B'_v tau_v.
/// State [x, y, phi, v_l, omega] (m, m, rad, m/s, rad/s), input [tau_r, tau_l] (N m).
/// Output point: C, the platform's centre of mass on the wheel axis.
class PlatformPlant final : public Plant {
 public:
  explicit PlatformPlant(const PlatformParams& params) : params_(params) {}
  const PlatformParams& params() const { return params_; }
  const char* model_name() const override { return "platform"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;
  /// Mass matrix in [v_l, omega] at time t (payload included once t >= payload_at_s).
  Mat2 mass_matrix(double t_s) const;
  /// Kinetic energy 1/2 v^T M(t) v (J) of the state's velocities.
  double kinetic_energy_J(double t_s, const PlantState& x) const;

 private:
  PlatformParams params_;
};

// ---------------------------------------------------------------------------------------------
// Controllers

/// Outer kinematic SMC gains, eq. (25)-(29); components [x, y, phi]. Default: seed 001 section 4.
struct PlatformOuterSmcGains {
  Vec3 k_voe = Vec3(0.5, 0.5, 0.5);    // 1/s
  Vec3 k_vo1 = Vec3(2.0, 2.0, 2.0);    // 1/s
  Vec3 k_vo2 = Vec3(10.0, 10.0, 5.0);  // m/s, m/s, rad/s
  Vec3 k_vo3 = Vec3(4.0, 4.0, 4.0);    // finite-time term; zero for the plain SMC
  double eps_vo = 0.1;                 // m or rad
  double gamma_vo = 0.5;
};

/// Kanayama backstepping gains, eq. (22). The seed gives none: chosen so that at v_lr = 0.1 m/s
/// the linearised lateral/heading loop is critically damped (s^2 + k3 v s + k2 v^2: 0.5 rad/s).
struct KanayamaGains {
  double k_v1 = 2.0;   // 1/s
  double k_v2 = 25.0;  // 1/m^2
  double k_v3 = 10.0;  // 1/m
};

/// Inner dynamic SMC gains and the assumed-model feed-forward, eq. (35)-(39); components
/// [v_l, omega]. Default: seed 001 section 4.
struct PlatformInnerSmcGains {
  Vec2 k_vi1 = Vec2(1.0, 1.0);      // N s/m, N m s/rad
  Vec2 k_vi2 = Vec2(2.5, 2.5);      // N, N m
  Vec2 k_vi3 = Vec2(2.0, 2.0);      // finite-time term; zero for the plain SMC
  Vec2 lambda_vi = Vec2(0.5, 0.5);  // 1/s
  double eps_vi = 0.1;              // m/s or rad/s
  double gamma_vi = 0.5;
  Vec2 K_mv = Vec2(8.16, 0.33);  // kg, kg m^2 (diagonal)
  Vec2 K_cv = Vec2(1.0, 0.0);    // N s/m, N m s/rad (diagonal)
  Vec2 K_dv = Vec2(0.15, 0.01);  // N, N m
  double rate_filter_s = 0.0;  // first-order low-pass on the backward difference v_vc' (s); 0: none
};

/// Bounds of the virtual velocity command v_vc (derivations section 4: saturate v_vc).
struct PlatformVelocityLimits {
  double v_max_mps = 1.0;
  double omega_max_radps = 3.0;
};

/// The parameters of the smc / pfsmc trackers: outer SMC (29) and inner SMC (39) gains. The
/// finite-time terms' keys (k_vo3, gamma_vo, k_vi3, gamma_vi) exist for pfsmc only; smc runs
/// with k_vo3 = k_vi3 = 0 (seed 001 Remark 3).
struct PlatformSmcParams {
  bool finite_time = true;  // which kind: not a key
  PlatformOuterSmcGains outer;
  PlatformInnerSmcGains inner;
  PlatformVelocityLimits limits;
  double min_speed_mps = 1e-3;
  void fields(FieldVisitor& v);  // seed001_platform.cpp
};

/// The parameters of kanayama_smc: Kanayama's law (22) outside, the finite-time SMC (39) inside.
struct PlatformKanayamaSmcParams {
  KanayamaGains kanayama;
  PlatformInnerSmcGains inner;
  PlatformVelocityLimits limits;
  double min_speed_mps = 1e-3;
  void fields(FieldVisitor& v);  // seed001_platform.cpp
};

/// sig(z)^g = |z|^g sign(z), element-wise.
double sig_pow(double z, double gamma);

/// Seed 001 eq. (29), unsaturated: v_vc = J_v^+ (q_vc' - k_voe q_ve - k_vo1 s_vo
///   - k_vo2 s_vo / (|s_vo| + eps_vo) - k_vo3 sig(s_vo)^gamma_vo), J_v^+ = [[c, s, 0], [0, 0, 1]],
/// with q_ve = q_v - q_vc (heading wrapped) and s_vo = q_ve + k_voe int q_ve (eq. (25)).
Vec2 outer_smc_command(const PlatformOuterSmcGains& g, double phi_rad, const Vec3& q_ve,
                       const Vec3& s_vo, const Vec3& q_vc_dot);

/// Seed 001 eq. (20), (22): errors in the robot frame (actual minus reference),
/// [e1, e2] = R(phi)^T [x - x_r, y - y_r], e3 = phi - phi_r (wrapped), and
/// v_c = [-k1 e1 + v_lr cos e3, omega_r - k2 v_lr e2 - k3 v_lr sin e3].
Vec3 kanayama_error(const Vec3& q, const Vec3& q_r);
Vec2 kanayama_command(const KanayamaGains& g, const Vec3& e, double v_lr_mps, double omega_r_radps);
/// V = (e1^2 + e2^2)/2 + (1 - cos e3)/k2; under (21) with v = v_c,
/// V' = -k1 e1^2 - (k3/k2) v_lr sin^2 e3 (derivations section 4).
double kanayama_lyapunov(const KanayamaGains& g, const Vec3& e);

/// Seed 001 eq. (39) with the signed feed-forward (derivations section 4):
/// B'_v tau = -k_vi1 s + K_mv r' + K_cv r + K_dv - k_vi2 s/(|s| + eps_vi) - k_vi3 sig(s)^gamma_vi.
/// Returns the generalised force [N, N m]; multiply by B'_v^-1 for [tau_r, tau_l].
Vec2 inner_smc_force(const PlatformInnerSmcGains& g, const Vec2& s_vi, const Vec2& r_vi,
                     const Vec2& r_vi_dot);

/// The inner loop's state: int e_vi and the previous v_vc (for v_vc' by backward difference,
/// optionally low-passed with time constant rate_filter_s; zero on the first step).
struct PlatformInnerSmcState {
  Vec2 e_integral = Vec2::Zero();
  Vec2 v_vc_prev = Vec2::Zero();
  Vec2 v_vc_rate = Vec2::Zero();  // filtered v_vc'
  bool has_prev = false;
  void fields(StateVisitor& v) {
    v.vector("inner_e_integral", e_integral);
    v.vector("inner_v_vc_prev", v_vc_prev);
    v.vector("inner_v_vc_rate", v_vc_rate);
    v.flag("inner_has_prev", has_prev);
  }
};

/// The inner loop (35)-(39).
class PlatformInnerSmc {
 public:
  PlatformInnerSmc(const PlatformInnerSmcGains& gains, double r_m, double d_m);
  /// Wheel torques [tau_r, tau_l] (N m) driving v = [v_l, omega] to v_vc; advances `state`.
  Vec2 step(const Vec2& v, const Vec2& v_vc, double dt_s, PlatformInnerSmcState& state) const;

 private:
  PlatformInnerSmcGains gains_;
  Mat2 b_inv_;
};

/// Which outer (kinematic) law produces v_vc.
enum class PlatformOuterLaw { kSlidingMode, kKanayama };

/// The dual loop's state: the outer integral, the held reference heading and the inner loop's
/// (whose inner_v_vc_prev is the last virtual command v_vc, after saturation).
struct PlatformDualLoopState {
  Vec3 q_integral = Vec3::Zero();  // int q_ve dt, eq. (25)
  double heading_hold_rad = 0.0;
  bool started = false;
  PlatformInnerSmcState inner;
  void fields(StateVisitor& v) {
    v.vector("q_integral", q_integral);
    v.scalar("heading_hold_rad", heading_hold_rad);
    v.flag("started", started);
    inner.fields(v);
  }
};

/// Dual closed-loop tracker: the outer law makes v_vc from the posture error against
/// q_vc = (reference point, heading of the reference velocity), q_vc' = (v_x, v_y, heading
/// rate); v_vc is clamped to PlatformVelocityLimits; the inner SMC turns it into wheel torques.
/// type "pfsmc": (29) + (39) with the finite-time terms; "smc": the same with k_vo3 = k_vi3 = 0
/// (seed 001 Remark 3); "kanayama_smc": (22) + (39). Below min_speed_mps the reference heading is
/// held (initially: the robot's heading).
class PlatformDualLoopTracker final : public StatefulTracker<PlatformDualLoopState> {
 public:
  PlatformDualLoopTracker(const char* type_name, PlatformOuterLaw law,
                          const PlatformOuterSmcGains& outer, const KanayamaGains& kanayama,
                          const PlatformInnerSmcGains& inner, const PlatformVelocityLimits& limits,
                          double r_m, double d_m, double min_speed_mps);
  const char* type_name() const override { return type_name_; }
  bool follows_reference() const override { return true; }
  PlantInput step(const TrackerInput& in, PlatformDualLoopState& state) const override;
  /// The dual loop on posture q = [x, y, phi] and velocities v = [v_l, omega] (the state layout
  /// of another plant, e.g. the mobile manipulator's); step() is this on the platform's state.
  /// Returns [tau_r, tau_l] (N m) and advances `state`.
  Vec2 wheel_torques(const Vec3& q, const Vec2& v, const TrackerInput& in,
                     PlatformDualLoopState& state) const;

 private:
  const char* type_name_;
  PlatformOuterLaw law_;
  PlatformOuterSmcGains outer_;
  KanayamaGains kanayama_;
  PlatformVelocityLimits limits_;
  double min_speed_mps_;
  PlatformInnerSmc inner_;
};

// ---------------------------------------------------------------------------------------------
// Trajectory

/// The "linear and rotary" command of seed 001 Fig. 5/7/10 (no numbers in the text): a straight
/// segment of length line_m from start_m along heading_rad, then an arc of radius_m turning by
/// turn_rad (> 0 left), then straight on. Speed: smooth start 0 -> speed_mps over ramp_s
/// (3u^2 - 2u^3 in u = t/ramp_s; ramp_s = 0: constant speed), then constant. Acceleration jumps
/// at the segment joints (centripetal v^2/R); jerk there is impulsive and not reported.
struct LineArcParams {
  Vec2 start_m = Vec2::Zero();
  double heading_rad = 0.0;
  double speed_mps = 0.1;
  double ramp_s = 2.0;
  double line_m = 1.0;
  double radius_m = 0.5;
  double turn_rad = 3.14159265358979323846;
  void fields(FieldVisitor& v);  // seed001_platform.cpp
};

class LineArcTrajectory final : public Trajectory {
 public:
  explicit LineArcTrajectory(const LineArcParams& params);  // throws on bad values
  TrajectorySample sample(double t_s) const override;

 private:
  LineArcParams params_;
};

}  // namespace formation
