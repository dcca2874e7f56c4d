// formation-agent --id I: robot I's controller (consensus layer + tracking controller).
// Reads formation/leader, formation/robot<I>/plant_state and formation/robot<J>/agent_state for
// its in-neighbours J only (a_IJ != 0); writes formation/robot<I>/agent_state and
// formation/robot<I>/command. lockstep: step k waits for every input of step k; realtime:
// the newest inputs at the control rate, with the scenario's stale-neighbour policy.

#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/control/agent.hpp"
#include "core/graph.hpp"
#include "core/sim/runtime.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/node.hpp"
#include "dds/realtime.hpp"
#include "dds/topics.hpp"
#include "scenario/build.hpp"
#include "scenario/fault.hpp"

namespace {

using namespace formation;
using namespace formation::dds;

template <class Msg>
struct Box {
  std::map<long long, Msg> by_step;  // lockstep
  long long used_through = -1;       // lockstep: steps already used (re-sends of them are ignored)
  Msg latest;                        // realtime
  long long latest_step = -1;
  double latest_received_s = -1.0;
  long received = 0;
  long invalid = 0;
  long link_dropped = 0;  // realtime: lost by the link model
  long link_delayed = 0;  // realtime: held back by the link model
  Samples age_s;  // use time - sample time (realtime)
  LinkModel* link = nullptr;  // realtime: the link fault model applied on receipt (or none)
  std::deque<std::pair<double, Msg>> pending;  // realtime: (release time, sample)

  template <class Valid>
  void store(const Msg& m, bool lockstep, Valid valid) {
    if (lockstep && m.step() <= used_through) return;  // a re-send of a step already used
    ++received;
    if (!valid(m)) {
      ++invalid;  // never used: realtime drops it here; lockstep passes it on to the runtime,
      if (!lockstep) return;  // which refuses non-finite data exactly as `formation sim` does
    }
    if (lockstep) {
      by_step[m.step()] = m;
      return;
    }
    const double now = steady_now_s();
    double release = now;
    if (link != nullptr) {
      // The same model as lockstep, on the steady clock: a timed delivery queue.
      const LinkDecision d = link->decide(static_cast<std::uint64_t>(m.step()), m.t_s());
      if (!d.delivered) {
        ++link_dropped;
        return;
      }
      release = now + (d.delivery_time_s - m.t_s());
      if (release > now) ++link_delayed;
    }
    pending.emplace_back(release, m);
    release_due(now);
  }

