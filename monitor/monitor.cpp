// formation-monitor: hears the leader and every robot, computes the same metrics as
// `formation sim` (shared code) and writes the run directory. Prints one progress line per
// second unless --quiet, with the counters every process reports (the same numbers
// summary.json sums at the end). lockstep: records every step once the leader's batch and
// every agent's record batch holding it are in; realtime: samples the newest plant states,
// commands and leader state at the control rate. With --view-port it also serves the live view
// (view/server.hpp, docs/view.md): a frame of what it measured at most 15 times a second, and
// the page's fault and process controls, published on formation/control.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "core/control/agent.hpp"
#include "core/metrics/metrics.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/mailbox.hpp"
#include "dds/topics.hpp"
#include "io/run_dir.hpp"
#include "process/lockstep.hpp"
#include "process/node.hpp"
#include "process/rate_loop.hpp"
#include "process/resend.hpp"
#include "scenario/build.hpp"
#include "scenario/fault.hpp"
#include "view/server.hpp"

namespace formation::monitor {

namespace lockstep = process::lockstep;
using process::kExitOk;
using process::kExitTimeout;
using process::run_clock_s;

namespace {

/// The live view's options (formation run --view): no port, no view.
struct ViewOptions {
  int port = -1;
  std::string address = "127.0.0.1";
  bool allow_remote = false;
};

class Monitor {
 public:
  Monitor(process::Node& node, bool quiet, const ViewOptions& view)
      : node_(node),
        sc_(node.scenario()),
        n_(static_cast<int>(sc_.robot_count)),
        quiet_(quiet),
        // lockstep with perfect leader and plant links: each command carries the true plant
        // output it was computed from, and the record batches carry no plant states.
        from_commands_(node.lockstep() && scenario::agents_see_truth(sc_)),
        commands_(n_),
        plants_(n_) {
    if (node.options().run_dir.empty()) throw std::invalid_argument("the monitor needs --run-dir");
    info_.mode = node.lockstep() ? "lockstep" : "realtime";
    info_.command = "formation run";
    for (int i = 0; i < n_; ++i) {
      plant_models_.push_back(scenario::make_plant(sc_, i));
      agents_.push_back(scenario::make_agent(sc_, i));
      info_.plant_models.push_back(plant_models_.back()->model_name());
      info_.input_names.push_back(plant_models_.back()->input_names());
      info_.state_names.push_back(plant_models_.back()->state_names());
    }
    if (node.lockstep()) {
      make_lockstep_readers();
    } else {
      make_realtime_readers();
    }
    halted_.assign(n_, false);
    if (view.port >= 0) start_view(view);
  }

  int run();

 private:
  /// Lockstep: the leader's batches and every agent's record batches, unpacked into the
  /// mailboxes by step.
  void make_lockstep_readers() {
    const dds::EndpointQos qos = node_.lockstep_batch_qos();
    leader_batch_reader_ = std::make_unique<dds::Reader<msg::LeaderBatchPubSubType>>(
        node_.participant(), dds::leader_batch_topic(), qos,
        [this](const msg::LeaderBatch& b, const auto&) {
          for (const msg::LeaderState& m : b.states()) store(leader_, m, dds::is_valid(m));
        });
    std::vector<std::string> owners = {"leader"};
    for (int i = 0; i < n_; ++i) {
      const int input_dim = plant_models_[i]->input_dim();
      const int state_dim = plant_models_[i]->state_dim();
      record_readers_.push_back(std::make_unique<dds::Reader<msg::RecordBatchPubSubType>>(
          node_.participant(), dds::record_topic(i), qos,
          [this, i, input_dim, state_dim](const msg::RecordBatch& b, const auto&) {
            {
              std::lock_guard<std::mutex> lock(node_.mutex());
              first_record_s_.emplace(b.step(), run_clock_s());  // kept if there already
            }
            for (const msg::Command& m : b.commands())
              store(commands_[i], m, dds::is_valid(m, input_dim));
            for (const msg::PlantState& m : b.plants())
              store(plants_[i], m, dds::is_valid(m, state_dim));
          }));
      owners.push_back("agent" + std::to_string(i));
    }
    channel_ = std::make_unique<process::ResendChannel>(node_, owners);
  }

