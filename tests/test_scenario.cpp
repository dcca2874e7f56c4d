// Scenario loading: defaults, strict errors with file:line and key path, --set overrides, the
// to_yaml round trip of every shipped config, and building a simulator from each of them.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/model/plants.hpp"
#include "core/seeds/seed003_two_wheel.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/param_io.hpp"
#include "scenario/scenario.hpp"

namespace formation::scenario {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFile = "dir/minimal.yaml";

/// A kind's parameters as YAML text (17 digits: equal text, equal values).
std::string yaml_of(const Params& params) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  emit_params(e, params);
  e << YAML::EndMap;
  return e.c_str();
}

// Line numbers of kMinimal, used by the error tests below.
//  1 time:
//  2   duration_s: 1
//  3 robots:
//  4   count: 2
//  5   plant:
//  6     model: single_integrator
//  7   initial:
//  8     - {x: 0, y: 0}
//  9     - {x: 1, y: 0, theta: 0.5}
// 10 graph:
// 11   topology: complete
// 12 formation:
// 13   shape: line
// 14 leader:
// 15   trajectory: line
const std::vector<std::string> kMinimal = {
    "time:",
    "  duration_s: 1",
    "robots:",
    "  count: 2",
    "  plant:",
    "    model: single_integrator",
    "  initial:",
    "    - {x: 0, y: 0}",
    "    - {x: 1, y: 0, theta: 0.5}",
    "graph:",
    "  topology: complete",
    "formation:",
    "  shape: line",
    "leader:",
    "  trajectory: line",
};

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

std::string minimal() { return join_lines(kMinimal); }

/// kMinimal with line `line` (1-based) replaced by `text` (which may hold several lines).
std::string minimal_with(int line, const std::string& text) {
  std::vector<std::string> lines = kMinimal;
  lines.at(line - 1) = text;
  return join_lines(lines);
}

/// kMinimal with `text` appended.
std::string minimal_plus(const std::string& text) { return minimal() + text; }

/// The message of the ScenarioError that parsing throws, or "" (and a test failure) if none.
std::string error_of(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    (void)parse_scenario(yaml, kFile, overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << yaml;
  return "";
}

std::string at_line(int line) { return std::string(kFile) + ":" + std::to_string(line) + ":"; }

void expect_contains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos)
      << "expected '" << part << "' in the message:\n  " << message;
}

void expect_error(const std::string& yaml, int line, const std::string& path,
                  const std::vector<std::string>& parts = {}) {
  const std::string message = error_of(yaml);
  expect_contains(message, at_line(line));
  expect_contains(message, ": " + path + ":");
  for (const auto& p : parts) expect_contains(message, p);
}

// --- defaults ---------------------------------------------------------------------------------

TEST(ScenarioParse, MinimalScenarioFillsDefaults) {
  const Scenario sc = parse_scenario(minimal(), kFile);
  EXPECT_EQ(sc.file, kFile);
  EXPECT_EQ(sc.name, "minimal");
  EXPECT_EQ(sc.description, "");
  EXPECT_EQ(sc.seed, 1u);
  EXPECT_DOUBLE_EQ(sc.dt_s, 0.01);
  EXPECT_DOUBLE_EQ(sc.duration_s, 1.0);
  EXPECT_EQ(sc.substeps, 1);
  EXPECT_EQ(sc.steps(), 100);

  EXPECT_EQ(sc.robot_count, 2);
  EXPECT_EQ(sc.plant.model, "single_integrator");
  EXPECT_EQ(sc.tracker.type, "direct");
  EXPECT_EQ(sc.initial_layout, "list");
  ASSERT_EQ(sc.initial_poses.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.initial_poses[0].x, 0.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[0].theta, 0.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[1].x, 1.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[1].theta, 0.5);

  EXPECT_EQ(sc.topology, "complete");
  EXPECT_FALSE(sc.directed);
  Eigen::MatrixXd complete(2, 2);
  complete << 0, 1, 1, 0;
  EXPECT_EQ(sc.adjacency, complete);
  EXPECT_TRUE(sc.pinned_all);
  EXPECT_TRUE(sc.pinned.empty());

  EXPECT_EQ(sc.shape, "line");
  EXPECT_EQ(sc.shape_params.numbers("spacing_m"), std::vector<double>{1.0});
  EXPECT_TRUE(sc.rotate_with_leader);
  ASSERT_EQ(sc.offsets.size(), 2u);
  EXPECT_NEAR((sc.offsets[0] - sc.offsets[1]).norm(), 1.0, 1e-12);

  EXPECT_EQ(sc.leader.trajectory, "line");
  EXPECT_EQ(sc.leader.params.as<LineParams>().start_m, Vec2(0.0, 0.0));
  EXPECT_EQ(sc.leader.params.as<LineParams>().velocity_mps, Vec2(1.0, 0.0));
  EXPECT_DOUBLE_EQ(sc.leader.initial_heading_rad, 0.0);

  EXPECT_EQ(sc.consensus.order, ConsensusOrder::kSingle);
  EXPECT_DOUBLE_EQ(sc.consensus.kp, 1.0);
  EXPECT_EQ(sc.pinning(), Eigen::VectorXd::Constant(2, 1.0));

  EXPECT_EQ(sc.output_dir, "runs");
  EXPECT_EQ(sc.output_every, 1);
}

