#include "core/formation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace formation {
namespace {

constexpr double kMinSpeedMps = 1e-9;

void require_size(double size, const char* name, Shape shape) {
  if (!std::isfinite(size) || size < 0.0) {
    throw std::invalid_argument(std::string("formation_offsets(") + shape_name(shape) + "): " +
                                name + " = " + std::to_string(size) + " must be finite and >= 0");
  }
}

void require_count(bool ok, int n, Shape shape, const char* allowed) {
  if (!ok) {
    throw std::invalid_argument(std::string("formation_offsets(") + shape_name(shape) +
                                "): n = " + std::to_string(n) + ", expected " + allowed);
  }
}

// Robot k (0-based) sits at phi = 2 pi k / n, i.e. phi_i = 2 pi (i-1)/n for the 1-based i of
// eq. (39).
std::vector<Vec2> ring_offsets(int n, double radius_m) {
  std::vector<Vec2> offsets;
  offsets.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * k / n;
    offsets.emplace_back(radius_m * std::cos(phi), radius_m * std::sin(phi));
  }
  return offsets;
}

}  // namespace

Shape parse_shape(const std::string& name) {
  if (name == "triangle") return Shape::kTriangle;
  if (name == "square") return Shape::kSquare;
  if (name == "polygon") return Shape::kPolygon;
  if (name == "line") return Shape::kLine;
  if (name == "explicit") return Shape::kExplicit;
  throw std::invalid_argument("unknown formation shape '" + name +
                              "' (expected triangle | square | polygon | line | explicit)");
}

const char* shape_name(Shape shape) {
  switch (shape) {
    case Shape::kTriangle:
      return "triangle";
    case Shape::kSquare:
      return "square";
    case Shape::kPolygon:
      return "polygon";
    case Shape::kLine:
      return "line";
    case Shape::kExplicit:
      return "explicit";
  }
  return "unknown";
}

std::vector<Vec2> formation_offsets(Shape shape, int n, double radius_m, double spacing_m) {
  switch (shape) {
    case Shape::kTriangle:
      require_count(n == 3, n, shape, "3");
      require_size(radius_m, "radius_m", shape);
      return ring_offsets(n, radius_m);
    case Shape::kSquare:
      require_count(n == 4, n, shape, "4");
      require_size(radius_m, "radius_m", shape);
      return ring_offsets(n, radius_m);
    case Shape::kPolygon:
      require_count(n >= 1, n, shape, ">= 1");
      require_size(radius_m, "radius_m", shape);
      return ring_offsets(n, radius_m);
    case Shape::kLine: {
      require_count(n >= 1, n, shape, ">= 1");
      require_size(spacing_m, "spacing_m", shape);
      std::vector<Vec2> offsets;
      offsets.reserve(static_cast<std::size_t>(n));
      const double centre = 0.5 * (n - 1);
      for (int k = 0; k < n; ++k) offsets.emplace_back(0.0, spacing_m * (k - centre));
      return offsets;
    }
    case Shape::kExplicit:
      throw std::invalid_argument(
          "formation_offsets(explicit): explicit offsets are read from the config, not generated");
  }
  throw std::invalid_argument("formation_offsets: unknown shape " +
                              std::to_string(static_cast<int>(shape)));
}

LeaderState make_leader_state(double t_s, const TrajectorySample& sample,
                              double fallback_heading_rad) {
  LeaderState leader;
  leader.t_s = t_s;
  leader.p = sample.p;
  leader.v = sample.v;
  leader.a = sample.a;
  const double speed2 = sample.v.squaredNorm();
  if (!(std::sqrt(speed2) >= kMinSpeedMps)) {
    // The heading of a (nearly) stopped leader is undefined; hold the caller's choice.
    leader.heading_rad = fallback_heading_rad;
    return leader;
  }
  const Vec2& v = sample.v;
  const Vec2& a = sample.a;
  const Vec2& j = sample.j;
  const double cross = v.x() * a.y() - v.y() * a.x();
  const double cross_rate = v.x() * j.y() - v.y() * j.x();
  const double speed2_rate = 2.0 * v.dot(a);
  leader.heading_rad = std::atan2(v.y(), v.x());
  leader.heading_rate_radps = cross / speed2;
  leader.heading_accel_radps2 = (cross_rate * speed2 - cross * speed2_rate) / (speed2 * speed2);
  return leader;
}

DesiredState desired_state(const LeaderState& leader, const Vec2& offset_m, bool rotate) {
  DesiredState desired;
  if (!rotate) {
    desired.p = leader.p + offset_m;
    desired.v = leader.v;
    desired.a = leader.a;
    return desired;
  }
  // seed 000 eq. (39) and its derivatives, using d/dt R(theta) = theta' R(theta) J.
  const Mat2 r = rotation(leader.heading_rad);
  const Vec2 r_offset = r * offset_m;
  const Vec2 r_j_offset = r * (quarter_turn() * offset_m);
  const double rate = leader.heading_rate_radps;
  desired.p = leader.p + r_offset;
  desired.v = leader.v + rate * r_j_offset;
  desired.a = leader.a + leader.heading_accel_radps2 * r_j_offset - rate * rate * r_offset;
  return desired;
}

}  // namespace formation
