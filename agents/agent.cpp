#include "agents/agent.hpp"

#include <spdlog/spdlog.h>

#include "core/graph.hpp"
#include "dds/convert.hpp"
#include "dds/topics.hpp"
#include "scenario/build.hpp"

namespace formation::agent {

using process::run_clock_s;

AgentIo::AgentIo(process::Node& n) : node(n), sc(n.scenario()), id(n.options().id) {
  plant_model = scenario::make_plant(sc, id);
  for (int j : in_neighbours(sc.adjacency, id)) {
    if (j == id) continue;
    neighbours.push_back(j);
    weights.push_back(sc.adjacency(id, j));
  }
  for (int j = 0; j < sc.robot_count; ++j) {
    if (j != id && sc.adjacency(j, id) != 0.0) ++out_degree;
  }
  const std::size_t m = neighbours.size();
  neighbour.resize(m);
  link_dropped.assign(m, 0);
  link_delayed.assign(m, 0);
  neighbour_age_s.resize(m);
  if (!node.lockstep()) {
    const NetworkOptions net = scenario::make_network_options(sc);
    const AgentRuntime::Links configs = scenario::make_agent_links(sc, id);
    for (std::size_t k = 0; k < m; ++k) {
      const int from = net.symmetric_links ? std::min(neighbours[k], id) : neighbours[k];
      const int to = net.symmetric_links ? std::max(neighbours[k], id) : id;
      realtime_links.emplace_back(configs.neighbours[k], net.seed,
                                  link_id(LinkKind::kNeighbour, from, to));
    }
  }
  const dds::EndpointQos qos =
      node.lockstep() ? node.lockstep_qos() : dds::realtime_qos(3.0 * sc.dt_s, 0.5);
  const int state_dim = plant_model->state_dim();
  if (node.lockstep()) {
    leader_batch_reader = std::make_unique<dds::Reader<msg::LeaderBatchPubSubType>>(
        node.participant(), dds::leader_batch_topic(), node.lockstep_batch_qos(),
        [this](const msg::LeaderBatch& b, const auto&) {
          for (const msg::LeaderState& s : b.states()) store(leader, s, dds::is_valid(s), -1);
        });
  } else {
    leader_reader = std::make_unique<dds::Reader<msg::LeaderStatePubSubType>>(
        node.participant(), dds::leader_topic(), qos,
        [this](const msg::LeaderState& s, const auto&) { store(leader, s, dds::is_valid(s), -1); });
  }
  plant_reader = std::make_unique<dds::Reader<msg::PlantStatePubSubType>>(
      node.participant(), dds::plant_state_topic(id), qos,
      [this, state_dim](const msg::PlantState& s, const auto&) {
        store(plant, s, dds::is_valid(s, state_dim), -1);
      });
  for (std::size_t k = 0; k < m; ++k) {
    neighbour_readers.push_back(std::make_unique<dds::Reader<msg::AgentStatePubSubType>>(
        node.participant(), dds::agent_state_topic(neighbours[k]), qos,
        [this, k](const msg::AgentState& s, const auto&) {
          store(neighbour[k], s, dds::is_valid(s), static_cast<int>(k));
        }));
  }
  state_writer = node.data_writer<msg::AgentStatePubSubType>(dds::agent_state_topic(id), qos);
  command_writer = node.data_writer<msg::CommandPubSubType>(dds::command_topic(id), qos);
  if (node.lockstep()) {
    record_writer = node.data_writer<msg::RecordBatchPubSubType>(dds::record_topic(id),
                                                                 node.lockstep_batch_qos());
  }
}

int AgentIo::leader_writers() const {
  return leader_reader ? leader_reader->matched() : leader_batch_reader->matched();
}

int AgentIo::command_readers() const { return node.lockstep() ? 1 : 2; }

template <class Msg>
void AgentIo::store(dds::Mailbox<Msg>& box, const Msg& m, bool valid, int k) {
  {
    std::lock_guard<std::mutex> lock(node.mutex());
    if (node.lockstep()) {
      // Invalid samples go on to the runtime, which refuses them exactly as `formation sim`.
      if (box.put(m) && !valid) ++invalid;
    } else if (!valid) {
      ++invalid;  // never used
    } else {
      const double now = run_clock_s();
      double release = now;
      if (k >= 0) {
        // The same link model as lockstep, on the steady clock: a timed delivery queue.
        const LinkDecision d =
            realtime_links[k].decide(static_cast<std::uint64_t>(m.step()), m.t_s());
        if (!d.delivered) {
          ++link_dropped[k];
          return;
        }
        release = now + (d.delivery_time_s - m.t_s());
        if (release > now) ++link_delayed[k];
      }
      box.arrive(m, release);
    }
  }
  if (node.lockstep()) {
    node.notify_step(m.step());
  } else if (k < 0 && std::is_same_v<Msg, msg::PlantState>) {
    node.notify();  // realtime: the plant state triggers the control step
  }
}

bool AgentIo::await_start() {
  auto matched = [&] {
    if (leader_writers() < 1 || plant_reader->matched() < 1) return false;
    for (const auto& r : neighbour_readers) {
      if (r->matched() < 1) return false;
    }
    // Readers of agent_state: the out-neighbours; of command: the plant (and in realtime the
    // monitor); of the record batches (lockstep): the monitor.
    return state_writer->matched() >= out_degree &&
           command_writer->matched() >= command_readers() &&
           (!record_writer || record_writer->matched() >= 1);
  };
  auto missing = [&] {
    std::string s;
    if (leader_writers() < 1)
      s += " " + (leader_reader ? dds::leader_topic() : dds::leader_batch_topic()) + " writer;";
    if (plant_reader->matched() < 1) s += " " + dds::plant_state_topic(id) + " writer;";
    for (std::size_t k = 0; k < neighbours.size(); ++k) {
      if (neighbour_readers[k]->matched() < 1)
        s += " " + dds::agent_state_topic(neighbours[k]) + " writer;";
    }
    if (state_writer->matched() < out_degree) {
      s += " " + dds::agent_state_topic(id) + " readers " +
           std::to_string(state_writer->matched()) + "/" + std::to_string(out_degree) + ";";
    }
    if (command_writer->matched() < command_readers()) {
      s += " " + dds::command_topic(id) + " readers " + std::to_string(command_writer->matched()) +
           "/" + std::to_string(command_readers()) + ";";
    }
    if (record_writer && record_writer->matched() < 1)
      s += " " + dds::record_topic(id) + " reader;";
    return "missing" + s;
  };
  if (!node.await_start(matched, missing)) return false;
  matched_state_readers = state_writer->matched();
  for (const auto& r : neighbour_readers) matched_neighbour_writers.push_back(r->matched());
  return true;
}

msg::Command AgentIo::command_msg(long k, double t, const msg::PlantState& pm,
                                  const PlantOutput& output, const AgentShared& shared,
                                  const Vec2& reference, const Vec2& command,
                                  const PlantInput& input, bool halt) const {
  msg::Command cm;
  cm.robot_id(static_cast<std::uint32_t>(id));
  cm.step(k);
  cm.t_s(t);
  cm.sample_time_s(pm.sample_time_s());
  cm.input(std::vector<double>(input.data(), input.data() + input.size()));
  cm.ux(command.x());
  cm.uy(command.y());
  cm.x_m(output.position.x());
  cm.y_m(output.position.y());
  cm.theta_rad(output.heading_rad);
  cm.vx_mps(output.velocity.x());
  cm.vy_mps(output.velocity.y());
  cm.xd_m(shared.desired.p.x());
  cm.yd_m(shared.desired.p.y());
  cm.xr_m(reference.x());
  cm.yr_m(reference.y());
  cm.halted(halt);
  cm.send_time_s(run_clock_s());
  return cm;
}

std::unique_ptr<io::ControllerStateWriter> AgentIo::controller_state_writer() const {
  if (sc.controller_state_every <= 0 || node.options().run_dir.empty()) return nullptr;
  return std::make_unique<io::ControllerStateWriter>(
      io::agent_controller_state_file(node.options().run_dir, id));
}

nlohmann::json AgentIo::stats(const process::Counters& counters,
                              const nlohmann::json& link_rows) const {
  nlohmann::json links = nlohmann::json::array();
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    links.push_back({{"source", neighbours[j]},
                     {"received", neighbour[j].received()},
                     {"age_p50_s", neighbour_age_s[j].percentile(50)},
                     {"age_p99_s", neighbour_age_s[j].percentile(99)}});
  }
  nlohmann::json j = counters.to_json();
  j["name"] = node.name();
  j["plant_age_p50_s"] = plant_age_s.percentile(50);
  j["plant_age_p99_s"] = plant_age_s.percentile(99);
  j["links"] = links;
  j["link_rows"] = link_rows;
  j["in_neighbours"] = neighbours;
  j["agent_state_readers_matched"] = matched_state_readers;
  j["neighbour_writers_matched"] = matched_neighbour_writers;
  return j;
}

}  // namespace formation::agent