TEST(ScenarioParse, ExplicitValuesOverrideDefaults) {
  const Scenario sc = parse_scenario(
      "name: custom\nseed: 7\ntime: {dt_s: 0.02, duration_s: 2, substeps: 4}\n"
      "robots:\n  count: 3\n  plant: {model: double_integrator}\n"
      "  initial: {layout: circle, radius_m: 2, centre_m: [1, 1], heading_rad: 0.25}\n"
      "graph: {topology: path, pinned: [0]}\n"
      "formation: {shape: polygon, radius_m: 0.5, rotate_with_leader: false}\n"
      "leader: {trajectory: circle, radius_m: 3}\n"
      "consensus: {order: double, kp: 2, kv: 3, acceleration_feedforward: false}\n"
      "output: {dir: elsewhere, every: 5}\n",
      kFile);
  EXPECT_EQ(sc.name, "custom");
  EXPECT_EQ(sc.seed, 7u);
  EXPECT_DOUBLE_EQ(sc.dt_s, 0.02);
  EXPECT_EQ(sc.substeps, 4);
  EXPECT_EQ(sc.steps(), 100);
  EXPECT_EQ(sc.initial_layout, "circle");
  ASSERT_EQ(sc.initial_poses.size(), 3u);
  for (const Pose2& p : sc.initial_poses) {
    EXPECT_NEAR(std::hypot(p.x - 1.0, p.y - 1.0), 2.0, 1e-12);
    EXPECT_DOUBLE_EQ(p.theta, 0.25);
  }
  EXPECT_FALSE(sc.pinned_all);
  EXPECT_EQ(sc.pinned, std::vector<long>{0});
  EXPECT_EQ(sc.pinning(), Eigen::Vector3d(2.0, 0.0, 0.0));
  EXPECT_FALSE(sc.rotate_with_leader);
  EXPECT_EQ(sc.consensus.order, ConsensusOrder::kDouble);
  EXPECT_DOUBLE_EQ(sc.consensus.kv, 3.0);
  EXPECT_FALSE(sc.consensus.acceleration_feedforward);
  EXPECT_EQ(sc.output_dir, "elsewhere");
  EXPECT_EQ(sc.output_every, 5);
}

// --- errors -----------------------------------------------------------------------------------

TEST(ScenarioErrors, UnknownTopLevelKey) {
  expect_error(minimal_plus("leeder: {trajectory: line}\n"), 16, "leeder",
               {"unknown key", "did you mean 'leader'", "accepted here:"});
}

TEST(ScenarioErrors, UnknownOptionalNestedKey) {
  expect_error(minimal_with(2, "  duration_s: 1\n  substep: 2"), 3, "time.substep",
               {"unknown key", "did you mean 'substeps'"});
}

// A misspelled required key must be reported as the unknown key it is, not only as a missing
// one: the user needs to see which of their keys is wrong.
TEST(ScenarioErrors, MisspelledRequiredSectionIsNamed) {
  expect_error(minimal_with(5, "  plnt:"), 5, "robots.plnt",
               {"unknown key", "did you mean 'plant'"});
}

TEST(ScenarioErrors, MisspelledRequiredKeyIsNamed) {
  expect_error(minimal_with(2, "  duraton_s: 1"), 2, "time.duraton_s",
               {"unknown key", "did you mean 'duration_s'"});
}

TEST(ScenarioErrors, WrongType) {
  expect_error(minimal_with(4, "  count: three"), 4, "robots.count",
               {"expected a number", "'three'"});
  expect_error(minimal_with(2, "  duration_s: [1, 2]"), 2, "time.duration_s",
               {"expected a number"});
  expect_error(minimal_with(13, "  shape: line\n  rotate_with_leader: maybe"), 14,
               "formation.rotate_with_leader", {"expected true or false"});
}

TEST(ScenarioErrors, MissingRequiredKey) {
  // The reported line is the one of the map that lacks the key.
  expect_error(minimal_with(2, "  dt_s: 0.01"), 2, "time.duration_s", {"required key is missing"});
  expect_error(minimal_with(4, "  tracker: direct"), 4, "robots.count",
               {"required key is missing"});
  expect_error(minimal_with(11, "  directed: false"), 11, "graph.topology",
               {"required key is missing", "complete, ring, path, star, explicit"});
}

TEST(ScenarioErrors, MissingRequiredSection) {
  std::vector<std::string> lines = kMinimal;
  lines.erase(lines.begin() + 13, lines.end());  // no leader
  const std::string message = error_of(join_lines(lines));
  expect_contains(message, kFile);
  expect_contains(message, "leader");
  expect_contains(message, "required section is missing");
}

