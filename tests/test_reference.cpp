// Raw and filtered references (consensus.reference): a reference tracker follows its slot on
// the leader's path as given (raw, corners and all) or the consensus filter's virtual double
// integrator (filtered), and summary.json reports the error against the raw path
// (tracking_*) and against the tracked reference (reference_*). Seed 002's square and seed
// 004's hexagon claims against the raw path, as the papers state them.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

scenario::Scenario seed(const std::string& name, const std::vector<std::string>& sets = {}) {
  return scenario::load_scenario(
      std::string(FORMATION_SOURCE_DIR) + "/configs/seeds/" + name + ".yaml", sets);
}

struct Errors {
  Summary summary;
  double raw_mse_after = 0.0;        // mean of tracking_rms^2 (against the raw path) from `from_s`
  double reference_mse_after = 0.0;  // the same against the tracked reference
};

Errors run(const scenario::Scenario& sc, double from_s = 0.0) {
  Simulator sim(scenario::make_sim_setup(sc));
  MetricsAccumulator acc(sc.dt_s, static_cast<int>(sc.robot_count));
  for (int i = 0; i < sim.robot_count(); ++i) acc.set_input_max(i, sim.setup().robots[i].input_max);
  Errors e;
  long n = 0;
  std::vector<PlantInput> inputs(static_cast<std::size_t>(sc.robot_count));
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    for (int i = 0; i < sim.robot_count(); ++i) inputs[i] = r.robots[i].input;
    acc.add(r.t_s, r.metrics, inputs);
    if (r.t_s >= from_s) {
      e.raw_mse_after += r.metrics.tracking_rms_m * r.metrics.tracking_rms_m;
      e.reference_mse_after += r.metrics.reference_rms_m * r.metrics.reference_rms_m;
      ++n;
    }
  }
  e.raw_mse_after /= static_cast<double>(n);
  e.reference_mse_after /= static_cast<double>(n);
  e.summary = acc.summary();
  return e;
}

// Raw: the tracker's reference is its slot, so the two errors are one. Filtered: the virtual
// reference rounds the hexagon's corners (and starts the tracker on the path), so the robot is
// far closer to what it tracks than to the raw path.
TEST(Reference, RawTracksTheSlotAndFilteredTheVirtualReference) {
  const Errors raw = run(seed("seed004_fl_smc"));
  EXPECT_EQ(raw.summary.rms_reference_error, raw.summary.rms_tracking_error);
  const Errors filtered = run(seed("seed004_fl_smc", {"consensus.reference=filtered"}), 75.0);
  EXPECT_LT(filtered.reference_mse_after, 0.8 * filtered.raw_mse_after);
  // A command tracker has no virtual reference: its reference is its slot in both modes.
  const scenario::Scenario line =
      scenario::load_scenario(std::string(FORMATION_SOURCE_DIR) + "/configs/default.yaml");
  const Errors command = run(line);
  EXPECT_EQ(command.summary.rms_reference_error, command.summary.rms_tracking_error);
}

// Seed 004 (section 7.1): the FLNN's better response is at the hexagon's corners. Measured over
// 75-150 s (the FLNN on from 75 s), mean square error against the raw hexagon:
// - tracking the raw hexagon: FLNN 6.68e-4, FL + SMC 3.15e-3 m^2, ratio 0.21;
// - tracking the filtered reference, measured against the raw hexagon: ratio 0.43 (the filter's
//   own corner-cutting, the same for both, dilutes the difference), against the filtered
//   reference it tracks: 0.10 (tests/test_seed004.cpp's claim test).
TEST(Reference, Seed004FlnnBeatsFlSmcOnTheRawHexagon) {
  const Errors nn = run(seed("seed004_flnn"), 75.0);
  const Errors smc = run(seed("seed004_fl_smc"), 75.0);
  EXPECT_LT(nn.raw_mse_after, 0.3 * smc.raw_mse_after)
      << nn.raw_mse_after << " vs " << smc.raw_mse_after;
  const std::vector<std::string> filtered = {"consensus.reference=filtered"};
  const Errors nn_f = run(seed("seed004_flnn", filtered), 75.0);
  const Errors smc_f = run(seed("seed004_fl_smc", filtered), 75.0);
  const double against_raw = nn_f.raw_mse_after / smc_f.raw_mse_after;
  const double against_reference = nn_f.reference_mse_after / smc_f.reference_mse_after;
  EXPECT_GT(against_raw, 0.3);
  EXPECT_LT(against_raw, 0.6);
  EXPECT_LT(against_reference, 0.2);
}

// Seed 002 (Table II): under +30 % parameters MRAC tracks the 30 m square better than the LQI.
// Against the raw square, tracked raw within the motors' 24 V (both saturate at the corners):
// mean square error 7.43e-3 m^2 against 2.03e-2 m^2.
TEST(Reference, Seed002MracBeatsLqiOnTheRawSquare) {
  const Errors mrac = run(seed("seed002_mrac"));
  const Errors lqi = run(seed("seed002_lqi_fast"));
  EXPECT_LT(mrac.summary.mse, 0.5 * lqi.summary.mse)
      << mrac.summary.mse << " vs " << lqi.summary.mse;
  EXPECT_GT(mrac.summary.saturated_steps, 0);
}

TEST(Reference, ModeIsReadWrittenAndCheckedForTheDoubleOrder) {
  const scenario::Scenario sc = seed("seed004_flnn");
  EXPECT_EQ(sc.consensus.reference, ReferenceMode::kRaw);
  const scenario::Scenario again = scenario::parse_scenario(scenario::to_yaml(sc), "resolved.yaml");
  EXPECT_EQ(again.consensus.reference, ReferenceMode::kRaw);
  EXPECT_THROW(seed("seed004_flnn", {"consensus.reference=smooth"}), scenario::ScenarioError);
  // Single-integrator consensus has no virtual reference to choose.
  EXPECT_THROW(scenario::load_scenario(
                   std::string(FORMATION_SOURCE_DIR) + "/configs/seed000_triangle_line.yaml",
                   {"consensus.reference=raw"}),
               scenario::ScenarioError);
}

}  // namespace
}  // namespace formation
