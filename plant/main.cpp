// formation-plant --id I: simulates robot I's body. Publishes formation/robot<I>/plant_state,
// applies formation/robot<I>/command. lockstep: integrates step k -> k+1 once command k is in;
// realtime: integrates at the control rate with the newest command held, and halts the robot
// (zero input) when the command is stale or invalid.

#include <spdlog/spdlog.h>

#include <map>
#include <nlohmann/json.hpp>

#include "core/model/plant.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/node.hpp"
#include "dds/realtime.hpp"
#include "dds/topics.hpp"
#include "scenario/build.hpp"

namespace {

using namespace formation;
using namespace formation::dds;

struct Inbox {
  std::map<long long, msg::Command> commands;  // lockstep: by step
  msg::Command latest;                          // realtime: newest
  double latest_received_s = -1.0;
  long long latest_step = -1;
  long invalid = 0;
};

int run(const NodeOptions& options) {
  const std::string name = "plant" + std::to_string(options.id);
  Node node(options, name, static_cast<std::uint32_t>(options.id));
  const scenario::Scenario& sc = node.scenario();
  const int id = options.id;
  const bool lockstep = node.mode() == TimeMode::kLockstep;
  const auto plant = scenario::make_plant(sc, id);
  PlantState x = plant->initial_state(sc.initial_poses.at(id));
  const int input_dim = plant->input_dim();

  Inbox inbox;
  const EndpointQos qos = lockstep ? lockstep_qos() : realtime_qos(0.0, 0.5);
  Writer<msg::PlantStatePubSubType> writer(node.participant(), plant_state_topic(id), qos);
  Reader<msg::CommandPubSubType> reader(
      node.participant(), command_topic(id), qos,
      [&](const msg::Command& c, const eprosima::fastdds::dds::SampleInfo&) {
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          if (!is_valid(c, input_dim)) {
            ++inbox.invalid;  // never used; lockstep applies zero input for that step
            msg::Command zero = c;
            zero.input(std::vector<double>(input_dim, 0.0));
            zero.halted(true);
            if (lockstep) inbox.commands[c.step()] = zero;
          } else if (lockstep) {
            inbox.commands[c.step()] = c;
          } else if (c.step() > inbox.latest_step) {
            inbox.latest = c;
            inbox.latest_step = c.step();
            inbox.latest_received_s = steady_now_s();
          }
        }
        if (lockstep) node.notify_step(c.step());
      });

  // lockstep: agent i reads the state; realtime: the monitor reads it too.
  const int expected_readers = lockstep ? 1 : 2;
  if (!node.await_start(
          [&] { return writer.matched() >= expected_readers && reader.matched() >= 1; },
          [&] {
            return plant_state_topic(id) + " has " + std::to_string(writer.matched()) + " of " +
                   std::to_string(expected_readers) + " readers, " + command_topic(id) + " has " +
                   std::to_string(reader.matched()) + " of 1 writers";
          })) {
    return node.stop_requested() ? kExitOk : kExitTimeout;
  }

  const long steps = sc.steps();
  auto publish = [&](long long k, double t) {
    msg::PlantState m = to_msg(plant->output(t, x), x, id, k, t);
    m.sample_time_s(steady_now_s());
    m.send_time_s(m.sample_time_s());
    writer.write(m);
  };
  PlantInput u = PlantInput::Zero(input_dim);
  long halts = 0;
  long applied_commands = 0;
  Samples latency_s;
  RateLoop loop(node.start_time_s(), sc.dt_s, 0.0);
  long long last_applied_step = -1;
  bool halted = false;

  for (long k = 0; k <= steps; ++k) {
    node.set_working_step(k);
    const double t = step_time(k, sc.dt_s);
    if (lockstep) {
      publish(k, t);
      if (k == steps) break;
      msg::Command c;
      if (!node.wait_until([&] { return inbox.commands.count(k) != 0; }, options.step_timeout_s)) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: no command from agent{} within {:.0f} s", k, id, options.step_timeout_s);
        return kExitTimeout;
      }
      {
        std::lock_guard<std::mutex> lock(node.mutex());
        c = inbox.commands[k];
        inbox.commands.erase(k);
      }
      if (c.halted()) ++halts;
      for (int j = 0; j < input_dim; ++j) u(j) = c.input()[j];
      x = rk4_step(*plant, t, x, u, sc.dt_s, static_cast<int>(sc.substeps));
      ++applied_commands;
    } else {
      loop.wait_for_tick(k);
      if (node.stop_requested()) break;
      publish(k, t);
      if (k == steps) break;
      msg::Command c;
      double received = -1.0;
      {
        std::lock_guard<std::mutex> lock(node.mutex());
        c = inbox.latest;
        received = inbox.latest_received_s;
      }
      const double now = steady_now_s();
      const bool stale = received < 0.0 || now - received > sc.stale_timeout_s;
      if (stale || c.halted()) {
        if (!halted && received >= 0.0) spdlog::warn("step {}: command stale or halted: robot halts", k);
        u.setZero();  // halt: zero command
        ++halts;
        halted = true;
      } else {
        halted = false;
        for (int j = 0; j < input_dim; ++j) u(j) = c.input()[j];
        if (c.step() != last_applied_step) {
          // End-to-end: the plant state this command was computed from -> applied here.
          latency_s.add(now - c.sample_time_s());
          last_applied_step = c.step();
          ++applied_commands;
        }
      }
      x = rk4_step(*plant, t, x, u, sc.dt_s, static_cast<int>(sc.substeps));
      loop.finished_tick(k);
    }
  }
  spdlog::info("done: {} commands applied, {} halted steps, {} invalid commands dropped",
               applied_commands, halts, inbox.invalid);
  if (!options.run_dir.empty()) {
    nlohmann::json j{{"name", name},
                     {"ticks", loop.ticks()},
                     {"deadline_misses", lockstep ? 0 : loop.deadline_misses()},
                     {"halted_steps", halts},
                     {"invalid_commands", inbox.invalid},
                     {"latency_count", latency_s.size()},
                     {"latency_p50_s", latency_s.percentile(50)},
                     {"latency_p99_s", latency_s.percentile(99)},
                     {"latency_max_s", latency_s.max()}};
    write_stats(options.run_dir + "/logs/" + name + ".stats.json", j.dump());
  }
  node.report(StatusState::kDone, steps);
  node.wait_until([] { return false; }, options.match_timeout_s);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"formation-plant: one simulated robot body of a Formation run"};
  NodeOptions options;
  add_node_options(app, options, true);
  CLI11_PARSE(app, argc, argv);
  install_signal_handlers();
  setup_logging("plant" + std::to_string(options.id));
  try {
    return run(options);
  } catch (const formation::scenario::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitFailure;
  }
}