TEST(ScenarioErrors, OutOfRange) {
  expect_error(minimal_with(2, "  duration_s: 1\n  dt_s: -0.01"), 3, "time.dt_s",
               {"value -0.01 is out of range", "in (0, 10]"});
  expect_error(minimal_with(4, "  count: 0"), 4, "robots.count",
               {"value 0 is out of range", "in [1, 1000]"});
  expect_error(minimal_with(4, "  count: 2.5"), 4, "robots.count", {"expected an integer"});
  expect_error(minimal_plus("consensus: {kp: -1}\n"), 16, "consensus.kp", {">= 0"});
}

TEST(ScenarioErrors, UnknownEnumValueListsAccepted) {
  expect_error(minimal_with(6, "    model: unicyle"), 6, "robots.plant.model",
               {"unknown value 'unicyle'",
                "single_integrator, double_integrator, unicycle, dynamic_wmr, slip_wmr"});
  expect_error(minimal_with(11, "  topology: rng"), 11, "graph.topology", {"'rng'"});
}

TEST(ScenarioErrors, InitialPoseCountMustMatchRobots) {
  expect_error(minimal_with(4, "  count: 3"), 8, "robots.initial",
               {"expected 3 poses (robots.count), got 2"});
}

TEST(ScenarioErrors, TriangleNeedsThreeRobots) {
  // Initial poses from a layout, so that only the shape is wrong.
  std::vector<std::string> lines = kMinimal;
  lines[3] = "  count: 4";
  lines[6] = "  initial: {layout: line, spacing_m: 1}";
  lines[7] = "  # poses from the layout";
  lines[8] = "  # ...";
  lines[12] = "  shape: triangle";
  expect_error(join_lines(lines), 13, "formation.shape",
               {"triangle needs robots.count = 3, got 4"});
}

TEST(ScenarioErrors, ExplicitAdjacencyMustBeSymmetricUnlessDirected) {
  const std::string asym = minimal_with(11, "  topology: explicit\n  adjacency: [[0, 1], [0, 0]]");
  expect_error(asym, 12, "graph.adjacency", {"not symmetric", "directed: true"});
  const std::string directed =
      minimal_with(11, "  topology: explicit\n  directed: true\n  adjacency: [[0, 1], [0, 0]]");
  const Scenario sc = parse_scenario(directed, kFile);
  EXPECT_TRUE(sc.directed);
  EXPECT_EQ(sc.adjacency(0, 1), 1.0);
  EXPECT_EQ(sc.adjacency(1, 0), 0.0);
}

TEST(ScenarioErrors, ExplicitAdjacencyDiagonalMustBeZero) {
  expect_error(minimal_with(11, "  topology: explicit\n  adjacency:\n    - [0, 1]\n    - [1, 2]"),
               14, "graph.adjacency.1.1", {"diagonal must be 0"});
}

TEST(ScenarioErrors, TrackerMustMatchPlant) {
  std::vector<std::string> lines = kMinimal;
  lines[5] = "    model: unicycle";
  lines[6] = "  tracker: direct\n  initial:";
  expect_error(join_lines(lines), 7, "robots.tracker",
               {"tracker direct cannot drive plant model unicycle; trackers for it: kinematic_fl"});
}

TEST(ScenarioErrors, ConsensusOrderMustMatchPlant) {
  expect_error(minimal_plus("consensus:\n  order: double\n"), 17, "consensus.order",
               {"robot 0 (plant single_integrator, tracker direct) needs consensus.order: single, got double"});
}

TEST(ScenarioErrors, DurationMustBeWholeSteps) {
  expect_error(minimal_with(2, "  duration_s: 1.005"), 2, "time.duration_s",
               {"whole number of steps of dt_s"});
}

TEST(ScenarioErrors, YamlSyntaxErrorHasLine) {
  const std::string flow = error_of(minimal_with(5, "  plant: {model: single_integrator]"));
  EXPECT_EQ(flow.rfind(at_line(5), 0), 0u) << flow;
  expect_contains(flow, "YAML syntax error");

  const std::string indent = error_of(minimal_with(2, "  duration_s: 1\n   bad: : indent"));
  EXPECT_EQ(indent.rfind(at_line(3), 0), 0u) << indent;
  expect_contains(indent, "YAML syntax error");
}

TEST(ScenarioErrors, InformationMustReachEveryRobot) {
  const std::string message = error_of(minimal_with(11,
                                                    "  topology: explicit\n"
                                                    "  adjacency: [[0, 0], [0, 0]]\n"
                                                    "  pinned: [0]"));
  expect_contains(message, kFile);
  expect_contains(message, "graph.pinned");
}

// --- --set overrides --------------------------------------------------------------------------

TEST(ScenarioOverrides, ChangesNestedValue) {
  const Scenario sc = parse_scenario(
      minimal(), kFile,
      {"time.dt_s=0.02", "robots.plant.model=double_integrator", "consensus.order=double"});
  EXPECT_DOUBLE_EQ(sc.dt_s, 0.02);
  EXPECT_EQ(sc.steps(), 50);
  EXPECT_EQ(sc.plant.model, "double_integrator");
  EXPECT_EQ(sc.consensus.order, ConsensusOrder::kDouble);
}