  /// Realtime: the newest leader state, command and plant state of every robot.
  void make_realtime_readers() {
    const dds::EndpointQos qos = dds::realtime_qos(3.0 * sc_.dt_s, 0.5);
    leader_reader_ = std::make_unique<dds::Reader<msg::LeaderStatePubSubType>>(
        node_.participant(), dds::leader_topic(), qos,
        [this](const msg::LeaderState& m, const auto&) { store(leader_, m, dds::is_valid(m)); });
    for (int i = 0; i < n_; ++i) {
      const int input_dim = plant_models_[i]->input_dim();
      const int state_dim = plant_models_[i]->state_dim();
      command_readers_.push_back(std::make_unique<dds::Reader<msg::CommandPubSubType>>(
          node_.participant(), dds::command_topic(i), qos,
          [this, i, input_dim](const msg::Command& m, const auto&) {
            store(commands_[i], m, dds::is_valid(m, input_dim));
          }));
      plant_readers_.push_back(std::make_unique<dds::Reader<msg::PlantStatePubSubType>>(
          node_.participant(), dds::plant_state_topic(i), qos,
          [this, i, state_dim](const msg::PlantState& m, const auto&) {
            store(plants_[i], m, dds::is_valid(m, state_dim));
          }));
    }
  }

  /// Lockstep: every sample of a step is recorded as is (like `formation sim`); realtime: the
  /// newest valid one.
  template <class Msg>
  void store(dds::Mailbox<Msg>& box, const Msg& m, bool valid) {
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      if (node_.lockstep()) {
        if (box.put(m) && !valid) ++invalid_;
      } else if (!valid) {
        ++invalid_;
      } else {
        box.arrive(m, 0.0);
        box.release_due(0.0);
      }
    }
    if (node_.lockstep()) {
      node_.notify_step(m.step());
    } else {
      node_.notify();
    }
  }

  bool await_start() {
    // The topics whose writer is not matched yet (the first one only, if first_only).
    auto unmatched = [&](bool first_only) {
      std::vector<std::string> topics;
      auto check = [&](const auto& reader) {
        if (reader && reader->matched() < 1 && !(first_only && !topics.empty()))
          topics.push_back(reader->topic());
      };
      check(leader_reader_);
      check(leader_batch_reader_);
      for (const auto& r : command_readers_) check(r);
      for (const auto& r : plant_readers_) check(r);
      for (const auto& r : record_readers_) check(r);
      return topics;
    };
    auto missing = [&] {
      std::string s = "missing writers:";
      for (const std::string& t : unmatched(false)) s += " " + t;
      return s;
    };
    return node_.await_start([&] { return unmatched(true).empty(); }, missing);
  }

  /// Lockstep: fills rec_ with step k once every input of it is in. False: timed out/stopped.
  bool gather_lockstep(long k) {
    const bool ok = node_.wait_until(
        [&] {
          if (!leader_.has(k)) return false;
          for (const auto& c : commands_) {
            if (!c.has(k)) return false;
          }
          if (!from_commands_) {
            for (const auto& p : plants_) {
              if (!p.has(k)) return false;
            }
          }
          return true;
        },
        node_.options().step_timeout_s, [&] { on_wait(k); }, lockstep::kRequestAfterS);
    if (!ok) return false;
    std::lock_guard<std::mutex> lock(node_.mutex());
    rec_.leader = dds::from_msg(leader_.take(k));
    progress_resent_ = false;
    first_record_s_.erase(first_record_s_.begin(), first_record_s_.lower_bound(k));
    step_done_s_ = 0.0;
    for (int i = 0; i < n_; ++i) {
      const msg::Command c = commands_[i].take(k);
      step_done_s_ = std::max(step_done_s_, c.send_time_s());
      RobotRecord& r = rec_.robots[i];
      // The truth: the plant's own state and the desired state from the leader's.
      if (from_commands_) {
        r.output.position = Vec2(c.x_m(), c.y_m());
        r.output.velocity = Vec2(c.vx_mps(), c.vy_mps());
        r.output.heading_rad = c.theta_rad();
      } else {
        r.output = dds::output_of(plants_[i].take(k));
      }
      set_command(r, c, static_cast<int>(c.input().size()));
      halted_[i] = c.halted();
    }
    return true;
  }

