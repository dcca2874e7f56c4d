#include "core/sim/simulator.hpp"

#include <stdexcept>
#include <string>

#include "core/graph.hpp"

namespace formation {

Simulator::Simulator(SimSetup setup) : setup_(std::move(setup)) {
  const int n = robot_count();
  if (n < 1) throw std::invalid_argument("Simulator needs at least one robot");
  if (setup_.adjacency.rows() != n || setup_.adjacency.cols() != n) {
    throw std::invalid_argument("adjacency is " + std::to_string(setup_.adjacency.rows()) + "x" +
                                std::to_string(setup_.adjacency.cols()) + " but there are " +
                                std::to_string(n) + " robots");
  }
  if (!setup_.trajectory) throw std::invalid_argument("Simulator needs a leader trajectory");
  if (!(setup_.dt_s > 0.0) || setup_.substeps < 1 || setup_.steps < 0) {
    throw std::invalid_argument("Simulator needs dt > 0, substeps >= 1 and steps >= 0");
  }

  in_neighbours_.resize(n);
  states_.reserve(n);
  agents_.reserve(n);
  plants_.reserve(n);
  std::size_t max_degree = 0;
  for (int i = 0; i < n; ++i) {
    RobotSetup& r = setup_.robots[i];
    if (!r.plant || !r.agent) throw std::invalid_argument("robot " + std::to_string(i) + " is incomplete");
    std::vector<double> weights;
    for (int j : in_neighbours(setup_.adjacency, i)) {
      if (j == i) continue;
      in_neighbours_[i].push_back(j);
      weights.push_back(setup_.adjacency(i, j));
    }
    if (r.links.neighbours.empty()) r.links.neighbours.resize(in_neighbours_[i].size());
    max_degree = std::max(max_degree, in_neighbours_[i].size());
    states_.push_back(r.plant->initial_state(r.initial_pose));
    // The runtime owns the controller from here on (robots[i].agent is then empty).
    agents_.emplace_back(i, std::move(r.agent), in_neighbours_[i], weights,
                         r.links, setup_.network, r.plant->input_dim());
    plants_.emplace_back(r.command_link, i, setup_.network, r.plant->input_dim());
  }
  edges_ = graph_edges(setup_.adjacency);
  scratch_shares_.resize(max_degree);
  positions_.resize(n);
  desired_positions_.resize(n);
  record_.robots.resize(n);
  last_heading_ = setup_.initial_heading_rad;
}

void Simulator::evaluate() {
  const int n = robot_count();
  for (const LinkEvent& e : setup_.link_events) {
    if (e.step != k_ || applied_events_through_ >= k_) continue;
    for (auto& a : agents_) a.reconfigure(e.change);
    for (auto& p : plants_) p.reconfigure(e.change);
  }
  applied_events_through_ = k_;
  const double t = step_time(k_, setup_.dt_s);
  record_.k = k_;
  record_.t_s = t;
  record_.leader = make_leader_state(t, setup_.trajectory->sample(t), last_heading_);
  last_heading_ = record_.leader.heading_rad;

  for (int i = 0; i < n; ++i) {
    RobotRecord& rr = record_.robots[i];
    const RobotSetup& r = setup_.robots[i];
    rr.state = states_[i];
    rr.output = r.plant->output(t, states_[i]);
    rr.desired = agents_[i].agent().desired(record_.leader);
    rr.shared = agents_[i].share(k_, record_.leader, PlantSample{states_[i], rr.output});
    positions_[i] = rr.output.position;
    desired_positions_[i] = rr.desired.p;
  }
  for (int i = 0; i < n; ++i) {
    RobotRecord& rr = record_.robots[i];
    const std::size_t degree = in_neighbours_[i].size();
    for (std::size_t k = 0; k < degree; ++k) scratch_shares_[k] = record_.robots[in_neighbours_[i][k]].shared;
    const CommandSample c =
        agents_[i].compute(k_, std::span<const AgentShared>(scratch_shares_.data(), degree));
    rr.command = c.command;
    rr.input = c.input;
    rr.applied = plants_[i].input_for(k_, c);
  }
  record_.metrics = compute_step_metrics(positions_, desired_positions_, edges_);
}

const StepRecord& Simulator::step() {
  if (done()) throw std::logic_error("Simulator::step called after the last step");
  evaluate();
  const double t = record_.t_s;
  for (int i = 0; i < robot_count(); ++i) {
    states_[i] = rk4_step(*setup_.robots[i].plant, t, states_[i], record_.robots[i].applied,
                          setup_.dt_s, setup_.substeps);
  }
  ++k_;
  return record_;
}

const StepRecord& Simulator::final_record() {
  evaluate();
  return record_;
}

Summary run_to_end(Simulator& sim) {
  MetricsAccumulator acc(sim.setup().dt_s, sim.robot_count());
  std::vector<PlantInput> inputs(static_cast<std::size_t>(sim.robot_count()));
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    for (int i = 0; i < sim.robot_count(); ++i) inputs[i] = r.robots[i].input;
    acc.add(r.t_s, r.metrics, inputs);
  }
  const StepRecord& f = sim.final_record();
  acc.add(f.t_s, f.metrics, {});
  return acc.summary();
}

}  // namespace formation