TEST(ScenarioOverrides, CreatesMissingKeysAndSections) {
  const Scenario sc =
      parse_scenario(minimal(), kFile, {"time.substeps=3", "consensus.kp=0.5", "output.every=10"});
  EXPECT_EQ(sc.substeps, 3);
  EXPECT_DOUBLE_EQ(sc.consensus.kp, 0.5);
  EXPECT_EQ(sc.output_every, 10);
}

TEST(ScenarioOverrides, ValueIsParsedAsYaml) {
  const Scenario sc =
      parse_scenario(minimal(), kFile, {"leader.velocity_mps=[0.5, -0.25]", "graph.pinned=[1]"});
  EXPECT_EQ(sc.leader.params.as<LineParams>().velocity_mps, Vec2(0.5, -0.25));
  EXPECT_EQ(sc.pinned, std::vector<long>{1});
}

TEST(ScenarioOverrides, SequenceIndex) {
  const Scenario sc =
      parse_scenario(minimal(), kFile, {"robots.initial.0.x=5", "robots.initial.1.theta=-1"});
  ASSERT_EQ(sc.initial_poses.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.initial_poses[0].x, 5.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[0].y, 0.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[1].x, 1.0);
  EXPECT_DOUBLE_EQ(sc.initial_poses[1].theta, -1.0);
}

TEST(ScenarioOverrides, IndexOutOfListIsAnError) {
  const std::string message = error_of(minimal(), {"robots.initial.2.x=1"});
  expect_contains(message, "--set robots.initial.2.x");
  expect_contains(message, "not an index");
}

TEST(ScenarioOverrides, BadValueIsReportedAsSet) {
  const std::string range = error_of(minimal(), {"time.dt_s=-1"});
  EXPECT_EQ(range.rfind("--set time.dt_s: ", 0), 0u) << range;
  expect_contains(range, "out of range");
  EXPECT_EQ(range.find(kFile), std::string::npos) << range;

  const std::string type = error_of(minimal(), {"robots.initial.0.x=abc"});
  EXPECT_EQ(type.rfind("--set robots.initial.0.x: ", 0), 0u) << type;
  expect_contains(type, "expected a number");

  const std::string unknown = error_of(minimal(), {"time.dtt_s=0.1"});
  expect_contains(unknown, "--set time.dtt_s");
  expect_contains(unknown, "did you mean 'dt_s'");
}

TEST(ScenarioOverrides, ErrorsOutsideTheOverrideStillNameTheFile) {
  const std::string message = error_of(minimal_with(4, "  count: 0"), {"time.dt_s=0.02"});
  expect_contains(message, at_line(4));
  expect_contains(message, "robots.count");
}

TEST(ScenarioOverrides, MalformedAssignment) {
  for (const std::string bad : {"time.dt_s", "=0.1"}) {
    const std::string message = error_of(minimal(), {bad});
    expect_contains(message, "--set " + bad);
    expect_contains(message, "expected key.path=value");
  }
  expect_contains(error_of(minimal(), {"time..dt_s=0.1"}), "empty key");
}

// --- catalogue kinds and per-robot plants and trackers ---------------------------------------

/// Two robots on a line, double-integrator consensus, robot 1 a Pioneer with FL + SMC.
std::string mixed(const std::string& per_robot, const std::string& default_tracker = "") {
  return "time: {duration_s: 1}\n"
         "robots:\n"
         "  count: 2\n"
         "  plant: {model: two_wheel}\n" +
         default_tracker +
         "  per_robot:\n" + per_robot +
         "  initial: [{x: 0, y: 0}, {x: 1, y: 0}]\n"
         "graph: {topology: complete}\n"
         "formation: {shape: line}\n"
         "leader: {trajectory: line}\n"
         "consensus: {order: double}\n";
}