  /// Every kRequestAfterS of waiting for step k: answer the leader's requests for progress, ask
  /// for the missing batches holding step k, and every kResendAfterS re-send the last progress.
  /// A batch is asked for only once some agent's record batch of the same steps has been in for
  /// the request delay: before that, nobody has finished those steps and nothing is lost.
  void on_wait(long long k) {
    (void)channel_->take();  // nobody asks the monitor for anything
    if (!progress_resent_ && last_report_ >= 0) {
      // Late inputs can mean a leader waiting on a lost progress report: one cheap re-report.
      node_.report(process::StatusState::kProgress, last_report_);
      progress_resent_ = true;
      ++counters_.served;
    }
    std::vector<process::Wanted> missing;
    const long long b = lockstep::batch_start(k);
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      auto seen = first_record_s_.find(b);
      if (seen != first_record_s_.end() &&
          run_clock_s() - seen->second >= node_.request_delay_s(lockstep::kRequestAfterS)) {
        if (!leader_.has(k)) missing.push_back({"leader", dds::leader_batch_topic(), b});
        for (int i = 0; i < n_; ++i) {
          if (!commands_[i].has(k) || (!from_commands_ && !plants_[i].has(k)))
            missing.push_back({"agent" + std::to_string(i), dds::record_topic(i), b});
        }
      }
    }
    for (const process::Wanted& w : missing) channel_->request(w);
    counters_.requests = channel_->asked();
    if (ticker_.tick(k, static_cast<int>(lockstep::kResendAfterS / lockstep::kRequestAfterS)) &&
        last_report_ >= 0) {
      // Re-send the last progress report (the leader may have lost it).
      if (++counters_.resends <= 5)
        spdlog::warn("step {}: inputs late: re-sending progress {}", k, last_report_);
      node_.report(process::StatusState::kProgress, last_report_);
    }
  }

  /// Realtime: the newest of everything. False: nothing to measure yet.
  bool gather_realtime() {
    std::lock_guard<std::mutex> lock(node_.mutex());
    if (!leader_.has_latest()) return false;
    rec_.leader = dds::from_msg(leader_.latest());
    for (int i = 0; i < n_; ++i) {
      RobotRecord& r = rec_.robots[i];
      if (plants_[i].has_latest()) r.output = dds::output_of(plants_[i].latest());
      set_command(r, commands_[i].latest(), plant_models_[i]->input_dim());
      halted_[i] = commands_[i].has_latest() && commands_[i].latest().halted();
      // Before its first command a robot follows nothing yet: measure it against its slot.
      if (!commands_[i].has_latest()) r.reference = agents_[i]->desired(rec_.leader).p;
    }
    return true;
  }

  void set_command(RobotRecord& r, const msg::Command& c, int input_dim) {
    r.command = Vec2(c.ux(), c.uy());
    r.reference = Vec2(c.xr_m(), c.yr_m());
    r.input = PlantInput::Zero(input_dim);
    for (std::size_t j = 0; j < c.input().size() && j < static_cast<std::size_t>(input_dim); ++j) {
      r.input(static_cast<Eigen::Index>(j)) = c.input()[j];
    }
  }

  /// The counters of every process as last reported, with the monitor's own (mutex held).
  process::Counters total_counters() const {
    process::Counters total = counters_;
    for (const auto& [name, report] : node_.reports()) {
      if (name != "monitor") total += report.counters;
    }
    return total;
  }

