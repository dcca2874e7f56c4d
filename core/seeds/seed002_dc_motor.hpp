#pragma once
/// Seed 002 (Naveed et al., "Adaptive trajectory control of wheeled mobile robot"): the WMR
/// driven by DC motors (eq. 4-11), the saturated kinematic law (39) of Martins et al. (2008),
/// direct MRAC (13)-(37) and LQI (40)-(46). Implemented from ../shared/derivations/README.md,
/// section 5.

#include <vector>

#include "core/catalog.hpp"
#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"

namespace formation::seed002 {

/// Physical parameters, seed 002 section V (and Table I). P_o is the axle midpoint, the point
/// the state describes; the platform centre of mass P_c lies d_m BEHIND P_o (x_c = x - d c),
/// the convention under which the text's M(q), F(q, q') of (5) follow from Lagrange
/// (derivations section 5); a negative d_m puts P_c ahead. The controlled point h is a_m
/// ahead of P_o.
struct DcMotorWmrParams {
  double r_m = 0.15;         // wheel radius
  double b_m = 0.75;         // half track (2b between the wheels)
  double d_m = 0.3;          // P_c behind P_o
  double m_c_kg = 36.0;      // platform without wheels
  double m_w_kg = 1.0;       // each wheel + motor rotor
  double I_c_kgm2 = 15.625;  // platform about the vertical through P_c (text: "15,625")
  double I_m_kgm2 = 0.0025;  // each wheel + rotor about a wheel diameter
  double K1_NmpV = 7.2;      // tau = K1 u_c - K2 W v, eq. (7)
  double K2_Nms = 2.59;
  double a_m = 0.3;           // h ahead of P_o (assumed: the seed gives no value)
  double perturbation = 0.0;  // simulated Mbar, Fbar = (1 + perturbation) x nominal
  void fields(FieldVisitor& v) {
    v.number("r_m", r_m, {0.0, 10.0, true}, "wheel radius (m), seed 002 section V");
    v.number("b_m", b_m, {0.0, 10.0, true},
             "half track, 2b between the wheels (m), seed 002 section V");
    v.number(
        "d_m", d_m, {-10.0, 10.0},
        "distance of the centre of mass P_c BEHIND the axle midpoint P_o (m; negative: ahead), "
        "seed 002 section V, sign from derivations section 5");
    v.number("m_c_kg", m_c_kg, {0.0, 1e5, true},
             "platform mass without wheels (kg), seed 002 section V");
    v.number("m_w_kg", m_w_kg, {0.0, 1e4},
             "each wheel + motor rotor mass (kg), seed 002 section V");
    v.number("I_c_kgm2", I_c_kgm2, {0.0, 1e5, true},
             "platform inertia about the vertical through P_c (kg m^2), seed 002 section V");
    v.number("I_m_kgm2", I_m_kgm2, {0.0, 1e4},
             "each wheel + rotor inertia about a wheel diameter (kg m^2), seed 002 section V");
    v.number("K1_NmpV", K1_NmpV, {0.0, 1e5, true},
             "motor gain K1 = N K_t/R_a of tau = K1 u_c - K2 W v (N m/V), seed 002 eq. (7)");
    v.number("K2_Nms", K2_Nms, {0.0, 1e5},
             "back-emf gain K2 = N^2 K_t K_e/R_a (N m s/rad), seed 002 eq. (7), section V");
    v.number("a_m", a_m, {0.0, 10.0, true},
             "controlled point h ahead of P_o (m), seed 002 eq. (39); assumed: the seed has none");
    v.number("perturbation", perturbation, {-0.9, 10.0},
             "model mismatch: simulated Mbar and Fbar = (1 + perturbation) x nominal (all masses, "
             "inertias and K2); seed 002 section V uses 0.3; trackers do not see it");
  }
};
/// The nominal model a tracker may know: every field except the perturbation (set to 0).
DcMotorWmrParams nominal(DcMotorWmrParams p);

/// Nominal matrices of the velocity form (9)-(10), v = [v_b, w_b]:
/// Mbar v' + Fbar v = K1 Bbar u_c.
Mat2 mass_matrix(const DcMotorWmrParams& p);                         // Mbar = diag(m, I)
Mat2 damping_matrix(const DcMotorWmrParams& p, double omega_radps);  // Fbar(w_b)
Mat2 input_matrix(const DcMotorWmrParams& p);                        // K1 Bbar

/// Eq. (4)-(11) in velocity form. State [x, y, th, v_b, w_b] of P_o (m, m, rad, m/s, rad/s),
/// input u_c = [u_R, u_L] (V). Output: position and velocity of h = P_o + a [c, s], heading th.
/// The simulated Mbar and Fbar (all masses and inertias, the Coriolis term m_c d w and the
/// back-emf term K2 Bbar W) are (1 + perturbation) times the nominal; K1, r, b are exact.
class DcMotorWmrPlant final : public Plant {
 public:
  explicit DcMotorWmrPlant(const DcMotorWmrParams& params) : params_(params) {}
  const DcMotorWmrParams& params() const { return params_; }
  const char* model_name() const override { return "dc_motor_wmr"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  DcMotorWmrParams params_;
};

/// Gains of the kinematic law (39): m (1/s) and saturation levels n (m/s), per axis x, y.
struct KinematicGains {
  Vec2 m_1ps = Vec2(10.0, 10.0);
  Vec2 n_mps = Vec2(4.0, 4.0);
  void fields(FieldVisitor& v) {
    v.vec2("m_1ps", m_1ps, {0.0, 1e6, true},
           "kinematic gains m_x, m_y of the saturated law (1/s), seed 002 eq. (39), section V: 10");
    v.vec2("n_mps", n_mps, {0.0, 1e6, true},
           "saturation levels n_x, n_y of eq. (39) (m/s), seed 002 section V: 4");
  }
};

/// [v_d, w_d] and its time derivative.
struct VelocityCommand {
  Vec2 velocity = Vec2::Zero();  // [m/s, rad/s]
  Vec2 rate = Vec2::Zero();      // [m/s^2, rad/s^2]
};

/// Seed 002 eq. (39) (Martins et al. 2008): [v_d, w_d] = [[c, s], [-s/a, c/a]] u,
/// u = p_r' + n tanh(m (p_r - h)/n), so with v = v_d, h' = u. The rate is the exact derivative
/// along the plant's current velocity and the reference acceleration (no backward difference).
VelocityCommand kinematic_law(const KinematicGains& gains, double a_m, const PlantState& x,
                              const TrackingReference& ref);

/// MRAC design quantities of (25)-(27): e' = A_r e + C_e x + D_e u_ref for the plant seen by
/// u_b', x' = -M_u^-1 F_u x + M_u^-1 u_b'.
struct MracErrorMatrices {
  Mat2 c_e;
  Mat2 d_e;
};
MracErrorMatrices mrac_error_matrices(const Mat2& m_u, const Mat2& f_u, const Mat2& k,
                                      const Mat2& theta, const Mat2& theta_r);
/// Ideal gains making C_e = D_e = 0: Theta* = F_u + K - M_u K, Theta_r* = M_u - I.
struct MracGains {
  Mat2 theta = Mat2::Zero();    // 1/s
  Mat2 theta_r = Mat2::Zero();  // dimensionless
};
MracGains mrac_ideal_gains(const Mat2& m_u, const Mat2& f_u, const Mat2& k);

struct MracParams {
  KinematicGains kinematic;
  Vec2 k_ref_1ps = Vec2(1000.0, 1000.0);  // K = -A_r of the reference model (18)
  double gain_theta = 100.0;              // a of (30)
  double gain_theta_r = 100.0;            // b of (30)
  void fields(FieldVisitor& v) {
    kinematic.fields(v);
    v.vec2("k_ref_1ps", k_ref_1ps, {0.0, 1e9, true},
           "reference model x_d' = -K x_d + u_ref, K = diag (1/s), seed 002 eq. (18), section V: "
           "1000; the discrete loop needs K dt_s < 2 (K dt_s = 1 is deadbeat)");
    v.number("gain_theta", gain_theta, {0.0, 1e9},
             "adaptation gain a of Theta' = a P e v^T, seed 002 eq. (30), section V: 100");
    v.number("gain_theta_r", gain_theta_r, {0.0, 1e9},
             "adaptation gain b of Theta_r' = b P e u_ref^T, seed 002 eq. (30), section V: 100");
  }
};

/// Kinematic law (39) + direct MRAC (18)-(30) on the velocity loop + u_c = (K1 Bbar)^-1 u_b with
/// u_b = M_k u_b' + F_k v (derivations section 5: the implementable form of (16)). Q = I, so
/// P = diag(1/(2 K_i)). Discrete form, one step per compute(): the reference model is advanced
/// by forward Euler, x_d += dt (-K x_d + u_ref), which is what the nominal loop does under a
/// zero-order hold (up to the plant's damping within a step), so e stays near 0 on the nominal
/// plant; stable for K dt < 2 (K dt = 1 deadbeat). Theta, Theta_r advance by Euler steps of (30).
/// x_d starts at the first measured velocity, Theta = Theta_r = 0.
/// Anti-windup (with actuator limits, robots.plant.input_max): while the voltages it asks for
/// exceed a limit, Theta and Theta_r are held (the plant does not follow u_c then, and the
/// error it leaves is not a parameter error); the reference model runs on.
/// State: the adaptive gains Theta, Theta_r (start at 0) and the reference model's x_d.
struct MracState {
  MracGains gains;
  Vec2 x_d = Vec2::Zero();  // reference-model velocity [m/s, rad/s]
  bool started = false;     // x_d set from the first measured velocity
  void fields(StateVisitor& v) {
    v.matrix("theta", gains.theta);
    v.matrix("theta_r", gains.theta_r);
    v.vector("x_d", x_d);
    v.flag("started", started);
  }
};

class MracTracker final : public StatefulTracker<MracState> {
 public:
  /// input_max: the motors' voltage limits (empty: none), for the anti-windup.
  MracTracker(const DcMotorWmrParams& nominal, const MracParams& params, PlantInput input_max = {});
  const char* type_name() const override { return "mrac"; }
  bool follows_reference() const override { return true; }
  PlantInput step(const TrackerInput& in, MracState& state) const override;

