#include "core/seeds/seed003_roller_racer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"

namespace formation {

// ---------------------------------------------------------------------------------------------
// Plant

RollerRacerTerms roller_racer_terms(const RollerRacerParams& p, double phi_rad, double w1_mps,
                                    double w2_radps) {
  // seed 003 eq. (53), (53a), (54); closed forms of derivations section 10, with
  // k = I2 / l2^2, u2 = forward speed of P2, n2 = -l2 psi'.
  const double s = std::sin(phi_rad);
  const double c = std::cos(phi_rad);
  const double l1 = p.l1_m;
  const double l2 = p.l2_m;
  const double m2 = p.m2_kg;
  const double k = p.I2_kgm2 / (l2 * l2);
  RollerRacerTerms t;
  const double m11 = p.m1_kg + m2 * c * c + k * s * s;
  const double m12 = l1 * s * c * (m2 - k);
  const double m22 = p.I1_kgm2 + m2 * l1 * l1 * s * s + k * l1 * l1 * c * c;
  t.M << m11, m12, m12, m22;
  t.E = Vec2(s / l2, -(1.0 + l1 * c / l2));
  t.phi_rate_radps = t.E.dot(Vec2(w1_mps, w2_radps));
  const double u2 = w1_mps * c + l1 * w2_radps * s;
  const double n2 = l1 * w2_radps * c - w1_mps * s;
  // C w = phi' [m2 cos(phi) n2 + k sin(phi) u2, l1 (m2 sin(phi) n2 - k cos(phi) u2)]
  t.a = t.phi_rate_radps * Vec2(m2 * c * n2 + k * s * u2, l1 * (m2 * s * n2 - k * c * u2)) +
        Vec2(p.d1_kgps * w1_mps, p.d2_kgm2ps * w2_radps);
  // (54) corrected: m11 (not m11 + d1) and E2 = e2 - 1 (derivations section 10).
  const double den = m12 * m12 - m11 * m22;  // -det M < 0
  t.f2 = (m11 * t.a(1) - m12 * t.a(0)) / den;
  t.b2 = (t.E(0) * m12 - t.E(1) * m11) / den;
  return t;
}

RollerRacerPlant::RollerRacerPlant(const RollerRacerParams& params) : params_(params) {
  if (!(std::abs(params.l2_m) >= 1e-6)) {
    throw std::invalid_argument(
        "roller_racer needs |l2_m| >= 1e-6 m (the second axle off the joint); got l2_m = " +
        std::to_string(params.l2_m));
  }
}

std::vector<std::string> RollerRacerPlant::state_names() const {
  return {"x_m", "y_m", "theta_rad", "phi_rad", "w1_mps", "w2_radps"};
}

std::vector<std::string> RollerRacerPlant::input_names() const { return {"tau_Nm"}; }

PlantState RollerRacerPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(6);
  x << pose.x, pose.y, pose.theta, params_.initial_phi_rad, params_.initial_speed_mps, 0.0;
  return x;
}

PlantState RollerRacerPlant::derivative(double /*t_s*/, const PlantState& x,
                                        const PlantInput& u) const {
  // seed 003 eq. (53), (53a)
  const double theta = x(2);
  const double w1 = x(4);
  const RollerRacerTerms t = roller_racer_terms(params_, x(3), w1, x(5));
  // M w' = E tau - a, M symmetric positive definite (m1, I1 > 0): solved in closed form.
  const Vec2 rhs = t.E * u(0) - t.a;
  const double det = t.M(0, 0) * t.M(1, 1) - t.M(0, 1) * t.M(0, 1);
  const Vec2 w_rate((t.M(1, 1) * rhs(0) - t.M(0, 1) * rhs(1)) / det,
                    (t.M(0, 0) * rhs(1) - t.M(0, 1) * rhs(0)) / det);
  PlantState dx(6);
  dx << w1 * std::cos(theta), w1 * std::sin(theta), x(5), t.phi_rate_radps, w_rate(0), w_rate(1);
  return dx;
}

PlantOutput RollerRacerPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  const Vec2 e(std::cos(x(2)), std::sin(x(2)));
  out.position = Vec2(x(0), x(1));
  out.velocity = x(4) * e;  // (51): w1 is the forward speed of P1, w3 = 0 its side speed
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Partial feedback linearisation

HeadingProgramme heading_programme(const RollerRacerPflParams& p, double t_s) {
  // seed 003 section 6.2: theta_d = 0.2 (t - t1) from t1 on.
  HeadingProgramme h;
  h.theta_rad = p.theta_d0_rad;
  if (t_s >= p.t1_s) {
    h.theta_rad += p.rate_radps * (t_s - p.t1_s);
    h.rate_radps = p.rate_radps;
  }
  return h;
}

double RollerRacerPflTracker::commanded_w2_rate(double t_s, const PlantState& x) const {
  const HeadingProgramme h = heading_programme(gains_, t_s);
  const double s = gains_.sigma_1ps;
  return h.acceleration_radps2 + 2.0 * s * (h.rate_radps - x(5)) +
         s * s * wrap_angle(h.theta_rad - x(2));
}

PlantInput RollerRacerPflTracker::compute(const TrackerInput& in, ControllerState&) const {
  // derivations section 10: tau = (u - f2) / b2, with |b2| bounded below by b2_min.
  const PlantState& x = *in.x;
  const RollerRacerTerms t = roller_racer_terms(model_, x(3), x(4), x(5));
  const double b2_min = gains_.b2_min_1pkgm2;
  const double b2 = std::abs(t.b2) >= b2_min ? t.b2 : (t.b2 < 0.0 ? -b2_min : b2_min);
  PlantInput tau(1);
  tau << (commanded_w2_rate(in.t_s, x) - t.f2) / b2;
  return tau;
}

// ---------------------------------------------------------------------------------------------
// Catalogue

void add_seed003_roller_racer_kinds(Catalog& catalog) {
  // The racer is a second-order system (its point's acceleration is what the joint moves), so
  // it runs double-integrator consensus, like the seeds' other robots it may share a formation
  // with; its tracker ignores the consensus command.
  catalog.plants.push_back(typed_plant_kind<RollerRacerParams>(
      "roller_racer",
      "seed 003 eq. (51)-(53a): roller-racer, two platforms and a joint torque, in "
      "quasi-velocities (forward speed, heading rate)",
      [](const RollerRacerParams& p, const PlantContext&) {
        return std::make_unique<RollerRacerPlant>(p);
      },
      ConsensusOrder::kDouble));
  TrackerKind pfl = typed_tracker_kind<RollerRacerPflParams>(
      "roller_racer_pfl",
      "seed 003 section 6.2, eq. (54) corrected: partial feedback linearisation on w2 and "
      "computed torque on the heading programme theta_d = rate (t - t1); ignores consensus",
      {"roller_racer"}, [](const RollerRacerPflParams& g, const TrackerContext& ctx) {
        return std::make_unique<RollerRacerPflTracker>(g, ctx.plant_params.as<RollerRacerParams>());
      });
  pfl.follows_reference = false;
  catalog.trackers.push_back(std::move(pfl));
}

FORMATION_BUILTIN_KINDS(41, add_seed003_roller_racer_kinds);

}  // namespace formation