// The erased parameters of a kind: typed inside, read and written by key outside.
TEST(KindParams, TypedInsideAndByKeyOutside) {
  const PlantKind* slip = find_plant_kind("slip_wmr");
  ASSERT_NE(slip, nullptr);
  Params p = slip->defaults;
  EXPECT_EQ(p.numbers("m_G_kg"), std::vector<double>{10.0});
  p.set("m_G_kg", {12.5});
  EXPECT_EQ(p.as<SlipWmrSetup>().model.m_G_kg, 12.5);
  EXPECT_EQ(slip->defaults.as<SlipWmrSetup>().model.m_G_kg, 10.0);  // a copy, not a view
  EXPECT_THROW(p.set("m_G_kg", {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(p.set("no_such_key", {1.0}), std::invalid_argument);
  EXPECT_THROW(p.numbers("slip.eta_rate_mps"), std::invalid_argument);  // a signal
  EXPECT_THROW(p.as<UnicycleParams>(), std::logic_error);
  EXPECT_FALSE(p.empty());
  EXPECT_TRUE(find_tracker_kind("direct")->defaults.empty());

  Params line = find_trajectory_kind("line")->defaults;
  line.set("velocity_mps", {0.5, -0.25});
  EXPECT_EQ(line.as<LineParams>().velocity_mps, Vec2(0.5, -0.25));
  Params lqi = find_tracker_kind("lqi")->defaults;
  EXPECT_EQ(lqi.numbers("k_r_1ps2"), (std::vector<double>{40.0, 40.0}));
  EXPECT_EQ(lqi.numbers("m_1ps"), (std::vector<double>{10.0, 10.0}));  // a nested struct's field
}

TEST(ScenarioCatalog, PerRobotPlantAndTrackerWithParameters) {
  const Scenario sc = parse_scenario(
      mixed("    - {robot: 1, plant: {model: pioneer, a_m: 0.25}, tracker: {type: fl_smc, kappa_per_s: [3, 4]}}\n",
            "  tracker: {type: computed_torque, sigma1_1ps: 15}\n"),
      kFile);
  EXPECT_EQ(sc.plant_of(0).model, "two_wheel");
  EXPECT_EQ(sc.tracker_of(0).type, "computed_torque");
  EXPECT_EQ(sc.tracker_of(0).params.as<ComputedTorqueParams>().sigma1_1ps, 15.0);
  EXPECT_EQ(sc.tracker_of(0).params.as<ComputedTorqueParams>().sigma2_1ps,
            20.0);  // the paper's value by default
  EXPECT_EQ(sc.plant_of(1).model, "pioneer");
  EXPECT_EQ(sc.plant_of(1).params.numbers("a_m"), std::vector<double>{0.25});
  EXPECT_EQ(sc.tracker_of(1).params.numbers("kappa_per_s"), (std::vector<double>{3.0, 4.0}));
  SimSetup setup = make_sim_setup(sc);
  EXPECT_STREQ(setup.robots[0].plant->model_name(), "two_wheel");
  EXPECT_STREQ(setup.robots[1].plant->model_name(), "pioneer");
  EXPECT_STREQ(setup.robots[1].agent->tracker().type_name(), "fl_smc");
  EXPECT_TRUE(setup.robots[1].agent->follows_reference());
}

TEST(ScenarioCatalog, PlantWithoutTrackerGetsItsFirstTracker) {
  const Scenario sc = parse_scenario(mixed("    - {robot: 1, plant: {model: pioneer}}\n"), kFile);
  EXPECT_EQ(sc.tracker_of(0).type, "computed_torque");
  EXPECT_EQ(sc.tracker_of(1).type, "fl_smc");
  // Default and bare-name trackers get their parameters' defaults and build.
  EXPECT_EQ(sc.tracker_of(0).params.as<ComputedTorqueParams>().sigma1_1ps, 20.0);
  EXPECT_EQ(sc.tracker_of(1).params.numbers("kappa_per_s"), (std::vector<double>{2.0, 2.0}));
  SimSetup setup = make_sim_setup(sc);
  EXPECT_STREQ(setup.robots[1].agent->tracker().type_name(), "fl_smc");
  const Scenario named = parse_scenario(
      mixed("    - {robot: 1, plant: {model: pioneer}, tracker: fl_smc_nn}\n", "  tracker: computed_torque\n"), kFile);
  EXPECT_EQ(named.tracker_of(1).params.numbers("nn_on_s"), std::vector<double>{75.0});
  EXPECT_NO_THROW(make_sim_setup(named));
  // The round trip keeps them.
  const Scenario again = parse_scenario(to_yaml(named), kFile);
  EXPECT_EQ(yaml_of(again.tracker_of(1).params), yaml_of(named.tracker_of(1).params));
}

TEST(ScenarioCatalog, Errors) {
  // line 6 is the per_robot entry
  expect_error(mixed("    - {robot: 1, tracker: {type: fl_smc}}\n"), 6, "robots.per_robot.0.tracker",
               {"tracker fl_smc cannot drive plant model two_wheel; trackers for it: computed_torque"});
  expect_error(mixed("    - {robot: 2, tracker: computed_torque}\n"), 6, "robots.per_robot.0.robot",
               {"in [0, 1]"});
  expect_error(mixed("    - {robot: 1, tracker: {type: computed_torque, sigma_1ps: 3}}\n"), 6,
               "robots.per_robot.0.tracker.sigma_1ps", {"sigma1_1ps"});
  expect_error(mixed("    - {robot: 1, plant: {model: pioneer, theta: [1, 2]}}\n"), 6,
               "robots.per_robot.0.plant.theta", {"6"});
  expect_error(mixed("    - {robot: 1}\n"), 6, "robots.per_robot.0.robot", {"give a plant, a tracker or both"});
  expect_error(mixed("    - {robot: 1, tracker: computed_torque}\n    - {robot: 1, tracker: computed_torque}\n"),
               7, "robots.per_robot.1.robot", {"listed twice"});
  // A reference tracker needs double-integrator consensus; a unicycle needs single.
  std::string text = mixed("    - {robot: 1, plant: {model: unicycle}}\n");
  text.replace(text.find("order: double"), 13, "order: single");
  expect_contains(error_of(text), "robot 0 (plant two_wheel, tracker computed_torque) needs consensus.order: double");
  expect_contains(error_of(mixed("    - {robot: 1, plant: {model: unicycle}}\n")),
                  "robot 1 (plant unicycle, tracker kinematic_fl) needs consensus.order: single");
}

// --- round trip and build of every shipped config ---------------------------------------------

std::vector<fs::path> config_files() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(FORMATION_SOURCE_DIR) / "configs")) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// Every resolved value, compared exactly: to_yaml writes doubles with 17 digits.
void expect_same_resolved(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.dt_s, b.dt_s);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.substeps, b.substeps);

  EXPECT_EQ(a.robot_count, b.robot_count);
  EXPECT_EQ(a.tracker.type, b.tracker.type);
  const PlantConfig& pa = a.plant;
  const PlantConfig& pb = b.plant;
  EXPECT_EQ(pa.model, pb.model);
  ASSERT_EQ(a.initial_poses.size(), b.initial_poses.size());
  for (std::size_t i = 0; i < a.initial_poses.size(); ++i) {
    EXPECT_EQ(a.initial_poses[i].x, b.initial_poses[i].x) << "robot " << i;
    EXPECT_EQ(a.initial_poses[i].y, b.initial_poses[i].y) << "robot " << i;
    EXPECT_EQ(a.initial_poses[i].theta, b.initial_poses[i].theta) << "robot " << i;
  }

  EXPECT_EQ(a.directed, b.directed);
  ASSERT_EQ(a.adjacency.rows(), b.adjacency.rows());
  ASSERT_EQ(a.adjacency.cols(), b.adjacency.cols());
  EXPECT_EQ(a.adjacency, b.adjacency);
  EXPECT_EQ(a.pinned_all, b.pinned_all);
  EXPECT_EQ(a.pinned, b.pinned);
  EXPECT_EQ(a.pinning(), b.pinning());

  EXPECT_EQ(a.rotate_with_leader, b.rotate_with_leader);
  ASSERT_EQ(a.offsets.size(), b.offsets.size());
  for (std::size_t i = 0; i < a.offsets.size(); ++i) EXPECT_EQ(a.offsets[i], b.offsets[i]);

  const LeaderConfig& la = a.leader;
  const LeaderConfig& lb = b.leader;
  EXPECT_EQ(la.trajectory, lb.trajectory);
  EXPECT_EQ(la.initial_heading_rad, lb.initial_heading_rad);

  EXPECT_EQ(a.consensus.order, b.consensus.order);
  EXPECT_EQ(a.consensus.kp, b.consensus.kp);
  EXPECT_EQ(a.consensus.kv, b.consensus.kv);
  EXPECT_EQ(a.consensus.acceleration_feedforward, b.consensus.acceleration_feedforward);
  EXPECT_EQ(a.consensus.reference_start, b.consensus.reference_start);

  // Every kind's parameters, per robot.
  EXPECT_EQ(yaml_of(la.params), yaml_of(lb.params));
  ASSERT_EQ(a.per_robot.size(), b.per_robot.size());
  for (long i = 0; i < a.robot_count; ++i) {
    EXPECT_EQ(a.plant_of(i).model, b.plant_of(i).model) << "robot " << i;
    EXPECT_EQ(yaml_of(a.plant_of(i).params), yaml_of(b.plant_of(i).params)) << "robot " << i;
    EXPECT_EQ(a.tracker_of(i).type, b.tracker_of(i).type) << "robot " << i;
    EXPECT_EQ(yaml_of(a.tracker_of(i).params), yaml_of(b.tracker_of(i).params)) << "robot " << i;
  }

  EXPECT_EQ(a.output_dir, b.output_dir);
  EXPECT_EQ(a.output_every, b.output_every);
}

