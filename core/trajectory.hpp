#pragma once
/// Virtual-leader trajectories with analytic derivatives (seed 000 section 5, seed 002
/// square, seed 003 growing circle, seed 004 hexagon).

#include <memory>
#include <vector>

#include "core/params.hpp"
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

// ---------------------------------------------------------------------------------------------
// The parameters of the seed-000 trajectory kinds (leader.trajectory), as configured.

struct LineParams {
  Vec2 start_m = Vec2(0.0, 0.0);
  Vec2 velocity_mps = Vec2(1.0, 0.0);
  void fields(FieldVisitor& v) {
    v.vec2("start_m", start_m, Bounds::any(), "p(0) (m)");
    v.vec2("velocity_mps", velocity_mps, Bounds::any(), "constant velocity (m/s)");
  }
};

struct CircleParams {
  Vec2 centre_m = Vec2(0.0, 0.0);
  double radius_m = 1.0;
  double rate_radps = 0.5;
  double phase_rad = 0.0;
  void fields(FieldVisitor& v) {
    v.vec2("centre_m", centre_m, Bounds::any(), "centre (m)");
    v.number("radius_m", radius_m, Bounds::positive(), "radius (m)");
    v.number("rate_radps", rate_radps, Bounds::any(), "angular rate w (rad/s, < 0 clockwise)");
    v.number("phase_rad", phase_rad, Bounds::any(), "angle at t = 0 (rad)");
  }
};

struct SquareParams {
  Vec2 centre_m = Vec2(0.0, 0.0);
  double side_m = 2.0;
  double speed_mps = 0.5;
  void fields(FieldVisitor& v) {
    v.vec2("centre_m", centre_m, Bounds::any(), "centre (m)");
    v.number("side_m", side_m, Bounds::positive(), "side (m)");
    v.number("speed_mps", speed_mps, Bounds::positive(), "constant speed along the sides (m/s)");
  }
};

struct HexagonParams {
  Vec2 centre_m = Vec2(0.0, 0.0);
  double radius_m = 1.0;
  double speed_mps = 0.5;
  void fields(FieldVisitor& v) {
    v.vec2("centre_m", centre_m, Bounds::any(), "centre (m)");
    v.number("radius_m", radius_m, Bounds::positive(), "circumradius, first vertex at angle 0 (m)");
    v.number("speed_mps", speed_mps, Bounds::positive(), "constant speed along the sides (m/s)");
  }
};

struct GrowingCircleParams {
  double c0_m2 = 1.0;
  double c1_m2ps = 0.2;
  double rate_radps = 0.5;
  double phase_rad = 0.0;
  void fields(FieldVisitor& v) {
    v.number("c0_m2", c0_m2, Bounds::positive(), "x^2 + y^2 at t = 0 (m^2)");
    v.number("c1_m2ps", c1_m2ps, Bounds::non_negative(), "growth of x^2 + y^2 (m^2/s)");
    v.number("rate_radps", rate_radps, Bounds::any(), "angular rate (rad/s)");
    v.number("phase_rad", phase_rad, Bounds::any(), "angle at t = 0 (rad)");
  }
};

struct WaypointsParams {
  std::vector<Vec2> points_m;
  double speed_mps = 0.5;
  bool closed = false;
  void fields(FieldVisitor& v) {
    v.points("points_m", points_m, 2, "waypoints [x, y] (m), at least 2");
    v.number("speed_mps", speed_mps, Bounds::positive(), "constant speed (m/s)");
    v.flag("closed", closed, "loop back to the first waypoint and repeat");
  }
};

}  // namespace formation
