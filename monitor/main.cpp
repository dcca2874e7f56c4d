// formation-monitor: hears the leader and every robot, computes the same metrics as
// `formation sim` (shared code) and writes the run directory. Prints one progress line per
// second unless --quiet. lockstep: records every step once its plant states and commands are
// in (positions from the plants, desired positions from the leader: the truth); realtime:
// samples the newest plant states, commands and leader state at the control rate.

#include <spdlog/spdlog.h>

#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/control/agent.hpp"
#include "core/metrics/metrics.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/node.hpp"
#include "dds/realtime.hpp"
#include "dds/topics.hpp"
#include "io/run_dir.hpp"
#include "scenario/build.hpp"

namespace {

using namespace formation;
using namespace formation::dds;

constexpr long kProgressEvery = 32;  // steps between progress reports to the leader

struct Inbox {
  std::map<long long, msg::LeaderState> leader;
  long long used_through = -1;  // lockstep: steps already recorded (re-sends of them are ignored)
  std::vector<std::map<long long, msg::Command>> commands;
  std::vector<std::map<long long, msg::PlantState>> plants;
  msg::LeaderState leader_latest;
  long long leader_latest_step = -1;
  std::vector<msg::Command> command_latest;
  std::vector<msg::PlantState> plant_latest;
  std::vector<long long> plant_latest_step;
  long received = 0;
  long invalid = 0;
};

int run(const NodeOptions& options, bool quiet) {
  Node node(options, "monitor", kLeaderId);
  const scenario::Scenario& sc = node.scenario();
  const int n = static_cast<int>(sc.robot_count);
  const bool lockstep = node.mode() == TimeMode::kLockstep;
  if (options.run_dir.empty()) throw std::invalid_argument("the monitor needs --run-dir");

  std::vector<std::unique_ptr<Plant>> plants;
  std::vector<std::unique_ptr<AgentController>> agents;
  io::RunInfo info;
  info.mode = lockstep ? "lockstep" : "realtime";
  info.command = "formation run";
  for (int i = 0; i < n; ++i) {
    plants.push_back(scenario::make_plant(sc, i));
    agents.push_back(scenario::make_agent(sc, i));
    info.plant_models.push_back(plants.back()->model_name());
    info.input_names.push_back(plants.back()->input_names());
    info.state_names.push_back(plants.back()->state_names());
  }

  // lockstep with perfect leader and plant links: each command carries the true plant output
  // it was computed from, so the plant states need not be read (n fewer samples per step).
  const bool from_commands = lockstep && scenario::agents_see_truth(sc);
  Inbox inbox;
  inbox.commands.resize(n);
  inbox.plants.resize(n);
  inbox.command_latest.resize(n);
  inbox.plant_latest.resize(n);
  inbox.plant_latest_step.assign(n, -1);
  const EndpointQos qos = lockstep ? lockstep_qos() : realtime_qos(3.0 * sc.dt_s, 0.5);

  Reader<msg::LeaderStatePubSubType> leader_reader(
      node.participant(), leader_topic(), qos, [&](const msg::LeaderState& m, const auto&) {
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          if (lockstep && m.step() <= inbox.used_through) return;  // a re-send of a recorded step
          ++inbox.received;
          if (!is_valid(m)) {
            ++inbox.invalid;
          } else if (lockstep) {
            inbox.leader[m.step()] = m;
          } else if (m.step() > inbox.leader_latest_step) {
            inbox.leader_latest = m;
            inbox.leader_latest_step = m.step();
          }
        }
        if (lockstep) node.notify_step(m.step());
      });
  std::vector<std::unique_ptr<Reader<msg::CommandPubSubType>>> command_readers;
  std::vector<std::unique_ptr<Reader<msg::PlantStatePubSubType>>> plant_readers;
  for (int i = 0; i < n; ++i) {
    const int input_dim = plants[i]->input_dim();
    const int state_dim = plants[i]->state_dim();
    command_readers.push_back(std::make_unique<Reader<msg::CommandPubSubType>>(
        node.participant(), command_topic(i), qos, [&, i, input_dim](const msg::Command& m, const auto&) {
          {
            std::lock_guard<std::mutex> lock(node.mutex());
            if (lockstep && m.step() <= inbox.used_through) return;  // a re-send of a recorded step
            ++inbox.received;
            if (!is_valid(m, input_dim)) ++inbox.invalid;
            if (lockstep) {
              inbox.commands[i][m.step()] = m;
            } else if (is_valid(m, input_dim)) {
              inbox.command_latest[i] = m;
            }
          }
          if (lockstep) node.notify_step(m.step());
        }));
    if (!from_commands) {
      plant_readers.push_back(std::make_unique<Reader<msg::PlantStatePubSubType>>(
          node.participant(), plant_state_topic(i), qos,
          [&, i, state_dim](const msg::PlantState& m, const auto&) {
            {
              std::lock_guard<std::mutex> lock(node.mutex());
              if (lockstep && m.step() <= inbox.used_through) return;  // a re-send of a recorded step
              ++inbox.received;
              if (!is_valid(m, state_dim)) ++inbox.invalid;
              if (lockstep) {
                inbox.plants[i][m.step()] = m;  // recorded as is, like `formation sim` does
              } else if (is_valid(m, state_dim) && m.step() > inbox.plant_latest_step[i]) {
                inbox.plant_latest[i] = m;
                inbox.plant_latest_step[i] = m.step();
              }
            }
            node.notify();
          }));
    }
  }

