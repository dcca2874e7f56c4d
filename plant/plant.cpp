// formation-plant --id I: simulates robot I's body. Publishes formation/robot<I>/plant_state,
// applies formation/robot<I>/command. lockstep: integrates step k -> k+1 once command k is in;
// realtime: integrates at the control rate, switching to each command the moment it arrives,
// and halts the robot (zero input) when the command is stale or invalid.

#include "core/model/plant.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/control/realtime_policy.hpp"
#include "core/sim/runtime.hpp"
#include "core/sim/simulator.hpp"
#include "core/stats.hpp"
#include "dds/convert.hpp"
#include "dds/mailbox.hpp"
#include "dds/topics.hpp"
#include "io/controller_state.hpp"
#include "io/plant_state.hpp"
#include "process/lockstep.hpp"
#include "process/node.hpp"
#include "process/rate_loop.hpp"
#include "process/resend.hpp"
#include "scenario/build.hpp"
#include "scenario/fault.hpp"

namespace formation::plant {

namespace lockstep = process::lockstep;
using process::kExitOk;
using process::kExitTimeout;
using process::run_clock_s;

namespace {

/// What both time modes share: the model, its state, the endpoints and the command mailbox.
class PlantIo {
 public:
  explicit PlantIo(process::Node& n)
      : node(n),
        sc(n.scenario()),
        id(n.options().id),
        plant(scenario::make_plant(sc, id)),
        x(plant->initial_state(sc.initial_poses.at(id))),
        input_dim(plant->input_dim()),
        input_max(scenario::make_input_max(sc, id)) {
    const dds::EndpointQos qos =
        node.lockstep() ? node.lockstep_qos() : dds::realtime_qos(3.0 * sc.dt_s, 0.5);
    writer = node.data_writer<msg::PlantStatePubSubType>(dds::plant_state_topic(id), qos);
    reader = std::make_unique<dds::Reader<msg::CommandPubSubType>>(
        node.participant(), dds::command_topic(id), qos,
        [this](const msg::Command& c, const auto&) { store(c); });
    if (sc.plant_state_every > 0 && !node.options().run_dir.empty()) {
      plant_state = std::make_unique<io::ControllerStateWriter>(
          io::plant_state_file(node.options().run_dir, id));
      plant_state_names = io::plant_state_names(*plant);
    }
  }

  /// plant_state.csv's rows of step k (output.plant_state_every): x at t_k and the input u held
  /// from t_k, flushed (a killed plant keeps what it logged).
  void log_state(long k, double t, const PlantInput& u) {
    if (plant_state && io::controller_state_due(k, sc.steps(), sc.plant_state_every))
      plant_state->write_values(k, t, id, plant_state_names, io::plant_state_values(x, u), true);
  }

  bool await_start() {
    // Agent i reads the state; in realtime the monitor too (in lockstep it records the states
    // from agent i's record batches).
    const int readers = node.lockstep() ? 1 : 2;
    return node.await_start(
        [&] { return writer->matched() >= readers && reader->matched() >= 1; },
        [&] {
          return dds::plant_state_topic(id) + " has " + std::to_string(writer->matched()) + " of " +
                 std::to_string(readers) + " readers, " + dds::command_topic(id) + " has " +
                 std::to_string(reader->matched()) + " of 1 writers";
        });
  }

  msg::PlantState publish(long long k, double t) {
    msg::PlantState m = dds::to_msg(plant->output(t, x), x, id, k, t);
    m.sample_time_s(run_clock_s());
    m.send_time_s(m.sample_time_s());
    writer->write(m);
    return m;
  }

  nlohmann::json stats(const process::Counters& c) const {
    nlohmann::json j = c.to_json();
    j["name"] = node.name();
    j["invalid_commands"] = c.invalid_samples;
    j["latency_count"] = latency_s.size();
    j["latency_p50_s"] = latency_s.percentile(50);
    j["latency_p99_s"] = latency_s.percentile(99);
    j["latency_max_s"] = latency_s.max();
    return j;
  }

  process::Node& node;
  const scenario::Scenario& sc;
  const int id;
  std::unique_ptr<Plant> plant;
  PlantState x;
  const int input_dim;
  const PlantInput input_max;                                 // actuator limits; empty: none
  dds::Mailbox<msg::Command> commands{dds::Released::kKept};  // applied in arrival order
  Samples latency_s;
  std::unique_ptr<dds::Writer<msg::PlantStatePubSubType>> writer;
  std::unique_ptr<dds::Reader<msg::CommandPubSubType>> reader;
  std::unique_ptr<io::ControllerStateWriter> plant_state;  // output.plant_state_every > 0
  std::vector<std::string> plant_state_names;

