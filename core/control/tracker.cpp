#include "core/control/tracker.hpp"

#include <cmath>

namespace formation {

double wrap_angle(double rad) {
  double w = std::remainder(rad, 2.0 * kPi);  // [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

ReferencePose reference_pose(const TrackingReference& ref, double fallback_rad,
                             double min_speed_mps) {
  ReferencePose r;
  r.p = ref.p;
  const double speed = ref.v.norm();
  r.speed_mps = speed;
  if (speed < min_speed_mps) {
    r.heading_rad = fallback_rad;
    return r;
  }
  r.heading_rad = std::atan2(ref.v.y(), ref.v.x());
  r.heading_rate_radps = (ref.v.x() * ref.a.y() - ref.v.y() * ref.a.x()) / (speed * speed);
  r.speed_rate_mps2 = ref.v.dot(ref.a) / speed;
  return r;
}

PlantInput DirectTracker::compute(const TrackerInput& in, ControllerState&) const {
  const Vec2& command = in.command;
  return make_plant_input(command(0), command(1));
}

PlantInput KinematicFlTracker::compute(const TrackerInput& in, ControllerState&) const {
  const PlantState& x = *in.x;
  const Vec2& command = in.command;
  // seed 000 eq. (28): v = S^-1 u, S^-1 = [[c, s], [-s/a, c/a]]
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = model_.a_m;
  return make_plant_input(c * command(0) + s * command(1), (-s * command(0) + c * command(1)) / a);
}

PlantInput DynamicFlTracker::compute(const TrackerInput& in, ControllerState&) const {
  const PlantState& x = *in.x;
  const Vec2& command = in.command;
  // seed 000 eq. (37), closed form of derivations section 1: the command in body axes, minus
  // (S' + S B) v = I_G/(I_G + m_G a^2) Theta Omega e_n, solved for the wheel torques.
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double theta_v = x(3);
  const double omega = x(4);
  const double m = model_.m_G_kg;
  const double a = model_.a_m;
  const double b = model_.b_m;
  const double r = model_.r_m;
  const double inertia_m = model_.I_G_kgm2 + m * a * a;
  const double u_t = c * command(0) + s * command(1);
  const double u_n = -s * command(0) + c * command(1);
  const double tau_sum = r * m * u_t;
  const double tau_diff = (r / b) * (inertia_m * u_n - model_.I_G_kgm2 * theta_v * omega) / a;
  return make_plant_input(0.5 * (tau_sum + tau_diff), 0.5 * (tau_sum - tau_diff));
}

PlantInput SlipWmrFlTracker::compute(const TrackerInput& in, ControllerState&) const {
  const PlantState& x = *in.x;
  const Vec2& command = in.command;
  // Nominal model (zero slip) in wheel-speed coordinates v = [phiR', phiL']:
  // p' = S v, S = R(th) P1 (seed 000 eq. (4)); S' = omega R(th) J2 P1 with J2 = quarter_turn().
  // tau = M S^-1 (u - S' v) + B v, and S^-1 (u - S' v) = P1^-1 (R^T u - omega J2 P1 v).
  const double r = model_.r_m;
  const double a = model_.a_m;
  const double b = model_.b_m;
  const Vec2 v(x(3), x(4));
  const double omega = r * (v(0) - v(1)) / (2.0 * b);

  Mat2 p1;
  p1 << r / 2.0, r / 2.0, a * r / (2.0 * b), -a * r / (2.0 * b);
  Mat2 p1_inv;  // det P1 = -a r^2 / (2 b), needs a != 0
  p1_inv << 1.0 / r, b / (a * r), 1.0 / r, -b / (a * r);

  const Vec2 body_command = rotation(x(2)).transpose() * command;
  const Vec2 wheel_acc = p1_inv * (body_command - omega * (quarter_turn() * (p1 * v)));
  const SlipWmrMatrices m = slip_wmr_matrices(model_, omega);
  const Vec2 tau = m.M * wheel_acc + m.B * v;
  return make_plant_input(tau(0), tau(1));
}

}  // namespace formation