  auto matched = [&] {
    if (leader_reader.matched() < 1) return false;
    for (const auto& r : command_readers) {
      if (r->matched() < 1) return false;
    }
    for (const auto& r : plant_readers) {
      if (r->matched() < 1) return false;
    }
    return true;
  };
  auto missing = [&] {
    std::string s = "missing writers:";
    if (leader_reader.matched() < 1) s += " formation/leader";
    for (int i = 0; i < n; ++i) {
      if (command_readers[i]->matched() < 1) s += " " + command_topic(i);
      if (!from_commands && plant_readers[i]->matched() < 1) s += " " + plant_state_topic(i);
    }
    return s;
  };
  // The run directory is written before the start so that a failed start leaves a trace.
  io::RunRecorder recorder(options.run_dir, sc, info);
  if (!node.await_start(matched, missing)) return node.stop_requested() ? kExitOk : kExitTimeout;

  const long steps = sc.steps();
  StepRecord rec;
  rec.robots.resize(n);
  const auto edges = graph_edges(sc.adjacency);
  std::vector<Vec2> positions(n);
  std::vector<Vec2> desired(n);
  RateLoop loop(node.start_time_s(), sc.dt_s, 0.6 * sc.dt_s);
  const double wall0 = steady_now_s();
  double next_progress = wall0 + 1.0;
  long resends = 0;
  long long last_report = -1;  // none yet
  long received_at_last_line = 0;
  long deadline_misses = 0;

  // Fault commands seen and liveliness changes of the robots' writers, with their times.
  std::FILE* faults_log = std::fopen((options.run_dir + "/faults.csv").c_str(), "w");
  if (faults_log != nullptr) std::fputs("t_s,steady_s,command\n", faults_log);
  nlohmann::json events = nlohmann::json::array();
  // 0 before a writer was first seen alive: its first appearance is no event.
  std::vector<int> alive_command(n, 0), alive_plant(n, 0);
  std::vector<int> seen_command(n, 0), seen_plant(n, 0);
  auto watch = [&](double t_s) {
    for (const std::string& text : node.take_fault_commands()) {
      spdlog::info("t = {:.3f} s: fault command {}", t_s, text);
      if (faults_log != nullptr) {
        std::string quoted;  // CSV: a quote inside a quoted field is doubled
        for (char ch : text) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        std::fprintf(faults_log, "%.6g,%.6f,\"%s\"\n", t_s, steady_now_s(), quoted.c_str());
        std::fflush(faults_log);
      }
    }
    if (lockstep) return;
    for (int i = 0; i < n; ++i) {
      for (int which = 0; which < 2; ++which) {
        const ReaderStatus& st = which == 0 ? command_readers[i]->status() : plant_readers[i]->status();
        int& before = which == 0 ? alive_command[i] : alive_plant[i];
        int& seen = which == 0 ? seen_command[i] : seen_plant[i];
        const int alive = st.alive_writers.load() > 0 ? 1 : 0;
        if (alive && !seen) {
          seen = 1;
          before = 1;
          continue;
        }
        if (seen && alive != before) {
          const std::string topic = which == 0 ? command_topic(i) : plant_state_topic(i);
          const std::string what = alive ? "liveliness regained" : "liveliness lost";
          spdlog::warn("t = {:.3f} s: {} on {}", t_s, what, topic);
          events.push_back({{"t_s", t_s}, {"steady_s", steady_now_s()}, {"robot", i},
                            {"process", (which == 0 ? "agent" : "plant") + std::to_string(i)},
                            {"event", alive ? "alive" : "lost"}});
          before = alive;
        }
      }
    }
  };

