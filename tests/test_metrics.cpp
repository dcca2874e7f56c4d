// Metrics against hand-computed cases.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/graph.hpp"
#include "core/metrics/metrics.hpp"

namespace formation {
namespace {

TEST(Metrics, EdgesFollowTheAdjacency) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3, 3);
  a(0, 1) = 1.0;
  a(2, 0) = 0.5;
  const auto edges = graph_edges(a);
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_EQ(edges[0], std::make_pair(0, 1));
  EXPECT_EQ(edges[1], std::make_pair(2, 0));
}

TEST(Metrics, StepMetricsByHand) {
  // Robot 0 is 3-4-5 off its desired point, robot 1 is on it.
  const std::vector<Vec2> p = {{3.0, 4.0}, {10.0, 0.0}};
  const std::vector<Vec2> d = {{0.0, 0.0}, {10.0, 0.0}};
  const std::vector<std::pair<int, int>> edges = {{0, 1}, {1, 0}};
  const StepMetrics m = compute_step_metrics(p, d, edges);
  EXPECT_DOUBLE_EQ(m.tracking_max_m, 5.0);
  EXPECT_DOUBLE_EQ(m.tracking_mean_m, 2.5);
  EXPECT_DOUBLE_EQ(m.tracking_rms_m, std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(m.formation_rms_m, 5.0);  // both directed edges see the same 5 m error
  EXPECT_DOUBLE_EQ(m.formation_max_m, 5.0);
  // errors (3,4) and (0,0), mean (1.5, 2): deviations 2.5 each
  EXPECT_DOUBLE_EQ(m.consensus_disagreement_m, 2.5);
}

TEST(Metrics, CommonOffsetIsNoFormationError) {
  const std::vector<Vec2> p = {{1.0, 1.0}, {2.0, 1.0}, {1.0, 2.0}};
  const std::vector<Vec2> d = {{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}};
  const auto edges = graph_edges(make_adjacency(Topology::kComplete, 3, false));
  const StepMetrics m = compute_step_metrics(p, d, edges);
  EXPECT_NEAR(m.formation_rms_m, 0.0, 1e-15);
  EXPECT_NEAR(m.consensus_disagreement_m, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.tracking_rms_m, std::sqrt(2.0));
}

// e(t) = exp(-t) sampled at dt: trapezoidal integrals against the exact ones.
TEST(Metrics, IndicesOfAnExponentialDecay) {
  const double dt = 1e-3;
  const int steps = 10000;  // 10 s
  MetricsAccumulator acc(dt, 1);
  PlantInput u(2);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    StepMetrics m;
    m.tracking_mean_m = m.tracking_rms_m = m.tracking_max_m = std::exp(-t);
    m.formation_rms_m = m.formation_max_m = 2.0 * std::exp(-t);
    u << 1.0, (k % 2 == 0 ? 1.0 : -1.0);
    std::vector<PlantInput> inputs = {u};
    acc.add(t, m, k < steps ? std::span<const PlantInput>(inputs) : std::span<const PlantInput>());
  }
  const Summary s = acc.summary();
  const double e10 = std::exp(-10.0);
  EXPECT_EQ(s.steps, steps);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 10.0);
  EXPECT_NEAR(s.iae, 1.0 - e10, 1e-6);                        // int e dt
  EXPECT_NEAR(s.ise, 0.5 * (1.0 - std::exp(-20.0)), 1e-6);    // int e^2 dt
  EXPECT_NEAR(s.itae, 1.0 - 11.0 * e10, 1e-6);                // int t e dt
  EXPECT_NEAR(s.max_tracking_error, 1.0, 1e-15);
  EXPECT_NEAR(s.max_formation_error, 2.0, 1e-15);
  EXPECT_NEAR(s.final_formation_error, 2.0 * e10, 1e-12);
  // settling into 2 % of the peak: exp(-t) <= 0.02 from t = ln 50 = 3.912 s
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_NEAR(*s.settling_time_s, std::log(50.0), dt);
  ASSERT_TRUE(s.formation_settling_time_s.has_value());
  EXPECT_NEAR(*s.formation_settling_time_s, std::log(50.0), dt);
  // effort: |u|^2 = 2 over 10 s; chattering: |du| = 2 per step after the first
  EXPECT_NEAR(s.control_effort, 20.0, 1e-9);
  EXPECT_NEAR(s.chattering, 2.0 * (steps - 1), 1e-9);
  // MSE is the sample mean of e^2
  double mse = 0.0;
  for (int k = 0; k <= steps; ++k) mse += std::exp(-2.0 * k * dt);
  EXPECT_NEAR(s.mse, mse / (steps + 1), 1e-15);
}

TEST(Metrics, NeverSettlingIsReported) {
  MetricsAccumulator acc(0.1, 1);
  for (int k = 0; k < 10; ++k) {
    StepMetrics m;
    m.tracking_rms_m = 1.0 + 0.1 * k;  // grows
    acc.add(0.1 * k, m, {});
  }
  EXPECT_FALSE(acc.summary().settling_time_s.has_value());
}

}  // namespace
}  // namespace formation
