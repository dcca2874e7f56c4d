// Experiments that must agree with theory (issue 4, item 7), on point plants so that the
// model is exactly the theory's.

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "core/graph.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

namespace fs = std::filesystem;

std::string temp_dir() {
  char tmpl[] = "/tmp/formation-theory-XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d ? d : "/tmp";
}

// The delay sweep through the real command: the zero crossing of the formation error's growth
// rate against the symmetric uniform delay is pi / (2 lambda_max(L)) within 2 %.
// With rate_tracks_theory, the measured growth rate at every delay of the grid is also within
// 0.01 1/s + 3 % of the rightmost characteristic root (sweep.json theory.growth_rate), and it is
// monotone on both sides of the delay where that root is lowest: falling while the roots are
// real, rising once they are complex, up to and past the critical delay.
void expect_critical_delay(const std::string& config, double theory_s, bool rate_tracks_theory) {
  const std::string dir = temp_dir();
  const std::string cmd = std::string(FORMATION_BIN_DIR) + "/formation sweep " + FORMATION_SOURCE_DIR +
                          "/configs/" + config + " --vary network.delay_s=0:0.02:0.6 --metric formation_growth_rate" +
                          " --quiet --no-plot --out " + dir + "/sweep";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream in(dir + "/sweep/sweep.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  ASSERT_TRUE(meta.contains("theory"));
  EXPECT_NEAR(meta["theory"]["critical_delay_s"].get<double>(), theory_s, 1e-4);
  ASSERT_TRUE(meta.contains("measured")) << "no sign change of the growth rate in the grid";
  const double measured = meta["measured"]["critical_delay_s"];
  EXPECT_NEAR(measured, theory_s, 0.02 * theory_s);
  // Converges clearly below, diverges clearly above.
  std::ifstream csv(dir + "/sweep/sweep.csv");
  std::string line;
  std::getline(csv, line);
  int below = 0, above = 0;
  std::vector<double> measured_rates;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    const double delay = std::stod(cells[1]);
    const double rate = std::stod(cells[3 + 16]);  // formation_growth_rate column
    measured_rates.push_back(rate);
    if (delay < 0.9 * theory_s) {
      EXPECT_LT(rate, 0.0) << "delay " << delay;
      ++below;
    }
    if (delay > 1.1 * theory_s) {
      EXPECT_GT(rate, 0.0) << "delay " << delay;
      ++above;
    }
  }
  EXPECT_GT(below, 5);
  EXPECT_GT(above, 3);
  const nlohmann::json& predicted = meta["theory"]["growth_rate"]["points"];
  ASSERT_EQ(predicted.size(), measured_rates.size());
  if (rate_tracks_theory) {
    std::size_t lowest = 0;
    for (std::size_t k = 0; k < predicted.size(); ++k) {
      const double p = predicted[k]["formation_growth_rate"];
      EXPECT_NEAR(measured_rates[k], p, 0.01 + 0.03 * std::abs(p))
          << "delay " << predicted[k]["delay_s"];
      if (p < predicted[lowest]["formation_growth_rate"].get<double>()) lowest = k;
    }
    EXPECT_GT(lowest, 3u);
    EXPECT_LT(lowest + 10, predicted.size());
    for (std::size_t k = 1; k < measured_rates.size(); ++k) {
      if (k <= lowest) {
        EXPECT_LT(measured_rates[k], measured_rates[k - 1]) << "delay " << predicted[k]["delay_s"];
      } else {
        EXPECT_GT(measured_rates[k], measured_rates[k - 1]) << "delay " << predicted[k]["delay_s"];
      }
    }
  }
  fs::remove_all(dir);
}

TEST(Theory, SymmetricDelayCriticalValueRing4) {
  expect_critical_delay("delay_ring4.yaml", kPi / 8.0, true);
}