  void progress_line(double t_s) {
    process::Counters total;
    long received = 0;
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      total = total_counters();
      received = received_samples();
    }
    if (!quiet_) {
      std::printf(
          "t %7.2f / %.2f s  formation rms %.4g m  tracking rms %.4g m  %ld msg/s  deadline misses "
          "%ld  "
          "halted steps %ld  link drops %ld  re-sends %ld\n",
          t_s, sc_.duration_s, rec_.metrics.formation_rms_m, rec_.metrics.tracking_rms_m,
          received - received_at_last_line_, total.deadline_misses, total.halted_steps,
          total.link_dropped, total.resends);
      std::fflush(stdout);
    }
    received_at_last_line_ = received;
  }

  long received_samples() const {
    long r = leader_.received();
    for (const auto& c : commands_) r += c.received();
    for (const auto& p : plants_) r += p.received();
    return r;
  }

  /// Waits (bounded) until every process has sent its final report, or has been silent for
  /// 2 s (it died): the final line and summary.json then count the same reports.
  void await_final_reports() {
    const std::size_t expected = static_cast<std::size_t>(2 * n_ + 1);
    node_.wait_until(
        [&] {
          std::size_t settled = 0;
          const double now = run_clock_s();
          for (const auto& [name, r] : node_.reports()) {
            if (name != "monitor" && (r.done || now - r.received_s > 2.0)) ++settled;
          }
          return settled >= expected;
        },
        5.0);
  }

  void watch_liveliness(double t_s);
  void log_fault_commands(double t_s);
  void finish(double wall_s);

  // --- the live view (view/server.hpp) ---
  void start_view(const ViewOptions& o);
  nlohmann::json view_run_info() const;
  nlohmann::json view_frame(const std::vector<Vec2>& positions, const std::vector<Vec2>& desired);
  nlohmann::json on_view_fault(const nlohmann::json& request);
  nlohmann::json on_view_process(const nlohmann::json& request);
  void publish_control(process::ControlKind kind, const std::string& text);

  process::Node& node_;
  const scenario::Scenario& sc_;
  const int n_;
  const bool quiet_;
  const bool from_commands_;
  io::RunInfo info_;
  std::vector<std::unique_ptr<Plant>> plant_models_;
  std::vector<std::unique_ptr<AgentController>> agents_;
  dds::Mailbox<msg::LeaderState> leader_;
  std::vector<dds::Mailbox<msg::Command>> commands_;
  std::vector<dds::Mailbox<msg::PlantState>> plants_;
  std::unique_ptr<dds::Reader<msg::LeaderStatePubSubType>> leader_reader_;              // realtime
  std::vector<std::unique_ptr<dds::Reader<msg::CommandPubSubType>>> command_readers_;   // realtime
  std::vector<std::unique_ptr<dds::Reader<msg::PlantStatePubSubType>>> plant_readers_;  // realtime
  std::unique_ptr<dds::Reader<msg::LeaderBatchPubSubType>> leader_batch_reader_;        // lockstep
  std::vector<std::unique_ptr<dds::Reader<msg::RecordBatchPubSubType>>> record_readers_;
  std::map<long long, double> first_record_s_;  // lockstep: batch start -> first record's arrival
  double step_done_s_ = 0.0;  // lockstep: when the last command of the step was written
  StepRecord rec_;
  process::Counters counters_;
  long invalid_ = 0;
  long long last_report_ = -1;
  bool progress_resent_ = false;                     // this step's wait re-reported the progress
  std::unique_ptr<process::ResendChannel> channel_;  // lockstep
  process::WaitTicker ticker_;
  long received_at_last_line_ = 0;
  double max_step_wall_s_ = 0.0;
  long slowest_step_ = 0;
  long steps_over_100ms_ = 0;
  std::FILE* faults_log_ = nullptr;
  nlohmann::json events_ = nlohmann::json::array();
  std::vector<int> alive_[2], seen_[2];  // per robot: command writer (0), plant writer (1)
  std::vector<bool> halted_;             // per robot: its newest command was a halt
  std::vector<bool> has_heading_;        // per robot: its plant has a body heading
  // The live view: its server, the writer of its controls, the links it colours.
  std::unique_ptr<view::Server> view_;
  std::unique_ptr<dds::Writer<msg::ControlPubSubType>> view_control_;
  std::vector<std::pair<int, int>> view_edges_;  // (from, to): agent `to` reads robot `from`
  struct LinkWindow {  // the receiving agent's last two reports of one link
    double report_s = -1.0;
    long sent = 0, delivered = 0;
    nlohmann::json ratio;  // delivered / sent between them (null: nothing sent)
  };
  std::vector<LinkWindow> link_windows_;
  double next_frame_s_ = 0.0;
};

