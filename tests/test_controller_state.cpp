// Explicit controller state (core/control/state.hpp): named numbers, the controller_state.csv
// log, and restoring a state (what a restarted agent does) continuing a run exactly.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/control/state.hpp"
#include "core/sim/simulator.hpp"
#include "io/controller_state.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation {
namespace {

namespace fs = std::filesystem;

struct TwoThings {
  Eigen::Vector2d v = Eigen::Vector2d(1.0, 2.0);
  Eigen::Matrix2d m = (Eigen::Matrix2d() << 3.0, 4.0, 5.0, 6.0).finished();
  double x = 7.0;
  bool on = true;
  void fields(StateVisitor& s) {
    s.vector("v", v);
    s.matrix("m", m);
    s.scalar("x", x);
    s.flag("on", on);
  }
};

TEST(ControllerState, NamesValuesAndAssign) {
  ControllerState empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_THROW(empty.get<TwoThings>(), std::logic_error);

  ControllerState s = ControllerState::of(TwoThings{});
  const std::vector<std::string> names = s.names("t.");
  const std::vector<std::string> expected = {"t.v[0]",    "t.v[1]",    "t.m[0][0]", "t.m[1][0]",
                                             "t.m[0][1]", "t.m[1][1]", "t.x",       "t.on"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(s.values(), (std::vector<double>{1, 2, 3, 5, 4, 6, 7, 1}));

  ControllerState copy = s;  // a copy is independent
  const std::vector<double> next = {-1, -2, -3, -5, -4, -6, -7, 0};
  s.assign(next);
  EXPECT_EQ(s.values(), next);
  EXPECT_FALSE(s.get<TwoThings>().on);
  EXPECT_EQ(s.get<TwoThings>().m(0, 1), -4.0);
  EXPECT_EQ(copy.get<TwoThings>().m(0, 1), 4.0);
  EXPECT_THROW(s.assign(std::vector<double>(7, 0.0)), std::invalid_argument);
  struct Other {
    void fields(StateVisitor&) {}
  };
  EXPECT_THROW(s.get<Other>(), std::logic_error);
}

/// A law with memory: the linear law plus an integral of the agent's own formation error, and a
/// count of its calls.
struct IntegralLawState {
  Vec2 integral = Vec2::Zero();
  double calls = 0.0;
  void fields(StateVisitor& v) {
    v.vector("integral", integral);
    v.scalar("calls", calls);
  }
};
class IntegralLaw final : public ConsensusLaw {
 public:
  ControllerState initial_state() const override { return ControllerState::of(IntegralLawState{}); }
  Vec2 input(const ConsensusParams& common, const ConsensusSelf& self,
             std::span<const NeighbourTerm> neighbours, ControllerState& state) const override {
    IntegralLawState& s = state.get<IntegralLawState>();
    s.calls += 1.0;
    s.integral += 0.01 * (self.p - self.desired.p);
    return consensus_input(common, self, neighbours) - 0.5 * s.integral;
  }
};

// The agent owns the law's state next to the tracker's: advanced once per consensus_command,
// named law.*, restored by set_state_values, reset by reset_state.
TEST(ControllerState, ALawWithStateIsPartOfTheAgentState) {
  ConsensusParams params;  // single integrator, direct tracker
  AgentController agent(params, Vec2(1.0, 0.0), false, std::make_unique<DirectTracker>(),
                        std::make_shared<IntegralLaw>());
  const std::vector<std::string> expected = {
      "reference.started", "reference.p[0]",  "reference.p[1]",  "reference.v[0]",
      "reference.v[1]",    "law.integral[0]", "law.integral[1]", "law.calls"};
  EXPECT_EQ(agent.state_names(), expected);
  LeaderState leader;
  PlantOutput out;
  out.position = Vec2(3.0, 2.0);
  const PlantState x = PlantState::Zero(2);
  for (int k = 0; k < 5; ++k) {
    const AgentShared shared = agent.share(leader, out);
    const Vec2 u = agent.consensus_command(shared, {});
    (void)agent.plant_input(0.01 * k, 0.01, x, out, u);
  }
  const IntegralLawState& s = agent.law_state().get<IntegralLawState>();
  EXPECT_EQ(s.calls, 5.0);
  // e = p - p_d = (3, 2) - (1, 0) every step: the integral is 5 * 0.01 * e.
  EXPECT_NEAR(s.integral.x(), 0.1, 1e-15);
  EXPECT_NEAR(s.integral.y(), 0.1, 1e-15);
  std::vector<double> saved;
  agent.append_state_values(saved);
  agent.reset_state();
  EXPECT_EQ(agent.law_state().get<IntegralLawState>().calls, 0.0);
  agent.set_state_values(saved);
  EXPECT_EQ(agent.law_state().get<IntegralLawState>().calls, 5.0);
  EXPECT_THROW(agent.set_state_values(std::vector<double>(3, 0.0)), std::invalid_argument);
}

scenario::Scenario load(const std::string& config, std::vector<std::string> overrides) {
  overrides.push_back("time.duration_s=3");
  return scenario::load_scenario(std::string(FORMATION_SOURCE_DIR) + "/configs/" + config,
                                 overrides);
}

/// Runs to the end; the plant inputs of every step.
std::vector<double> run_rest(Simulator& sim) {
  std::vector<double> inputs;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    for (const RobotRecord& rr : r.robots)
      for (int j = 0; j < rr.input.size(); ++j) inputs.push_back(rr.input(j));
  }
  return inputs;
}

// For every tracker kind of configs/compare: run 3 s straight through; run again, and half-way
// overwrite every agent's whole state with its initial state, then give it back the state it
// logged in controller_state.csv form (io::last_logged_state). The rest of the run must equal
// the straight run to the last bit: the log holds everything the controllers carry. Without
// the restore, the inputs differ for every kind that carries state (if only the reference).
TEST(ControllerState, RestoredStateContinuesTheRunExactly) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> configs = {
      {"compare/00_adp_dob.yaml", {}},
      {"compare/01_dynamic_fl.yaml", {}},
      {"compare/02_smc.yaml", {}},
      {"compare/03_pfsmc.yaml", {}},
      {"compare/04_kanayama_smc.yaml", {}},
      {"compare/05_mrac.yaml", {}},
      {"compare/06_lqi.yaml", {}},
      {"compare/07_computed_torque.yaml", {}},
      {"compare/08_fl_smc.yaml", {}},
      {"compare/09_fl_smc_nn.yaml", {"robots.tracker.nn_on_s=0.5"}},
      // Not in configs/compare (docs/controllers.md): a stateless tracker on its own programme.
      {"seeds/seed003_roller_racer.yaml", {"robots.tracker.t1_s=1.0"}},
  };
  const fs::path dir = fs::temp_directory_path() / ("formation_state_" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const auto& [config, overrides] : configs) {
    SCOPED_TRACE(config);
    const scenario::Scenario sc = load(config, overrides);
    Simulator straight(scenario::make_sim_setup(sc));
    const std::vector<double> expected = run_rest(straight);

    for (const bool restore : {true, false}) {
      Simulator sim(scenario::make_sim_setup(sc));
      const long half = sc.steps() / 2;
      std::vector<double> inputs;
      while (sim.next_step() < half) {
        const StepRecord& r = sim.step();
        for (const RobotRecord& rr : r.robots)
          for (int j = 0; j < rr.input.size(); ++j) inputs.push_back(rr.input(j));
      }
      // What each agent process writes: its own file, its rows after step half - 1.
      for (int i = 0; i < sim.robot_count(); ++i) {
        const fs::path own = dir / ("agent" + std::to_string(i) + ".csv");
        fs::remove(own);
        io::ControllerStateWriter(own).write(half - 1, 0.0, i, sim.agent_runtime(i).agent(), true);
      }
      // Every agent back to its state before the first step (a new process), then restored
      // from its file.
      for (int i = 0; i < sim.robot_count(); ++i) {
        AgentController& agent = sim.agent_runtime(i).agent();
        agent.reset_state();
        if (!restore) continue;
        const auto logged = io::last_logged_state(dir / ("agent" + std::to_string(i) + ".csv"),
                                                  agent.state_names());
        ASSERT_TRUE(logged.has_value()) << "robot " << i;
        EXPECT_EQ(logged->step, half - 1);
        agent.set_state_values(logged->values);
      }
      const std::vector<double> rest = run_rest(sim);
      inputs.insert(inputs.end(), rest.begin(), rest.end());
      ASSERT_EQ(inputs.size(), expected.size());
      // A command tracker (dynamic_fl) carries nothing: its virtual reference is unused.
      const AgentController& a0 = sim.agent_runtime(0).agent();
      const bool carries_state = a0.follows_reference() || !a0.tracker_state().empty();
      if (restore || !carries_state) {
        EXPECT_EQ(inputs, expected);
      } else {
        EXPECT_NE(inputs, expected);
      }
    }
  }
  fs::remove_all(dir);
}

