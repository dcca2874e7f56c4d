// Actuator limits (robots.plant.input_max): the plant applies at most the limit, the seed-002
// trackers' anti-windup, and the scenario keys.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/model/plant.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

// The seed 002 configs, tracking the consensus filter's reference (they track the raw square by
// default; the numbers below were measured on the filtered one).
scenario::Scenario seed002(const std::string& name, std::vector<std::string> sets = {}) {
  sets.insert(sets.begin(), "consensus.reference=filtered");
  return scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/seeds/" + name + ".yaml", sets);
}

Summary simulate(const scenario::Scenario& sc) {
  Simulator sim(scenario::make_sim_setup(sc));
  return run_to_end(sim);
}

TEST(Actuators, SaturateClampsEachEntryToItsLimit) {
  PlantInput u = make_plant_input(30.0, -7.0);
  EXPECT_TRUE(saturate(u, make_plant_input(24.0, 5.0)));
  EXPECT_EQ(u, make_plant_input(24.0, -5.0));
  PlantInput inside = make_plant_input(3.0, -4.0);
  EXPECT_FALSE(saturate(inside, make_plant_input(24.0, 5.0)));
  EXPECT_EQ(inside, make_plant_input(3.0, -4.0));
  EXPECT_FALSE(saturate(inside, PlantInput()));  // no limit
}

// seed002_mrac.yaml (24 V motors): started from rest on a 3 m/s square, MRAC asks for up to
// 1.2 kV; the plant never gets more than 24 V, and summary's saturated_steps counts the steps.
TEST(Actuators, PlantNeverGetsMoreThanItsLimit) {
  const scenario::Scenario sc = seed002("seed002_mrac");
  ASSERT_EQ(scenario::make_input_max(sc, 0), make_plant_input(24.0, 24.0));
  Simulator sim(scenario::make_sim_setup(sc));
  long asked_more = 0;
  double max_asked = 0.0, max_applied = 0.0;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    const RobotRecord& rr = r.robots[0];
    max_asked = std::max(max_asked, rr.input.cwiseAbs().maxCoeff());
    max_applied = std::max(max_applied, rr.applied.cwiseAbs().maxCoeff());
    if (rr.input.cwiseAbs().maxCoeff() > 24.0) ++asked_more;
  }
  EXPECT_GT(max_asked, 1000.0);  // measured 1199 V
  EXPECT_EQ(max_applied, 24.0);
  EXPECT_GT(asked_more, 10);
  EXPECT_EQ(simulate(sc).saturated_steps, asked_more);
  EXPECT_EQ(simulate(seed002("seed002_mrac", {"robots.plant.input_max=[]"})).saturated_steps, 0);
}

// At 12 V the perturbed LQI robot needs most of its supply (9.4 V median) and saturates often;
// the integral's anti-windup (conditioning) keeps it from winding up: measured 1434 saturated
// steps and an rms tracking error 0.1 % above the unlimited run's; with the integral left free
// (no anti-windup, measured once) 5837 steps and 0.4 %.
TEST(Actuators, LqiAntiWindupKeepsTheRobotOutOfSaturation) {
  const Summary free = simulate(seed002("seed002_lqi_fast", {"robots.plant.input_max=[]"}));
  const Summary limited = simulate(seed002("seed002_lqi_fast", {"robots.plant.input_max=12"}));
  EXPECT_GT(limited.saturated_steps, 100);
  EXPECT_LT(limited.saturated_steps, 2500);
  EXPECT_LT(limited.rms_tracking_error, 1.002 * free.rms_tracking_error);
}

// A stiff reference (kp = 25, kv = 10) asks for 1e5 V at the square's first corner: without a
// limit MRAC diverges; within 24 V, with its adaptation held while saturated, it tracks.
TEST(Actuators, StiffReferenceIsTrackedWithinTheVoltage) {
  const std::vector<std::string> stiff = {"consensus.kp=25", "consensus.kv=10"};
  std::vector<std::string> unlimited = stiff;
  unlimited.push_back("robots.plant.input_max=[]");
  const Summary diverged = simulate(seed002("seed002_mrac", unlimited));
  EXPECT_FALSE(std::isfinite(diverged.rms_tracking_error) && diverged.rms_tracking_error < 1.0);
  const Summary s = simulate(seed002("seed002_mrac", stiff));
  EXPECT_GT(s.saturated_steps, 100);
  EXPECT_LT(s.final_tracking_error, 1e-6);  // measured 1.3e-14 m
}

TEST(Actuators, LimitsAreCheckedAndRoundTrip) {
  const scenario::Scenario sc = seed002("seed002_lqi", {"robots.plant.input_max=[10, 20]"});
  EXPECT_EQ(scenario::make_input_max(sc, 0), make_plant_input(10.0, 20.0));
  const scenario::Scenario again = scenario::parse_scenario(scenario::to_yaml(sc), "resolved.yaml");
  EXPECT_EQ(again.plant.input_max, (std::vector<double>{10.0, 20.0}));
  EXPECT_THROW(seed002("seed002_lqi", {"robots.plant.input_max=[1, 2, 3]"}),
               scenario::ScenarioError);
  EXPECT_THROW(seed002("seed002_lqi", {"robots.plant.input_max=-1"}), scenario::ScenarioError);
  EXPECT_THROW(seed002("seed002_lqi", {"robots.plant.input_max=0"}), scenario::ScenarioError);
}

}  // namespace
}  // namespace formation