TEST(Theory, SymmetricDelayCriticalValuePath4) {
  // Not rate_tracks_theory: at 0.28-0.32 s the path's two slowest modes decay at close rates
  // (-0.73 and -1.00 1/s at 0.30 s) and a 30 s run's fit sees both (-0.88 measured).
  expect_critical_delay("delay_path4.yaml", kPi / (2.0 * (2.0 + std::sqrt(2.0))), false);
}

const char* kPointsYaml = R"(
time: {dt_s: 0.01, duration_s: 80}
robots:
  count: 4
  plant: {model: single_integrator}
  initial: [{x: 1.0, y: 0.0}, {x: -0.5, y: 0.3}, {x: 2.0, y: -1.0}, {x: 0.0, y: 0.5}]
graph: {topology: path}
formation: {shape: explicit, offsets: [[0, 0], [0, 0], [0, 0], [0, 0]]}
leader: {trajectory: line, start_m: [0, 0], velocity_mps: [0, 0]}
consensus: {order: single, kp: 0}
network: {applies_to: [neighbour]}
)";

// Pure transmission delay x_i' = sum_j a_ij (x_j(t - tau) - x_i(t)) on an undirected graph:
// bounded for every delay, and the agreement is sum_i (1 + tau d_i) x_i(0) / sum_i (1 + tau d_i)
// (the invariant sum_i x_i + sum_ij a_ij int_{t - tau}^t x_j with a constant initial history).
TEST(Theory, PureTransmissionDelayAgreesOnTheWeightedAverage) {
  for (double tau : {0.1, 0.5, 1.0, 2.0}) {
    const scenario::Scenario sc =
        scenario::parse_scenario(kPointsYaml, "points.yaml", {"network.delay_s=" + std::to_string(tau)});
    Simulator sim(scenario::make_sim_setup(sc));
    const Eigen::VectorXd degree = sc.adjacency.rowwise().sum();
    double num_x = 0.0, num_y = 0.0, den = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double w = 1.0 + tau * degree(i);
      num_x += w * sc.initial_poses[i].x;
      num_y += w * sc.initial_poses[i].y;
      den += w;
    }
    double max_spread = 0.0;
    while (!sim.done()) {
      const StepRecord& r = sim.step();
      for (const auto& robot : r.robots) {
        max_spread = std::max(max_spread, std::abs(robot.output.position.x()));
      }
    }
    const StepRecord& f = sim.final_record();
    EXPECT_LE(max_spread, 2.0 + 1e-9) << "tau " << tau << ": not bounded by the initial hull";
    double worst = 0.0;
    for (int i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(f.robots[i].output.position.x() - num_x / den));
    }
    std::printf("tau %.1f s: agreement predicted x = %.6f, worst robot off by %.2g\n", tau, num_x / den, worst);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(f.robots[i].output.position.x(), num_x / den, 1e-3) << "tau " << tau << " robot " << i;
      EXPECT_NEAR(f.robots[i].output.position.y(), num_y / den, 1e-3) << "tau " << tau << " robot " << i;
    }
    // Without the delay weighting the plain average would be wrong by more than the tolerance.
    EXPECT_GT(std::abs(num_x / den - 0.625), 1e-3 * (tau > 0.05));
  }
}

