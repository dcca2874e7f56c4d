// formation-leader: publishes the virtual leader's state on formation/leader.
// lockstep: every step k, at most kWindow steps ahead of the monitor's reported progress;
// realtime: at the control rate on the steady clock.

#include <deque>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "core/formation.hpp"
#include "core/sim/simulator.hpp"
#include "dds/convert.hpp"
#include "dds/node.hpp"
#include "dds/realtime.hpp"
#include "dds/topics.hpp"
#include "scenario/build.hpp"

namespace {

using namespace formation;
using namespace formation::dds;

// The leader's reference is a pure function of k, so it may run ahead of the robots; the
// window bounds the queues of a slow monitor.
constexpr long long kWindow = 64;
// The monitor reports its progress every 32 steps: keep that many more for re-sending.
constexpr long long kProgressSlack = 32;

int run(const NodeOptions& options) {
  Node node(options, "leader", kLeaderId);
  const scenario::Scenario& sc = node.scenario();
  const int n = static_cast<int>(sc.robot_count);
  const bool lockstep = node.mode() == TimeMode::kLockstep;
  const EndpointQos qos = lockstep ? lockstep_qos() : realtime_qos(3.0 * sc.dt_s, 0.5);
  Writer<msg::LeaderStatePubSubType> writer(node.participant(), leader_topic(), qos);
  const auto trajectory = scenario::make_trajectory(sc.leader);

  const int expected = n + 1;  // every agent and the monitor
  if (!node.await_start([&] { return writer.matched() >= expected; },
                        [&] { return "formation/leader has " + std::to_string(writer.matched()) +
                                     " of " + std::to_string(expected) + " readers"; })) {
    return node.stop_requested() ? kExitOk : kExitTimeout;
  }

  const long steps = sc.steps();
  double heading = sc.leader.initial_heading_rad;
  RateLoop loop(node.start_time_s(), sc.dt_s, 0.0);
  long write_failures = 0;
  long resends = 0;
  std::deque<msg::LeaderState> recent;  // lockstep: the states written ahead of the monitor
  long long waiting_step = 0;
  // Re-send what the monitor has not reported yet (an agent or the monitor may have lost it).
  const auto resend = [&] {
    long long done = 0;
    {
      std::lock_guard<std::mutex> lock(node.mutex());  // progress_of reads the listener's map
      done = node.progress_of("monitor");
    }
    if (++resends <= 5) {
      spdlog::warn("step {}: no progress from the monitor for 1 s (at {}): re-sending", waiting_step, done);
    }
    for (msg::LeaderState& m : recent) {
      if (static_cast<long long>(m.step()) > done) writer.write(m);
    }
  };
  for (long k = 0; k <= steps; ++k) {
    if (lockstep) {
      waiting_step = k;
      if (!node.wait_until([&] { return node.progress_of("monitor") >= k - kWindow; },
                           options.step_timeout_s, resend)) {
        if (node.stop_requested()) return kExitOk;
        spdlog::error("step {}: the monitor reported no progress for {:.0f} s", k, options.step_timeout_s);
        return kExitTimeout;
      }
    } else {
      loop.wait_for_tick(k);
      if (node.stop_requested()) break;
    }
    const double t = step_time(k, sc.dt_s);
    const LeaderState state = make_leader_state(t, trajectory->sample(t), heading);
    heading = state.heading_rad;
    msg::LeaderState m = to_msg(state, k);
    m.sample_time_s(steady_now_s());
    m.send_time_s(m.sample_time_s());
    if (!writer.write(m)) ++write_failures;
    if (lockstep) {
      recent.push_back(m);
      while (recent.size() > static_cast<std::size_t>(kWindow + kProgressSlack)) recent.pop_front();
    }
    if (!lockstep) loop.finished_tick(k);
  }
  spdlog::info("published {} leader states ({} write failures, {} deadline misses)", steps + 1,
               write_failures, loop.deadline_misses());
  if (!options.run_dir.empty()) {
    nlohmann::json j{{"name", "leader"}, {"ticks", loop.ticks()},
                     {"deadline_misses", lockstep ? 0 : loop.deadline_misses()},
                     {"write_failures", write_failures},
                     {"lockstep_resends", resends}};
    write_stats(options.run_dir + "/logs/leader.stats.json", j.dump());
  }
  waiting_step = steps + 1;
  node.finish(steps, lockstep ? std::function<void()>(resend) : std::function<void()>());
  return write_failures == 0 ? kExitOk : kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
  return formation::dds::node_main(argc, argv, "formation-leader: the virtual leader of a Formation run", "leader", false, run);
}
