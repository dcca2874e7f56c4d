#include "core/seeds/seed001_platform.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"

namespace formation {
namespace {

Vec2 smooth_sign(const Vec2& s, double eps) {
  return Vec2(s(0) / (std::abs(s(0)) + eps), s(1) / (std::abs(s(1)) + eps));
}

Vec3 smooth_sign(const Vec3& s, double eps) {
  return Vec3(s(0) / (std::abs(s(0)) + eps), s(1) / (std::abs(s(1)) + eps),
              s(2) / (std::abs(s(2)) + eps));
}

Vec2 sig_pow_each(const Vec2& s, double gamma) {
  return Vec2(sig_pow(s(0), gamma), sig_pow(s(1), gamma));
}

Vec3 sig_pow_each(const Vec3& s, double gamma) {
  return Vec3(sig_pow(s(0), gamma), sig_pow(s(1), gamma), sig_pow(s(2), gamma));
}

}  // namespace

double PlatformDisturbance::at(double t_s) const {
  return offset + amplitude * std::sin(rate_radps * t_s + phase_rad);
}

double platform_mass_kg(const PlatformParams& p) {
  // seed 001 eq. (32), derivations section 4: m_v = m_p + 2 m_w + 2 I_w / r^2, plus the arm
  return p.m_p_kg + 2.0 * p.m_w_kg + 2.0 * p.I_w_kgm2 / (p.r_m * p.r_m) + p.m_arm_kg;
}

double platform_inertia_kgm2(const PlatformParams& p) {
  // seed 001 eq. (32), derivations section 4: I_v = I_z + 2 I_zw + 2 d^2 (m_w + I_w / r^2)
  return p.I_z_kgm2 + 2.0 * p.I_zw_kgm2 +
         2.0 * p.d_m * p.d_m * (p.m_w_kg + p.I_w_kgm2 / (p.r_m * p.r_m));
}

Mat2 platform_input_matrix(double r_m, double d_m) {
  Mat2 b;
  b << 1.0 / r_m, 1.0 / r_m, d_m / r_m, -d_m / r_m;  // seed 001 eq. (32): B'_v = J_v^T B_v
  return b;
}

Mat2 platform_input_matrix_inverse(double r_m, double d_m) {
  Mat2 b;
  b << 0.5 * r_m, 0.5 * r_m / d_m, 0.5 * r_m, -0.5 * r_m / d_m;
  return b;
}

// ---------------------------------------------------------------------------------------------
// Plant

std::vector<std::string> PlatformPlant::state_names() const {
  return {"x_m", "y_m", "phi_rad", "v_l_mps", "omega_radps"};
}

std::vector<std::string> PlatformPlant::input_names() const { return {"tau_r_Nm", "tau_l_Nm"}; }

PlantState PlatformPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(5);
  x(0) = pose.x;
  x(1) = pose.y;
  x(2) = pose.theta;
  return x;
}

Mat2 PlatformPlant::mass_matrix(double t_s) const {
  const PlatformParams& p = params_;
  Mat2 m = Mat2::Zero();
  m(0, 0) = platform_mass_kg(p);
  m(1, 1) = platform_inertia_kgm2(p);
  if (t_s >= p.payload_at_s) {
    const double a = p.payload_offset_m(0);
    const double b = p.payload_offset_m(1);
    m(0, 0) += p.payload_kg;
    m(0, 1) -= p.payload_kg * b;
    m(1, 0) -= p.payload_kg * b;
    m(1, 1) += p.payload_I_kgm2 + p.payload_kg * (a * a + b * b);
  }
  return m;
}

double PlatformPlant::kinetic_energy_J(double t_s, const PlantState& x) const {
  const Vec2 v(x(3), x(4));
  return 0.5 * v.dot(mass_matrix(t_s) * v);
}

