#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <vector>

#include "core/graph.hpp"

namespace formation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-9;

// Every expected eigenvalue is matched to a distinct computed one within tol (order-free, so
// conjugate pairs and repeated values do not depend on rounding in the sort).
void expect_same_spectrum(const Eigen::VectorXcd& computed,
                          const std::vector<std::complex<double>>& expected, double tol) {
  ASSERT_EQ(computed.size(), static_cast<Eigen::Index>(expected.size()));
  std::vector<bool> used(expected.size(), false);
  for (const auto& want : expected) {
    bool found = false;
    for (Eigen::Index k = 0; k < computed.size(); ++k) {
      if (!used[k] && std::abs(computed(k) - want) < tol) {
        used[k] = true;
        found = true;
        break;
      }
    }
    EXPECT_TRUE(found) << "eigenvalue " << want << " missing from\n" << computed;
  }
}

std::vector<std::complex<double>> real_values(const std::vector<double>& values) {
  return {values.begin(), values.end()};
}

Eigen::VectorXcd laplacian_spectrum(Topology topology, int n, bool directed) {
  return sorted_eigenvalues(laplacian(make_adjacency(topology, n, directed)));
}

class TopologySpectrum : public ::testing::TestWithParam<int> {};

TEST_P(TopologySpectrum, RingMatchesCycleClosedForm) {
  const int n = GetParam();
  std::vector<double> expected;
  for (int k = 0; k < n; ++k) expected.push_back(2.0 - 2.0 * std::cos(2.0 * kPi * k / n));
  expect_same_spectrum(laplacian_spectrum(Topology::kRing, n, false), real_values(expected), kTol);
}

TEST_P(TopologySpectrum, PathMatchesClosedForm) {
  const int n = GetParam();
  std::vector<double> expected;
  for (int k = 0; k < n; ++k) expected.push_back(2.0 - 2.0 * std::cos(kPi * k / n));
  expect_same_spectrum(laplacian_spectrum(Topology::kPath, n, false), real_values(expected), kTol);
}

TEST_P(TopologySpectrum, CompleteIsZeroAndN) {
  const int n = GetParam();
  std::vector<double> expected(n, static_cast<double>(n));
  expected[0] = 0.0;
  expect_same_spectrum(laplacian_spectrum(Topology::kComplete, n, false), real_values(expected),
                       kTol);
}

TEST_P(TopologySpectrum, StarIsZeroOnesAndN) {
  const int n = GetParam();
  std::vector<double> expected(n, 1.0);
  expected.front() = 0.0;
  expected.back() = n;
  expect_same_spectrum(laplacian_spectrum(Topology::kStar, n, false), real_values(expected), kTol);
}

TEST_P(TopologySpectrum, SortedAscendingAndReal) {
  const Eigen::VectorXcd values = laplacian_spectrum(Topology::kPath, GetParam(), false);
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    EXPECT_EQ(values(k).imag(), 0.0);
    if (k > 0) {
      EXPECT_LE(values(k - 1).real(), values(k).real());
    }
  }
  EXPECT_NEAR(values(0).real(), 0.0, kTol);
}

TEST_P(TopologySpectrum, DirectedRingIsOneMinusRootsOfUnity) {
  const int n = GetParam();
  std::vector<std::complex<double>> expected;
  for (int k = 0; k < n; ++k) {
    expected.push_back(1.0 - std::polar(1.0, 2.0 * kPi * k / n));
  }
  expect_same_spectrum(laplacian_spectrum(Topology::kRing, n, true), expected, 1e-8);
}

TEST_P(TopologySpectrum, DirectedStarIsZeroAndOnes) {
  const int n = GetParam();
  std::vector<double> expected(n, 1.0);
  expected[0] = 0.0;
  expect_same_spectrum(laplacian_spectrum(Topology::kStar, n, true), real_values(expected), kTol);
}