int Monitor::run() {
  // The run directory is written before the start so that a failed start leaves a trace.
  io::RunRecorder recorder(node_.options().run_dir, sc_, info_);
  if (!await_start()) return node_.stop_requested() ? kExitOk : kExitTimeout;
  faults_log_ = std::fopen((node_.options().run_dir + "/faults.csv").c_str(), "w");
  if (faults_log_ != nullptr) std::fputs("t_s,steady_s,source,command\n", faults_log_);
  for (auto* v : {&alive_[0], &alive_[1], &seen_[0], &seen_[1]}) v->assign(n_, 0);

  const long steps = sc_.steps();
  rec_.robots.resize(n_);
  const auto edges = graph_edges(sc_.adjacency);
  std::vector<Vec2> positions(n_), desired(n_), references(n_);
  process::RateLoop loop(node_.start_time_s(), sc_.dt_s, 0.6 * sc_.dt_s);
  const double wall0 = run_clock_s();
  double next_line = wall0 + 1.0;
  double last_step_s = wall0;
  for (long k = 0; k <= steps; ++k) {
    node_.set_working_step(k);
    rec_.k = k;
    rec_.t_s = step_time(k, sc_.dt_s);
    log_fault_commands(rec_.t_s);
    if (node_.lockstep()) {
      if (!gather_lockstep(k)) {
        if (node_.stop_requested()) return kExitOk;
        spdlog::error("step {}: commands missing after {:.0f} s", k,
                      node_.options().step_timeout_s);
        return kExitTimeout;
      }
      // The wall time of step k after step k - 1 (step 0 waits for the start: not a step): from
      // when the last command of each step was written (the steady clock of one host; the
      // monitor receives the steps in batches).
      const double now = step_done_s_;
      if (k > 0 && now - last_step_s > max_step_wall_s_) {
        max_step_wall_s_ = now - last_step_s;
        slowest_step_ = k;
      }
      if (k > 0 && now - last_step_s > 0.1) ++steps_over_100ms_;
      last_step_s = now;
    } else {
      watch_liveliness(rec_.t_s);
      loop.wait_for_tick(k);
      if (node_.stop_requested()) break;
      if (!gather_realtime()) {
        loop.finished_tick(k);
        continue;  // nothing to measure yet
      }
    }
    for (int i = 0; i < n_; ++i) {
      rec_.robots[i].desired = agents_[i]->desired(rec_.leader);
      positions[i] = rec_.robots[i].output.position;
      desired[i] = rec_.robots[i].desired.p;
      references[i] = rec_.robots[i].reference;
    }
    rec_.metrics = compute_step_metrics(positions, desired, references, edges);
    const bool row = k % sc_.output_every == 0 || k == steps;
    recorder.record(rec_, row, k < steps);
    if (view_) {
      if (row) {
        view_->add_history({rec_.t_s, rec_.metrics.formation_rms_m, rec_.metrics.tracking_rms_m,
                            rec_.leader.p.x(), rec_.leader.p.y()});
      }
      // Frames at 15 Hz of wall time, and the last step's.
      if (run_clock_s() >= next_frame_s_ || k == steps) {
        next_frame_s_ = run_clock_s() + 1.0 / 15.0;
        view_->publish(view_frame(positions, desired));
      }
    }
    if (node_.lockstep() && (k % lockstep::kProgressEvery == 0 || k == steps)) {
      node_.report(process::StatusState::kProgress, k);
      last_report_ = k;
    }
    if (!node_.lockstep()) {
      loop.finished_tick(k);
      counters_.ticks = loop.ticks();
      counters_.deadline_misses = loop.deadline_misses();
    }
    if (run_clock_s() >= next_line) {
      next_line += 1.0;
      progress_line(rec_.t_s);
    }
  }
  const double wall = run_clock_s() - wall0;
  recorder.finish(wall);
  if (view_) view_->finish();
  finish(wall);
  return kExitOk;
}

