// The lockstep agent (docs/lockstep-protocol.md): per step k, wait for leader k and plant k,
// share agent_state k, wait for every in-neighbour's agent_state k, compute, write command k;
// at the end of each batch of steps, write the batch's record for the monitor.

#include "process/lockstep.hpp"

#include <spdlog/spdlog.h>

#include "agents/agent.hpp"
#include "core/sim/runtime.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/topics.hpp"
#include "process/resend.hpp"
#include "scenario/build.hpp"
#include "scenario/fault.hpp"

namespace formation::agent {

namespace lockstep = process::lockstep;
using process::kExitOk;
using process::kExitTimeout;
using process::run_clock_s;

namespace {

class LockstepAgent {
 public:
  explicit LockstepAgent(AgentIo& io)
      : io_(io),
        node_(io.node),
        sc_(io.sc),
        runtime_(io.id, scenario::make_agent(sc_, io.id), io.neighbours, io.weights,
                 scenario::make_agent_links(sc_, io.id), scenario::make_network_options(sc_),
                 io.plant_model->input_dim()),
        events_(scenario::make_link_events(sc_)),
        shares_(io.neighbours.size()),
        record_plants_(!scenario::agents_see_truth(sc_)),
        records_(lockstep::kResendBatches),
        channel_(io.node, owners(io)),
        controller_state_(io.controller_state_writer()) {
    runtime_.set_sensor(scenario::make_sensor(sc_, io.id));
  }

  int run() {
    const long steps = sc_.steps();
    for (long k = 0; k <= steps; ++k) {
      node_.set_working_step(k);
      apply_faults(k);
      const int code = step(k);
      if (code >= 0) return code;
      node_.report_counters_every_second(k, counters_, [this] { return live_links(); });
    }
    write_stats();  // sets the final counters
    waiting_step_ = steps + 1;
    node_.finish(
        steps, counters_, [this] { on_wait(); }, lockstep::kRequestAfterS);
    return kExitOk;
  }

 private:
  /// Step k; returns an exit code to end the process with, or -1 to go on.
  int step(long k) {
    waiting_step_ = k;
    waiting_for_neighbours_ = false;
    if (!wait([&] { return io_.leader.has(k) && io_.plant.has(k); })) {
      if (node_.stop_requested()) return kExitOk;
      spdlog::error("step {}: waiting for {}{}", k, has_leader(k) ? "" : "leader ",
                    has_plant(k) ? "" : "plant" + std::to_string(io_.id));
      return kExitTimeout;
    }
    msg::LeaderState lm;
    msg::PlantState pm;
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      lm = io_.leader.take(k);
      pm = io_.plant.take(k);
    }
    PlantState x;
    dds::state_of(pm, x);
    const PlantOutput output = dds::output_of(pm);
    const AgentShared shared = runtime_.share(k, dds::from_msg(lm), PlantSample{x, output});
    const double t = step_time(k, sc_.dt_s);
    msg::AgentState sm = dds::to_msg(shared, io_.id, k, t);
    sm.sample_time_s(pm.sample_time_s());
    sm.send_time_s(run_clock_s());
    io_.state_writer->write(sm);
    states_.add(sm);
    waiting_for_neighbours_ = true;

    if (!wait([&] {
          for (const auto& b : io_.neighbour) {
            if (!b.has(k)) return false;
          }
          return true;
        })) {
      if (node_.stop_requested()) return kExitOk;
      spdlog::error("step {}: neighbour states missing after {:.0f} s", k,
                    io_.node.options().step_timeout_s);
      return kExitTimeout;
    }
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      for (std::size_t j = 0; j < io_.neighbours.size(); ++j)
        shares_[j] = dds::from_msg(io_.neighbour[j].take(k));
    }
    const CommandSample c = runtime_.compute(k, shares_);
    if (c.halted) ++counters_.halted_steps;
    if (controller_state_ && io::controller_state_due(k, sc_.steps(), sc_.controller_state_every))
      controller_state_->write(k, t, io_.id, runtime_.agent());
    msg::Command cm =
        io_.command_msg(k, t, pm, output, shared, runtime_.agent().reference_point(shared),
                        c.command, c.input, c.halted);
    io_.command_writer->write(cm);
    commands_.add(cm);
    record(k, cm, pm);
    return -1;
  }

