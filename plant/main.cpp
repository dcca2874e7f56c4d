// formation-plant --id I: simulates robot I's body. Publishes formation/robot<I>/plant_state,
// applies formation/robot<I>/command. lockstep: integrates step k -> k+1 once command k is in;
// realtime: integrates at the control rate, switching to each command the moment it arrives,
// and halts the robot (zero input) when the command is stale or invalid.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>

#include "core/model/plant.hpp"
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

struct Arrival {
  double received_s;
  msg::Command command;
};

struct Inbox {
  std::map<long long, msg::Command> commands;  // lockstep: by step
  long long used_through = -1;                 // lockstep: steps already applied (re-sends of them are ignored)
  std::vector<Arrival> arrivals;               // realtime: since the last tick, in order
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
  const EndpointQos qos = lockstep ? lockstep_qos() : realtime_qos(3.0 * sc.dt_s, 0.5);
  Writer<msg::PlantStatePubSubType> writer(node.participant(), plant_state_topic(id), qos);
  Reader<msg::CommandPubSubType> reader(
      node.participant(), command_topic(id), qos,
      [&](const msg::Command& c, const eprosima::fastdds::dds::SampleInfo&) {
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          if (lockstep && c.step() <= inbox.used_through) return;  // a re-send of a used step
          if (!is_valid(c, input_dim)) {
            ++inbox.invalid;  // never used; lockstep applies zero input for that step
            msg::Command zero = c;
            zero.input(std::vector<double>(input_dim, 0.0));
            zero.halted(true);
            if (lockstep) inbox.commands[c.step()] = zero;
          } else if (lockstep) {
            inbox.commands[c.step()] = c;
          } else if (c.step() > inbox.latest_step) {
            inbox.latest_step = c.step();
            inbox.arrivals.push_back({steady_now_s(), c});
          }
        }
        if (lockstep) node.notify_step(c.step());
      });

  // Agent i reads the state, and the monitor too unless (lockstep) the agents see the truth.
  const int expected_readers = lockstep && scenario::agents_see_truth(sc) ? 1 : 2;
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
  std::deque<msg::PlantState> recent;  // lockstep: re-sent while waiting (see Node::wait_until)
  auto publish = [&](long long k, double t) {
    msg::PlantState m = to_msg(plant->output(t, x), x, id, k, t);
    m.sample_time_s(steady_now_s());
    m.send_time_s(m.sample_time_s());
    writer.write(m);
    if (lockstep) {
      recent.push_back(m);
      if (recent.size() > kLockstepResendHistory) recent.pop_front();
    }
  };
  long resends = 0;
  long long waiting_step = 0;
  const auto resend = [&] {
    if (++resends <= 5) {
      spdlog::warn("step {}: no command from agent{} for 1 s: re-sending the last {} states", waiting_step, id,
                   recent.size());
    }
    for (msg::PlantState& m : recent) writer.write(m);
  };
  PlantInput u = PlantInput::Zero(input_dim);
  PlantRuntime runtime(scenario::make_command_link(sc, id), id, scenario::make_network_options(sc), input_dim);
  const std::vector<LinkEvent> link_events = scenario::make_link_events(sc);
  long halts = 0;
  long applied_commands = 0;
  Samples latency_s;
  RateLoop loop(node.start_time_s(), sc.dt_s, 0.0);
  double last_command_s = -1e9;
  bool halted = false;

  for (long k = 0; k <= steps; ++k) {
    node.set_working_step(k);
    const double t = step_time(k, sc.dt_s);
    if (lockstep) {
      publish(k, t);
      if (k == steps) break;
      msg::Command c;
      waiting_step = k;
      if (!node.wait_until([&] { return inbox.commands.count(k) != 0; }, options.step_timeout_s, resend)) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: no command from agent{} within {:.0f} s", k, id, options.step_timeout_s);
        return kExitTimeout;
      }
      {
        std::lock_guard<std::mutex> lock(node.mutex());
        c = inbox.commands[k];
        inbox.commands.erase(k);
        inbox.used_through = k;
      }
      if (c.halted()) ++halts;
      CommandSample sample;
      sample.command = Vec2(c.ux(), c.uy());
      sample.input = PlantInput::Zero(input_dim);
      for (int j = 0; j < input_dim; ++j) sample.input(j) = c.input()[j];
      sample.halted = c.halted();
      // The command link decides, as in `formation sim`, which command is held this step
      // (after this step's scheduled and live link faults).
      for (const LinkEvent& e : link_events) {
        if (e.step == k) runtime.reconfigure(e.change);
      }
      for (const std::string& text : node.take_fault_commands()) {
        try {
          if (runtime.reconfigure(scenario::make_link_change(scenario::FaultCommand::parse(text))) > 0) {
            spdlog::info("step {}: live fault applied to the command link: {}", k, text);
          }
        } catch (const std::exception& e) {
          spdlog::warn("step {}: ignored fault command: {}", k, e.what());
        }
      }
      u = runtime.input_for(k, sample);
      x = rk4_step(*plant, t, x, u, sc.dt_s, static_cast<int>(sc.substeps));
      ++applied_commands;
    } else {
      loop.wait_for_tick(k);
      if (node.stop_requested()) break;
      if (k > 0) {
        // Integrate the interval that just ended, switching the input at the moment each
        // command arrived (a motor controller applies a command as soon as it has it).
        std::vector<Arrival> arrivals;
        {
          std::lock_guard<std::mutex> lock(node.mutex());
          arrivals.swap(inbox.arrivals);
        }
        const double interval_start = loop.due_s(k - 1);
        const double t0 = step_time(k - 1, sc.dt_s);
        double done_fraction = 0.0;
        auto advance = [&](double to_fraction) {
          if (to_fraction <= done_fraction) return;
          x = rk4_step(*plant, t0 + done_fraction * sc.dt_s, x, u, (to_fraction - done_fraction) * sc.dt_s,
                       static_cast<int>(sc.substeps));
          done_fraction = to_fraction;
        };
        for (const Arrival& a : arrivals) {
          advance(std::clamp((a.received_s - interval_start) / sc.dt_s, 0.0, 1.0));
          if (a.command.halted()) {
            u.setZero();
            continue;
          }
          for (int j = 0; j < input_dim; ++j) u(j) = a.command.input()[j];
          // End-to-end: the plant state this command was computed from -> applied here.
          latency_s.add(a.received_s - a.command.sample_time_s());
          last_command_s = a.received_s;
          ++applied_commands;
          halted = false;
        }
        advance(1.0);
      }
      // A command older than the stale timeout is not trusted for the next interval.
      // (Before the first command the robot simply stands still: not counted as a halt.)
      if (applied_commands > 0 && steady_now_s() - last_command_s > sc.stale_timeout_s && k < steps) {
        if (!halted) spdlog::warn("step {}: command stale: robot halts", k);
        u.setZero();
        ++halts;
        halted = true;
      }
      publish(k, t);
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
                     {"lockstep_resends", resends},
                     {"latency_count", latency_s.size()},
                     {"latency_p50_s", latency_s.percentile(50)},
                     {"latency_p99_s", latency_s.percentile(99)},
                     {"latency_max_s", latency_s.max()}};
    write_stats(options.run_dir + "/logs/" + name + ".stats.json", j.dump());
  }
  waiting_step = steps + 1;
  node.finish(steps, lockstep ? std::function<void()>(resend) : std::function<void()>());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return formation::dds::node_main(argc, argv, "formation-plant: one simulated robot body of a Formation run", "plant", true, run);
}
