#pragma once
/// Virtual-structure formation, seed 000 eq. (39): p_i^d = p_c + R(theta_c) p_iF^d,
/// p_iF^d = l_i [cos phi_i, sin phi_i].

#include <string>
#include <vector>

#include "core/trajectory.hpp"
#include "core/types.hpp"

namespace formation {

enum class Shape { kTriangle, kSquare, kPolygon, kLine, kExplicit };

/// Parses "triangle" | "square" | "polygon" | "line" | "explicit".
Shape parse_shape(const std::string& name);
const char* shape_name(Shape shape);

/// Offsets p_iF^d in the formation frame (x forward along the leader heading).
/// triangle: n = 3, phi_i = 2 pi (i-1)/3; square: n = 4, phi_i = pi/2 (i-1);
/// polygon: any n, phi_i = 2 pi (i-1)/n; all at distance radius_m. line: n robots abreast,
/// spaced spacing_m along the formation y axis and centred on the leader.
/// Throws std::invalid_argument for a count the shape does not allow or a negative size.
std::vector<Vec2> formation_offsets(Shape shape, int n, double radius_m, double spacing_m);

/// The leader's state with the heading theta_c of its velocity and its derivatives.
struct LeaderState {
  double t_s = 0.0;
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  Vec2 a = Vec2::Zero();
  double heading_rad = 0.0;
  double heading_rate_radps = 0.0;
  double heading_accel_radps2 = 0.0;
};

/// theta_c = atan2(v_y, v_x), theta_c' = (v x a)/|v|^2, theta_c'' by differentiating once more
/// (uses the jerk). Below a speed of 1e-9 m/s the heading is fallback_heading_rad and its
/// derivatives are zero.
LeaderState make_leader_state(double t_s, const TrajectorySample& sample,
                              double fallback_heading_rad);

/// Desired position, velocity and acceleration of one robot (m, m/s, m/s^2).
struct DesiredState {
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  Vec2 a = Vec2::Zero();
};

/// Eq. (39) and its first two time derivatives. With rotate == false the formation keeps
/// its orientation (theta_c = 0).
DesiredState desired_state(const LeaderState& leader, const Vec2& offset_m, bool rotate);

}  // namespace formation
