#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/formation.hpp"
#include "core/trajectory.hpp"
#include "core/types.hpp"

namespace formation {
namespace {

constexpr double kTol = 1e-12;

void expect_vec_near(const Vec2& actual, const Vec2& expected, double tol) {
  EXPECT_NEAR(actual.x(), expected.x(), tol);
  EXPECT_NEAR(actual.y(), expected.y(), tol);
}

TEST(FormationOffsets, TriangleAnglesAndRadius) {
  const auto offsets = formation_offsets(Shape::kTriangle, 3, 2.0, 0.0);
  ASSERT_EQ(offsets.size(), 3u);
  // phi = 0, 2 pi / 3, 4 pi / 3 at radius 2.
  expect_vec_near(offsets[0], Vec2(2.0, 0.0), kTol);
  expect_vec_near(offsets[1], Vec2(-1.0, std::sqrt(3.0)), kTol);
  expect_vec_near(offsets[2], Vec2(-1.0, -std::sqrt(3.0)), kTol);
  for (const Vec2& p : offsets) EXPECT_NEAR(p.norm(), 2.0, kTol);
}

TEST(FormationOffsets, SquareAnglesAndRadius) {
  const auto offsets = formation_offsets(Shape::kSquare, 4, 1.5, 0.0);
  ASSERT_EQ(offsets.size(), 4u);
  expect_vec_near(offsets[0], Vec2(1.5, 0.0), kTol);
  expect_vec_near(offsets[1], Vec2(0.0, 1.5), kTol);
  expect_vec_near(offsets[2], Vec2(-1.5, 0.0), kTol);
  expect_vec_near(offsets[3], Vec2(0.0, -1.5), kTol);
}

TEST(FormationOffsets, HexagonPolygon) {
  const auto offsets = formation_offsets(Shape::kPolygon, 6, 1.0, 0.0);
  ASSERT_EQ(offsets.size(), 6u);
  expect_vec_near(offsets[1], Vec2(0.5, 0.8660254037844386), kTol);
  expect_vec_near(offsets[3], Vec2(-1.0, 0.0), kTol);
  expect_vec_near(offsets[5], Vec2(0.5, -0.8660254037844386), kTol);
  // Neighbouring vertices of a regular hexagon are one circumradius apart.
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR((offsets[(k + 1) % 6] - offsets[k]).norm(), 1.0, kTol);
  }
}

TEST(FormationOffsets, LineIsAbreastAndCentred) {
  const auto four = formation_offsets(Shape::kLine, 4, 0.0, 1.5);
  ASSERT_EQ(four.size(), 4u);
  const double expected_y[] = {-2.25, -0.75, 0.75, 2.25};
  for (int k = 0; k < 4; ++k) expect_vec_near(four[k], Vec2(0.0, expected_y[k]), kTol);

  const auto three = formation_offsets(Shape::kLine, 3, 0.0, 2.0);
  expect_vec_near(three[0], Vec2(0.0, -2.0), kTol);
  expect_vec_near(three[1], Vec2(0.0, 0.0), kTol);
  expect_vec_near(three[2], Vec2(0.0, 2.0), kTol);

  const auto one = formation_offsets(Shape::kLine, 1, 0.0, 3.0);
  expect_vec_near(one[0], Vec2::Zero(), kTol);
}

TEST(FormationOffsets, RejectsWrongCountsAndSizes) {
  EXPECT_THROW(formation_offsets(Shape::kTriangle, 4, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kSquare, 3, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kPolygon, 0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kLine, 0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kTriangle, 3, -1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kLine, 3, 0.0, -0.5), std::invalid_argument);
  EXPECT_THROW(formation_offsets(Shape::kExplicit, 3, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(parse_shape("circle"), std::invalid_argument);
}

TEST(FormationOffsets, ShapeNamesRoundTrip) {
  for (Shape shape :
       {Shape::kTriangle, Shape::kSquare, Shape::kPolygon, Shape::kLine, Shape::kExplicit}) {
    EXPECT_EQ(parse_shape(shape_name(shape)), shape);
  }
}

TEST(LeaderState, HeadingOfKnownMotions) {
  // Seed 000 circle, clockwise at pi/6 rad/s: heading rate -pi/6, no heading acceleration.
  const CircleTrajectory circle(Vec2::Zero(), 3.0, -kPi / 6.0, kPi / 2.0);
  const LeaderState at_zero = make_leader_state(0.0, circle.sample(0.0), 0.0);
  // At t = 0 the leader is at (0, 3) moving in +x.
  EXPECT_NEAR(at_zero.heading_rad, 0.0, kTol);
  EXPECT_NEAR(at_zero.heading_rate_radps, -kPi / 6.0, kTol);
  EXPECT_NEAR(at_zero.heading_accel_radps2, 0.0, kTol);

  const LineTrajectory line(Vec2(3.0, -2.0), Vec2(0.75, 0.5));
  const LeaderState straight = make_leader_state(2.0, line.sample(2.0), 1.0);
  EXPECT_NEAR(straight.heading_rad, std::atan2(0.5, 0.75), kTol);
  EXPECT_EQ(straight.heading_rate_radps, 0.0);
  EXPECT_DOUBLE_EQ(straight.t_s, 2.0);
}

TEST(LeaderState, StoppedLeaderKeepsFallbackHeading) {
  TrajectorySample still;
  still.p = Vec2(1.0, 2.0);
  still.a = Vec2(1.0, 0.0);
  const LeaderState leader = make_leader_state(0.0, still, 0.7);
  EXPECT_EQ(leader.heading_rad, 0.7);
  EXPECT_EQ(leader.heading_rate_radps, 0.0);
  EXPECT_EQ(leader.heading_accel_radps2, 0.0);
}

TEST(LeaderState, HeadingDerivativesMatchFiniteDifferences) {
  const SeedCurveTrajectory curve;
  const double h = 1e-4;
  for (double t : {0.3, 1.7, 4.0, 6.0, 9.5}) {
    const LeaderState minus = make_leader_state(t - h, curve.sample(t - h), 0.0);
    const LeaderState mid = make_leader_state(t, curve.sample(t), 0.0);
    const LeaderState plus = make_leader_state(t + h, curve.sample(t + h), 0.0);
    const double dheading = std::remainder(plus.heading_rad - minus.heading_rad, 2.0 * kPi);
    EXPECT_NEAR(dheading / (2.0 * h), mid.heading_rate_radps, 1e-7) << "t = " << t;
    EXPECT_NEAR((plus.heading_rate_radps - minus.heading_rate_radps) / (2.0 * h),
                mid.heading_accel_radps2, 1e-7)
        << "t = " << t;
  }
}

TEST(DesiredState, RotatedOffsetByHand) {
  // Leader heading +y: the forward offset (1, 0) ends up at +y, the left offset (0, 1) at -x.
  TrajectorySample sample;
  sample.p = Vec2(2.0, 1.0);
  sample.v = Vec2(0.0, 3.0);
  const LeaderState leader = make_leader_state(0.0, sample, 0.0);
  expect_vec_near(desired_state(leader, Vec2(1.0, 0.0), true).p, Vec2(2.0, 2.0), kTol);
  expect_vec_near(desired_state(leader, Vec2(0.0, 1.0), true).p, Vec2(1.0, 1.0), kTol);
}

TEST(DesiredState, CircleLeaderRigidBodyRotation) {
  // On a circle of radius r at rate w, a robot offset l ahead of the leader moves on a circle
  // of radius sqrt(r^2 + l^2) at the same rate: |v| = w sqrt(r^2 + l^2), |a| = w^2 sqrt(...).
  const double r = 3.0;
  const double w = -kPi / 6.0;
  const CircleTrajectory circle(Vec2(1.0, -1.0), r, w, kPi / 2.0);
  const Vec2 offset(2.0, 0.0);
  for (double t : {0.0, 1.0, 5.5}) {
    const DesiredState d = desired_state(make_leader_state(t, circle.sample(t), 0.0), offset, true);
    EXPECT_NEAR((d.p - Vec2(1.0, -1.0)).norm(), std::sqrt(13.0), 1e-12);
    EXPECT_NEAR(d.v.norm(), std::abs(w) * std::sqrt(13.0), 1e-12);
    EXPECT_NEAR(d.a.norm(), w * w * std::sqrt(13.0), 1e-12);
  }
}

void expect_desired_matches_differences(const Trajectory& trajectory, const Vec2& offset,
                                        bool rotate, double t) {
  const double h = 1e-4;
  auto desired_at = [&](double time) {
    return desired_state(make_leader_state(time, trajectory.sample(time), 0.0), offset, rotate);
  };
  const DesiredState minus = desired_at(t - h);
  const DesiredState mid = desired_at(t);
  const DesiredState plus = desired_at(t + h);
  expect_vec_near((plus.p - minus.p) / (2.0 * h), mid.v, 1e-6);
  expect_vec_near((plus.v - minus.v) / (2.0 * h), mid.a, 1e-6);
}

TEST(DesiredState, DerivativesMatchFiniteDifferencesOnCircle) {
  const CircleTrajectory circle(Vec2::Zero(), 3.0, -kPi / 6.0, kPi / 2.0);
  for (const Vec2& offset : formation_offsets(Shape::kTriangle, 3, 1.0, 0.0)) {
    for (double t : {0.0, 1.3, 4.0, 10.0}) {
      SCOPED_TRACE(testing::Message() << "t = " << t);
      expect_desired_matches_differences(circle, offset, true, t);
    }
  }
}

TEST(DesiredState, DerivativesMatchFiniteDifferencesOnSeedCurve) {
  const SeedCurveTrajectory curve;
  for (const Vec2& offset : formation_offsets(Shape::kSquare, 4, 1.5, 0.0)) {
    for (double t : {0.5, 2.0, 6.0, 7.5, 12.0}) {
      SCOPED_TRACE(testing::Message() << "t = " << t);
      expect_desired_matches_differences(curve, offset, true, t);
    }
  }
}

TEST(DesiredState, WithoutRotationOffsetsStayFixed) {
  const SeedCurveTrajectory curve;
  const Vec2 offset(-1.0, 0.5);
  for (double t : {0.0, 3.0, 8.0}) {
    const TrajectorySample s = curve.sample(t);
    const DesiredState d = desired_state(make_leader_state(t, s, 0.0), offset, false);
    expect_vec_near(d.p - s.p, offset, kTol);
    expect_vec_near(d.v, s.v, kTol);
    expect_vec_near(d.a, s.a, kTol);
    expect_desired_matches_differences(curve, offset, false, t);
  }
}

}  // namespace
}  // namespace formation