// Discrete-time consensus x(k+1) = W(k) x(k), W(k) = I - h L(k), where every undirected edge
// independently loses its messages (both directions) with probability p at each step. The
// mean-square disagreement E|y(k)|^2, y = x - mean(x), follows Y(k+1) = E[W (x) W] Y(k)
// exactly. Compare the Monte-Carlo mean over seeds against it.
TEST(Theory, BernoulliLossMeanSquareDecayFollowsTheSecondMoment) {
  const double p = 0.3;
  const double h = 0.1;
  const int steps = 40;
  const int seeds = 4000;
  std::ostringstream yaml;
  yaml << "time: {dt_s: " << h << ", duration_s: " << h * steps << R"(}
robots:
  count: 4
  plant: {model: single_integrator}
  initial: [{x: 1.0, y: 0.0}, {x: -0.5, y: 0.0}, {x: 2.0, y: 0.0}, {x: 0.0, y: 0.0}]
graph: {topology: ring}
formation: {shape: explicit, offsets: [[0, 0], [0, 0], [0, 0], [0, 0]]}
leader: {trajectory: line, start_m: [0, 0], velocity_mps: [0, 0]}
consensus: {order: single, kp: 0}
network: {applies_to: [neighbour], loss: bernoulli, loss_p: )"
       << p << ", on_loss: drop, symmetric_links: true}\n";
  const int n = 4;
  std::vector<double> mc(steps + 1, 0.0), mc_sq(steps + 1, 0.0);
  Eigen::MatrixXd adjacency;
  for (int s = 0; s < seeds; ++s) {
    const scenario::Scenario sc = scenario::parse_scenario(yaml.str(), "loss.yaml", {"seed=" + std::to_string(100 + s)});
    adjacency = sc.adjacency;
    Simulator sim(scenario::make_sim_setup(sc));
    for (int k = 0; k <= steps; ++k) {
      const StepRecord& r = k < steps ? sim.step() : sim.final_record();
      double mean = 0.0;
      for (const auto& robot : r.robots) mean += robot.output.position.x() / n;
      double y2 = 0.0;
      for (const auto& robot : r.robots) y2 += std::pow(robot.output.position.x() - mean, 2);
      mc[k] += y2 / seeds;
      mc_sq[k] += y2 * y2 / seeds;
    }
  }
  // E[W (x) W] = I(x)I - h q (L(x)I + I(x)L) + h^2 (q^2 L(x)L + q (1 - q) sum_e L_e(x)L_e), q = 1 - p.
  const double q = 1.0 - p;
  const Eigen::MatrixXd L = laplacian(adjacency);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  auto kron = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    Eigen::MatrixXd k(a.rows() * b.rows(), a.cols() * b.cols());
    for (int i = 0; i < a.rows(); ++i)
      for (int j = 0; j < a.cols(); ++j) k.block(i * b.rows(), j * b.cols(), b.rows(), b.cols()) = a(i, j) * b;
    return k;
  };
  Eigen::MatrixXd edge_sum = Eigen::MatrixXd::Zero(n * n, n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (adjacency(i, j) == 0.0) continue;
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      d(i) = 1.0;
      d(j) = -1.0;
      const Eigen::MatrixXd le = adjacency(i, j) * d * d.transpose();
      edge_sum += kron(le, le);
    }
  }
  const Eigen::MatrixXd EWW = kron(I, I) - h * q * (kron(L, I) + kron(I, L)) + h * h * (q * q * kron(L, L) + q * (1 - q) * edge_sum);
  Eigen::VectorXd x0(n);
  x0 << 1.0, -0.5, 2.0, 0.0;
  const Eigen::VectorXd y0 = x0.array() - x0.mean();
  Eigen::MatrixXd Y0 = y0 * y0.transpose();
  Eigen::VectorXd vecY = Eigen::Map<Eigen::VectorXd>(Y0.data(), n * n);
  for (int k = 0; k <= steps; ++k) {
    const Eigen::Map<const Eigen::MatrixXd> Y(vecY.data(), n, n);
    const double predicted = Y.trace();
    const double sem = std::sqrt(std::max(0.0, mc_sq[k] - mc[k] * mc[k]) / seeds);
    if (k % 10 == 0) {
      std::printf("step %2d: E|y|^2 predicted %.6g, Monte-Carlo %.6g +/- %.2g (%d seeds)\n", k, predicted, mc[k],
                  sem, seeds);
      EXPECT_NEAR(mc[k], predicted, 4.0 * sem + 1e-12) << "step " << k << ", predicted " << predicted;
    }
    vecY = EWW * vecY;
  }
  // And the decay rate is not the loss-free one: E[W] alone would predict a faster decay.
  const Eigen::MatrixXd W = I - h * L;
  Eigen::VectorXd y_free = y0;
  for (int k = 0; k < steps; ++k) y_free = W * y_free;
  EXPECT_GT(mc[steps], 2.0 * y_free.squaredNorm());
}

}  // namespace
}  // namespace formation
