// Sensor noise and quantisation (core/model/sensor.hpp): what the controller reads of the true
// state, seeded per (robot, entry, step), and what it does to a closed loop.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/model/plants.hpp"
#include "core/model/sensor.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

std::unique_ptr<Plant> wmr() { return std::make_unique<DynamicWmrPlant>(DynamicWmrParams{}); }

PlantState wmr_state() {
  PlantState x(5);
  x << 1.5, -2.0, 0.7, 0.3, -0.2;  // x_m, y_m, theta_rad, Theta_mps, Omega_radps
  return x;
}

TEST(Sensor, EntryKindsComeFromTheUnitSuffix) {
  EXPECT_EQ(sensor_kind("x_m"), SensorKind::kPosition);
  EXPECT_EQ(sensor_kind("theta_rad"), SensorKind::kAngle);
  EXPECT_EQ(sensor_kind("Theta_mps"), SensorKind::kVelocity);
  EXPECT_EQ(sensor_kind("phiR_dot_radps"), SensorKind::kAngularVelocity);
  EXPECT_EQ(sensor_kind("Omega_radps"), SensorKind::kAngularVelocity);
  EXPECT_EQ(sensor_kind("i_A"), SensorKind::kOther);
}

// Each entry gets the spread of its kind, zero mean, no correlation between entries, and the
// same draw for the same (seed, robot, step): 40 000 steps, bounds of about 4 standard errors.
TEST(Sensor, NoiseHasTheSpreadOfItsKindAndRepeats) {
  SensorConfig c;
  c.noise_std = {0.02, 0.01, 0.05, 0.03};
  const SensorModel sensor(wmr(), c, 7, 3);
  const std::vector<double> expected = {0.02, 0.02, 0.01, 0.05, 0.03};
  const PlantState x = wmr_state();
  const long n = 40000;
  std::vector<double> sum(5, 0.0), sum_sq(5, 0.0);
  double cross = 0.0;  // x-noise times y-noise
  for (long k = 0; k < n; ++k) {
    const PlantState d = sensor.measure(k, x) - x;
    for (int e = 0; e < 5; ++e) {
      sum[e] += d(e);
      sum_sq[e] += d(e) * d(e);
    }
    cross += d(0) * d(1);
  }
  for (int e = 0; e < 5; ++e) {
    const double mean = sum[e] / n;
    const double sd = std::sqrt(sum_sq[e] / n - mean * mean);
    EXPECT_LT(std::abs(mean), 4.0 * expected[e] / std::sqrt(static_cast<double>(n))) << e;
    EXPECT_NEAR(sd, expected[e], 0.02 * expected[e]) << e;  // 4 standard errors: 0.014 sd
  }
  EXPECT_LT(std::abs(cross / n), 4.0 * 0.02 * 0.02 / std::sqrt(static_cast<double>(n)));
  // A pure function of (seed, robot, step): the same again, another robot or seed differs.
  EXPECT_EQ(sensor.measure(123, x), SensorModel(wmr(), c, 7, 3).measure(123, x));
  EXPECT_NE(sensor.measure(123, x)(0), SensorModel(wmr(), c, 7, 4).measure(123, x)(0));
  EXPECT_NE(sensor.measure(123, x)(0), SensorModel(wmr(), c, 8, 3).measure(123, x)(0));
  EXPECT_NE(sensor.measure(123, x)(0), sensor.measure(124, x)(0));
}

TEST(Sensor, QuantisationRoundsToTheStepAfterTheNoise) {
  SensorConfig c;
  c.quantization = {0.01, 0.002, 0.0, 0.0};
  const SensorModel sensor(wmr(), c, 1, 0);
  const PlantState x = wmr_state();
  const PlantState m = sensor.measure(5, x);
  // Nearest multiple: 1.5 and -2.0 stay, 0.7 rad -> 0.7 (350 steps), velocities untouched.
  EXPECT_DOUBLE_EQ(m(0), 1.5);
  EXPECT_DOUBLE_EQ(m(1), -2.0);
  EXPECT_DOUBLE_EQ(m(2), 0.002 * 350);
  EXPECT_EQ(m(3), x(3));
  EXPECT_EQ(m(4), x(4));
  PlantState y = x;
  y(0) = 1.2345;
  EXPECT_DOUBLE_EQ(sensor.measure(5, y)(0), 0.01 * 123);
  // With noise: every position reading is on the grid and within half a step of truth + noise.
  c.noise_std.position_m = 0.003;
  const SensorModel noisy(wmr(), c, 1, 0);
  SensorConfig noise_only = c;
  noise_only.quantization = {};
  const SensorModel raw(wmr(), noise_only, 1, 0);
  for (long k = 0; k < 200; ++k) {
    const double q = noisy.measure(k, y)(0);
    EXPECT_NEAR(q / 0.01, std::round(q / 0.01), 1e-9);
    EXPECT_LE(std::abs(q - raw.measure(k, y)(0)), 0.005 + 1e-12);
  }
}

scenario::Scenario default_with(const std::vector<std::string>& sets) {
  return scenario::load_scenario(std::string(FORMATION_SOURCE_DIR) + "/configs/default.yaml", sets);
}

Summary simulate(const scenario::Scenario& sc) {
  Simulator sim(scenario::make_sim_setup(sc));
  return run_to_end(sim);
}

// The default formation converges to rounding level with ideal sensors; with 1 cm position and
// 0.01 rad heading noise it holds a residual error of that order, and twice the noise about
// doubles it (the loop is linear in the noise near the formation).
TEST(Sensor, NoisyFormationHoldsAnErrorOfTheNoiseLevel) {
  const Summary ideal = simulate(default_with({}));
  EXPECT_LT(ideal.final_formation_error, 1e-9);
  auto noisy = [](double sd) {
    const std::string v = std::to_string(sd);
    return simulate(default_with(
        {"robots.sensors.noise.position_m=" + v, "robots.sensors.noise.angle_rad=" + v}));
  };
  const Summary one = noisy(0.01);
  const Summary two = noisy(0.02);
  EXPECT_GT(one.final_formation_error, 1e-4);
  EXPECT_LT(one.final_formation_error, 0.02);
  EXPECT_NEAR(two.final_formation_error / one.final_formation_error, 2.0, 0.2);
  // The run is seeded: the same scenario measures the same noise.
  EXPECT_EQ(noisy(0.01).final_formation_error, one.final_formation_error);
}

TEST(Sensor, ScenarioKeysRoundTripAndBadValuesAreRefused) {
  const scenario::Scenario sc = default_with(
      {"robots.sensors.noise.velocity_mps=0.05", "robots.sensors.quantization.angle_rad=0.001"});
  EXPECT_EQ(sc.sensors.noise_std.velocity_mps, 0.05);
  EXPECT_EQ(sc.sensors.quantization.angle_rad, 0.001);
  const scenario::Scenario again = scenario::parse_scenario(scenario::to_yaml(sc), "resolved.yaml");
  EXPECT_EQ(again.sensors.noise_std.velocity_mps, 0.05);
  EXPECT_EQ(again.sensors.quantization.angle_rad, 0.001);
  EXPECT_FALSE(scenario::agents_see_truth(sc));  // the monitor must record the true states
  EXPECT_TRUE(scenario::agents_see_truth(default_with({})));
  try {
    (void)default_with({"robots.sensors.noise.position_m=-0.1"});
    FAIL() << "a negative noise was accepted";
  } catch (const scenario::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("robots.sensors.noise.position_m"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)default_with({"robots.sensors.noise.pos_m=0.1"}), scenario::ScenarioError);
}

}  // namespace
}  // namespace formation
