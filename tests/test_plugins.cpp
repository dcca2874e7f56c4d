// Plugins (core/plugin.hpp): the example's tracker and consensus law loaded from a scenario,
// used in `formation sim`'s engine and written back in the resolved scenario; plugins that
// must be refused, with the reason.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/plugin.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/plugins.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

const std::string kExample = std::string(FORMATION_SOURCE_DIR) + "/examples/plugin/scenario.yaml";

std::vector<std::string> with_plugin(const std::string& library) {
  return {"plugins=[" + library + "]"};
}

std::string load_error(const std::string& library) {
  try {
    scenario::load_scenario(kExample, with_plugin(library));
  } catch (const scenario::ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(Plugins, ExampleKindsRunInTheSimulatorAndHoldTheFormation) {
  const scenario::Scenario sc = scenario::load_scenario(kExample, with_plugin(EXAMPLE_PLUGIN));
  ASSERT_EQ(sc.plugins.size(), 1u);
  EXPECT_EQ(sc.tracker.type, "pd_reference");
  EXPECT_EQ(sc.consensus_law, "saturated");
  EXPECT_EQ(sc.consensus_law_params.numbers("max_norm"), std::vector<double>{2.0});
  EXPECT_EQ(sc.tracker.params.numbers("kd_1ps"), std::vector<double>{6.0});
  const auto run = [](const scenario::Scenario& s) {
    Simulator sim(scenario::make_sim_setup(s));
    return run_to_end(sim);
  };
  const Summary s = run(sc);
  EXPECT_EQ(s.steps, sc.steps());
  // Starting up to 4 m from their places, the robots reach the square within the 20 s.
  EXPECT_GT(s.max_formation_error, 1.0);
  EXPECT_LT(s.final_formation_error, 0.01);
  EXPECT_LT(s.final_tracking_error, 0.01);
  // Below the circle's own 0.82 m/s^2 the law's limit is felt: they never settle.
  const Summary tight = run(scenario::load_scenario(
      kExample, {with_plugin(EXAMPLE_PLUGIN)[0], "consensus.max_norm=0.8"}));
  EXPECT_GT(tight.final_formation_error, 1.0);
}

TEST(Plugins, TheLawLimitsTheCommandWhereTheLinearOneDoesNot) {
  scenario::Scenario sc = scenario::load_scenario(kExample, with_plugin(EXAMPLE_PLUGIN));
  LeaderState leader;
  PlantOutput far;
  far.position = Vec2(10.0, -7.0);
  const auto command = [&](const scenario::Scenario& s) {
    auto agent = scenario::make_agent(s, 0);
    const AgentShared self = agent->share(leader, far);
    return agent->consensus_command(self, {}).norm();
  };
  EXPECT_NEAR(command(sc), 2.0, 1e-12);
  sc.consensus_law = "linear";
  sc.consensus_law_params = find_consensus_law_kind("linear")->defaults;
  EXPECT_GT(command(sc), 10.0);  // kp |e| with |e| > 12 m
}

TEST(Plugins, ResolvedScenarioNamesThePluginAndReadsBackTheSame) {
  const scenario::Scenario sc = scenario::load_scenario(kExample, with_plugin(EXAMPLE_PLUGIN));
  const std::string text = scenario::to_yaml(sc);
  EXPECT_NE(text.find("plugins: [" + sc.plugins[0] + "]"), std::string::npos) << text;
  EXPECT_NE(text.find("law: saturated"), std::string::npos) << text;
  EXPECT_NE(text.find("max_norm: 2"), std::string::npos) << text;
  EXPECT_EQ(scenario::to_yaml(scenario::parse_scenario(text, "/tmp/elsewhere.yaml")), text);
  // Loading it again (a second scenario, a process reading the run's scenario.yaml) is a no-op.
  EXPECT_EQ(scenario::loaded_plugins().size(), 1u);
}

TEST(Plugins, RelativePathIsRelativeToTheScenarioFile) {
  // A copy of the example scenario in another directory, naming lib/libold.so beside it: the
  // wrong-version plugin, so that the refusal names the path the reader resolved.
  const std::string dir = ::testing::TempDir() + "formation-plugin-relative";
  std::filesystem::create_directories(dir + "/lib");
  std::filesystem::copy_file(WRONG_VERSION_PLUGIN, dir + "/lib/libold.so",
                             std::filesystem::copy_options::overwrite_existing);
  std::ifstream in(kExample);
  std::stringstream text;
  text << in.rdbuf();
  std::ofstream(dir + "/s.yaml") << text.str();
  try {
    scenario::load_scenario(dir + "/s.yaml", {"plugins=[lib/libold.so]"});
    FAIL() << "lib/libold.so was built against another API version";
  } catch (const scenario::ScenarioError& e) {
    const std::string resolved = std::filesystem::canonical(dir + "/lib/libold.so").string();
    EXPECT_NE(std::string(e.what()).find("plugin " + resolved + " was built against"),
              std::string::npos)
        << e.what();
  }
}

TEST(Plugins, AnotherApiVersionIsRefused) {
  const std::string e = load_error(WRONG_VERSION_PLUGIN);
  EXPECT_NE(e.find("built against plugin API version 999, this formation has version " +
                   std::to_string(kPluginApiVersion)),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("plugins.0"), std::string::npos) << e;
}

TEST(Plugins, AClashingPluginAddsNothing) {
  const std::string e = load_error(CLASH_PLUGIN);
  EXPECT_NE(e.find("tracker 'direct' is already in the catalogue"), std::string::npos) << e;
  EXPECT_EQ(find_consensus_law_kind("clash_law"), nullptr);
}

TEST(Plugins, ALibraryThatIsNoPluginAndAMissingFileAreRefused) {
  std::string e = load_error(CORE_LIBRARY);
  EXPECT_NE(e.find("is not a formation plugin"), std::string::npos) << e;
  e = load_error("/nonexistent/libnothing.so");
  EXPECT_NE(e.find("no plugin file /nonexistent/libnothing.so"), std::string::npos) << e;
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

/// A command tracker (follows_reference false) registered as a kind that declares the opposite.
class LyingTracker final : public Tracker {
 public:
  const char* type_name() const override { return "lying"; }
  PlantInput compute(const TrackerInput& in, ControllerState&) const override {
    return make_plant_input(in.command);
  }
};

// The reader picks the consensus order from the kind's declaration, so a kind whose trackers
// contradict it is refused when the scenario is built, with the kind's name.
TEST(Plugins, AKindWhoseTrackerContradictsItsDeclarationIsRefused) {
  Catalog c;
  c.trackers.push_back(typed_tracker_kind<NoParams>(
      "lying_test_tracker", "declares a reference tracker, makes a command tracker",
      {"double_integrator"},
      [](const NoParams&, const TrackerContext&) { return std::make_unique<LyingTracker>(); }));
  ASSERT_TRUE(c.trackers.back().follows_reference);
  extend_catalog(std::move(c), "this test");
  const std::string text = R"(
name: lying
time: {dt_s: 0.01, duration_s: 1}
robots:
  count: 2
  plant: {model: double_integrator}
  tracker: lying_test_tracker
  initial: {layout: circle, radius_m: 1}
graph: {topology: complete}
formation: {shape: line, spacing_m: 1}
leader: {trajectory: line}
consensus: {order: double}
)";
  const scenario::Scenario sc = scenario::parse_scenario(text, "lying.yaml");
  try {
    (void)scenario::make_sim_setup(sc);
    FAIL() << "built a scenario whose tracker contradicts its kind";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tracker kind lying_test_tracker declares "
                                         "follows_reference = true"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace formation