void Monitor::finish(double wall) {
  if (faults_log_ != nullptr) std::fclose(faults_log_);
  await_final_reports();
  nlohmann::json reported = nlohmann::json::object();
  process::Counters total;
  {
    std::lock_guard<std::mutex> lock(node_.mutex());
    counters_.invalid_samples = invalid_;
    for (const auto& [name, r] : node_.reports()) {
      if (name != "monitor") reported[name] = r.counters.to_json();
    }
    total = total_counters();
  }
  if (!quiet_) {
    std::printf(
        "final: deadline misses %ld  halted steps %ld  link drops %ld  re-sends %ld  resent on "
        "request %ld\n",
        total.deadline_misses, total.halted_steps, total.link_dropped, total.resends, total.served);
    std::fflush(stdout);
  }
  long requested_deadline_missed =
      leader_reader_ ? leader_reader_->status().deadline_missed.load() : 0;
  for (const auto& r : command_readers_)
    requested_deadline_missed += r->status().deadline_missed.load();
  for (const auto& r : plant_readers_)
    requested_deadline_missed += r->status().deadline_missed.load();
  nlohmann::json j = counters_.to_json();
  j["name"] = "monitor";
  j["liveliness_events"] = events_;
  j["requested_deadline_missed"] = requested_deadline_missed;  // DDS's own count (of sample gaps)
  j["received"] = received_samples();
  j["wall_time_s"] = wall;
  j["max_step_wall_s"] = max_step_wall_s_;
  j["slowest_step"] = slowest_step_;
  j["steps_over_100ms"] = steps_over_100ms_;
  j["reported"] = reported;
  process::write_stats(node_.options().run_dir, "monitor", j);
  const long steps = sc_.steps();
  spdlog::info("done: {} steps in {:.3f} s ({:.0f} steps/s), {} samples, {} invalid", steps, wall,
               steps / std::max(wall, 1e-9), received_samples(), invalid_);
  node_.finish(steps, counters_);
}

