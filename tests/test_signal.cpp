#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "core/signal.hpp"
#include "core/types.hpp"

namespace formation {
namespace {

TEST(Signal, DefaultAndConstant) {
  EXPECT_TRUE(Signal().is_zero());
  EXPECT_EQ(Signal().eval(3.0).value, 0.0);
  const Signal c = Signal::constant(0.25);
  EXPECT_FALSE(c.is_zero());
  EXPECT_EQ(c.eval(10.0).value, 0.25);
  EXPECT_EQ(c.eval(10.0).rate, 0.0);
  EXPECT_TRUE(Signal::constant(0.0).is_zero());
}

TEST(Signal, SinusoidByHand) {
  // 1 + 2 sin(2 pi 0.5 t + pi/6) at t = 1: 1 + 2 sin(7 pi / 6) = 0,
  // rate 2 pi cos(7 pi / 6) = -pi sqrt 3.
  const Signal s = Signal::sinusoid(1.0, 2.0, 0.5, kPi / 6.0);
  EXPECT_NEAR(s.eval(1.0).value, 0.0, 1e-12);
  EXPECT_NEAR(s.eval(1.0).rate, -kPi * std::sqrt(3.0), 1e-12);
  // At t = 0: 1 + 2 sin(pi/6) = 2, rate 2 pi cos(pi/6) = pi sqrt 3.
  EXPECT_NEAR(s.eval(0.0).value, 2.0, 1e-12);
  EXPECT_NEAR(s.eval(0.0).rate, kPi * std::sqrt(3.0), 1e-12);
}

TEST(Signal, RandomRateMatchesFiniteDifferences) {
  const Signal s = Signal::random(0.1, 0.05, 2.0, 8, 42, 7);
  const double h = 1e-5;
  for (double t : {0.0, 0.37, 5.0, 123.4}) {
    const double fd = (s.eval(t + h).value - s.eval(t - h).value) / (2.0 * h);
    // Truncation ~ h^2 (2 pi fmax)^3 |A| / 6 ~ 1e-8.
    EXPECT_NEAR(fd, s.eval(t).rate, 1e-7) << "t = " << t;
  }
}

TEST(Signal, RandomIsAPureFunctionOfSeedAndStream) {
  const Signal a = Signal::random(0.0, 1.0, 1.0, 6, 2024, 3);
  const Signal b = Signal::random(0.0, 1.0, 1.0, 6, 2024, 3);
  const Signal other_stream = Signal::random(0.0, 1.0, 1.0, 6, 2024, 4);
  const Signal other_seed = Signal::random(0.0, 1.0, 1.0, 6, 2025, 3);
  double max_difference_stream = 0.0;
  double max_difference_seed = 0.0;
  for (double t = 0.0; t < 20.0; t += 0.5) {
    EXPECT_EQ(a.eval(t).value, b.eval(t).value);
    EXPECT_EQ(a.eval(t).rate, b.eval(t).rate);
    max_difference_stream =
        std::max(max_difference_stream, std::abs(a.eval(t).value - other_stream.eval(t).value));
    max_difference_seed =
        std::max(max_difference_seed, std::abs(a.eval(t).value - other_seed.eval(t).value));
  }
  EXPECT_GT(max_difference_stream, 0.1);
  EXPECT_GT(max_difference_seed, 0.1);
}

TEST(Signal, RandomRmsMatchesRequest) {
  // Cross terms of the time average decay like 1 / (T |f_k - f_l|) and the lowest frequency is
  // not bounded below, so a long window (4000 s, 100 samples per second) is used.
  const double rms = 0.3;
  for (std::uint64_t stream : {0u, 1u, 2u}) {
    const Signal s = Signal::random(2.0, rms, 1.0, 10, 11, stream);
    const double dt = 0.01;
    const int steps = 400000;
    double sum_squares = 0.0;
    double sum = 0.0;
    for (int k = 0; k < steps; ++k) {
      const double x = s.eval(k * dt).value - 2.0;
      sum += x;
      sum_squares += x * x;
    }
    EXPECT_NEAR(std::sqrt(sum_squares / steps), rms, 0.05 * rms) << "stream " << stream;
    EXPECT_NEAR(sum / steps, 0.0, 0.05 * rms) << "stream " << stream;
  }
}

TEST(Signal, RandomStaysWithinAmplitudeBound) {
  // |x - offset| <= sum A_k <= sqrt(n sum A_k^2) = sqrt(2 n) rms (Cauchy-Schwarz).
  const int terms = 5;
  const double rms = 0.2;
  const Signal s = Signal::random(-1.0, rms, 3.0, terms, 5, 9);
  for (double t = 0.0; t < 50.0; t += 0.01) {
    EXPECT_LE(std::abs(s.eval(t).value + 1.0), std::sqrt(2.0 * terms) * rms + 1e-12);
  }
}

TEST(Signal, RandomZeroRmsIsConstant) {
  const Signal s = Signal::random(0.0, 0.0, 1.0, 4, 1, 1);
  EXPECT_TRUE(s.is_zero());
  EXPECT_EQ(Signal::random(0.5, 0.0, 1.0, 4, 1, 1).eval(3.0).value, 0.5);
}

TEST(Signal, RandomRejectsBadParameters) {
  EXPECT_THROW(Signal::random(0.0, -0.1, 1.0, 4, 1, 1), std::invalid_argument);
  EXPECT_THROW(Signal::random(0.0, 0.1, 0.0, 4, 1, 1), std::invalid_argument);
  EXPECT_THROW(Signal::random(0.0, 0.1, -1.0, 4, 1, 1), std::invalid_argument);
  EXPECT_THROW(Signal::random(0.0, 0.1, 1.0, 0, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace formation