TEST_P(TopologySpectrum, LaplacianRowsSumToZero) {
  const int n = GetParam();
  for (Topology topology :
       {Topology::kComplete, Topology::kRing, Topology::kPath, Topology::kStar}) {
    for (bool directed : {false, true}) {
      const Eigen::MatrixXd l = laplacian(make_adjacency(topology, n, directed));
      EXPECT_LT(l.rowwise().sum().cwiseAbs().maxCoeff(), 1e-12)
          << topology_name(topology) << " directed=" << directed;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, TopologySpectrum, ::testing::Values(3, 4, 5, 8, 20));

TEST(Adjacency, DirectedConventionsIHearsPredecessor) {
  const Eigen::MatrixXd ring = make_adjacency(Topology::kRing, 4, true);
  EXPECT_EQ(in_neighbours(ring, 0), std::vector<int>({3}));
  EXPECT_EQ(in_neighbours(ring, 2), std::vector<int>({1}));
  EXPECT_DOUBLE_EQ(ring.sum(), 4.0);

  const Eigen::MatrixXd path = make_adjacency(Topology::kPath, 4, true);
  EXPECT_TRUE(in_neighbours(path, 0).empty());
  EXPECT_EQ(in_neighbours(path, 3), std::vector<int>({2}));

  const Eigen::MatrixXd star = make_adjacency(Topology::kStar, 4, true);
  EXPECT_TRUE(in_neighbours(star, 0).empty());
  EXPECT_EQ(in_neighbours(star, 2), std::vector<int>({0}));

  const Eigen::MatrixXd complete = make_adjacency(Topology::kComplete, 4, true);
  EXPECT_EQ(in_neighbours(complete, 1), std::vector<int>({0, 2, 3}));
  EXPECT_TRUE(is_symmetric(complete));
}

TEST(Adjacency, UndirectedIsSymmetricWithZeroDiagonal) {
  for (Topology topology :
       {Topology::kComplete, Topology::kRing, Topology::kPath, Topology::kStar}) {
    const Eigen::MatrixXd a = make_adjacency(topology, 6, false);
    EXPECT_TRUE(is_symmetric(a)) << topology_name(topology);
    EXPECT_EQ(a.diagonal().cwiseAbs().sum(), 0.0);
  }
  EXPECT_EQ(in_neighbours(make_adjacency(Topology::kRing, 5, false), 0), std::vector<int>({1, 4}));
  EXPECT_FALSE(is_symmetric(make_adjacency(Topology::kPath, 3, true)));
}

TEST(Adjacency, SmallRings) {
  const Eigen::MatrixXd one = make_adjacency(Topology::kRing, 1, false);
  EXPECT_EQ(one.rows(), 1);
  EXPECT_EQ(one(0, 0), 0.0);

  // n = 2: one undirected edge of unit weight, spectrum {0, 2} (not the doubled {0, 4}).
  const Eigen::MatrixXd two = make_adjacency(Topology::kRing, 2, false);
  EXPECT_EQ(two(0, 1), 1.0);
  EXPECT_EQ(two(1, 0), 1.0);
  expect_same_spectrum(sorted_eigenvalues(laplacian(two)), real_values({0.0, 2.0}), kTol);

  const Eigen::MatrixXd two_directed = make_adjacency(Topology::kRing, 2, true);
  EXPECT_EQ(two_directed(0, 1), 1.0);
  EXPECT_EQ(two_directed(1, 0), 1.0);
}

TEST(Adjacency, RejectsBadInput) {
  EXPECT_THROW(make_adjacency(Topology::kRing, 0, false), std::invalid_argument);
  EXPECT_THROW(make_adjacency(Topology::kPath, -3, true), std::invalid_argument);
  EXPECT_THROW(parse_topology("mesh"), std::invalid_argument);
  EXPECT_THROW(parse_topology("Ring"), std::invalid_argument);
  EXPECT_THROW(laplacian(Eigen::MatrixXd::Zero(2, 3)), std::invalid_argument);
  EXPECT_THROW(in_neighbours(make_adjacency(Topology::kRing, 3, false), 3), std::invalid_argument);
  EXPECT_THROW(in_neighbours(make_adjacency(Topology::kRing, 3, false), -1), std::invalid_argument);
}

TEST(Adjacency, TopologyNamesRoundTrip) {
  for (Topology topology :
       {Topology::kComplete, Topology::kRing, Topology::kPath, Topology::kStar}) {
    EXPECT_EQ(parse_topology(topology_name(topology)), topology);
  }
}

TEST(Connectivity, UndirectedCases) {
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kPath, 5, false)));
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kRing, 1, false)));
  // Two components: {0, 1} and {2, 3}.
  Eigen::MatrixXd split = Eigen::MatrixXd::Zero(4, 4);
  split(0, 1) = split(1, 0) = 1.0;
  split(2, 3) = split(3, 2) = 1.0;
  EXPECT_FALSE(is_connected(split));
}

