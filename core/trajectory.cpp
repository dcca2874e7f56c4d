#include "core/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace formation {
namespace {

void require_positive(double value, const char* what) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string(what) + " = " + std::to_string(value) +
                                " must be finite and > 0");
  }
}

void require_finite(const Vec2& value, const char* what) {
  if (!value.allFinite()) {
    throw std::invalid_argument(std::string(what) + " = (" + std::to_string(value.x()) + ", " +
                                std::to_string(value.y()) + ") must be finite");
  }
}

void require_finite(double value, const char* what) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string(what) + " = " + std::to_string(value) +
                                " must be finite");
  }
}

}  // namespace

LineTrajectory::LineTrajectory(const Vec2& start_m, const Vec2& velocity_mps)
    : start_(start_m), velocity_(velocity_mps) {
  require_finite(start_m, "LineTrajectory: start_m");
  require_finite(velocity_mps, "LineTrajectory: velocity_mps");
}

TrajectorySample LineTrajectory::sample(double t_s) const {
  TrajectorySample s;
  s.p = start_ + velocity_ * t_s;
  s.v = velocity_;
  return s;
}

CircleTrajectory::CircleTrajectory(const Vec2& centre_m, double radius_m, double rate_radps,
                                   double phase_rad)
    : centre_(centre_m), radius_(radius_m), rate_(rate_radps), phase_(phase_rad) {
  require_finite(centre_m, "CircleTrajectory: centre_m");
  require_positive(radius_m, "CircleTrajectory: radius_m");
  require_finite(rate_radps, "CircleTrajectory: rate_radps");
  require_finite(phase_rad, "CircleTrajectory: phase_rad");
}

TrajectorySample CircleTrajectory::sample(double t_s) const {
  const double angle = rate_ * t_s + phase_;
  const Vec2 u(std::cos(angle), std::sin(angle));
  const Vec2 ju(-u.y(), u.x());  // J u = du/d(angle)
  const double w = rate_;
  TrajectorySample s;
  s.p = centre_ + radius_ * u;
  s.v = radius_ * w * ju;
  s.a = -radius_ * w * w * u;
  s.j = -radius_ * w * w * w * ju;
  return s;
}

TrajectorySample SeedCurveTrajectory::sample(double t_s) const {
  const double sn = std::sin(0.5 * t_s);
  const double cs = std::cos(0.5 * t_s);
  TrajectorySample s;
  s.p = Vec2(-t_s, sn + 0.5 * t_s + 1.0);
  s.v = Vec2(-1.0, 0.5 * cs + 0.5);
  s.a = Vec2(0.0, -0.25 * sn);
  s.j = Vec2(0.0, -0.125 * cs);
  return s;
}

GrowingCircleTrajectory::GrowingCircleTrajectory(double c0_m2, double c1_m2ps, double rate_radps,
                                                 double phase_rad)
    : c0_(c0_m2), c1_(c1_m2ps), rate_(rate_radps), phase_(phase_rad) {
  require_positive(c0_m2, "GrowingCircleTrajectory: c0_m2");
  if (!std::isfinite(c1_m2ps) || c1_m2ps < 0.0) {
    throw std::invalid_argument("GrowingCircleTrajectory: c1_m2ps = " + std::to_string(c1_m2ps) +
                                " must be finite and >= 0");
  }
  require_finite(rate_radps, "GrowingCircleTrajectory: rate_radps");
  require_finite(phase_rad, "GrowingCircleTrajectory: phase_rad");
}

TrajectorySample GrowingCircleTrajectory::sample(double t_s) const {
  // R = sqrt(c0 + c1 t): R' = c1 / (2R), R'' = -c1^2 / (4 R^3), R''' = 3 c1^3 / (8 R^5).
  const double r = std::sqrt(c0_ + c1_ * t_s);
  const double r1 = c1_ / (2.0 * r);
  const double r2 = -c1_ * c1_ / (4.0 * r * r * r);
  const double r3 = 3.0 * c1_ * c1_ * c1_ / (8.0 * r * r * r * r * r);
  const double w = rate_;
  const double angle = w * t_s + phase_;
  const Vec2 u(std::cos(angle), std::sin(angle));
  const Vec2 ju(-u.y(), u.x());  // u' = w J u, (J u)' = -w u
  TrajectorySample s;
  s.p = r * u;
  s.v = r1 * u + r * w * ju;
  s.a = (r2 - r * w * w) * u + 2.0 * r1 * w * ju;
  s.j = (r3 - 3.0 * r1 * w * w) * u + (3.0 * r2 * w - r * w * w * w) * ju;
  return s;
}

