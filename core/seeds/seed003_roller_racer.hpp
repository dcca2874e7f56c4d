#pragma once
/// Seed 003 (control-oriented dynamic modelling of wheeled mobile systems, section 6.2): the
/// roller-racer in quasi-velocities, eq. (51)-(54), and the partial feedback linearising
/// controller on w2 with computed torque on the heading. The seed gives only the quasi-velocities
/// and the form of the model; the kinetic energy, the closed forms of M, C, E, the corrected
/// (54) and the controller are derived and checked in ../shared/derivations/README.md,
/// section 10 (script s003_roller_racer.py), which this file implements.

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"

namespace formation {

/// Physical parameters of the roller-racer (derivations section 10, geometry): P1 = (x, y) is
/// the midpoint of the first axle, the joint J = P1 + l1 e(theta), the second axle midpoint
/// P2 = J + l2 e(psi), psi = theta + phi. l2 is signed: l2 < 0 puts the second axle behind the
/// joint (trailing), the geometry for which the controller below is stable with w1 > 0.
/// Platform i has mass m_i and yaw inertia I_i about P_i. The seed gives no numbers: the
/// defaults are the derivations' assumptions. The plant starts with forward speed
/// initial_speed_mps and joint angle initial_phi_rad (0, 0: at rest, straight), because the
/// controller only steers: it cannot bring the racer up to speed from rest.
struct RollerRacerParams {
  double m1_kg = 2.0;
  double I1_kgm2 = 0.05;
  double m2_kg = 0.5;
  double I2_kgm2 = 0.005;
  double l1_m = 0.3;
  double l2_m = -0.1;
  double d1_kgps = 0.0;
  double d2_kgm2ps = 0.0;
  double initial_speed_mps = 0.0;
  double initial_phi_rad = 0.0;
  void fields(FieldVisitor& v) {
    v.number("m1_kg", m1_kg, {0.0, 1e6, true},
             "mass of platform 1, centre on its axle P1 (kg), eq. (53); not in seed 003: "
             "assumed 2 kg (derivations section 10)");
    v.number("I1_kgm2", I1_kgm2, {0.0, 1e6, true},
             "yaw inertia of platform 1 about P1 (kg m^2); assumed 0.05");
    v.number("m2_kg", m2_kg, {0.0, 1e6},
             "mass of platform 2, centre on its axle P2 (kg); assumed 0.5");
    v.number("I2_kgm2", I2_kgm2, {0.0, 1e6},
             "yaw inertia of platform 2 about P2 (kg m^2); assumed 0.005");
    v.number("l1_m", l1_m, {0.0, 100.0},
             "distance from P1 forward to the joint (m), eq. (52); assumed 0.3");
    v.number("l2_m", l2_m, {-100.0, 100.0},
             "signed distance from the joint to P2 along platform 2 (m), eq. (52), at least 1e-6 "
             "m from 0; < 0: trailing second axle (stable zero dynamics for w1 > 0); assumed "
             "-0.1");
    v.number("d1_kgps", d1_kgps, {0.0, 1e6},
             "viscous resistance on w1 (N s/m), D of eq. (53); the seed gives none: 0");
    v.number("d2_kgm2ps", d2_kgm2ps, {0.0, 1e6},
             "viscous resistance on w2 (N m s/rad), D of eq. (53); 0");
    v.number("initial_speed_mps", initial_speed_mps, {-1e3, 1e3},
             "forward speed w1 of P1 at t = 0 (m/s); derivations' run: 1");
    v.number("initial_phi_rad", initial_phi_rad, {-kPi, kPi},
             "joint angle phi = psi - theta at t = 0 (rad); derivations' run: 0.05");
  }
};

/// The terms of seed 003 eq. (53), (53a), (54) at one joint angle and quasi-velocity
/// w = (w1, w2) (derivations section 10): M(phi) w' + C(phi, phi') w + D w = E(phi) tau.
struct RollerRacerTerms {
  Mat2 M = Mat2::Identity();    // M(phi) (kg, kg m, kg m^2), symmetric positive definite
  Vec2 a = Vec2::Zero();        // C w + D w (N, N m)
  Vec2 E = Vec2::Zero();        // E(phi) = d phi'/d w = [sin(phi)/l2, -(1 + l1 cos(phi)/l2)]
  double phi_rate_radps = 0.0;  // phi' = w1 e1 + w2 (e2 - 1), eq. (53a)
  double f2 = 0.0;              // w2' = f2 + b2 tau, eq. (54) corrected (rad/s^2)
  double b2 = 0.0;              // (rad/s^2 per N m = 1/(kg m^2)); 0 is singular for the law
};
RollerRacerTerms roller_racer_terms(const RollerRacerParams& p, double phi_rad, double w1_mps,
                                    double w2_radps);

/// Seed 003 eq. (53), (53a): x' = w1 cos theta, y' = w1 sin theta, theta' = w2,
/// phi' = w1 e1 + w2 (e2 - 1), M(phi) w' = E(phi) tau - C w - D w. State
/// [x, y, theta, phi, w1, w2] (m, m, rad, rad, m/s, rad/s): the quasi-velocity form has no
/// constraint to drift from. Input [tau] (N m), the joint torque (input_dim 1). Output: P1,
/// its velocity w1 e(theta) and the heading theta of platform 1. Throws
/// std::invalid_argument for |l2| < 1e-6 m (no second axle behind or ahead of the joint).
class RollerRacerPlant final : public Plant {
 public:
  explicit RollerRacerPlant(const RollerRacerParams& params);
  const RollerRacerParams& params() const { return params_; }
  const char* model_name() const override { return "roller_racer"; }
  int state_dim() const override { return 6; }
  int input_dim() const override { return 1; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  /// P1 at (pose.x, pose.y), theta = pose.theta, phi = initial_phi_rad, w1 =
  /// initial_speed_mps, w2 = 0.
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  RollerRacerParams params_;
};

/// Gains and heading programme of seed 003 section 6.2 (derivations section 10):
/// theta_d = theta_d0 for t < t1, theta_d0 + rate (t - t1) from t1 on (the seed:
/// theta_d = 0.2 (t - t1)). The seed gives no gain or t1: sigma = 2 1/s and t1 = 5 s are the
/// derivations'. b2_min bounds the gain the law divides by (see RollerRacerPflTracker).
struct RollerRacerPflParams {
  double sigma_1ps = 2.0;
  double t1_s = 5.0;
  double rate_radps = 0.2;
  double theta_d0_rad = 0.0;
  double b2_min_1pkgm2 = 1.0;
  void fields(FieldVisitor& v) {
    v.number("sigma_1ps", sigma_1ps, {0.0, 1e4, true},
             "heading convergence rate sigma (1/s): double pole at -sigma; derivations: 2");
    v.number("t1_s", t1_s, {0.0, 1e7},
             "time the manoeuvre theta_d = rate (t - t1) starts (s), seed 003 section 6.2; "
             "derivations: 5");
    v.number("rate_radps", rate_radps, {-1e3, 1e3},
             "heading rate of the manoeuvre theta_d' (rad/s); seed 003: 0.2");
    v.number("theta_d0_rad", theta_d0_rad, {-1e3, 1e3},
             "heading held before t1 (rad); seed 003: 0");
    v.number("b2_min_1pkgm2", b2_min_1pkgm2, {0.0, 1e6, true},
             "smallest magnitude of b2 the law divides by (1/(kg m^2) = rad/s^2 per N m); b2 = "
             "21 at phi = 0 with the default racer");
  }
};

/// The heading programme at one time: theta_d, theta_d', theta_d'' (0: the step of theta_d'
/// at t1 is not fed forward).
struct HeadingProgramme {
  double theta_rad = 0.0;
  double rate_radps = 0.0;
  double acceleration_radps2 = 0.0;
};
HeadingProgramme heading_programme(const RollerRacerPflParams& p, double t_s);

/// Seed 003 section 6.2, eq. (54) corrected (derivations section 10): partial feedback
/// linearisation on w2 plus computed torque on the heading,
/// tau = (u - f2) / b2, u = theta_d'' + 2 sigma (theta_d' - w2) + sigma^2 wrap(theta_d - theta),
/// so that w2' = u and the heading error obeys e'' + 2 sigma e' + sigma^2 e = 0. w1 and phi are
/// the zero dynamics: stable for w1 l2 < 0 (with D = 0 the racer then settles on a circle of
/// radius w1 / rate with tau -> 0; with D > 0 its speed and radius decay), unstable for
/// w1 l2 > 0 (the joint folds).
///
/// b2 = 0 (E2 m11 = E1 m12: the torque does not move w2) is a singularity of the law. Where
/// |b2| < b2_min the tracker divides by b2_min with the sign of b2 (+ at 0): the torque stays
/// finite, |tau| <= |u - f2| / b2_min, and w2' = u no longer holds on those steps.
///
/// The tracker follows its own heading programme, a function of time: it ignores the
/// consensus command and the formation's reference (follows_reference false), and has no
/// state. Its robot shares its measured P1 and velocity with its neighbours.
class RollerRacerPflTracker final : public Tracker {
 public:
  RollerRacerPflTracker(const RollerRacerPflParams& gains, const RollerRacerParams& model)
      : gains_(gains), model_(model) {}
  const char* type_name() const override { return "roller_racer_pfl"; }
  bool follows_reference() const override { return false; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;
  /// u of the law (the w2' it asks for) at this time and state (rad/s^2).
  double commanded_w2_rate(double t_s, const PlantState& x) const;

 private:
  RollerRacerPflParams gains_;
  RollerRacerParams model_;
};

}  // namespace formation