TEST(Connectivity, DirectedSpanningTree) {
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kPath, 5, true)));
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kStar, 5, true)));
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kRing, 5, true)));
  // The reversed path: agent 0 hears 1, root is 4, still a spanning tree.
  EXPECT_TRUE(is_connected(make_adjacency(Topology::kPath, 5, true).transpose()));
  // Agents 0 and 1 are both roots (hear no one), 2 hears both: no single root reaches all.
  Eigen::MatrixXd two_roots = Eigen::MatrixXd::Zero(3, 3);
  two_roots(2, 0) = 1.0;
  two_roots(2, 1) = 1.0;
  EXPECT_FALSE(is_connected(two_roots));
  // A reversed star: the centre hears every leaf, but no leaf hears anyone.
  EXPECT_FALSE(is_connected(make_adjacency(Topology::kStar, 4, true).transpose()));
}

TEST(Connectivity, LeaderReachesAll) {
  const Eigen::MatrixXd path = make_adjacency(Topology::kPath, 4, true);
  EXPECT_TRUE(leader_reaches_all(path, Eigen::Vector4d(1, 0, 0, 0)));
  // Pinning the tail leaves 0..2 without the leader's information.
  EXPECT_FALSE(leader_reaches_all(path, Eigen::Vector4d(0, 0, 0, 1)));
  EXPECT_FALSE(leader_reaches_all(path, Eigen::Vector4d::Zero()));
  EXPECT_TRUE(leader_reaches_all(path.transpose(), Eigen::Vector4d(0, 0, 0, 2)));

  Eigen::MatrixXd split = Eigen::MatrixXd::Zero(4, 4);
  split(0, 1) = split(1, 0) = 1.0;
  split(2, 3) = split(3, 2) = 1.0;
  EXPECT_FALSE(leader_reaches_all(split, Eigen::Vector4d(1, 0, 0, 0)));
  EXPECT_TRUE(leader_reaches_all(split, Eigen::Vector4d(0, 1, 1, 0)));

  EXPECT_THROW(leader_reaches_all(path, Eigen::Vector3d(1, 0, 0)), std::invalid_argument);
  EXPECT_THROW(leader_reaches_all(path, Eigen::Vector4d(1, -1, 0, 0)), std::invalid_argument);
}

