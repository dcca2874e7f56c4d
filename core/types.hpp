#pragma once
/// Basic types shared by every core component. SI units throughout.

#include <Eigen/Core>
#include <cmath>

namespace formation {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;

inline constexpr double kPi = 3.14159265358979323846;

/// Planar pose: position (m) and heading (rad).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// R(theta): rotation by theta (rad).
inline Mat2 rotation(double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  Mat2 r;
  r << c, -s, s, c;
  return r;
}

/// J = [[0, -1], [1, 0]]: rotation by +pi/2, so d/dt R(theta) = theta' R(theta) J.
inline Mat2 quarter_turn() {
  Mat2 j;
  j << 0.0, -1.0, 1.0, 0.0;
  return j;
}

}  // namespace formation