PolylineTrajectory::PolylineTrajectory(std::vector<Vec2> waypoints_m, double speed_mps, bool closed)
    : speed_(speed_mps), closed_(closed) {
  require_positive(speed_mps, "PolylineTrajectory: speed_mps");
  if (waypoints_m.size() < 2) {
    throw std::invalid_argument("PolylineTrajectory: " + std::to_string(waypoints_m.size()) +
                                " waypoints, need at least 2");
  }
  for (const Vec2& w : waypoints_m) require_finite(w, "PolylineTrajectory: waypoint");
  // Repeated points would make zero-length segments with an undefined direction.
  for (const Vec2& w : waypoints_m) {
    if (points_.empty() || w != points_.back()) points_.push_back(w);
  }
  if (closed_ && points_.size() > 1 && points_.back() != points_.front()) {
    points_.push_back(points_.front());
  }
  if (points_.size() < 2) {
    throw std::invalid_argument("PolylineTrajectory: all " + std::to_string(waypoints_m.size()) +
                                " waypoints coincide, the path has zero length");
  }
  for (std::size_t k = 0; k + 1 < points_.size(); ++k) {
    arc_start_.push_back(length_m_);
    length_m_ += (points_[k + 1] - points_[k]).norm();
  }
}

TrajectorySample PolylineTrajectory::sample(double t_s) const {
  TrajectorySample s;
  if (t_s < 0.0) {
    s.p = points_.front();
    return s;
  }
  double arc = speed_ * t_s;
  if (closed_) {
    arc = std::fmod(arc, length_m_);
  } else if (arc >= length_m_) {
    s.p = points_.back();
    return s;
  }
  const auto it = std::upper_bound(arc_start_.begin(), arc_start_.end(), arc);
  const std::size_t k =
      it == arc_start_.begin() ? 0 : static_cast<std::size_t>(it - arc_start_.begin()) - 1;
  const Vec2 segment = points_[k + 1] - points_[k];
  const double segment_length = segment.norm();
  const double fraction = std::clamp((arc - arc_start_[k]) / segment_length, 0.0, 1.0);
  s.p = points_[k] + fraction * segment;
  s.v = (speed_ / segment_length) * segment;
  return s;
}

std::unique_ptr<Trajectory> make_square_trajectory(const Vec2& centre_m, double side_m,
                                                   double speed_mps) {
  require_finite(centre_m, "make_square_trajectory: centre_m");
  require_positive(side_m, "make_square_trajectory: side_m");
  const double h = 0.5 * side_m;
  std::vector<Vec2> corners = {centre_m + Vec2(-h, -h), centre_m + Vec2(h, -h),
                               centre_m + Vec2(h, h), centre_m + Vec2(-h, h)};
  return std::make_unique<PolylineTrajectory>(std::move(corners), speed_mps, true);
}

std::unique_ptr<Trajectory> make_hexagon_trajectory(const Vec2& centre_m, double radius_m,
                                                    double speed_mps) {
  require_finite(centre_m, "make_hexagon_trajectory: centre_m");
  require_positive(radius_m, "make_hexagon_trajectory: radius_m");
  std::vector<Vec2> vertices;
  for (int k = 0; k < 6; ++k) {
    const double angle = k * kPi / 3.0;
    vertices.push_back(centre_m + radius_m * Vec2(std::cos(angle), std::sin(angle)));
  }
  return std::make_unique<PolylineTrajectory>(std::move(vertices), speed_mps, true);
}

}  // namespace formation
