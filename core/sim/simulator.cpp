#include "core/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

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

  states_.reserve(n);
  agents_.reserve(n);
  plants_.reserve(n);
  std::size_t max_degree = 0;
  for (int i = 0; i < n; ++i) {
    RobotSetup& r = setup_.robots[i];
    if (!r.plant || !r.agent)
      throw std::invalid_argument("robot " + std::to_string(i) + " is incomplete");
    std::vector<int> neighbours;
    std::vector<double> weights;
    for (int j : in_neighbours(setup_.adjacency, i)) {
      if (j == i) continue;
      neighbours.push_back(j);
      weights.push_back(setup_.adjacency(i, j));
    }
    if (r.links.neighbours.empty()) r.links.neighbours.resize(neighbours.size());
    max_degree = std::max(max_degree, neighbours.size());
    states_.push_back(r.plant->initial_state(r.initial_pose));
    // The runtimes own the controller and the link configurations from here on
    // (robots[i].agent and robots[i].links are then empty): one copy per link.
    agents_.emplace_back(i, std::move(r.agent), std::move(neighbours), std::move(weights),
                         std::move(r.links), setup_.network, r.plant->input_dim());
    r.links = {};
    agents_.back().set_sensor(std::move(r.sensor));
    plants_.emplace_back(std::move(r.command_link), i, setup_.network, r.plant->input_dim());
    plants_.back().set_input_max(r.input_max);
  }
  edges_ = graph_edges(setup_.adjacency);
  scratch_shares_.resize(max_degree);
  positions_.resize(n);
  desired_positions_.resize(n);
  reference_positions_.resize(n);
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
    rr.reference = agents_[i].agent().reference_point(rr.shared);
    positions_[i] = rr.output.position;
    desired_positions_[i] = rr.desired.p;
    reference_positions_[i] = rr.reference;
  }
  for (int i = 0; i < n; ++i) {
    RobotRecord& rr = record_.robots[i];
    const std::vector<int>& neighbours = agents_[i].in_neighbours();
    const std::size_t degree = neighbours.size();
    for (std::size_t k = 0; k < degree; ++k) {
      scratch_shares_[k] = record_.robots[neighbours[k]].shared;
    }
    const CommandSample c =
        agents_[i].compute(k_, std::span<const AgentShared>(scratch_shares_.data(), degree));
    rr.command = c.command;
    rr.input = c.input;
    rr.applied = plants_[i].input_for(k_, c);
  }
  record_.metrics =
      compute_step_metrics(positions_, desired_positions_, reference_positions_, edges_);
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
  for (int i = 0; i < sim.robot_count(); ++i) acc.set_input_max(i, sim.setup().robots[i].input_max);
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

namespace {

/// Capacity of a std::vector grown one element at a time to `count` elements (doubling).
double grown_capacity(double count) {
  return std::exp2(std::ceil(std::log2(std::max(1.0, count))));
}

}  // namespace

double estimate_memory_bytes(const SimSize& size) {
  // The process itself (code, libraries, allocator) before any scenario.
  constexpr double kProcessBytes = 24e6;
  // Per robot: plant, controller, agent and plant runtimes with their leader, plant and command
  // links, records, scenario entries (measured on the seeds' plants and trackers, with margin).
  constexpr double kRobotBytes = 16e3;
  // Per neighbour link: its StepLink, consensus-term scratch, in-neighbour entry, weight, edge
  // (metrics) and configuration (the set-up's, while the simulator is built).
  constexpr double kLinkBytes = sizeof(StepLink<AgentShared>) + sizeof(NeighbourTerm) +
                                sizeof(int) + sizeof(double) + sizeof(std::pair<int, int>) +
                                sizeof(LinkConfig);
  // Dense n x n adjacency matrices alive at once: the scenario's, the simulator's and one
  // being copied.
  constexpr double kAdjacencyCopies = 3.0;

  const double n = static_cast<double>(std::max(0L, size.robots));
  const double links = static_cast<double>(std::max(0L, size.neighbour_links));
  const double faulty = static_cast<double>(std::max(0L, size.faulty_links));
  const double horizon = static_cast<double>(std::max(0L, size.steps)) + 1.0;
  const double in_flight = std::clamp(static_cast<double>(size.in_flight_steps), 0.0, horizon);
  const double max_age = std::clamp(static_cast<double>(size.max_age_steps), 0.0, horizon);
  const double faulty_link_bytes =
      grown_capacity(in_flight + 1.0) *
          static_cast<double>(StepLink<AgentShared>::in_flight_bytes()) +
      std::min(static_cast<double>(AgeHistogram::kBins), grown_capacity(max_age + 1.0)) *
          sizeof(std::uint64_t);
  // MetricsAccumulator: four doubles per step, in vectors grown by doubling.
  const double metrics_bytes = 4.0 * sizeof(double) * grown_capacity(horizon);
  return kProcessBytes + n * kRobotBytes + links * kLinkBytes + faulty * faulty_link_bytes +
         kAdjacencyCopies * n * n * sizeof(double) + metrics_bytes;
}

}  // namespace formation