PlantState PlatformPlant::derivative(double t_s, const PlantState& x, const PlantInput& u) const {
  const PlatformParams& p = params_;
  const double phi = x(2);
  const double v_l = x(3);
  const double omega = x(4);
  // Payload at body offset (a, b): velocity-product terms m_e a omega [-omega, v_l] (the b terms
  // cancel); zero when the payload sits at C or is absent.
  Vec2 bias = Vec2::Zero();
  if (t_s >= p.payload_at_s) {
    const double ma = p.payload_kg * p.payload_offset_m(0);
    bias = Vec2(-ma * omega * omega, ma * omega * v_l);
  }
  const Vec2 disturbance(p.force_N.at(t_s), p.torque_Nm.at(t_s));  // F'_dv
  // seed 001 eq. (32): M'_v v' + C'_v v + F'_dv = B'_v tau_v, C'_v = 0 (derivations section 4)
  const Vec2 rhs = platform_input_matrix(p.r_m, p.d_m) * Vec2(u(0), u(1)) - bias - disturbance;
  const Vec2 v_dot = mass_matrix(t_s).inverse() * rhs;
  PlantState dx = PlantState::Zero(5);
  // seed 001 eq. (15): q_v' = J_v(phi) v
  dx << v_l * std::cos(phi), v_l * std::sin(phi), omega, v_dot(0), v_dot(1);
  return dx;
}

PlantOutput PlatformPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = x(3) * Vec2(std::cos(x(2)), std::sin(x(2)));
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Control laws

double sig_pow(double z, double gamma) {
  const double m = std::pow(std::abs(z), gamma);
  return z > 0.0 ? m : (z < 0.0 ? -m : 0.0);
}

Vec2 outer_smc_command(const PlatformOuterSmcGains& g, double phi_rad, const Vec3& q_ve,
                       const Vec3& s_vo, const Vec3& q_vc_dot) {
  // seed 001 eq. (29); J_v^+ = [[c, s, 0], [0, 0, 1]] (derivations section 4)
  const Vec3 w = q_vc_dot - g.k_voe.cwiseProduct(q_ve) - g.k_vo1.cwiseProduct(s_vo) -
                 g.k_vo2.cwiseProduct(smooth_sign(s_vo, g.eps_vo)) -
                 g.k_vo3.cwiseProduct(sig_pow_each(s_vo, g.gamma_vo));
  return Vec2(std::cos(phi_rad) * w(0) + std::sin(phi_rad) * w(1), w(2));
}

Vec3 kanayama_error(const Vec3& q, const Vec3& q_r) {
  // seed 001 eq. (20)
  const double c = std::cos(q(2));
  const double s = std::sin(q(2));
  const double dx = q(0) - q_r(0);
  const double dy = q(1) - q_r(1);
  return Vec3(c * dx + s * dy, -s * dx + c * dy, wrap_angle(q(2) - q_r(2)));
}

Vec2 kanayama_command(const KanayamaGains& g, const Vec3& e, double v_lr_mps,
                      double omega_r_radps) {
  // seed 001 eq. (22) (with (21)'s third row corrected to e3' = omega - omega_r, derivations
  // section 4, the signs below make V' <= 0)
  return Vec2(-g.k_v1 * e(0) + v_lr_mps * std::cos(e(2)),
              omega_r_radps - g.k_v2 * v_lr_mps * e(1) - g.k_v3 * v_lr_mps * std::sin(e(2)));
}

double kanayama_lyapunov(const KanayamaGains& g, const Vec3& e) {
  return 0.5 * (e(0) * e(0) + e(1) * e(1)) + (1.0 - std::cos(e(2))) / g.k_v2;
}

Vec2 inner_smc_force(const PlatformInnerSmcGains& g, const Vec2& s_vi, const Vec2& r_vi,
                     const Vec2& r_vi_dot) {
  // seed 001 eq. (39), feed-forward signed K_mv r' + K_cv r + K_dv (derivations section 4; the
  // text's norms would break the proof (59)-(60))
  return -g.k_vi1.cwiseProduct(s_vi) + g.K_mv.cwiseProduct(r_vi_dot) + g.K_cv.cwiseProduct(r_vi) +
         g.K_dv - g.k_vi2.cwiseProduct(smooth_sign(s_vi, g.eps_vi)) -
         g.k_vi3.cwiseProduct(sig_pow_each(s_vi, g.gamma_vi));
}

