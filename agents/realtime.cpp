// The realtime agent: runs when its plant's state of tick k arrives (bounded by the stale
// timeout), with the newest neighbour states the link models have released; stale inputs are
// handled by core's realtime policy (decide_realtime_inputs).

#include <spdlog/spdlog.h>

#include "agents/agent.hpp"
#include "core/control/realtime_policy.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "process/rate_loop.hpp"
#include "scenario/build.hpp"
#include "scenario/fault.hpp"

namespace formation::agent {

using process::kExitOk;
using process::run_clock_s;

namespace {

class RealtimeAgent {
 public:
  explicit RealtimeAgent(AgentIo& io)
      : io_(io),
        node_(io.node),
        sc_(io.sc),
        agent_(scenario::make_agent(sc_, io.id)),
        sensor_(scenario::make_sensor(sc_, io.id)),
        policy_(parse_stale_neighbour_policy(sc_.stale_neighbour)),
        events_(scenario::make_link_events(sc_)),
        held_(io.neighbours.size()),
        have_held_(io.neighbours.size(), false),
        controller_state_(io.controller_state_writer()) {
    if (node_.options().restore_state) restore_state();
  }

  int run() {
    process::RateLoop start(node_.start_time_s(), sc_.dt_s, 0.0);
    start.wait_for_tick(0);  // the plants start their clocks then
    const long steps = sc_.steps();
    for (long k = 0; k <= steps; ++k) {
      node_.set_working_step(k);
      if (!step(k)) break;
      node_.report_counters_every_second(k, counters(), [this] { return live_links(); });
    }
    const process::Counters c = counters();  // the stats file and the final report say the same
    write_stats(c);
    node_.finish(steps, c);
    return kExitOk;
  }

 private:
  /// Tick k (may jump ahead to catch up with the plant); false when stopped.
  bool step(long& k) {
    apply_faults(k);
    // Triggered by the plant's state of tick k (the controller runs as soon as its sensor data
    // is in); the robot halts if it does not come within the stale timeout.
    const bool in_time =
        node_.wait_until([&] { return release_plant() >= k; }, sc_.dt_s + sc_.stale_timeout_s);
    if (node_.stop_requested()) return false;
    std::unique_lock<std::mutex> lock(node_.mutex());
    if (io_.plant.latest_step() > k) k = static_cast<long>(io_.plant.latest_step());  // catch up
    if (!in_time && ++deadline_misses_ <= 5) {
      spdlog::warn("step {}: no plant state within {:.3f} s: robot halts", k,
                   sc_.dt_s + sc_.stale_timeout_s);
    }
    const double now = run_clock_s();
    io_.leader.release_due(now);
    RealtimeInputAges ages;
    ages.plant_in_time = in_time;
    ages.leader_s = io_.leader.has_latest() ? now - io_.leader.latest_received_s() : -1.0;
    ages.plant_s = io_.plant.has_latest() ? now - io_.plant.latest_received_s() : -1.0;
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      auto& box = io_.neighbour[j];
      box.release_due(now, [&](double at, const msg::AgentState& m) {
        io_.neighbour_age_s[j].add(at - m.sample_time_s());
      });
      ages.neighbours_s.push_back(box.has_latest() ? now - box.latest_received_s() : -1.0);
      ages.neighbour_held.push_back(have_held_[j]);
    }
    const RealtimeInputDecision d = decide_realtime_inputs(ages, sc_.stale_timeout_s, policy_);
    stale_neighbour_steps_ += d.stale_neighbours;
    std::vector<NeighbourTerm> terms;
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      if (d.neighbours[j] == NeighbourUse::kFresh) {
        held_[j] = io_.neighbour[j].latest();
        have_held_[j] = true;
      }
      if (d.neighbours[j] != NeighbourUse::kLeftOut) {
        terms.push_back({io_.weights[j], dds::from_msg(held_[j]).formation_error(), std::nullopt});
      }
    }
    const msg::LeaderState lm = io_.leader.latest();
    const msg::PlantState pm = io_.plant.latest();
    const bool have_inputs = io_.leader.has_latest() && io_.plant.has_latest();
    lock.unlock();
    control(k, lm, pm, have_inputs, d.halt, terms);
    return true;
  }