  for (long k = 0; k <= steps; ++k) {
    node.set_working_step(k);
    watch(step_time(k, sc.dt_s));
    rec.k = k;
    rec.t_s = step_time(k, sc.dt_s);
    if (lockstep) {
      const bool ok = node.wait_until(
          [&] {
            if (!inbox.leader.count(k)) return false;
            for (const auto& c : inbox.commands) {
              if (!c.count(k)) return false;
            }
            if (!from_commands) {
              for (const auto& p : inbox.plants) {
                if (!p.count(k)) return false;
              }
            }
            return true;
          },
          options.step_timeout_s, [&] {
            // Re-send the last progress report (the leader may have lost it).
            if (last_report < 0) return;
            if (++resends <= 5) spdlog::warn("step {}: inputs late by 1 s: re-sending progress {}", k, last_report);
            node.report(StatusState::kProgress, last_report);
          });
      if (!ok) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: commands missing after {:.0f} s", k, options.step_timeout_s);
        return kExitTimeout;
      }
      std::lock_guard<std::mutex> lock(node.mutex());
      rec.leader = from_msg(inbox.leader[k]);
      inbox.leader.erase(k);
      inbox.used_through = k;
      for (int i = 0; i < n; ++i) {
        const msg::Command c = inbox.commands[i][k];
        inbox.commands[i].erase(k);
        RobotRecord& r = rec.robots[i];
        // The truth: the plant's own state and the desired state from the leader's.
        if (from_commands) {
          r.output.position = Vec2(c.x_m(), c.y_m());
          r.output.velocity = Vec2(c.vx_mps(), c.vy_mps());
          r.output.heading_rad = c.theta_rad();
        } else {
          r.output = output_of(inbox.plants[i][k]);
          inbox.plants[i].erase(k);
        }
        r.desired = agents[i]->desired(rec.leader);
        r.command = Vec2(c.ux(), c.uy());
        r.input.resize(static_cast<Eigen::Index>(c.input().size()));
        for (std::size_t j = 0; j < c.input().size(); ++j) r.input(static_cast<Eigen::Index>(j)) = c.input()[j];
      }
    } else {
      loop.wait_for_tick(k);
      if (node.stop_requested()) break;
      std::lock_guard<std::mutex> lock(node.mutex());
      if (inbox.leader_latest_step < 0) {
        loop.finished_tick(k);
        continue;  // nothing to measure yet
      }
      rec.leader = from_msg(inbox.leader_latest);
      for (int i = 0; i < n; ++i) {
        RobotRecord& r = rec.robots[i];
        if (inbox.plant_latest_step[i] >= 0) r.output = output_of(inbox.plant_latest[i]);
        r.desired = agents[i]->desired(rec.leader);
        const msg::Command& c = inbox.command_latest[i];
        r.command = Vec2(c.ux(), c.uy());
        r.input = PlantInput::Zero(plants[i]->input_dim());
        for (std::size_t j = 0; j < c.input().size() && j < static_cast<std::size_t>(r.input.size()); ++j) {
          r.input(static_cast<Eigen::Index>(j)) = c.input()[j];
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      positions[i] = rec.robots[i].output.position;
      desired[i] = rec.robots[i].desired.p;
    }
    rec.metrics = compute_step_metrics(positions, desired, edges);
    recorder.record(rec, k % sc.output_every == 0 || k == steps, k < steps);
    if (lockstep && (k % kProgressEvery == 0 || k == steps)) {
      node.report(StatusState::kProgress, k);
      last_report = k;
    }
    if (!lockstep) loop.finished_tick(k);

    const double now = steady_now_s();
    if (now >= next_progress) {
      next_progress += 1.0;
      long received = 0;
      {
        std::lock_guard<std::mutex> lock(node.mutex());
        received = inbox.received;
      }
      deadline_misses = leader_reader.status().deadline_missed.load();
      for (const auto& r : command_readers) deadline_misses += r->status().deadline_missed.load();
      for (const auto& r : plant_readers) deadline_misses += r->status().deadline_missed.load();
      if (!quiet) {
        std::printf("t %7.2f / %.2f s  formation rms %.4g m  tracking rms %.4g m  %ld msg/s  deadline misses %ld\n",
                    rec.t_s, sc.duration_s, rec.metrics.formation_rms_m, rec.metrics.tracking_rms_m,
                    received - received_at_last_line, deadline_misses);
        std::fflush(stdout);
      }
      received_at_last_line = received;
    }
  }
  const double wall = steady_now_s() - wall0;
  recorder.finish(wall);
  deadline_misses = leader_reader.status().deadline_missed.load();
  for (const auto& r : command_readers) deadline_misses += r->status().deadline_missed.load();
  for (const auto& r : plant_readers) deadline_misses += r->status().deadline_missed.load();
  if (faults_log != nullptr) std::fclose(faults_log);
  nlohmann::json j{{"name", "monitor"},
                   {"liveliness_events", events},
                   {"ticks", loop.ticks()},
                   {"deadline_misses", lockstep ? 0 : loop.deadline_misses()},
                   {"requested_deadline_missed", deadline_misses},
                   {"received", inbox.received},
                   {"invalid_samples", inbox.invalid},
                   {"wall_time_s", wall}};
  write_stats(options.run_dir + "/logs/monitor.stats.json", j.dump());
  spdlog::info("done: {} steps in {:.3f} s ({:.0f} steps/s), {} samples, {} invalid", steps, wall,
               steps / std::max(wall, 1e-9), inbox.received, inbox.invalid);
  node.finish(steps);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  bool quiet = false;
  return formation::dds::node_main(
      argc, argv, "formation-monitor: measures a Formation run and writes its run directory", "monitor", false,
      [&](const NodeOptions& options) { return run(options, quiet); },
      [&](CLI::App& app) { app.add_flag("--quiet", quiet, "No progress lines"); });
}
