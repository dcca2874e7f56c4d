// formation-leader: publishes the virtual leader's state.
// lockstep: on formation/leader_batch, lockstep::kBatchSteps steps per sample, a batch once its
// last step is at most lockstep::kLeaderWindow steps ahead of the monitor's reported progress;
// realtime: every step on formation/leader, at the control rate on the steady clock.

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/formation.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/topics.hpp"
#include "process/lockstep.hpp"
#include "process/node.hpp"
#include "process/rate_loop.hpp"
#include "process/resend.hpp"
#include "scenario/build.hpp"

namespace formation::leader {

namespace lockstep = process::lockstep;
using process::kExitOk;
using process::kExitTimeout;

namespace {

class Leader {
 public:
  explicit Leader(process::Node& node)
      : node_(node),
        sc_(node.scenario()),
        trajectory_(scenario::make_trajectory(sc_.leader)),
        heading_(sc_.leader.initial_heading_rad),
        history_(lockstep::kResendBatches) {
    if (node.lockstep()) {
      batch_writer_ = node.data_writer<msg::LeaderBatchPubSubType>(dds::leader_batch_topic(),
                                                                   node.lockstep_batch_qos());
      channel_ = std::make_unique<process::ResendChannel>(node, std::vector<std::string>{});
    } else {
      writer_ = std::make_unique<dds::Writer<msg::LeaderStatePubSubType>>(
          node.participant(), dds::leader_topic(), dds::realtime_qos(3.0 * sc_.dt_s, 0.5));
    }
  }

  int run() {
    const int expected = static_cast<int>(sc_.robot_count) + 1;  // every agent and the monitor
    const auto matched = [&] { return writer_ ? writer_->matched() : batch_writer_->matched(); };
    if (!node_.await_start([&] { return matched() >= expected; },
                           [&] {
                             return (writer_ ? writer_->topic() : batch_writer_->topic()) +
                                    " has " + std::to_string(matched()) + " of " +
                                    std::to_string(expected) + " readers";
                           })) {
      return node_.stop_requested() ? kExitOk : kExitTimeout;
    }
    process::RateLoop loop(node_.start_time_s(), sc_.dt_s, 0.0);
    const long steps = sc_.steps();
    for (long k = 0; k <= steps; ++k) {
      if (node_.lockstep()) {
        // A batch goes out once its last step is within the window of the monitor's progress.
        const long long last = std::min<long long>(k + lockstep::kBatchSteps - 1, steps);
        waiting_step_ = k;
        if (k == lockstep::batch_start(k) &&
            !node_.wait_until(
                [&] { return node_.progress_of("monitor") >= last - lockstep::kLeaderWindow; },
                node_.options().step_timeout_s, [this] { on_wait(); }, lockstep::kRequestAfterS)) {
          if (node_.stop_requested()) return kExitOk;
          spdlog::error("step {}: the monitor reported no progress for {:.0f} s", k,
                        node_.options().step_timeout_s);
          return kExitTimeout;
        }
      } else {
        loop.wait_for_tick(k);
        if (node_.stop_requested()) break;
      }
      publish(k);
      if (!node_.lockstep()) loop.finished_tick(k);
      counters_.ticks = loop.ticks();
      counters_.deadline_misses = node_.lockstep() ? 0 : loop.deadline_misses();
      node_.report_counters_every_second(k, counters_);
    }
    spdlog::info("published {} leader states ({} write failures, {} deadline misses)", steps + 1,
                 write_failures_, counters_.deadline_misses);
    nlohmann::json j = counters_.to_json();
    j["name"] = node_.name();
    j["write_failures"] = write_failures_;
    process::write_stats(node_.options().run_dir, node_.name(), j);
    waiting_step_ = steps + 1;
    node_.finish(steps, counters_,
                 node_.lockstep() ? std::function<void()>([this] { on_wait(); }) : nullptr,
                 lockstep::kRequestAfterS);
    return write_failures_ == 0 ? kExitOk : process::kExitFailure;
  }

 private:
  void publish(long k) {
    const double t = step_time(k, sc_.dt_s);
    const LeaderState state = make_leader_state(t, trajectory_->sample(t), heading_);
    heading_ = state.heading_rad;
    msg::LeaderState m = dds::to_msg(state, k);
    m.sample_time_s(process::run_clock_s());
    m.send_time_s(m.sample_time_s());
    if (!node_.lockstep()) {
      if (!writer_->write(m)) ++write_failures_;
      return;
    }
    if (k == lockstep::batch_start(k)) {
      batch_.robot_id(dds::kLeaderId);
      batch_.step(k);
      batch_.states().clear();
    }
    batch_.states().push_back(m);
    if (lockstep::batch_ends(k, sc_.steps())) {
      for (auto& s : batch_.states()) s.send_time_s(process::run_clock_s());
      if (!batch_writer_->write(batch_)) ++write_failures_;
      history_.add(batch_);
    }
  }

  /// Every kRequestAfterS of waiting: answer requests for leader states, and every
  /// kResendAfterS re-send what the monitor has not reported yet. (The leader waits for the
  /// monitor's progress all the time: the monitor re-reports it when its own inputs are late.)
  void on_wait() {
    for (const process::ResendRequest& r : channel_->take()) {
      msg::LeaderBatch* b = r.topic == dds::leader_batch_topic() ? history_.find(r.step) : nullptr;
      if (b != nullptr && batch_writer_->write(*b)) ++counters_.served;
    }
    if (ticker_.tick(waiting_step_,
                     static_cast<int>(lockstep::kResendAfterS / lockstep::kRequestAfterS)))
      resend();
  }

  /// Re-sends what the monitor has not reported yet (an agent or the monitor may have lost it).
  void resend() {
    long long done = 0;
    {
      std::lock_guard<std::mutex> lock(node_.mutex());
      done = node_.progress_of("monitor");
    }
    if (++counters_.resends <= 5) {
      spdlog::warn("step {}: no progress from the monitor for {:.1f} s (at {}): re-sending",
                   waiting_step_, lockstep::kResendAfterS, done);
    }
    history_.resend(*batch_writer_, [done](const msg::LeaderBatch& b) {
      return b.step() + static_cast<long long>(b.states().size()) - 1 > done;
    });
  }

  process::Node& node_;
  const scenario::Scenario& sc_;
  std::unique_ptr<Trajectory> trajectory_;
  double heading_;
  std::unique_ptr<dds::Writer<msg::LeaderStatePubSubType>> writer_;        // realtime
  std::unique_ptr<dds::Writer<msg::LeaderBatchPubSubType>> batch_writer_;  // lockstep
  msg::LeaderBatch batch_;                                                 // lockstep, being filled
  lockstep::History<msg::LeaderBatch> history_;
  process::Counters counters_;
  long write_failures_ = 0;
  long long waiting_step_ = 0;
  std::unique_ptr<process::ResendChannel> channel_;  // lockstep
  process::WaitTicker ticker_;
};

}  // namespace

}  // namespace formation::leader

int main(int argc, char** argv) {
  return formation::process::node_main(
      argc, argv, "formation-leader: the virtual leader of a Formation run", "leader", false,
      [](const formation::process::NodeOptions& options) {
        formation::process::Node node(options, "leader", formation::dds::kLeaderId,
                                      formation::process::StatusReader::kAll);
        return formation::leader::Leader(node).run();
      });
}