  /// Releases the plant's states that are due; the newest step (under the node mutex).
  long long release_plant() {
    io_.plant.release_due(run_clock_s(), [&](double at, const msg::PlantState& m) {
      io_.plant_age_s.add(at - m.sample_time_s());
    });
    return io_.plant.latest_step();
  }

  void control(long k, const msg::LeaderState& lm, const msg::PlantState& pm, bool have_inputs,
               bool halt, const std::vector<NeighbourTerm>& terms) {
    const double t = step_time(k, sc_.dt_s);
    PlantState x;
    dds::state_of(pm, x);
    PlantOutput output = dds::output_of(pm);
    if (sensor_) {  // the same draw for the plant's step as in lockstep
      x = sensor_->measure(static_cast<long>(pm.step()), x);
      output = sensor_->output(pm.t_s(), x);
    }
    // Before the first leader and plant states there is nothing to share (the virtual
    // reference of a reference tracker must not start from empty messages).
    if (have_inputs) shared_ = agent_->share(dds::from_msg(lm), output);
    msg::AgentState sm = dds::to_msg(shared_, io_.id, k, t);
    sm.sample_time_s(pm.sample_time_s());
    sm.send_time_s(run_clock_s());
    io_.state_writer->write(sm);
    Vec2 command = Vec2::Zero();
    PlantInput input = PlantInput::Zero(io_.plant_model->input_dim());
    if (!halt) {
      command = agent_->consensus_command(shared_, terms);
      // Over the time since the previous step (a catch-up skips steps), but over at most
      // kMaxCatchUpSteps periods: a long open-loop step diverges (realtime_policy.hpp).
      const double elapsed_s =
          realtime_step_elapsed_s(previous_k_ >= 0 ? k - previous_k_ : 1, sc_.dt_s);
      input = agent_->plant_input(t, elapsed_s, x, output, command);
      if (!input.allFinite()) {
        input.setZero();  // never send a non-finite input
        halt = true;
      }
    }
    previous_k_ = k;  // a halted step holds the reference, as in `formation sim`
    // The first tick at or after each multiple of controller_state_every (ticks can jump),
    // flushed: the file is also the checkpoint a restarted agent restores.
    if (controller_state_ && k >= next_state_log_ && k < sc_.steps()) {
      controller_state_->write(k, t, io_.id, *agent_, true);
      next_state_log_ = (k / sc_.controller_state_every + 1) * sc_.controller_state_every;
    }
    if (halt) ++halts_;
    const msg::Command cm = io_.command_msg(k, t, pm, output, shared_,
                                            agent_->reference_point(shared_), command, input, halt);
    msg::Command out = cm;
    io_.command_writer->write(out);
    // Deadline: the command must be out within one period of the state it uses.
    if (cm.send_time_s() - pm.sample_time_s() > sc_.dt_s && ++deadline_misses_ <= 5) {
      spdlog::warn("step {}: command {:.2f} ms after its state (period {:.1f} ms)", k,
                   1e3 * (cm.send_time_s() - pm.sample_time_s()), 1e3 * sc_.dt_s);
    }
  }

  /// A restarted agent (--restore-state): the last complete state its predecessor logged.
  void restore_state() {
    const auto file = io::agent_controller_state_file(node_.options().run_dir, io_.id);
    const auto logged = io::last_logged_state(file, agent_->state_names());
    if (!logged) {
      spdlog::warn("no controller state logged in {}: starting from the initial state",
                   file.string());
      return;
    }
    agent_->set_state_values(logged->values);
    next_state_log_ = logged->step + 1;
    spdlog::info("restored the controller state of step {} ({} numbers) from {}", logged->step,
                 logged->values.size(), file.string());
  }