 private:
  DcMotorWmrParams model_;
  MracParams params_;
  PlantInput input_max_;
};

struct LqiParams {
  KinematicGains kinematic;
  Vec2 k_x_1ps = Vec2(9.0, 9.0);     // K_x of (44)/(46), per channel [v, w]
  Vec2 k_r_1ps2 = Vec2(40.0, 40.0);  // K_r
  void fields(FieldVisitor& v) {
    kinematic.fields(v);
    v.vec2("k_x_1ps", k_x_1ps, {0.0, 1e9},
           "LQI state gain K_x per channel [v, w] (1/s), seed 002 eq. (44)-(46), section V: 9");
    v.vec2(
        "k_r_1ps2", k_r_1ps2, {0.0, 1e9},
        "LQI integral gain K_r per channel [v, w] (1/s^2), seed 002 eq. (44)-(46), section V: 40");
  }
};

/// Kinematic law (39) + LQI (46) on the feedback-linearised velocity loop:
/// u = K_r int (v_d - v) - K_x v, u_b = M_k u + F_k v, u_c = (K1 Bbar)^-1 u_b. The integral is
/// advanced by one Euler step per compute(), after the input is formed. Anti-windup (with
/// actuator limits): on a step whose voltages exceed a limit the integral is first reset to the
/// value that gives the saturated voltages (conditioning), so a saturated start or corner does
/// not wind it up. Precondition for that: k_r_1ps2 > 0.
/// State: the integral int (v_d - v) dt [m, rad].
struct LqiState {
  Vec2 integral = Vec2::Zero();
  void fields(StateVisitor& v) { v.vector("integral", integral); }
};

class LqiTracker final : public StatefulTracker<LqiState> {
 public:
  LqiTracker(const DcMotorWmrParams& nominal, const LqiParams& params, PlantInput input_max = {});
  const char* type_name() const override { return "lqi"; }
  bool follows_reference() const override { return true; }
  PlantInput step(const TrackerInput& in, LqiState& state) const override;

 private:
  DcMotorWmrParams model_;
  LqiParams params_;
  PlantInput input_max_;
};

/// u_c = (K1 Bbar)^-1 (M_k accel + F_k v): the nominal motor voltages that give v' = accel.
PlantInput motor_voltages(const DcMotorWmrParams& nominal, const Vec2& accel, const Vec2& v);

}  // namespace formation::seed002
