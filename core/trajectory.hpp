#pragma once
/// Virtual-leader trajectories with analytic derivatives (seed 000 section 5, seed 002
/// square, seed 003 growing circle, seed 004 hexagon).

#include <memory>
#include <vector>

#include "core/types.hpp"

namespace formation {

/// Position (m), velocity (m/s), acceleration (m/s^2) and jerk (m/s^3) at one time.
struct TrajectorySample {
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  Vec2 a = Vec2::Zero();
  Vec2 j = Vec2::Zero();
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual TrajectorySample sample(double t_s) const = 0;
};

/// p(t) = p0 + v t. Seed 000: p0 = (3, -2), v = (0.75, 0.5).
class LineTrajectory final : public Trajectory {
 public:
  LineTrajectory(const Vec2& start_m, const Vec2& velocity_mps);
  TrajectorySample sample(double t_s) const override;

 private:
  Vec2 start_;
  Vec2 velocity_;
};

/// p(t) = c + r [cos(w t + phase), sin(w t + phase)]; w < 0 turns clockwise.
/// Seed 000: x = 3 sin(pi t / 6), y = 3 cos(pi t / 6), i.e. r = 3, w = -pi/6, phase = pi/2.
class CircleTrajectory final : public Trajectory {
 public:
  CircleTrajectory(const Vec2& centre_m, double radius_m, double rate_radps, double phase_rad);
  TrajectorySample sample(double t_s) const override;

 private:
  Vec2 centre_;
  double radius_;
  double rate_;
  double phase_;
};

/// Seed 000 curve: x = -t, y = sin(0.5 t) + 0.5 t + 1.
class SeedCurveTrajectory final : public Trajectory {
 public:
  TrajectorySample sample(double t_s) const override;
};

/// Spiral on x^2 + y^2 = c0 + c1 t (seed 003: c0 = 1 m^2, c1 = 0.2 m^2/s), angle w t + phase.
/// Precondition: c0 > 0, c1 >= 0 (radius stays positive for t >= 0).
class GrowingCircleTrajectory final : public Trajectory {
 public:
  GrowingCircleTrajectory(double c0_m2, double c1_m2ps, double rate_radps, double phase_rad);
  TrajectorySample sample(double t_s) const override;

 private:
  double c0_;
  double c1_;
  double rate_;
  double phase_;
};

/// Constant-speed motion along straight segments through waypoints (>= 2); closed paths loop
/// back to the first waypoint and repeat, open paths stop at the last one. Velocity is
/// piecewise constant: acceleration and jerk are zero inside segments (impulsive at corners).
class PolylineTrajectory final : public Trajectory {
 public:
  PolylineTrajectory(std::vector<Vec2> waypoints_m, double speed_mps, bool closed);
  TrajectorySample sample(double t_s) const override;

 private:
  std::vector<Vec2> points_;      // closed paths repeat the first point at the end
  std::vector<double> arc_start_;  // arc length at the start of each segment (m)
  double length_m_ = 0.0;
  double speed_;
  bool closed_;
};

/// Square of the given side, centred on centre, traversed counter-clockwise from its lower-left
/// corner (seed 002).
std::unique_ptr<Trajectory> make_square_trajectory(const Vec2& centre_m, double side_m,
                                                   double speed_mps);
/// Regular hexagon with the given circumradius, first vertex at angle 0 (seed 004).
std::unique_ptr<Trajectory> make_hexagon_trajectory(const Vec2& centre_m, double radius_m,
                                                    double speed_mps);

}  // namespace formation