  /// Realtime: moves the samples whose release time has come into `latest`.
  void release_due(double now) {
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->first <= now) {
        if (it->second.step() > latest_step) {
          latest = it->second;
          latest_step = it->second.step();
          latest_received_s = it->first;
          age_s.add(it->first - it->second.sample_time_s());
        }
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
  }
};

int run(const NodeOptions& options) {
  const std::string name = "agent" + std::to_string(options.id);
  Node node(options, name, static_cast<std::uint32_t>(options.id));
  const scenario::Scenario& sc = node.scenario();
  const int id = options.id;
  const bool lockstep = node.mode() == TimeMode::kLockstep;
  const auto agent = scenario::make_agent(sc, id);
  const auto plant_model = scenario::make_plant(sc, id);  // for the state size only
  const int state_dim = plant_model->state_dim();

  std::vector<int> neighbours;
  std::vector<double> weights;
  for (int j : in_neighbours(sc.adjacency, id)) {
    if (j == id) continue;
    neighbours.push_back(j);
    weights.push_back(sc.adjacency(id, j));
  }
  int out_degree = 0;
  for (int j = 0; j < sc.robot_count; ++j) {
    if (j != id && sc.adjacency(j, id) != 0.0) ++out_degree;
  }

  const EndpointQos qos = lockstep ? lockstep_qos() : realtime_qos(3.0 * sc.dt_s, 0.5);
  Box<msg::LeaderState> leader_box;
  Box<msg::PlantState> plant_box;
  std::vector<Box<msg::AgentState>> neighbour_box(neighbours.size());
  // Realtime: the neighbour links' fault models (seeded like lockstep's) act on receipt.
  const NetworkOptions net = scenario::make_network_options(sc);
  const AgentRuntime::Links link_configs = scenario::make_agent_links(sc, id);
  std::vector<LinkModel> realtime_links;
  for (std::size_t k = 0; k < neighbours.size(); ++k) {
    const int from = net.symmetric_links ? std::min(neighbours[k], id) : neighbours[k];
    const int to = net.symmetric_links ? std::max(neighbours[k], id) : id;
    realtime_links.emplace_back(link_configs.neighbours[k], net.seed, link_id(LinkKind::kNeighbour, from, to));
  }
  if (!lockstep) {
    for (std::size_t k = 0; k < neighbours.size(); ++k) neighbour_box[k].link = &realtime_links[k];
  }

  Reader<msg::LeaderStatePubSubType> leader_reader(
      node.participant(), leader_topic(), qos, [&](const msg::LeaderState& m, const auto&) {
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          leader_box.store(m, lockstep, [](const auto& s) { return is_valid(s); });
        }
        if (lockstep) node.notify_step(m.step());
      });
  Reader<msg::PlantStatePubSubType> plant_reader(
      node.participant(), plant_state_topic(id), qos, [&](const msg::PlantState& m, const auto&) {
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          plant_box.store(m, lockstep, [&](const auto& s) { return is_valid(s, state_dim); });
        }
        if (lockstep) {
          node.notify_step(m.step());
        } else {
          node.notify();  // realtime: the plant state triggers the control step
        }
      });
  std::vector<std::unique_ptr<Reader<msg::AgentStatePubSubType>>> neighbour_readers;
  for (std::size_t k = 0; k < neighbours.size(); ++k) {
    neighbour_readers.push_back(std::make_unique<Reader<msg::AgentStatePubSubType>>(
        node.participant(), agent_state_topic(neighbours[k]), qos,
        [&, k](const msg::AgentState& m, const auto&) {
          {
            std::lock_guard<std::mutex> lock(node.mutex());
            neighbour_box[k].store(m, lockstep, [](const auto& s) { return is_valid(s); });
          }
          if (lockstep) node.notify_step(m.step());
        }));
  }
  Writer<msg::AgentStatePubSubType> state_writer(node.participant(), agent_state_topic(id), qos);
  Writer<msg::CommandPubSubType> command_writer(node.participant(), command_topic(id), qos);

  // Readers of agent_state: the out-neighbours (the monitor measures plant states); of command:
  // the plant and the monitor.
  const int state_readers = out_degree;
  auto matched = [&] {
    if (leader_reader.matched() < 1 || plant_reader.matched() < 1) return false;
    for (const auto& r : neighbour_readers) {
      if (r->matched() < 1) return false;
    }
    return state_writer.matched() >= state_readers && command_writer.matched() >= 2;
  };
  auto missing = [&] {
    std::string s;
    if (leader_reader.matched() < 1) s += " formation/leader writer;";
    if (plant_reader.matched() < 1) s += " " + plant_state_topic(id) + " writer;";
    for (std::size_t k = 0; k < neighbours.size(); ++k) {
      if (neighbour_readers[k]->matched() < 1) s += " " + agent_state_topic(neighbours[k]) + " writer;";
    }
    if (state_writer.matched() < state_readers) {
      s += " " + agent_state_topic(id) + " readers " + std::to_string(state_writer.matched()) + "/" +
           std::to_string(state_readers) + ";";
    }
    if (command_writer.matched() < 2) {
      s += " " + command_topic(id) + " readers " + std::to_string(command_writer.matched()) + "/2;";
    }
    return "missing" + s;
  };
  if (!node.await_start(matched, missing)) return node.stop_requested() ? kExitOk : kExitTimeout;

  // Recorded for the graph-matching test: readers exist exactly for the in-neighbours, so
  // agent_state writers match exactly the out-neighbours.
  const int matched_state_readers = state_writer.matched();
  std::vector<int> matched_neighbour_writers;
  for (const auto& r : neighbour_readers) matched_neighbour_writers.push_back(r->matched());

  AgentRuntime runtime(id, scenario::make_agent(sc, id), neighbours, weights,
                       scenario::make_agent_links(sc, id), scenario::make_network_options(sc),
                       plant_model->input_dim());
  std::vector<AgentShared> shares(neighbours.size());
  const long steps = sc.steps();
  std::vector<NeighbourTerm> terms;
  terms.reserve(neighbours.size());
  std::vector<msg::AgentState> last_neighbour(neighbours.size());
  std::vector<bool> have_neighbour(neighbours.size(), false);
  long deadline_misses = 0;
  long resends = 0;
  // Test hook: FORMATION_TEST_LOSE_STATE=<agent id>:<step> makes that agent skip writing its
  // state of that step once, as if the transport had lost it (the lockstep re-send must
  // recover it). Unset in normal use.
  long long lose_state_step = -1;
  if (const char* lose = std::getenv("FORMATION_TEST_LOSE_STATE")) {
    int lose_id = -1;
    long long step = -1;
    if (std::sscanf(lose, "%d:%lld", &lose_id, &step) == 2 && lose_id == id) lose_state_step = step;
  }
  // Lockstep: the recent outputs, re-sent while this agent waits (see Node::wait_until).
  std::deque<msg::AgentState> recent_states;
  std::deque<msg::Command> recent_commands;
  long long waiting_step = 0;
  AgentShared last_shared;  // what this agent shares (held while it has no inputs yet)
  long previous_k = -1;     // realtime: the previous step computed
  const auto resend = [&] {
    if (++resends <= 5) {
      spdlog::warn("step {}: inputs late by 1 s: re-sending the last {} states and {} commands",
                   waiting_step, recent_states.size(), recent_commands.size());
    }
    for (msg::AgentState& m : recent_states) state_writer.write(m);
    for (msg::Command& m : recent_commands) command_writer.write(m);
  };
  long halts = 0;
  if (!lockstep) {
    RateLoop start(node.start_time_s(), sc.dt_s, 0.0);
    start.wait_for_tick(0);  // the plants start their clocks then
  }
  long stale_neighbour_steps = 0;

  const std::vector<LinkEvent> link_events = scenario::make_link_events(sc);
  long next_event = 0;
  long faults_applied = 0;
  auto apply_change = [&](const LinkChange& change) {
    if (lockstep) return runtime.reconfigure(change);
    int changed = 0;
    std::lock_guard<std::mutex> lock(node.mutex());
    for (std::size_t j = 0; j < neighbours.size(); ++j) {
      if (auto c = change("neighbour", neighbours[j], id, realtime_links[j].config())) {
        realtime_links[j].reconfigure(*c);
        ++changed;
      }
    }
    return changed;
  };
  for (long k = 0; k <= steps; ++k) {
    node.set_working_step(k);
    // Scheduled link faults at their step (as `formation sim`), then live ones from
    // `formation fault`, applied from this step on.
    for (const LinkEvent& e : link_events) {
      if (e.step >= next_event && e.step <= k) apply_change(e.change);  // realtime k may jump
    }
    next_event = k + 1;
    for (const std::string& text : node.take_fault_commands()) {
      try {
        const scenario::FaultCommand f = scenario::FaultCommand::parse(text);
        const int changed = apply_change(scenario::make_link_change(f));
        ++faults_applied;
        if (changed > 0) spdlog::info("step {}: live fault applied to {} link(s): {}", k, changed, f.describe());
      } catch (const std::exception& e) {
        spdlog::warn("step {}: ignored fault command: {}", k, e.what());
      }
    }
    msg::LeaderState lm;
    msg::PlantState pm;
    bool halt = false;
    if (lockstep) {
      waiting_step = k;
      if (!node.wait_until([&] { return leader_box.by_step.count(k) && plant_box.by_step.count(k); },
                           options.step_timeout_s, resend)) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: waiting for {}{}", k, leader_box.by_step.count(k) ? "" : "leader ",
                      plant_box.by_step.count(k) ? "" : "plant" + std::to_string(id));
        return kExitTimeout;
      }
      std::lock_guard<std::mutex> lock(node.mutex());
      lm = leader_box.by_step[k];
      pm = plant_box.by_step[k];
      leader_box.by_step.erase(k);
      plant_box.by_step.erase(k);
      leader_box.used_through = k;
      plant_box.used_through = k;
    } else {
      // Realtime: triggered by the plant's state of tick k (the controller runs as soon as
      // its sensor data is in); the robot halts if it does not come within the stale timeout.
      const bool fresh_state = node.wait_until([&] { return plant_box.latest_step >= k; },
                                               sc.dt_s + sc.stale_timeout_s);
      if (node.stop_requested()) break;
      std::lock_guard<std::mutex> lock(node.mutex());
      if (plant_box.latest_step > k) k = static_cast<long>(plant_box.latest_step);  // catch up
      if (!fresh_state) {
        ++deadline_misses;
        if (deadline_misses <= 5) spdlog::warn("step {}: no plant state within {:.3f} s: robot halts", k, sc.dt_s + sc.stale_timeout_s);
      }
      const double now = steady_now_s();
      if (leader_box.latest_step < 0 || plant_box.latest_step < 0 ||
          now - plant_box.latest_received_s > sc.stale_timeout_s ||
          now - leader_box.latest_received_s > sc.stale_timeout_s) {
        halt = true;  // stale or missing plant state or reference: the robot halts
      }
      if (!fresh_state) halt = true;
      lm = leader_box.latest;
      pm = plant_box.latest;
    }
    const double t = step_time(k, sc.dt_s);
    const LeaderState leader = from_msg(lm);
    PlantState x;
    state_of(pm, x);
    const PlantOutput output = output_of(pm);
    // lockstep: the same runtime as `formation sim` decides what the links deliver.
    // Realtime: before the first leader and plant states there is nothing to share (the virtual
    // reference of a reference tracker must not start from empty messages).
    const bool have_inputs = lockstep || (leader_box.latest_step >= 0 && plant_box.latest_step >= 0);
    if (have_inputs) {
      last_shared = lockstep ? runtime.share(k, leader, PlantSample{x, output}) : agent->share(leader, output);
    }
    const AgentShared& shared = last_shared;

    msg::AgentState sm = to_msg(shared, id, k, t);
    sm.sample_time_s(pm.sample_time_s());
    sm.send_time_s(steady_now_s());
    if (k == lose_state_step) {
      spdlog::warn("step {}: FORMATION_TEST_LOSE_STATE: state {} not written (a lost sample)", k, k);
    } else {
      state_writer.write(sm);
    }
    if (lockstep) {
      recent_states.push_back(sm);  // the hook's "lost" state too: a re-send must recover it
      if (recent_states.size() > kLockstepResendHistory) recent_states.pop_front();
    }

    terms.clear();
    if (lockstep) {
      const bool all = node.wait_until(
          [&] {
            for (const auto& b : neighbour_box) {
              if (!b.by_step.count(k)) return false;
            }
            return true;
          },
          options.step_timeout_s, resend);
      if (!all) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: neighbour states missing after {:.0f} s", k, options.step_timeout_s);
        return kExitTimeout;
      }
      std::lock_guard<std::mutex> lock(node.mutex());
      for (std::size_t j = 0; j < neighbours.size(); ++j) {
        shares[j] = from_msg(neighbour_box[j].by_step[k]);
        neighbour_box[j].by_step.erase(k);
        neighbour_box[j].used_through = k;
      }
    } else {
      std::lock_guard<std::mutex> lock(node.mutex());
      const double now = steady_now_s();
      for (std::size_t j = 0; j < neighbours.size(); ++j) {
        neighbour_box[j].release_due(now);
        const auto& b = neighbour_box[j];
        const bool fresh = b.latest_step >= 0 && now - b.latest_received_s <= sc.stale_timeout_s;
        if (fresh) {
          last_neighbour[j] = b.latest;
          have_neighbour[j] = true;
        } else {
          ++stale_neighbour_steps;
          if (sc.stale_neighbour == "halt") halt = true;
          if (sc.stale_neighbour == "drop" || !have_neighbour[j]) continue;
        }
        if (have_neighbour[j]) {
          terms.push_back({weights[j], from_msg(last_neighbour[j]).formation_error(), std::nullopt});
        }
      }
    }

    msg::Command cm;
    cm.robot_id(static_cast<std::uint32_t>(id));
    cm.step(k);
    cm.t_s(t);
    cm.sample_time_s(pm.sample_time_s());
    Vec2 command = Vec2::Zero();
    PlantInput input = PlantInput::Zero(plant_model->input_dim());
    if (lockstep) {
      const CommandSample c = runtime.compute(k, shares);
      command = c.command;
      input = c.input;
      halt = c.halted;
    } else if (!halt) {
      command = agent->consensus_command(shared, terms);
      // Over the time since the previous step: a catch-up skips steps, and the tracker and the
      // virtual reference must not fall behind the wall clock.
      const double elapsed_s = static_cast<double>(previous_k >= 0 ? k - previous_k : 1) * sc.dt_s;
      input = agent->plant_input(t, elapsed_s, x, output, command);
      if (!input.allFinite()) {
        input.setZero();  // never send a non-finite input
        halt = true;
      }
    }
    previous_k = k;  // a halted step holds the reference, as in `formation sim`
    if (halt) ++halts;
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
    cm.halted(halt);
    cm.send_time_s(steady_now_s());
    command_writer.write(cm);
    if (lockstep) {
      recent_commands.push_back(cm);
      if (recent_commands.size() > kLockstepResendHistory) recent_commands.pop_front();
    }
    // Realtime deadline: the command must be out within one period of the state it uses.
    if (!lockstep && cm.send_time_s() - pm.sample_time_s() > sc.dt_s) {
      ++deadline_misses;
      if (deadline_misses <= 5) spdlog::warn("step {}: command {:.2f} ms after its state (period {:.1f} ms)", k, 1e3 * (cm.send_time_s() - pm.sample_time_s()), 1e3 * sc.dt_s);
    }
  }

  long invalid = leader_box.invalid + plant_box.invalid + runtime.invalid_samples();
  // links.csv rows: lockstep from the link model (as `formation sim`), realtime from what
  // DDS delivered (neighbours publish every step, so a missing step is a lost sample).
  nlohmann::json link_rows = nlohmann::json::array();
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    if (lockstep) {
      const auto& l = runtime.neighbour_link(j);
      const auto& c = l.counters();
      link_rows.push_back({{"from", neighbours[j]}, {"to", id}, {"sent", c.sent}, {"delivered", c.delivered},
                           {"dropped", c.dropped}, {"delayed", c.delayed},
                           {"age_mean_s", l.age_mean_steps() * sc.dt_s},
                           {"age_p50_s", l.age_percentile_steps(50) * sc.dt_s},
                           {"age_p99_s", l.age_percentile_steps(99) * sc.dt_s}});
    } else {
      const auto& b = neighbour_box[j];
      const long sent = std::max<long>(b.latest_step + 1, b.received);
      const long delivered = b.received - b.link_dropped - b.invalid - static_cast<long>(b.pending.size());
      link_rows.push_back({{"from", neighbours[j]}, {"to", id}, {"sent", sent}, {"delivered", delivered},
                           {"dropped", sent - delivered}, {"delayed", b.link_delayed}, {"age_mean_s", b.age_s.mean()},
                           {"age_p50_s", b.age_s.percentile(50)}, {"age_p99_s", b.age_s.percentile(99)}});
    }
  }
  nlohmann::json links = nlohmann::json::array();
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    invalid += neighbour_box[j].invalid;
    links.push_back({{"source", neighbours[j]},
                     {"received", neighbour_box[j].received},
                     {"invalid", neighbour_box[j].invalid},
                     {"age_p50_s", neighbour_box[j].age_s.percentile(50)},
                     {"age_p99_s", neighbour_box[j].age_s.percentile(99)}});
  }
  spdlog::info("done: {} halted steps, {} stale neighbour steps, {} invalid samples dropped", halts,
               stale_neighbour_steps, invalid);
  if (!options.run_dir.empty()) {
    nlohmann::json j{{"name", name},
                     {"ticks", lockstep ? 0 : steps + 1},
                     {"deadline_misses", deadline_misses},
                     {"lockstep_resends", resends},
                     {"halted_steps", halts},
                     {"live_faults", faults_applied},
                     {"stale_neighbour_steps", stale_neighbour_steps},
                     {"invalid_samples", invalid},
                     {"plant_age_p50_s", plant_box.age_s.percentile(50)},
                     {"plant_age_p99_s", plant_box.age_s.percentile(99)},
                     {"links", links},
                     {"link_rows", link_rows},
                     {"in_neighbours", neighbours},
                     {"agent_state_readers_matched", matched_state_readers},
                     {"neighbour_writers_matched", matched_neighbour_writers}};
    write_stats(options.run_dir + "/logs/" + name + ".stats.json", j.dump());
  }
  waiting_step = steps + 1;
  node.finish(steps, lockstep ? std::function<void()>(resend) : std::function<void()>());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return formation::dds::node_main(argc, argv, "formation-agent: one robot's controller in a Formation run", "agent", true, run);
}
