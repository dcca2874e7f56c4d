#pragma once
/// Turns a validated Scenario into core objects (through the catalogue's factories; random
/// signals draw from (scenario seed, 16 * robot + channel)). Every process (and `formation sim`)
/// builds its pieces here, so they all run the same models with the same parameters and seeds.

#include <memory>

#include "core/control/agent.hpp"
#include "core/model/plant.hpp"
#include "core/signal.hpp"
#include "core/sim/runtime.hpp"
#include "core/sim/simulator.hpp"
#include "core/trajectory.hpp"
#include "scenario/scenario.hpp"

namespace formation::scenario {

std::unique_ptr<Plant> make_plant(const Scenario& scenario, int robot);
std::unique_ptr<Tracker> make_tracker(const Scenario& scenario, int robot);
std::unique_ptr<AgentController> make_agent(const Scenario& scenario, int robot);
/// Robot `robot`'s actuator limits, one per plant input (robots.plant.input_max); empty: none.
/// Throws std::invalid_argument when the count fits neither 1 nor the plant's inputs.
PlantInput make_input_max(const Scenario& scenario, int robot);
/// Robot `robot`'s sensors (robots.sensors, seeded by the scenario's seed); null when ideal.
std::unique_ptr<const SensorModel> make_sensor(const Scenario& scenario, int robot);
std::unique_ptr<Trajectory> make_trajectory(const LeaderConfig& leader);
/// The links into agent `robot` (neighbour links in in-neighbour order) and into its plant.
AgentRuntime::Links make_agent_links(const Scenario& scenario, int robot);
LinkConfig make_command_link(const Scenario& scenario, int robot);
NetworkOptions make_network_options(const Scenario& scenario);
/// The scheduled link changes (process actions are the launcher's), at whole steps
/// round(at_s / dt).
std::vector<LinkEvent> make_link_events(const Scenario& scenario);
/// A LinkChange applying one fault command.
LinkChange make_link_change(const FaultCommand& command);
SimSetup make_sim_setup(const Scenario& scenario);
/// True when the sensors are ideal and no leader or plant link can ever be faulty (no default,
/// override or scheduled fault reaches them): every agent then sees the true plant state and
/// leader, so a lockstep monitor can take positions from the commands instead of subscribing to
/// every plant state.
bool agents_see_truth(const Scenario& scenario);

}  // namespace formation::scenario