void expect_round_trip(const Scenario& original) {
  const std::string first = to_yaml(original);
  Scenario again;
  ASSERT_NO_THROW(again = parse_scenario(first, original.file)) << first;
  expect_same_resolved(original, again);
  EXPECT_EQ(to_yaml(again), first);
}

TEST(ScenarioRoundTrip, EveryConfig) {
  const std::vector<fs::path> files = config_files();
  ASSERT_GE(files.size(), 6u);
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    Scenario sc;
    ASSERT_NO_THROW(sc = load_scenario(file.string()));
    expect_round_trip(sc);
  }
}

TEST(ScenarioRoundTrip, FeaturesTheConfigsDoNotUse) {
  const Scenario sc = parse_scenario(
      "name: rich\ndescription: \"colons: and 'quotes'\"\nseed: 42\n"
      "time: {dt_s: 0.005, duration_s: 0.5, substeps: 3}\n"
      "robots:\n  count: 3\n"
      "  plant:\n    model: slip_wmr\n    m_G_kg: 12\n"
      "    slip:\n      gamma_rate_right_mps: 0.01\n"
      "      eta_rate_mps: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.5}\n"
      "      torque_left_Nm: {kind: random, rms: 0.1, terms: 4}\n"
      "  initial: {layout: circle, radius_m: 1.5, heading_rad: 0.3}\n"
      "graph: {topology: path, pinned: [0]}\n"
      "formation: {shape: explicit, offsets: [[0, 0], [0.1, 0.2], [-0.3, 1e-3]]}\n"
      "leader: {trajectory: waypoints, points_m: [[0, 0], [1, 0], [1, 1]], closed: true,"
      " initial_heading_rad: 0.1}\n"
      "consensus: {order: double, kp: 0.7, kv: 1.1}\n",
      "rich.yaml");
  expect_round_trip(sc);
  EXPECT_EQ(sc.plant.params.as<SlipWmrSetup>().eta_rate.kind, "sinusoid");
  EXPECT_EQ(sc.plant.params.as<SlipWmrSetup>().torque_left.terms, 4);
}