  /// Adds step k to the monitor's record batch; writes the batch after its last step.
  void record(long k, const msg::Command& cm, const msg::PlantState& pm) {
    if (k == lockstep::batch_start(k)) {
      batch_.robot_id(static_cast<std::uint32_t>(io_.id));
      batch_.step(k);
      batch_.commands().clear();
      batch_.plants().clear();
    }
    batch_.commands().push_back(cm);
    // With a faulty leader or plant link the command's output fields are what the link
    // delivered; the monitor records the truth.
    if (record_plants_) batch_.plants().push_back(pm);
    if (lockstep::batch_ends(k, sc_.steps())) {
      io_.record_writer->write(batch_);
      records_.add(batch_);
    }
  }

  /// The inputs of step k this agent waits for and does not have. First the leader's (its
  /// batch holding k) and the plant's, then (once its own state k is out) the neighbours'.
  std::vector<process::Wanted> missing_inputs(long long k) {
    std::vector<process::Wanted> out;
    std::lock_guard<std::mutex> lock(node_.mutex());
    if (!waiting_for_neighbours_) {
      if (!io_.leader.has(k))
        out.push_back({"leader", dds::leader_batch_topic(), lockstep::batch_start(k)});
      if (!io_.plant.has(k))
        out.push_back({"plant" + std::to_string(io_.id), dds::plant_state_topic(io_.id), k});
      return out;
    }
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      const int n = io_.neighbours[j];
      if (!io_.neighbour[j].has(k))
        out.push_back({"agent" + std::to_string(n), dds::agent_state_topic(n), k});
    }
    return out;
  }

  std::string missing(long long k) {
    std::string s;
    for (const process::Wanted& w : missing_inputs(k)) s += " " + w.topic;
    return s;
  }

  bool has_leader(long k) {
    std::lock_guard<std::mutex> lock(node_.mutex());
    return io_.leader.has(k);
  }
  bool has_plant(long k) {
    std::lock_guard<std::mutex> lock(node_.mutex());
    return io_.plant.has(k);
  }

  bool wait(const std::function<bool()>& pred) {
    return node_.wait_until(
        pred, node_.options().step_timeout_s, [this] { on_wait(); }, lockstep::kRequestAfterS);
  }

  /// The processes whose outputs this agent reads.
  static std::vector<std::string> owners(const AgentIo& io) {
    std::vector<std::string> o = {"leader", "plant" + std::to_string(io.id)};
    for (int j : io.neighbours) o.push_back("agent" + std::to_string(j));
    return o;
  }

  /// Every kRequestAfterS of waiting: answer requests for this agent's outputs, ask for the
  /// missing inputs of the step it waits on, and every kResendAfterS re-send everything.
  void on_wait() {
    for (const process::ResendRequest& r : channel_.take()) {
      msg::AgentState* s =
          r.topic == dds::agent_state_topic(io_.id) ? states_.find(r.step) : nullptr;
      msg::Command* c = r.topic == dds::command_topic(io_.id) ? commands_.find(r.step) : nullptr;
      msg::RecordBatch* b = r.topic == dds::record_topic(io_.id) ? records_.find(r.step) : nullptr;
      if (s != nullptr && io_.state_writer->write(*s)) ++counters_.served;
      if (c != nullptr && io_.command_writer->write(*c)) ++counters_.served;
      if (b != nullptr && io_.record_writer->write(*b)) ++counters_.served;
    }
    const long long k = waiting_step_;
    if (k <= sc_.steps()) {
      for (const process::Wanted& w : missing_inputs(k)) channel_.request(w);
      counters_.requests = channel_.asked();
    }
    if (ticker_.tick(k, static_cast<int>(lockstep::kResendAfterS / lockstep::kRequestAfterS)))
      resend();
  }

  /// Inputs late: re-publish the recent outputs (receivers ignore steps they already used).
  void resend() {
    if (++counters_.resends <= 5) {
      spdlog::warn(
          "step {}: inputs late by {:.1f} s (missing:{}): re-sending the last {} states and {} "
          "commands",
          waiting_step_, lockstep::kResendAfterS, missing(waiting_step_), states_.size(),
          commands_.size());
    }
    states_.resend(*io_.state_writer);
    commands_.resend(*io_.command_writer);
    records_.resend(*io_.record_writer);
  }

  /// Scheduled link faults at their step (as `formation sim`), then live ones from
  /// `formation fault`, applied from this step on.
  void apply_faults(long k) {
    for (const LinkEvent& e : events_) {
      if (e.step == k) runtime_.reconfigure(e.change);
    }
    for (const process::FaultMessage& m : node_.take_fault_commands()) {
      const std::string& text = m.text;
      try {
        const scenario::FaultCommand f = scenario::FaultCommand::parse(text);
        const int changed = runtime_.reconfigure(scenario::make_link_change(f));
        if (changed > 0)
          spdlog::info("step {}: live fault applied to {} link(s): {}", k, changed, f.describe());
      } catch (const std::exception& e) {
        spdlog::warn("step {}: ignored fault command: {}", k, e.what());
      }
    }
  }

  /// The live rows of the progress reports (process::Node::report_counters_every_second): the
  /// link model's counts, and the age of the newest state used at the last step (sim time).
  nlohmann::json live_links() const {
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      const auto& l = runtime_.neighbour_link(j);
      rows.push_back({io_.neighbours[j], l.counters().sent, l.counters().delivered,
                      static_cast<double>(l.last_age_steps()) * sc_.dt_s});
    }
    return rows;
  }

  void write_stats() {
    counters_.invalid_samples = io_.invalid + runtime_.invalid_samples();
    // links.csv rows from the link model, as `formation sim` writes them.
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t j = 0; j < io_.neighbours.size(); ++j) {
      const auto& l = runtime_.neighbour_link(j);
      const auto& c = l.counters();
      rows.push_back({{"from", io_.neighbours[j]},
                      {"to", io_.id},
                      {"sent", c.sent},
                      {"delivered", c.delivered},
                      {"dropped", c.dropped},
                      {"delayed", c.delayed},
                      {"age_mean_s", l.age_mean_steps() * sc_.dt_s},
                      {"age_p50_s", l.age_percentile_steps(50) * sc_.dt_s},
                      {"age_p99_s", l.age_percentile_steps(99) * sc_.dt_s}});
    }
    spdlog::info("done: {} halted steps, {} invalid samples dropped, {} re-sends",
                 counters_.halted_steps, counters_.invalid_samples, counters_.resends);
    process::write_stats(node_.options().run_dir, node_.name(), io_.stats(counters_, rows));
  }

  AgentIo& io_;
  process::Node& node_;
  const scenario::Scenario& sc_;
  AgentRuntime runtime_;
  const std::vector<LinkEvent> events_;
  std::vector<AgentShared> shares_;
  lockstep::History<msg::AgentState> states_;
  lockstep::History<msg::Command> commands_;
  const bool record_plants_;  // the record batches carry the true plant states
  msg::RecordBatch batch_;    // the monitor's record of the current batch, being filled
  lockstep::History<msg::RecordBatch> records_;
  process::Counters counters_;
  long long waiting_step_ = 0;
  bool waiting_for_neighbours_ = false;  // step part 2: this agent's state of waiting_step_ is out
  process::ResendChannel channel_;
  process::WaitTicker ticker_;
  std::unique_ptr<io::ControllerStateWriter> controller_state_;  // null: not logged
};

}  // namespace

int run_lockstep(AgentIo& io) { return LockstepAgent(io).run(); }

}  // namespace formation::agent