 private:
  void store(const msg::Command& c) {
    {
      std::lock_guard<std::mutex> lock(node.mutex());
      const bool valid = dds::is_valid(c, input_dim);
      if (node.lockstep()) {
        msg::Command used = c;
        if (!valid) {
          used.input(std::vector<double>(input_dim, 0.0));  // never used: zero input that step
          used.halted(true);
        }
        if (commands.put(used) && !valid) commands.count_invalid();
      } else if (!valid) {
        commands.count_invalid();
      } else if (c.step() > commands.latest_step()) {
        commands.arrive(c, run_clock_s());
        commands.release_due(run_clock_s());
      }
    }
    if (node.lockstep()) node.notify_step(c.step());
  }
};

class LockstepPlant {
 public:
  explicit LockstepPlant(PlantIo& io)
      : io_(io),
        runtime_(scenario::make_command_link(io.sc, io.id), io.id,
                 scenario::make_network_options(io.sc), io.input_dim),
        events_(scenario::make_link_events(io.sc)),
        channel_(io.node, {"agent" + std::to_string(io.id)}) {
    runtime_.set_input_max(io.input_max);
  }

  int run() {
    process::Node& node = io_.node;
    const long steps = io_.sc.steps();
    for (long k = 0; k <= steps; ++k) {
      node.set_working_step(k);
      const double t = step_time(k, io_.sc.dt_s);
      history_.add(io_.publish(k, t));
      if (k == steps) break;
      waiting_step_ = k;
      if (!node.wait_until([&] { return io_.commands.has(k); }, node.options().step_timeout_s,
                           [this] { on_wait(); }, lockstep::kRequestAfterS)) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: no command from agent{} within {:.0f} s", k, io_.id,
                      node.options().step_timeout_s);
        return kExitTimeout;
      }
      msg::Command c;
      {
        std::lock_guard<std::mutex> lock(node.mutex());
        c = io_.commands.take(k);
      }
      if (c.halted()) ++counters_.halted_steps;
      CommandSample sample;
      sample.command = Vec2(c.ux(), c.uy());
      sample.input = PlantInput::Zero(io_.input_dim);
      for (int j = 0; j < io_.input_dim; ++j) sample.input(j) = c.input()[j];
      sample.halted = c.halted();
      apply_faults(k);
      // The command link decides, as in `formation sim`, which command is held this step.
      const PlantInput& u = runtime_.input_for(k, sample);
      io_.log_state(k, t, u);
      io_.x = rk4_step(*io_.plant, t, io_.x, u, io_.sc.dt_s, static_cast<int>(io_.sc.substeps));
      node.report_counters_every_second(k, counters());
    }
    const process::Counters c = counters();  // the stats file and the final report say the same
    spdlog::info("done: {} halted steps, {} invalid commands dropped", c.halted_steps,
                 c.invalid_samples);
    process::write_stats(node.options().run_dir, node.name(), io_.stats(c));
    waiting_step_ = steps + 1;
    node.finish(
        steps, c, [this] { on_wait(); }, lockstep::kRequestAfterS);
    return kExitOk;
  }

 private:
  /// Every kRequestAfterS of waiting: answer requests for this plant's states, ask for the
  /// missing command, and every kResendAfterS re-send everything.
  void on_wait() {
    for (const process::ResendRequest& r : channel_.take()) {
      msg::PlantState* m =
          r.topic == dds::plant_state_topic(io_.id) ? history_.find(r.step) : nullptr;
      if (m != nullptr && io_.writer->write(*m)) ++counters_.served;
    }
    if (waiting_step_ < io_.sc.steps()) {
      channel_.request("agent" + std::to_string(io_.id), dds::command_topic(io_.id), waiting_step_);
      counters_.requests = channel_.asked();
    }
    if (ticker_.tick(waiting_step_,
                     static_cast<int>(lockstep::kResendAfterS / lockstep::kRequestAfterS)))
      resend();
  }

  void resend() {
    if (++counters_.resends <= 5) {
      spdlog::warn("step {}: no command from agent{} for {:.1f} s: re-sending the last {} states",
                   waiting_step_, io_.id, lockstep::kResendAfterS, history_.size());
    }
    history_.resend(*io_.writer);
  }

  /// This step's scheduled and live link faults (the command link).
  void apply_faults(long k) {
    for (const LinkEvent& e : events_) {
      if (e.step == k) runtime_.reconfigure(e.change);
    }
    for (const process::FaultMessage& m : io_.node.take_fault_commands()) {
      const std::string& text = m.text;
      try {
        if (runtime_.reconfigure(scenario::make_link_change(scenario::FaultCommand::parse(text))) >
            0) {
          spdlog::info("step {}: live fault applied to the command link: {}", k, text);
        }
      } catch (const std::exception& e) {
        spdlog::warn("step {}: ignored fault command: {}", k, e.what());
      }
    }
  }