  void apply_faults(long k) {
    int changed = 0;
    auto apply = [&](const LinkChange& change) {
      std::lock_guard<std::mutex> lock(node_.mutex());
      for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
        if (auto c =
                change("neighbour", io_.neighbours[j], io_.id, io_.realtime_links[j].config())) {
          io_.realtime_links[j].reconfigure(*c);
          ++changed;
        }
      }
    };
    for (const LinkEvent& e : events_) {
      if (e.step >= next_event_ && e.step <= k) apply(e.change);  // k may jump
    }
    next_event_ = k + 1;
    for (const process::FaultMessage& m : node_.take_fault_commands()) {
      const std::string& text = m.text;
      try {
        const scenario::FaultCommand f = scenario::FaultCommand::parse(text);
        changed = 0;
        apply(scenario::make_link_change(f));
        if (changed > 0)
          spdlog::info("step {}: live fault applied to {} link(s): {}", k, changed, f.describe());
      } catch (const std::exception& e) {
        spdlog::warn("step {}: ignored fault command: {}", k, e.what());
      }
    }
  }

  process::Counters counters() {
    process::Counters c;
    c.ticks = ticks_ = std::max(ticks_, previous_k_ + 1);
    c.deadline_misses = deadline_misses_;
    c.halted_steps = halts_;
    std::lock_guard<std::mutex> lock(node_.mutex());
    for (long d : io_.link_dropped) c.link_dropped += d;
    c.invalid_samples = io_.invalid;
    return c;
  }

  /// What neighbour j's link has carried so far (under the node mutex): DDS delivered every
  /// sample that arrived (neighbours publish every step, so a missing step is a lost sample),
  /// minus those the link model still holds.
  std::pair<long, long> sent_delivered(std::size_t j) const {
    const auto& b = io_.neighbour[j];
    const long arrived = b.received();
    const long sent =
        std::max<long>(static_cast<long>(b.latest_step()) + 1, arrived + io_.link_dropped[j]);
    return {sent, arrived - static_cast<long>(b.pending())};
  }

  /// The live rows of the progress reports (process::Node::report_counters_every_second).
  nlohmann::json live_links() {
    nlohmann::json rows = nlohmann::json::array();
    std::lock_guard<std::mutex> lock(node_.mutex());
    const double now = run_clock_s();
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      const auto [sent, delivered] = sent_delivered(j);
      const auto& b = io_.neighbour[j];
      const double age = b.has_latest() ? now - b.latest().sample_time_s() : -1.0;
      rows.push_back({io_.neighbours[j], sent, delivered, age});
    }
    return rows;
  }

  void write_stats(const process::Counters& c) {
    // links.csv rows from what DDS delivered.
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      const auto [sent, delivered] = sent_delivered(j);
      const auto& age = io_.neighbour_age_s[j];
      rows.push_back({{"from", io_.neighbours[j]},
                      {"to", io_.id},
                      {"sent", sent},
                      {"delivered", delivered},
                      {"dropped", sent - delivered},
                      {"delayed", io_.link_delayed[j]},
                      {"age_mean_s", age.mean()},
                      {"age_p50_s", age.percentile(50)},
                      {"age_p99_s", age.percentile(99)}});
    }
    spdlog::info("done: {} halted steps, {} stale neighbour steps, {} invalid samples dropped",
                 c.halted_steps, stale_neighbour_steps_, c.invalid_samples);
    nlohmann::json j = io_.stats(c, rows);
    j["stale_neighbour_steps"] = stale_neighbour_steps_;
    process::write_stats(node_.options().run_dir, node_.name(), j);
  }

  AgentIo& io_;
  process::Node& node_;
  const scenario::Scenario& sc_;
  std::unique_ptr<AgentController> agent_;
  std::unique_ptr<const SensorModel> sensor_;  // null: ideal sensors
  const StaleNeighbourPolicy policy_;
  const std::vector<LinkEvent> events_;
  std::vector<msg::AgentState> held_;  // the last fresh state of each neighbour
  std::vector<bool> have_held_;
  AgentShared shared_;  // what this agent shares (held while it has no inputs yet)
  long previous_k_ = -1;
  long next_event_ = 0;
  long ticks_ = 0;
  long deadline_misses_ = 0;
  long halts_ = 0;
  long stale_neighbour_steps_ = 0;
  std::unique_ptr<io::ControllerStateWriter> controller_state_;  // null: not logged
  long next_state_log_ = 0;
};

}  // namespace

int run_realtime(AgentIo& io) { return RealtimeAgent(io).run(); }

}  // namespace formation::agent