void Monitor::log_fault_commands(double t_s) {
  // CSV: a field in quotes, a quote inside it doubled.
  auto quoted = [](const std::string& text) {
    std::string q = "\"";
    for (char ch : text) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  for (const process::FaultMessage& m : node_.take_fault_commands(true)) {
    const bool action = m.kind == process::ControlKind::kProcess;
    spdlog::info("t = {:.3f} s: {} from {}: {}", t_s, action ? "process action" : "fault command",
                 m.source.empty() ? "?" : m.source, m.text);
    if (faults_log_ == nullptr) continue;
    std::fprintf(faults_log_, "%.6g,%.6f,%s,%s\n", t_s, run_clock_s(), quoted(m.source).c_str(),
                 quoted(m.text).c_str());
    std::fflush(faults_log_);
  }
}

/// Realtime: liveliness changes of the robots' writers, with their times (0 before a writer
/// was first seen alive: its first appearance is no event).
void Monitor::watch_liveliness(double t_s) {
  for (int i = 0; i < n_; ++i) {
    for (int which = 0; which < 2; ++which) {
      const dds::ReaderStatus& st =
          which == 0 ? command_readers_[i]->status() : plant_readers_[i]->status();
      int& before = alive_[which][i];
      int& seen = seen_[which][i];
      const int alive = st.alive_writers.load() > 0 ? 1 : 0;
      if (alive && !seen) {
        seen = 1;
        before = 1;
        continue;
      }
      if (!seen || alive == before) continue;
      const std::string topic = which == 0 ? dds::command_topic(i) : dds::plant_state_topic(i);
      spdlog::warn("t = {:.3f} s: {} on {}", t_s, alive ? "liveliness regained" : "liveliness lost",
                   topic);
      events_.push_back({{"t_s", t_s},
                         {"steady_s", run_clock_s()},
                         {"robot", i},
                         {"process", (which == 0 ? "agent" : "plant") + std::to_string(i)},
                         {"event", alive ? "alive" : "lost"}});
      before = alive;
    }
  }
}

// --- the live view ---

void Monitor::start_view(const ViewOptions& o) {
  view::ServerOptions so{o.address, o.port, o.allow_remote};
  view::check_address(so, "--view-allow-remote");
  for (const auto& [i, j] : graph_edges(sc_.adjacency)) view_edges_.push_back({j, i});
  link_windows_.resize(view_edges_.size());
  for (int i = 0; i < n_; ++i) {
    const auto names = plant_models_[i]->state_names();
    has_heading_.push_back(std::find(names.begin(), names.end(), "theta_rad") != names.end());
  }
  view_control_ = std::make_unique<dds::Writer<msg::ControlPubSubType>>(
      node_.participant(), dds::control_topic(), dds::control_qos(2 * n_ + 8));
  view_ = std::make_unique<view::Server>(so, view_run_info());
  view_->on_fault([this](const nlohmann::json& r) { return on_view_fault(r); });
  if (!node_.lockstep())
    view_->on_process([this](const nlohmann::json& r) { return on_view_process(r); });
  spdlog::info("live view: {}", view_->url());
  std::printf("formation-monitor: live view at %s\n", view_->url().c_str());
  std::fflush(stdout);
}

/// The processes whose kill and restart the launcher can carry out: those on its host.
std::vector<std::string> local_processes(const scenario::Scenario& sc, int n) {
  std::vector<std::string> names;
  const int here = sc.host_of("launcher");
  for (int i = 0; i < n; ++i) {
    for (const std::string& name : {"agent" + std::to_string(i), "plant" + std::to_string(i)}) {
      if (sc.hosts.empty() || sc.host_of(name) == here) names.push_back(name);
    }
  }
  return names;
}

nlohmann::json Monitor::view_run_info() const {
  nlohmann::json edges = nlohmann::json::array();
  for (const auto& [from, to] : view_edges_) edges.push_back({from, to});
  const bool realtime = !node_.lockstep();
  return {{"source", "live"},
          {"name", sc_.name},
          {"run_dir", node_.options().run_dir},
          {"time_mode", realtime ? "realtime" : "lockstep"},
          {"robots", n_},
          {"dt_s", sc_.dt_s},
          {"duration_s", sc_.duration_s},
          {"stale_s", sc_.stale_timeout_s},
          {"edges", edges},
          {"processes", local_processes(sc_, n_)},
          {"controls", true},
          {"actions", realtime},
          {"actions_note", realtime ? "" : "kill and restart need formation run --mode realtime"}};
}

nlohmann::json Monitor::view_frame(const std::vector<Vec2>& positions,
                                   const std::vector<Vec2>& desired) {
  nlohmann::json p = nlohmann::json::array(), d = nlohmann::json::array();
  nlohmann::json halted = nlohmann::json::array(), dead = nlohmann::json::array();
  for (int i = 0; i < n_; ++i) {
    nlohmann::json xy = {positions[i].x(), positions[i].y()};
    if (has_heading_[i]) xy.push_back(rec_.robots[i].output.heading_rad);
    p.push_back(std::move(xy));
    d.push_back({desired[i].x(), desired[i].y()});
    if (halted_[i]) halted.push_back(i);
  }
  if (!node_.lockstep()) {
    for (int which = 0; which < 2; ++which) {
      for (int i = 0; i < n_; ++i) {
        if (seen_[which][i] && !alive_[which][i])
          dead.push_back((which == 0 ? "agent" : "plant") + std::to_string(i));
      }
    }
  }
  nlohmann::json links = nlohmann::json::array();
  process::Counters total;
  {
    std::lock_guard<std::mutex> lock(node_.mutex());
    total = total_counters();
    const auto& reports = node_.reports();
    for (std::size_t e = 0; e < view_edges_.size(); ++e) {
      const auto [from, to] = view_edges_[e];
      LinkWindow& w = link_windows_[e];
      nlohmann::json age = nullptr;
      auto it = reports.find("agent" + std::to_string(to));
      if (it != reports.end() && it->second.links.is_array()) {
        for (const auto& row : it->second.links) {  // [from, sent, delivered, age_s]
          if (!row.is_array() || row.size() < 4 || row[0].get<int>() != from) continue;
          if (it->second.received_s != w.report_s) {  // a new report: a new window
            const long sent = row[1].get<long>(), delivered = row[2].get<long>();
            if (w.report_s >= 0.0 && sent > w.sent) {
              // At most 1: a sample sent late in the last window may arrive in this one.
              w.ratio = std::min(1.0, static_cast<double>(delivered - w.delivered) /
                                          static_cast<double>(sent - w.sent));
            } else if (w.report_s >= 0.0) {
              w.ratio = nullptr;
            }
            if (w.report_s < 0.0 && sent > 0) w.ratio = static_cast<double>(delivered) / sent;
            w.report_s = it->second.received_s;
            w.sent = sent;
            w.delivered = delivered;
          }
          if (row[3].get<double>() >= 0.0) age = row[3];
        }
      }
      links.push_back({w.ratio, age});
    }
  }
  return {{"k", rec_.k},
          {"t", rec_.t_s},
          {"leader", {rec_.leader.p.x(), rec_.leader.p.y()}},
          {"p", p},
          {"d", d},
          {"ef", rec_.metrics.formation_rms_m},
          {"et", rec_.metrics.tracking_rms_m},
          {"halted", halted},
          {"dead", dead},
          {"links", links},
          {"c",
           {{"deadline_misses", total.deadline_misses},
            {"link_dropped", total.link_dropped},
            {"halted_steps", total.halted_steps},
            {"resends", total.resends}}}};
}

void Monitor::publish_control(process::ControlKind kind, const std::string& text) {
  msg::Control c;
  c.robot_id(dds::kLeaderId);
  c.kind(static_cast<std::uint32_t>(kind));
  c.send_time_s(run_clock_s());
  c.text(text);
  c.source("view");
  if (!view_control_->write(c)) throw std::runtime_error("the middleware refused the command");
}

nlohmann::json Monitor::on_view_fault(const nlohmann::json& r) {
  static const std::set<std::string> keys = {"kind",    "from",     "to",     "clear",
                                             "delay_s", "jitter_s", "loss_p", "down"};
  for (const auto& [key, value] : r.items()) {
    if (!keys.count(key)) return {{"ok", false}, {"error", "unknown field '" + key + "'"}};
  }
  scenario::FaultCommand f;
  try {
    f = scenario::FaultCommand::parse(r.dump());
  } catch (const std::exception& e) {
    return {{"ok", false}, {"error", e.what()}};
  }
  if (!f.changes_anything())
    return {{"ok", false},
            {"error", "nothing to change: give loss_p, delay_s, jitter_s, down or clear"}};
  if (f.from >= n_ || f.to >= n_ || f.from < -1 || f.to < -1)
    return {{"ok", false}, {"error", "robots are 0 to " + std::to_string(n_ - 1)}};
  if (f.kind == "neighbour" && f.from >= 0 && f.to >= 0 &&
      std::find(view_edges_.begin(), view_edges_.end(), std::pair<int, int>(f.from, f.to)) ==
          view_edges_.end()) {
    return {{"ok", false},
            {"error", "robot " + std::to_string(f.to) + " does not read robot " +
                          std::to_string(f.from) + ": no such link in the graph"}};
  }
  try {
    publish_control(process::ControlKind::kFault, f.to_text());
  } catch (const std::exception& e) {
    return {{"ok", false}, {"error", e.what()}};
  }
  return {{"ok", true}, {"message", "sent: " + f.describe()}};
}

nlohmann::json Monitor::on_view_process(const nlohmann::json& r) {
  const std::string action = r.value("action", std::string());
  const std::string name = r.value("process", std::string());
  if (action != "kill" && action != "restart")
    return {{"ok", false}, {"error", "action must be kill or restart"}};
  const auto names = local_processes(sc_, n_);
  if (std::find(names.begin(), names.end(), name) == names.end())
    return {{"ok", false},
            {"error", "'" + name + "' is no agent or plant the launcher runs on its host"}};
  try {
    publish_control(process::ControlKind::kProcess, action + " " + name);
  } catch (const std::exception& e) {
    return {{"ok", false}, {"error", e.what()}};
  }
  return {{"ok", true}, {"message", "asked the launcher to " + action + " " + name}};
}

}  // namespace

}  // namespace formation::monitor

int main(int argc, char** argv) {
  bool quiet = false;
  formation::monitor::ViewOptions view;
  return formation::process::node_main(
      argc, argv, "formation-monitor: measures a Formation run and writes its run directory",
      "monitor", false,
      [&](const formation::process::NodeOptions& options) {
        formation::process::Node node(options, "monitor", formation::dds::kLeaderId,
                                      formation::process::StatusReader::kAll);
        return formation::monitor::Monitor(node, quiet, view).run();
      },
      [&](CLI::App& app) {
        app.add_flag("--quiet", quiet, "No progress lines");
        app.add_option("--view-port", view.port,
                       "Serve the live view on this port (0: any free one; default: no view)");
        app.add_option("--view-address", view.address,
                       "The live view's address (default 127.0.0.1; another one needs "
                       "--view-allow-remote)");
        app.add_flag("--view-allow-remote", view.allow_remote,
                     "Let the live view listen on a non-loopback address (the page can break "
                     "the run's network and has no login)");
      });
}
