#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/trajectory.hpp"
#include "core/types.hpp"

namespace formation {
namespace {

constexpr double kTol = 1e-12;

void expect_vec_near(const Vec2& actual, const Vec2& expected, double tol) {
  EXPECT_NEAR(actual.x(), expected.x(), tol);
  EXPECT_NEAR(actual.y(), expected.y(), tol);
}

// Central differences with h = 1e-4: truncation ~ h^2 |p''''| / 6, rounding ~ 1e-16 / h, both
// far below 1e-6 for the smooth test curves.
void expect_derivatives_match(const Trajectory& trajectory, double t) {
  SCOPED_TRACE(testing::Message() << "t = " << t);
  const double h = 1e-4;
  const TrajectorySample minus = trajectory.sample(t - h);
  const TrajectorySample mid = trajectory.sample(t);
  const TrajectorySample plus = trajectory.sample(t + h);
  expect_vec_near((plus.p - minus.p) / (2.0 * h), mid.v, 1e-6);
  expect_vec_near((plus.v - minus.v) / (2.0 * h), mid.a, 1e-6);
  expect_vec_near((plus.a - minus.a) / (2.0 * h), mid.j, 1e-6);
}

TEST(LineTrajectory, SeedLine) {
  const LineTrajectory line(Vec2(3.0, -2.0), Vec2(0.75, 0.5));
  const TrajectorySample s = line.sample(4.0);
  expect_vec_near(s.p, Vec2(6.0, 0.0), kTol);
  expect_vec_near(s.v, Vec2(0.75, 0.5), kTol);
  expect_vec_near(s.a, Vec2::Zero(), kTol);
  expect_vec_near(s.j, Vec2::Zero(), kTol);
  for (double t : {0.0, 1.0, 7.3}) expect_derivatives_match(line, t);
}

TEST(CircleTrajectory, SeedCircleIsThreeSinThreeCos) {
  const CircleTrajectory circle(Vec2::Zero(), 3.0, -kPi / 6.0, kPi / 2.0);
  for (double t : {0.0, 1.0, 2.5, 3.0, 7.0, 11.0}) {
    const TrajectorySample s = circle.sample(t);
    expect_vec_near(s.p, Vec2(3.0 * std::sin(kPi * t / 6.0), 3.0 * std::cos(kPi * t / 6.0)), kTol);
    expect_vec_near(
        s.v, Vec2(0.5 * kPi * std::cos(kPi * t / 6.0), -0.5 * kPi * std::sin(kPi * t / 6.0)), kTol);
  }
  // Quarter period: t = 3 s puts the robot at (3, 0).
  expect_vec_near(circle.sample(3.0).p, Vec2(3.0, 0.0), kTol);
  for (double t : {0.0, 1.0, 4.2, 9.9}) expect_derivatives_match(circle, t);
}

TEST(CircleTrajectory, OffCentreCounterClockwise) {
  const CircleTrajectory circle(Vec2(1.0, 2.0), 0.5, 2.0, 0.0);
  const TrajectorySample s = circle.sample(kPi / 4.0);  // angle pi/2
  expect_vec_near(s.p, Vec2(1.0, 2.5), kTol);
  expect_vec_near(s.v, Vec2(-1.0, 0.0), kTol);
  expect_vec_near(s.a, Vec2(0.0, -2.0), kTol);
  expect_vec_near(s.j, Vec2(4.0, 0.0), kTol);
  expect_derivatives_match(circle, 0.7);
  EXPECT_THROW(CircleTrajectory(Vec2::Zero(), 0.0, 1.0, 0.0), std::invalid_argument);
}

TEST(SeedCurveTrajectory, ValuesAndDerivatives) {
  const SeedCurveTrajectory curve;
  const TrajectorySample s = curve.sample(kPi);  // sin(pi/2) = 1
  expect_vec_near(s.p, Vec2(-kPi, 2.0 + 0.5 * kPi), kTol);
  expect_vec_near(s.v, Vec2(-1.0, 0.5), kTol);
  expect_vec_near(s.a, Vec2(0.0, -0.25), kTol);
  expect_vec_near(s.j, Vec2(0.0, 0.0), kTol);
  for (double t : {0.0, 1.0, 5.0, 12.6}) expect_derivatives_match(curve, t);
}

TEST(GrowingCircleTrajectory, StaysOnTheGrowingCircle) {
  const GrowingCircleTrajectory spiral(1.0, 0.2, 0.5, 0.3);
  for (double t : {0.0, 1.0, 5.0, 20.0, 100.0}) {
    const Vec2 p = spiral.sample(t).p;
    EXPECT_NEAR(p.squaredNorm(), 1.0 + 0.2 * t, 1e-12 * (1.0 + 0.2 * t));
    EXPECT_NEAR(std::atan2(p.y(), p.x()), std::remainder(0.5 * t + 0.3, 2.0 * kPi), 1e-12);
  }
  // At t = 0: R = 1, R' = 0.1, so v = 0.1 u + 0.5 J u with u = (cos 0.3, sin 0.3).
  const Vec2 u(std::cos(0.3), std::sin(0.3));
  const Vec2 ju(-u.y(), u.x());
  expect_vec_near(spiral.sample(0.0).v, 0.1 * u + 0.5 * ju, kTol);
  for (double t : {0.0, 0.5, 3.0, 15.0, 40.0}) expect_derivatives_match(spiral, t);
}

TEST(GrowingCircleTrajectory, ConstantRadiusIsACircle) {
  const GrowingCircleTrajectory still(4.0, 0.0, 1.0, 0.0);
  const CircleTrajectory circle(Vec2::Zero(), 2.0, 1.0, 0.0);
  for (double t : {0.0, 2.0}) {
    expect_vec_near(still.sample(t).p, circle.sample(t).p, kTol);
    expect_vec_near(still.sample(t).j, circle.sample(t).j, kTol);
  }
}

TEST(GrowingCircleTrajectory, RejectsBadCoefficients) {
  EXPECT_THROW(GrowingCircleTrajectory(0.0, 0.2, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(GrowingCircleTrajectory(-1.0, 0.2, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(GrowingCircleTrajectory(1.0, -0.1, 1.0, 0.0), std::invalid_argument);
}

TEST(PolylineTrajectory, OpenPathSegmentsCornersAndStop) {
  // Legs of length 3 then 4 at 2 m/s: corner at t = 1.5 s, end at t = 3.5 s.
  const PolylineTrajectory path({Vec2(0, 0), Vec2(3, 0), Vec2(3, 4)}, 2.0, false);
  TrajectorySample s = path.sample(0.5);
  expect_vec_near(s.p, Vec2(1.0, 0.0), kTol);
  expect_vec_near(s.v, Vec2(2.0, 0.0), kTol);
  expect_vec_near(s.a, Vec2::Zero(), kTol);
  expect_vec_near(s.j, Vec2::Zero(), kTol);
  expect_derivatives_match(path, 0.5);
  expect_derivatives_match(path, 2.5);

  expect_vec_near(path.sample(1.5).p, Vec2(3.0, 0.0), kTol);
  expect_vec_near(path.sample(1.5 + 1e-9).v, Vec2(0.0, 2.0), kTol);
  expect_vec_near(path.sample(1.5 - 1e-9).v, Vec2(2.0, 0.0), kTol);
  expect_vec_near(path.sample(2.5).p, Vec2(3.0, 2.0), kTol);

  for (double t : {3.5, 3.6, 100.0}) {
    s = path.sample(t);
    expect_vec_near(s.p, Vec2(3.0, 4.0), kTol);
    expect_vec_near(s.v, Vec2::Zero(), kTol);
  }
  s = path.sample(-1.0);
  expect_vec_near(s.p, Vec2(0.0, 0.0), kTol);
  expect_vec_near(s.v, Vec2::Zero(), kTol);
}

TEST(PolylineTrajectory, ClosedPathLoops) {
  // Triangle 3-4-5 at 1 m/s: period 12 s; the closing leg runs (3, 4) -> (0, 0).
  const PolylineTrajectory loop({Vec2(0, 0), Vec2(3, 0), Vec2(3, 4)}, 1.0, true);
  expect_vec_near(loop.sample(9.5).p, Vec2(1.5, 2.0), kTol);
  expect_vec_near(loop.sample(9.5).v, Vec2(-0.6, -0.8), kTol);
  expect_vec_near(loop.sample(12.0).p, Vec2(0.0, 0.0), 1e-12);
  for (double t : {0.25, 4.0, 8.0, 11.0}) {
    expect_vec_near(loop.sample(t + 12.0).p, loop.sample(t).p, 1e-9);
    expect_vec_near(loop.sample(t + 120.0).v, loop.sample(t).v, 1e-9);
  }
}

TEST(PolylineTrajectory, RepeatedPointsAndExplicitClosure) {
  // An explicitly closed list and repeated points give the same loop as the plain list.
  const PolylineTrajectory plain({Vec2(0, 0), Vec2(2, 0), Vec2(2, 2)}, 1.0, true);
  const PolylineTrajectory messy({Vec2(0, 0), Vec2(2, 0), Vec2(2, 0), Vec2(2, 2), Vec2(0, 0)}, 1.0,
                                 true);
  for (double t : {0.5, 2.5, 5.0, 7.0}) {
    expect_vec_near(messy.sample(t).p, plain.sample(t).p, 1e-12);
    expect_vec_near(messy.sample(t).v, plain.sample(t).v, 1e-12);
  }
}

TEST(PolylineTrajectory, RejectsBadInput) {
  EXPECT_THROW(PolylineTrajectory({Vec2(0, 0)}, 1.0, false), std::invalid_argument);
  EXPECT_THROW(PolylineTrajectory({Vec2(1, 1), Vec2(1, 1)}, 1.0, true), std::invalid_argument);
  EXPECT_THROW(PolylineTrajectory({Vec2(0, 0), Vec2(1, 0)}, 0.0, false), std::invalid_argument);
  EXPECT_THROW(PolylineTrajectory({Vec2(0, 0), Vec2(1, 0)}, -1.0, false), std::invalid_argument);
}

TEST(SquareTrajectory, CornersPerimeterAndPeriod) {
  // Side 2 at 0.5 m/s: perimeter 8 m, period 16 s, 4 s per side, counter-clockwise.
  const auto square = make_square_trajectory(Vec2(1.0, 1.0), 2.0, 0.5);
  expect_vec_near(square->sample(0.0).p, Vec2(0.0, 0.0), kTol);
  expect_vec_near(square->sample(4.0).p, Vec2(2.0, 0.0), kTol);
  expect_vec_near(square->sample(8.0).p, Vec2(2.0, 2.0), kTol);
  expect_vec_near(square->sample(12.0).p, Vec2(0.0, 2.0), kTol);
  expect_vec_near(square->sample(16.0).p, Vec2(0.0, 0.0), kTol);
  expect_vec_near(square->sample(2.0).p, Vec2(1.0, 0.0), kTol);
  expect_vec_near(square->sample(2.0).v, Vec2(0.5, 0.0), kTol);
  expect_vec_near(square->sample(6.0).v, Vec2(0.0, 0.5), kTol);
  expect_vec_near(square->sample(10.0).v, Vec2(-0.5, 0.0), kTol);
  expect_vec_near(square->sample(14.0).v, Vec2(0.0, -0.5), kTol);
  expect_vec_near(square->sample(18.0).p, Vec2(1.0, 0.0), kTol);
  EXPECT_THROW(make_square_trajectory(Vec2::Zero(), 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(make_square_trajectory(Vec2::Zero(), 1.0, 0.0), std::invalid_argument);
}

TEST(HexagonTrajectory, VerticesAndSides) {
  // The side of a regular hexagon equals its circumradius: perimeter 6 m at 1 m/s.
  const auto hexagon = make_hexagon_trajectory(Vec2(0.0, 1.0), 1.0, 1.0);
  expect_vec_near(hexagon->sample(0.0).p, Vec2(1.0, 1.0), kTol);
  expect_vec_near(hexagon->sample(1.0).p, Vec2(0.5, 1.0 + 0.8660254037844386), 1e-12);
  expect_vec_near(hexagon->sample(3.0).p, Vec2(-1.0, 1.0), 1e-12);
  expect_vec_near(hexagon->sample(0.5).p, Vec2(0.75, 1.0 + 0.4330127018922193), 1e-12);
  expect_vec_near(hexagon->sample(6.0).p, Vec2(1.0, 1.0), 1e-12);
  EXPECT_NEAR(hexagon->sample(0.5).v.norm(), 1.0, kTol);
  EXPECT_THROW(make_hexagon_trajectory(Vec2::Zero(), -1.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace formation