TEST(ScenarioBuild, EveryConfigBuildsAndStepsFinitely) {
  for (const fs::path& file : config_files()) {
    SCOPED_TRACE(file.string());
    const Scenario sc = load_scenario(file.string());
    SimSetup setup = make_sim_setup(sc);
    ASSERT_EQ(static_cast<long>(setup.robots.size()), sc.robot_count);
    EXPECT_EQ(setup.steps, sc.steps());
    EXPECT_EQ(setup.steps, std::lround(sc.duration_s / sc.dt_s));
    EXPECT_EQ(setup.dt_s, sc.dt_s);
    EXPECT_EQ(setup.substeps, sc.substeps);
    EXPECT_EQ(setup.adjacency, sc.adjacency);

    Simulator sim(std::move(setup));
    ASSERT_FALSE(sim.done());
    const StepRecord& rec = sim.step();
    EXPECT_EQ(rec.k, 0);
    ASSERT_EQ(static_cast<long>(rec.robots.size()), sc.robot_count);
    EXPECT_TRUE(rec.leader.p.allFinite());
    for (std::size_t i = 0; i < rec.robots.size(); ++i) {
      const RobotRecord& r = rec.robots[i];
      SCOPED_TRACE("robot " + std::to_string(i));
      EXPECT_TRUE(r.state.allFinite());
      EXPECT_TRUE(r.output.position.allFinite());
      EXPECT_TRUE(r.output.velocity.allFinite());
      EXPECT_TRUE(std::isfinite(r.output.heading_rad));
      EXPECT_TRUE(r.shared.p.allFinite());
      EXPECT_TRUE(r.shared.desired.p.allFinite());
      EXPECT_TRUE(r.command.allFinite());
      EXPECT_TRUE(r.input.allFinite());
      EXPECT_GT(r.input.size(), 0);
    }
    for (double m :
         {rec.metrics.formation_rms_m, rec.metrics.formation_max_m, rec.metrics.tracking_rms_m,
          rec.metrics.tracking_max_m, rec.metrics.consensus_disagreement_m}) {
      EXPECT_TRUE(std::isfinite(m));
    }
    EXPECT_EQ(sim.current_step(), 1);
  }
}

}  // namespace
}  // namespace formation::scenario