PlatformInnerSmc::PlatformInnerSmc(const PlatformInnerSmcGains& gains, double r_m, double d_m)
    : gains_(gains), b_inv_(platform_input_matrix_inverse(r_m, d_m)) {}

Vec2 PlatformInnerSmc::step(const Vec2& v, const Vec2& v_vc, double dt_s,
                            PlatformInnerSmcState& s) const {
  if (s.has_prev && dt_s > 0.0) {
    const Vec2 backward = (v_vc - s.v_vc_prev) / dt_s;
    // Discrete first-order low-pass; rate_filter_s = 0 gives the plain backward difference.
    s.v_vc_rate += (dt_s / (gains_.rate_filter_s + dt_s)) * (backward - s.v_vc_rate);
  }
  const Vec2 v_vc_dot = s.v_vc_rate;
  const Vec2 e_vi = v - v_vc;                                            // eq. (35)
  const Vec2 r_vi = v_vc - gains_.lambda_vi.cwiseProduct(s.e_integral);  // eq. (36)
  const Vec2 r_vi_dot = v_vc_dot - gains_.lambda_vi.cwiseProduct(e_vi);
  const Vec2 s_vi = v - r_vi;  // eq. (37)
  const Vec2 tau = b_inv_ * inner_smc_force(gains_, s_vi, r_vi, r_vi_dot);
  s.e_integral += dt_s * e_vi;
  s.v_vc_prev = v_vc;
  s.has_prev = true;
  return tau;
}

PlatformDualLoopTracker::PlatformDualLoopTracker(const char* type_name, PlatformOuterLaw law,
                                                 const PlatformOuterSmcGains& outer,
                                                 const KanayamaGains& kanayama,
                                                 const PlatformInnerSmcGains& inner,
                                                 const PlatformVelocityLimits& limits, double r_m,
                                                 double d_m, double min_speed_mps)
    : type_name_(type_name),
      law_(law),
      outer_(outer),
      kanayama_(kanayama),
      limits_(limits),
      min_speed_mps_(min_speed_mps),
      inner_(inner, r_m, d_m) {}

PlantInput PlatformDualLoopTracker::step(const TrackerInput& in, PlatformDualLoopState& s) const {
  const PlantState& x = *in.x;
  return make_plant_input(wheel_torques(Vec3(x(0), x(1), x(2)), Vec2(x(3), x(4)), in, s));
}

Vec2 PlatformDualLoopTracker::wheel_torques(const Vec3& q, const Vec2& v, const TrackerInput& in,
                                            PlatformDualLoopState& s) const {
  if (!s.started) {
    s.heading_hold_rad = q(2);
    s.started = true;
  }
  // Command posture q_vc = (p, heading of v) and q_vc' = (v_x, v_y, heading rate).
  const ReferencePose ref = reference_pose(in.reference, s.heading_hold_rad, min_speed_mps_);
  s.heading_hold_rad = ref.heading_rad;
  const Vec3 q_c(ref.p.x(), ref.p.y(), ref.heading_rad);

  Vec2 command;
  if (law_ == PlatformOuterLaw::kSlidingMode) {
    Vec3 q_ve = q - q_c;  // seed 001 eq. (24)
    q_ve(2) = wrap_angle(q_ve(2));
    const Vec3 s_vo = q_ve + outer_.k_voe.cwiseProduct(s.q_integral);  // eq. (25)
    const Vec3 q_c_dot(in.reference.v.x(), in.reference.v.y(), ref.heading_rate_radps);
    command = outer_smc_command(outer_, q(2), q_ve, s_vo, q_c_dot);
    s.q_integral += in.dt_s * q_ve;
  } else {
    command =
        kanayama_command(kanayama_, kanayama_error(q, q_c), ref.speed_mps, ref.heading_rate_radps);
  }
  // Derivations section 4: with the paper's k_vo2 the unsaturated command reaches 8.9 m/s.
  const Vec2 v_vc(std::clamp(command(0), -limits_.v_max_mps, limits_.v_max_mps),
                  std::clamp(command(1), -limits_.omega_max_radps, limits_.omega_max_radps));
  return inner_.step(v, v_vc, in.dt_s, s.inner);
}