// A block cut short (the process was killed while writing) is skipped: the previous complete
// one is restored. Rows naming other variables do not count.
TEST(ControllerState, LastLoggedStateSkipsATruncatedBlock) {
  const fs::path file =
      fs::temp_directory_path() / ("formation_state_cut_" + std::to_string(getpid()) + ".csv");
  {
    std::ofstream out(file);
    out << io::kControllerStateHeader << "\n"
        << "10,0.1,2,a,1.5\n10,0.1,2,b,2.5\n"
        << "20,0.2,2,a,3.5\n20,0.2,2,b,4.5\n"
        << "30,0.3,2,a,5.5\n30,0.3,2,b,6";  // no newline at the end: still a whole row
  }
  auto got = io::last_logged_state(file, {"a", "b"});
  ASSERT_TRUE(got);
  EXPECT_EQ(got->step, 30);
  EXPECT_EQ(got->values, (std::vector<double>{5.5, 6.0}));
  {
    std::ofstream out(file, std::ios::app);
    out << "\n40,0.4,2,a,7.5\n40,0.4,2,b";  // the last row lost its value
  }
  got = io::last_logged_state(file, {"a", "b"});
  ASSERT_TRUE(got);
  EXPECT_EQ(got->step, 30);
  EXPECT_FALSE(io::last_logged_state(file, {"a", "c"}));
  EXPECT_FALSE(io::last_logged_state(file.string() + ".missing", {"a"}));
  fs::remove(file);
}

}  // namespace
}  // namespace formation