namespace formation::scenario {
namespace {

TEST(ScenarioFaults, NetworkAndFaultEventsParseAndRoundTrip) {
  const std::string yaml = minimal_plus(
      "network:\n  applies_to: [neighbour]\n  delay_s: 0.1\n  jitter: uniform\n  jitter_s: 0.02\n"
      "  loss: gilbert_elliott\n  ge_p_fail: 0.1\n  ge_p_recover: 0.5\n"
      "  partitions: [{robots: [0], start_s: 1, end_s: 2}]\n"
      "faults:\n  - {at_s: 0.25, link: {kind: neighbour, from: 1, to: 0}, loss_p: 0.3}\n"
      "  - {at_s: 0.5, kill: agent1}\n");
  const Scenario sc = parse_scenario(yaml, kFile);
  EXPECT_EQ(sc.network.applies_to, std::vector<std::string>{"neighbour"});
  const LinkConfig c = sc.network.defaults.to_link_config();
  EXPECT_EQ(c.delay.kind, DelayModel::Kind::kUniform);
  EXPECT_DOUBLE_EQ(c.delay.jitter_s, 0.02);
  EXPECT_EQ(c.loss.kind, LossModel::Kind::kGilbertElliott);
  ASSERT_EQ(sc.faults.size(), 2u);
  EXPECT_DOUBLE_EQ(*sc.faults[0].link->loss_p, 0.3);
  EXPECT_EQ(sc.faults[1].action, "kill");
  EXPECT_TRUE(sc.has_process_faults());
  const Scenario again = parse_scenario(to_yaml(sc), "again.yaml");
  EXPECT_EQ(to_yaml(again), to_yaml(sc));
}

TEST(ScenarioFaults, BadFaultEventsNameTheKey) {
  expect_contains(error_of(minimal_plus("faults:\n  - {at_s: 1, kill: ab}\n")), "faults.0.kill");
  expect_contains(error_of(minimal_plus("faults:\n  - {at_s: 1, kill: agent99999999999999}\n")), "faults.0.kill");
  expect_contains(error_of(minimal_plus("faults:\n  - {at_s: 1, kill: agent0, link: all}\n")), "faults.0.link");
  expect_contains(error_of(minimal_plus("faults:\n  - {at_s: 1, link: all, loss_p: 2}\n")), "faults.0.loss_p");
  expect_contains(error_of(minimal_plus("network:\n  partitions: [{robots: [0.5], start_s: 0, end_s: 1}]\n")),
                  "network.partitions.0.robots.0");
  expect_contains(error_of(minimal_plus("network:\n  loss: bursty\n")), "network.loss");
}

// --- hosts (a run on several hosts) -----------------------------------------------------------

TEST(ScenarioHosts, GroupsExpandToEveryProcessAndRoundTrip) {
  const Scenario sc = parse_scenario(
      minimal_plus(
          "hosts:\n"
          "  - {name: base, address: 10.0.0.1, runs: [launcher, monitor, leader, plants]}\n"
          "  - {name: r1, address: 10.0.0.2, runs: [agent0]}\n"
          "  - {name: r2, address: 10.0.0.3, runs: [agent1]}\n"),
      kFile);
  ASSERT_EQ(sc.hosts.size(), 3u);
  EXPECT_EQ(sc.hosts[0].runs,
            (std::vector<std::string>{"launcher", "monitor", "leader", "plant0", "plant1"}));
  EXPECT_EQ(sc.host_of("agent1"), 2);
  EXPECT_EQ(sc.host_of("plant1"), 0);
  EXPECT_EQ(sc.host_of("agent7"), -1);
  const Scenario again = parse_scenario(to_yaml(sc), kFile);
  ASSERT_EQ(again.hosts.size(), 3u);
  EXPECT_EQ(again.hosts[2].address, "10.0.0.3");
  EXPECT_EQ(again.hosts[0].runs, sc.hosts[0].runs);
}

TEST(ScenarioHosts, RobotIsItsPlantAndAgent) {
  const Scenario sc = parse_scenario(
      minimal_plus(
          "hosts:\n"
          "  - {name: base, address: 10.0.0.1, runs: [launcher, monitor, leader, robot0]}\n"
          "  - {name: r1, address: 10.0.0.2, runs: [robot1]}\n"),
      kFile);
  EXPECT_EQ(sc.host_of("plant1"), 1);
  EXPECT_EQ(sc.host_of("agent1"), 1);
  EXPECT_EQ(sc.host_of("agent0"), 0);
}

TEST(ScenarioHosts, EveryProcessPlacedExactlyOnce) {
  expect_contains(
      error_of(minimal_plus(
          "hosts:\n  - {name: a, address: 10.0.0.1, runs: [launcher, monitor, plants]}\n")),
      "not placed: leader, agent0, agent1");
  expect_contains(
      error_of(minimal_plus("hosts:\n"
                            "  - {name: a, address: 10.0.0.1, runs: [launcher, monitor, "
                            "leader, robots]}\n"
                            "  - {name: b, address: 10.0.0.2, runs: [agent1]}\n")),
      "agent1 is placed twice (hosts a and b)");
  expect_contains(error_of(minimal_plus("hosts:\n  - {name: a, address: 10.0.0.1, runs: [launcher, "
                                        "monitor, leader, robots, agent2]}\n")),
                  "got 'agent2'");
}

TEST(ScenarioHosts, AddressesAreUnicastIpv4AndDistinct) {
  const std::string rest = ", runs: [launcher, monitor, leader, robots]}\n";
  expect_contains(error_of(minimal_plus("hosts:\n  - {name: a, address: my-laptop" + rest)),
                  "expected an IPv4 address");
  expect_contains(error_of(minimal_plus("hosts:\n  - {name: a, address: 239.255.0.1" + rest)),
                  "expected a unicast address");
  expect_contains(error_of(minimal_plus("hosts:\n  - {name: a, address: 10.0.0.1" + rest +
                                        "  - {name: b, address: 10.0.0.1, runs: []}\n")),
                  "hosts a and b share address 10.0.0.1");
}

TEST(ScenarioHosts, KillsAndRestartsOnlyOnTheLaunchersHost) {
  const std::string hosts =
      "hosts:\n"
      "  - {name: base, address: 10.0.0.1, runs: [launcher, monitor, leader, plants, agent0]}\n"
      "  - {name: r1, address: 10.0.0.2, runs: [agent1]}\n";
  expect_contains(error_of(minimal_plus("faults:\n  - {at_s: 1, kill: agent1}\n" + hosts)),
                  "faults.0: kill agent1: it runs on host r1");
  const Scenario sc =
      parse_scenario(minimal_plus("faults:\n  - {at_s: 1, kill: agent0}\n" + hosts), kFile);
  EXPECT_EQ(sc.faults.size(), 1u);
}

}  // namespace
}  // namespace formation::scenario