TEST(DelayMargin, RingAndPathMatchClosedForm) {
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(4);
  // 4-ring: lambda_max = 4, tau* = pi/8.
  const Eigen::MatrixXd ring = make_adjacency(Topology::kRing, 4, false);
  EXPECT_NEAR(lambda_max_pinned(ring, none), 4.0, 1e-12);
  EXPECT_NEAR(delay_margin_s(ring, none), kPi / 8.0, 1e-12);
  EXPECT_NEAR(delay_margin_s(ring, none), 0.3927, 5e-5);
  // 4-path: lambda_max = 2 - 2 cos(3 pi / 4) = 2 + sqrt 2.
  const Eigen::MatrixXd path = make_adjacency(Topology::kPath, 4, false);
  EXPECT_NEAR(lambda_max_pinned(path, none), 2.0 + std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(delay_margin_s(path, none), kPi / (2.0 * (2.0 + std::sqrt(2.0))), 1e-12);
  EXPECT_NEAR(delay_margin_s(path, none), 0.4601, 5e-5);
}

TEST(DelayMargin, UniformPinningShiftsSpectrum) {
  // L + I on the 4-ring: lambda_max = 4 + 1.
  const Eigen::MatrixXd ring = make_adjacency(Topology::kRing, 4, false);
  const Eigen::VectorXd pinning = Eigen::VectorXd::Ones(4);
  EXPECT_NEAR(lambda_max_pinned(ring, pinning), 5.0, 1e-12);
  EXPECT_NEAR(delay_margin_s(ring, pinning), kPi / (2.0 * 5.0), 1e-12);
  // A single pinned agent of a single-agent team: L + diag(b) = [2].
  EXPECT_NEAR(delay_margin_s(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Constant(1, 2.0)),
              kPi / 4.0, 1e-12);
}

TEST(DelayMargin, ZeroMatrixIsInfiniteAndDirectedThrows) {
  EXPECT_EQ(delay_margin_s(Eigen::MatrixXd::Zero(3, 3), Eigen::VectorXd::Zero(3)),
            std::numeric_limits<double>::infinity());
  const Eigen::MatrixXd directed = make_adjacency(Topology::kPath, 4, true);
  EXPECT_THROW(delay_margin_s(directed, Eigen::VectorXd::Zero(4)), std::invalid_argument);
  EXPECT_THROW(lambda_max_pinned(directed, Eigen::VectorXd::Zero(4)), std::invalid_argument);
  EXPECT_THROW(delay_margin_s(make_adjacency(Topology::kRing, 4, false), Eigen::VectorXd::Zero(3)),
               std::invalid_argument);
}

// Reference values from scipy.special.lambertw(x, 0) (SciPy 1.10), independent of this code.
TEST(LambertW, PrincipalBranchMatchesScipy) {
  using C = std::complex<double>;
  const std::vector<std::pair<C, C>> cases = {
      {C(-0.1), C(-0.11183255915896297, 0.0)},
      {C(-0.3), C(-0.4894022271802149, 0.0)},
      {C(-0.36777944117144235), C(-0.9768628655744274, 0.0)},
      {C(-0.5), C(-0.7940236323446893, 0.7701117505103791)},
      {C(-1.2), C(-0.19046298905767756, 1.439223535205852)},
      {C(-3.0), C(0.4669978579256601, 1.8217398230084245)},
      {C(-40.0), C(2.459697360085846, 2.373935386242521)},
      {C(0.5), C(0.35173371124919584, 0.0)},
      {C(2.0), C(0.8526055020137254, 0.0)},
      {C(1.0, 2.0), C(0.8237712167092305, 0.5329289867954417)},
  };
  for (const auto& [x, w] : cases) {
    const C got = lambert_w0(x);
    EXPECT_NEAR(got.real(), w.real(), 1e-12) << x;
    EXPECT_NEAR(got.imag(), w.imag(), 1e-12) << x;
  }
}

TEST(DelayMargin, GrowthRateIsTheRightmostRootAndCrossesZeroAtTheMargin) {
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(4);
  const Eigen::MatrixXd ring = make_adjacency(Topology::kRing, 4, false);
  // No delay: the slowest nonzero Laplacian eigenvalue (2 on the 4-ring) sets the decay.
  EXPECT_NEAR(delay_consensus_growth_rate(ring, none, 0.0), -2.0, 1e-12);
  // scipy: max over lambda in {2, 4} of Re lambertw(-lambda tau) / tau.
  EXPECT_NEAR(delay_consensus_growth_rate(ring, none, 0.16), -3.5031, 1e-4);
  EXPECT_NEAR(delay_consensus_growth_rate(ring, none, 0.30), -0.6349, 1e-4);
  EXPECT_NEAR(delay_consensus_growth_rate(ring, none, 0.50), 0.3456, 1e-4);
  // Zero exactly at tau* = pi / (2 lambda_max): the root is i pi / (2 tau*).
  EXPECT_NEAR(delay_consensus_growth_rate(ring, none, delay_margin_s(ring, none)), 0.0, 1e-9);
  // Every root satisfies its characteristic equation s + lambda e^{-s tau} = 0.
  const double tau = 0.25;
  const std::complex<double> s = lambert_w0(-4.0 * tau) / tau;
  EXPECT_LT(std::abs(s + 4.0 * std::exp(-s * tau)), 1e-12);
  EXPECT_EQ(delay_consensus_growth_rate(Eigen::MatrixXd::Zero(3, 3), Eigen::VectorXd::Zero(3), 0.1),
            -std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace formation