  process::Counters counters() {
    std::lock_guard<std::mutex> lock(io_.node.mutex());
    counters_.invalid_samples = io_.commands.invalid();
    return counters_;
  }

  PlantIo& io_;
  PlantRuntime runtime_;
  const std::vector<LinkEvent> events_;
  lockstep::History<msg::PlantState> history_;
  process::Counters counters_;
  long long waiting_step_ = 0;
  process::ResendChannel channel_;
  process::WaitTicker ticker_;
};

class RealtimePlant {
 public:
  explicit RealtimePlant(PlantIo& io)
      : io_(io),
        loop_(io.node.start_time_s(), io.sc.dt_s, 0.0),
        u_(PlantInput::Zero(io.input_dim)) {}

  int run() {
    process::Node& node = io_.node;
    const long steps = io_.sc.steps();
    for (long k = 0; k <= steps; ++k) {
      node.set_working_step(k);
      loop_.wait_for_tick(k);
      if (node.stop_requested()) break;
      if (k > 0) integrate(k);
      // A command older than the stale timeout is not trusted for the next interval.
      if (k < steps &&
          command_is_stale(applied_ > 0, run_clock_s() - last_command_s_, io_.sc.stale_timeout_s)) {
        if (!halted_) spdlog::warn("step {}: command stale: robot halts", k);
        u_.setZero();
        ++halts_;
        halted_ = true;
      }
      io_.publish(k, step_time(k, io_.sc.dt_s));
      io_.log_state(k, step_time(k, io_.sc.dt_s), u_);
      loop_.finished_tick(k);
      node.report_counters_every_second(k, counters());
    }
    const process::Counters c = counters();  // the stats file and the final report say the same
    spdlog::info("done: {} commands applied, {} halted steps, {} invalid commands dropped",
                 applied_, halts_, c.invalid_samples);
    process::write_stats(node.options().run_dir, node.name(), io_.stats(c));
    node.finish(steps, c);
    return kExitOk;
  }

 private:
  /// Integrates the interval that just ended, switching the input at the moment each command
  /// arrived (a motor controller applies a command as soon as it has it).
  void integrate(long k) {
    std::vector<std::pair<double, msg::Command>> arrivals;
    {
      std::lock_guard<std::mutex> lock(io_.node.mutex());
      arrivals = io_.commands.take_released();
    }
    const double dt = io_.sc.dt_s;
    const double interval_start = loop_.due_s(k - 1);
    const double t0 = step_time(k - 1, dt);
    double done = 0.0;
    auto advance = [&](double to) {
      if (to <= done) return;
      io_.x = rk4_step(*io_.plant, t0 + done * dt, io_.x, u_, (to - done) * dt,
                       static_cast<int>(io_.sc.substeps));
      done = to;
    };
    for (const auto& [received_s, command] : arrivals) {
      advance(std::clamp((received_s - interval_start) / dt, 0.0, 1.0));
      if (command.halted()) {
        u_.setZero();
        continue;
      }
      for (int j = 0; j < io_.input_dim; ++j) u_(j) = command.input()[j];
      saturate(u_, io_.input_max);  // the actuators' limits
      // End-to-end: the plant state this command was computed from -> applied here.
      io_.latency_s.add(received_s - command.sample_time_s());
      last_command_s_ = received_s;
      ++applied_;
      halted_ = false;
    }
    advance(1.0);
  }

  process::Counters counters() {
    process::Counters c;
    c.ticks = loop_.ticks();
    c.deadline_misses = loop_.deadline_misses();
    c.halted_steps = halts_;
    std::lock_guard<std::mutex> lock(io_.node.mutex());
    c.invalid_samples = io_.commands.invalid();
    return c;
  }

  PlantIo& io_;
  process::RateLoop loop_;
  PlantInput u_;
  double last_command_s_ = -1e9;
  long applied_ = 0;
  long halts_ = 0;
  bool halted_ = false;
};

int run(const process::NodeOptions& options) {
  process::Node node(options, "plant" + std::to_string(options.id),
                     static_cast<std::uint32_t>(options.id));
  PlantIo io(node);
  if (!io.await_start()) return node.stop_requested() ? kExitOk : kExitTimeout;
  return node.lockstep() ? LockstepPlant(io).run() : RealtimePlant(io).run();
}

}  // namespace

}  // namespace formation::plant

int main(int argc, char** argv) {
  return formation::process::node_main(
      argc, argv, "formation-plant: one simulated robot body of a Formation run", "plant", true,
      formation::plant::run);
}
