#include "core/sim/runtime.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace formation {

AgentRuntime::AgentRuntime(int id, std::unique_ptr<AgentController> agent,
                           std::vector<int> in_neighbours, std::vector<double> weights, Links links,
                           const NetworkOptions& options, int input_dim)
    : id_(id),
      agent_(std::move(agent)),
      neighbours_(std::move(in_neighbours)),
      weights_(std::move(weights)),
      options_(options),
      leader_link_(
          LinkModel(std::move(links.leader), options.seed, link_id(LinkKind::kLeader, -1, id)),
          options.dt_s),
      plant_link_(
          LinkModel(std::move(links.plant), options.seed, link_id(LinkKind::kPlantToAgent, id, id)),
          options.dt_s) {
  if (neighbours_.size() != weights_.size() || neighbours_.size() != links.neighbours.size()) {
    throw std::invalid_argument("AgentRuntime: in-neighbours, weights and links differ in size");
  }
  neighbour_links_.reserve(neighbours_.size());
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const int from = options.symmetric_links ? std::min(neighbours_[k], id) : neighbours_[k];
    const int to = options.symmetric_links ? std::max(neighbours_[k], id) : id;
    neighbour_links_.emplace_back(LinkModel(std::move(links.neighbours[k]), options.seed,
                                            link_id(LinkKind::kNeighbour, from, to)),
                                  options.dt_s);
  }
  terms_.reserve(neighbours_.size());
  input_dim_ = input_dim;
}

namespace {
bool finite(const PlantSample& s) {
  return s.x.allFinite() && s.output.position.allFinite() && s.output.velocity.allFinite() &&
         std::isfinite(s.output.heading_rad);
}
bool finite(const AgentShared& s) {
  return s.p.allFinite() && s.v.allFinite() && s.desired.p.allFinite() && s.desired.v.allFinite() &&
         s.desired.a.allFinite();
}
}  // namespace

const AgentShared& AgentRuntime::share(long k, const LeaderState& leader,
                                       const PlantSample& plant) {
  leader_link_.offer(k, leader);
  if (sensor_) {
    PlantSample measured{sensor_->measure(k, plant.x), {}};
    measured.output = sensor_->output(leader.t_s, measured.x);
    plant_link_.offer(k, measured);
  } else {
    plant_link_.offer(k, plant);
  }
  const LeaderState* l = leader_link_.newest_at(k);
  used_plant_ = plant_link_.newest_at(k);
  t_ = leader.t_s;
  // Non-finite sensor data is never used: the robot halts this step and shares what it
  // shared before (the same rule in `formation sim` and in the processes).
  halted_ = !finite(*used_plant_);
  if (halted_) {
    ++invalid_;
  } else {
    shared_ = agent_->share(*l, used_plant_->output);
  }
  // One entry per step, halted ones included (they hold the previous share): compute()
  // indexes this history by step.
  if (options_.symmetric_delay) own_errors_.emplace_back(k, shared_.formation_error());
  return shared_;
}

CommandSample AgentRuntime::compute(long k, std::span<const AgentShared> shares) {
  terms_.clear();
  long oldest_used = k;
  for (std::size_t j = 0; j < neighbours_.size(); ++j) {
    StepLink<AgentShared>& link = neighbour_links_[j];
    link.offer(k, shares[j]);
    bool fresh = false;
    const AgentShared* s = link.newest_at(k, &fresh);
    if (options_.on_loss == LossPolicy::kDrop && !fresh) continue;
    if (!finite(*s)) {
      ++invalid_;
      continue;  // never used
    }
    NeighbourTerm term{weights_[j], s->formation_error(), std::nullopt};
    if (options_.symmetric_delay) {
      // Own error of the same step as the neighbour's message (step 0 before any delivery).
      const long step = link.newest_step();
      oldest_used = std::min(oldest_used, step);
      // own_errors_ holds consecutive steps: index directly.
      const long offset = step - own_errors_.front().first;
      if (offset >= 0 && offset < static_cast<long>(own_errors_.size())) {
        term.own_error = own_errors_[static_cast<std::size_t>(offset)].second;
      }
    }
    terms_.push_back(term);
  }
  if (options_.symmetric_delay) {
    while (own_errors_.size() > 1 && own_errors_.front().first < oldest_used)
      own_errors_.pop_front();
  }
  CommandSample out;
  if (halted_) {
    out.input = PlantInput::Zero(input_dim_);
    out.halted = true;
    return out;
  }
  out.command = agent_->consensus_command(shared_, terms_);
  out.input =
      agent_->plant_input(t_, options_.dt_s, used_plant_->x, used_plant_->output, out.command);
  if (!out.input.allFinite()) {
    out.input.setZero();  // never apply a non-finite input
    out.halted = true;
  }
  return out;
}

int AgentRuntime::reconfigure(const LinkChange& change) {
  int changed = 0;
  auto apply = [&](auto& link, const char* kind, int from) {
    if (auto c = change(kind, from, id_, link.model().config())) {
      link.model().reconfigure(*c);
      ++changed;
    }
  };
  apply(leader_link_, "leader", -1);
  apply(plant_link_, "plant", id_);
  for (std::size_t k = 0; k < neighbour_links_.size(); ++k)
    apply(neighbour_links_[k], "neighbour", neighbours_[k]);
  return changed;
}

std::size_t AgentRuntime::link_memory_bytes() const {
  std::size_t bytes = leader_link_.memory_bytes() + plant_link_.memory_bytes();
  for (const auto& link : neighbour_links_) bytes += link.memory_bytes();
  bytes += (neighbour_links_.capacity() - neighbour_links_.size()) * sizeof(StepLink<AgentShared>);
  bytes += neighbours_.capacity() * sizeof(int) + weights_.capacity() * sizeof(double) +
           terms_.capacity() * sizeof(NeighbourTerm);
  return bytes;
}

int PlantRuntime::reconfigure(const LinkChange& change) {
  if (auto c = change("command", id_, id_, link_.model().config())) {
    link_.model().reconfigure(*c);
    return 1;
  }
  return 0;
}

PlantRuntime::PlantRuntime(LinkConfig command_link, int id, const NetworkOptions& options,
                           int input_dim)
    : id_(id),
      link_(LinkModel(std::move(command_link), options.seed,
                      link_id(LinkKind::kAgentToPlant, id, id)),
            options.dt_s, false),  // before t = 0 the robot stood still: no command
      zero_(PlantInput::Zero(input_dim)) {}

const PlantInput& PlantRuntime::input_for(long k, const CommandSample& command) {
  link_.offer(k, command);
  const CommandSample* c = link_.newest_at(k);
  if (c == nullptr || c->halted) return zero_;
  if (input_max_.size() == 0) return c->input;
  applied_ = c->input;
  saturate(applied_, input_max_);  // summary.json counts saturation (MetricsAccumulator)
  return applied_;
}

}  // namespace formation