// ---------------------------------------------------------------------------------------------
// Trajectory

LineArcTrajectory::LineArcTrajectory(const LineArcParams& params) : params_(params) {
  const LineArcParams& p = params;
  const bool ok = p.start_m.allFinite() && std::isfinite(p.heading_rad) &&
                  std::isfinite(p.speed_mps) && p.speed_mps >= 0.0 && std::isfinite(p.ramp_s) &&
                  p.ramp_s >= 0.0 && std::isfinite(p.line_m) && p.line_m >= 0.0 &&
                  std::isfinite(p.radius_m) && p.radius_m > 0.0 && std::isfinite(p.turn_rad);
  if (!ok) {
    throw std::invalid_argument(
        "LineArcTrajectory: need finite values, speed_mps >= 0, ramp_s >= 0, line_m >= 0, "
        "radius_m > 0; got speed_mps = " +
        std::to_string(p.speed_mps) + ", ramp_s = " + std::to_string(p.ramp_s) +
        ", line_m = " + std::to_string(p.line_m) + ", radius_m = " + std::to_string(p.radius_m) +
        ", turn_rad = " + std::to_string(p.turn_rad));
  }
}

TrajectorySample LineArcTrajectory::sample(double t_s) const {
  const LineArcParams& p = params_;
  const double speed = p.speed_mps;
  const double t = std::max(t_s, 0.0);
  // Arc length sigma(t) and its derivatives.
  double sigma, sigma_d, sigma_dd = 0.0, sigma_ddd = 0.0;
  if (t < p.ramp_s) {
    const double u = t / p.ramp_s;
    sigma = speed * p.ramp_s * (u * u * u - 0.5 * u * u * u * u);
    sigma_d = speed * (3.0 * u * u - 2.0 * u * u * u);
    sigma_dd = speed / p.ramp_s * (6.0 * u - 6.0 * u * u);
    sigma_ddd = speed / (p.ramp_s * p.ramp_s) * (6.0 - 12.0 * u);
  } else {
    sigma = speed * (0.5 * p.ramp_s + (t - p.ramp_s));
    sigma_d = speed;
  }

  const auto tangent = [](double psi) { return Vec2(std::cos(psi), std::sin(psi)); };
  const auto normal = [](double psi) { return Vec2(-std::sin(psi), std::cos(psi)); };
  const double arc_m = p.radius_m * std::abs(p.turn_rad);
  const double kappa =
      p.turn_rad > 0.0 ? 1.0 / p.radius_m : (p.turn_rad < 0.0 ? -1.0 / p.radius_m : 0.0);
  const Vec2 p1 = p.start_m + p.line_m * tangent(p.heading_rad);

  Vec2 pos;
  double psi = p.heading_rad;
  double k = 0.0;  // curvature of the current segment (1/m)
  if (sigma <= p.line_m || kappa == 0.0) {
    pos = p.start_m + sigma * tangent(psi);
  } else {
    const Vec2 centre = p1 + normal(p.heading_rad) / kappa;
    if (sigma <= p.line_m + arc_m) {
      psi = p.heading_rad + kappa * (sigma - p.line_m);
      pos = centre - normal(psi) / kappa;
      k = kappa;
    } else {
      psi = p.heading_rad + p.turn_rad;
      pos = centre - normal(psi) / kappa + (sigma - p.line_m - arc_m) * tangent(psi);
    }
  }
  const Vec2 t_hat = tangent(psi);
  const Vec2 n_hat = normal(psi);
  TrajectorySample s;
  s.p = pos;
  s.v = sigma_d * t_hat;
  s.a = sigma_dd * t_hat + k * sigma_d * sigma_d * n_hat;
  s.j = sigma_ddd * t_hat + 3.0 * k * sigma_d * sigma_dd * n_hat -
        k * k * sigma_d * sigma_d * sigma_d * t_hat;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Catalogue

namespace {

constexpr double kBig = 1e300;
const Bounds kPositive{0.0, kBig, true};
const Bounds kNonNegative{0.0, kBig};

void disturbance_field(FieldVisitor& v, const char* key, PlatformDisturbance& d,
                       const std::string& help) {
  double* const parts[] = {&d.offset, &d.amplitude, &d.rate_radps, &d.phase_rad};
  v.numbers(key, parts, Bounds::any(), help);
}

/// The inner SMC's keys, shared by the three trackers (the finite-time ones last).
void inner_smc_fields(FieldVisitor& v, PlatformInnerSmcGains& g, PlatformVelocityLimits& lim,
                      double& min_speed_mps, bool finite_time) {
  v.vec2("k_vi1", g.k_vi1, kPositive,
         "linear gain of (39), [v, omega] (N s/m, N m s/rad); seed 001 section 4");
  v.vec2("k_vi2", g.k_vi2, kNonNegative,
         "smoothed switching gain of (39), [v, omega] (N, N m); seed 001 section 4");
  v.vec2("lambda_vi", g.lambda_vi, kPositive,
         "integral gain of (36), [v, omega] (1/s); seed 001 section 4");
  v.number("eps_vi", g.eps_vi, kPositive,
           "boundary layer of s/(|s| + eps) in (39); seed 001 section 4");
  v.vec2("K_mv", g.K_mv, kNonNegative,
         "assumed-model inertia feed-forward diag (kg, kg m^2), seed 001 section 4; signed K_mv r' "
         "(derivations section 4)");
  v.vec2("K_cv", g.K_cv, kNonNegative,
         "assumed-model velocity feed-forward diag (N s/m, N m s/rad); seed 001 section 4");
  v.vec2("K_dv", g.K_dv, Bounds::any(),
         "assumed-model constant disturbance feed-forward (N, N m); seed 001 section 4");
  v.number("v_max_mps", lim.v_max_mps, kPositive,
           "saturation of the virtual command v_vc (m/s); not in seed 001 (derivations section 4: "
           "saturate)");
  v.number("omega_max_radps", lim.omega_max_radps, kPositive,
           "saturation of the virtual command omega_vc (rad/s); not in seed 001");
  v.number("min_speed_mps", min_speed_mps, kPositive,
           "below this reference speed the reference heading is held (m/s)");
  v.number("rate_filter_s", g.rate_filter_s, kNonNegative,
           "time constant of a first-order low-pass on the backward difference v_vc' (s); 0: plain "
           "backward difference (derivations section 4 allows either)");
  if (finite_time) {
    v.vec2("k_vi3", g.k_vi3, kNonNegative,
           "finite-time gain of sig(s)^gamma in (39), [v, omega]; seed 001 section 4");
    v.number("gamma_vi", g.gamma_vi, {0.0, 1.0, true},
             "exponent of the finite-time term of (39), (0, 1]; seed 001 section 4: 0.5");
  }
}

}  // namespace

void PlatformParams::fields(FieldVisitor& v) {
  v.number("m_p_kg", m_p_kg, kPositive, "platform body mass (kg), seed 001 Table 1");
  v.number("m_w_kg", m_w_kg, kNonNegative, "mass of each driving wheel (kg), seed 001 Table 1");
  v.number("d_m", d_m, kPositive, "distance from C to each wheel (m), seed 001 Table 1");
  v.number("r_m", r_m, kPositive, "wheel radius (m), seed 001 Table 1");
  v.number("I_z_kgm2", I_z_kgm2, kNonNegative,
           "body inertia about the vertical through C (kg m^2); not in seed 001, derivations "
           "section 4 assumption");
  v.number("I_w_kgm2", I_w_kgm2, kNonNegative,
           "wheel spin inertia (kg m^2); assumed m_w r^2 / 2 (derivations section 4)");
  v.number("I_zw_kgm2", I_zw_kgm2, kNonNegative,
           "wheel inertia about its vertical diameter (kg m^2); assumed m_w r^2 / 4 (derivations "
           "section 4)");
  v.number("m_arm_kg", m_arm_kg, kNonNegative,
           "arm mass carried rigidly at C (kg); m_2 + m_3 of seed 001 Table 1 (derivations section "
           "4)");
  v.number("payload_kg", payload_kg, kNonNegative,
           "extra mass added from payload_at_s (kg), unknown to the tracker; 1.5 = link 3 at 4x "
           "its 0.5 kg (seed 001 section 4.1)");
  v.number("payload_at_s", payload_at_s, kNonNegative, "time the payload is added (s)");
  v.vec2("payload_offset_m", payload_offset_m, {-10.0, 10.0},
         "payload position from C in the body frame [forward, left] (m)");
  v.number("payload_I_kgm2", payload_I_kgm2, kNonNegative,
           "payload inertia about its own vertical axis (kg m^2)");
  disturbance_field(v, "disturbance_force_N", force_N,
                    "F'_dv(1) = offset + amplitude sin(rate t + phase): [offset N, amplitude N, "
                    "rate rad/s, phase rad], opposes the forward force (seed 001 eq. (32)); "
                    "derivations check: [0.1, 0.05, 1, 0]");
  disturbance_field(v, "disturbance_torque_Nm", torque_Nm,
                    "F'_dv(2) the same for the yaw torque: [offset N m, amplitude N m, rate "
                    "rad/s, phase rad]; derivations check: [0, 0.005, 0.5, 1.5708]");
}

void PlatformSmcParams::fields(FieldVisitor& v) {
  v.vec3("k_voe", outer.k_voe, kPositive,
         "integral gain of the outer surface (25), [x, y, phi] (1/s); seed 001 section 4");
  v.vec3("k_vo1", outer.k_vo1, kPositive,
         "linear reaching gain of (29), [x, y, phi] (1/s); seed 001 section 4");
  v.vec3("k_vo2", outer.k_vo2, kNonNegative,
         "smoothed switching gain of (29), [x, y, phi] (m/s, m/s, rad/s); seed 001 section 4");
  v.number("eps_vo", outer.eps_vo, kPositive,
           "boundary layer of s/(|s| + eps) in (29); seed 001 section 4");
  if (finite_time) {
    v.vec3("k_vo3", outer.k_vo3, kNonNegative,
           "finite-time gain of sig(s)^gamma in (29), [x, y, phi]; seed 001 section 4");
    v.number("gamma_vo", outer.gamma_vo, {0.0, 1.0, true},
             "exponent of the finite-time term of (29), (0, 1]; seed 001 section 4: 0.5");
  }
  inner_smc_fields(v, inner, limits, min_speed_mps, finite_time);
}

void PlatformKanayamaSmcParams::fields(FieldVisitor& v) {
  v.number("k_v1", kanayama.k_v1, kPositive,
           "longitudinal gain of (22) (1/s); not in seed 001 (chosen: 2)");
  v.number("k_v2", kanayama.k_v2, kPositive,
           "lateral gain of (22) (1/m^2); not in seed 001 (chosen: 25, critical damping at 0.1 "
           "m/s)");
  v.number("k_v3", kanayama.k_v3, kPositive,
           "heading gain of (22) (1/m); not in seed 001 (chosen: 10)");
  inner_smc_fields(v, inner, limits, min_speed_mps, true);
}

void LineArcParams::fields(FieldVisitor& v) {
  v.vec2("start_m", start_m, Bounds::any(), "start point (m)");
  v.number("heading_rad", heading_rad, Bounds::any(), "direction of the first line (rad)");
  v.number("speed_mps", speed_mps, kNonNegative, "cruise speed (m/s)");
  v.number("ramp_s", ramp_s, kNonNegative, "smooth start from rest over this time (s); 0: none");
  v.number("line_m", line_m, kNonNegative, "length of the first straight segment (m)");
  v.number("radius_m", radius_m, kPositive, "radius of the arc (m)");
  v.number("turn_rad", turn_rad, Bounds::any(),
           "turn angle of the arc (rad, > 0 left); then straight on");
}

void add_seed001_kinds(Catalog& catalog) {
  catalog.plants.push_back(typed_plant_kind<PlatformParams>(
      "platform",
      "seed 001 eq. (30)-(32): mobile platform of the mobile manipulator, point C, "
      "payload and F'_dv",
      [](const PlatformParams& p, const PlantContext&) {
        return std::make_unique<PlatformPlant>(p);
      }));

  // Tracker factories read only the nominal r_m, d_m of the plant (B'_v^-1 of eq. (39)); the
  // assumed model K_mv, K_cv, K_dv is the tracker's own.
  // The paper's comparison: the same dual loop with (pfsmc) and without (smc) the finite-time
  // terms.
  const auto sliding_mode_kind = [](const char* name, const char* summary, bool finite_time) {
    TrackerKind k = typed_tracker_kind<PlatformSmcParams>(
        name, summary, {"platform"}, [name](const PlatformSmcParams& p, const TrackerContext& ctx) {
          const auto& plant = ctx.plant_params.as<PlatformParams>();
          PlatformOuterSmcGains outer = p.outer;
          PlatformInnerSmcGains inner = p.inner;
          if (!p.finite_time) {
            outer.k_vo3 = Vec3::Zero();  // seed 001 Remark 3: the plain SMC drops the term
            inner.k_vi3 = Vec2::Zero();
          }
          return std::make_unique<PlatformDualLoopTracker>(name, PlatformOuterLaw::kSlidingMode,
                                                           outer, KanayamaGains{}, inner, p.limits,
                                                           plant.r_m, plant.d_m, p.min_speed_mps);
        });
    PlatformSmcParams defaults;
    defaults.finite_time = finite_time;
    k.defaults = Params::of(defaults);
    return k;
  };
  catalog.trackers.push_back(sliding_mode_kind(
      "pfsmc",
      "seed 001 eq. (25)-(29) + (35)-(39): dual closed-loop finite-time SMC (outer kinematic, "
      "inner dynamic)",
      true));
  catalog.trackers.push_back(sliding_mode_kind(
      "smc",
      "seed 001 eq. (29) + (39) without the finite-time terms (Remark 3): dual closed-loop SMC",
      false));
  catalog.trackers.push_back(typed_tracker_kind<PlatformKanayamaSmcParams>(
      "kanayama_smc",
      "seed 001 eq. (22) Kanayama backstepping (outer) + (35)-(39) finite-time SMC (inner)",
      {"platform"}, [](const PlatformKanayamaSmcParams& p, const TrackerContext& ctx) {
        const auto& plant = ctx.plant_params.as<PlatformParams>();
        return std::make_unique<PlatformDualLoopTracker>(
            "kanayama_smc", PlatformOuterLaw::kKanayama, PlatformOuterSmcGains{}, p.kanayama,
            p.inner, p.limits, plant.r_m, plant.d_m, p.min_speed_mps);
      }));

  catalog.trajectories.push_back(typed_trajectory_kind<LineArcParams>(
      "line_arc",
      "seed 001 Fig. 5: linear then rotary command (line, arc, line) with a smooth start",
      [](const LineArcParams& p) { return std::make_unique<LineArcTrajectory>(p); }));
}

FORMATION_BUILTIN_KINDS(20, add_seed001_kinds);

}  // namespace formation
