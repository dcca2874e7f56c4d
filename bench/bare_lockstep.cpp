// formation-bare: the bare Fast DDS reference of lockstep (issue 9 item 6). The same processes
// (N plants, N agents on a ring, the leader, the monitor), topics, message types, QoS and
// per-step sample pattern as `formation run --mode lockstep`, with trivial maths (each output
// copies a number of its inputs), so that bench_run.py can report the project's lockstep speed
// as a ratio of what Fast DDS itself allows on this machine.
//
//   formation-bare --role leader|plant|agent|monitor [--id I] --robots N --domain D --steps S
//                  [--transport shm|udp] [--timeout SECONDS] [--launch-time STEADY_S] [--run-id ID]
//
// Per step k (k = 0 .. S): the leader publishes its states in batches of --batch steps (16, as
// formation run; 1 gives the per-step pattern of earlier sessions), a batch once its last step is
// at most 64 steps ahead of the monitor's progress; plant i publishes PlantState k and waits for
// Command k; agent i waits for LeaderState k and PlantState k, publishes AgentState k, waits for
// AgentState k of i-1 and i+1, publishes Command k (read by plant i) and, at the end of a batch,
// the batch's commands to the monitor; the monitor waits for the batches holding k and reports
// its progress every 32 steps. Start barrier: every process waits until its endpoints have
// matched and publishes "ready" on formation/status; the monitor sends start on formation/control
// once it holds all 2N+1 readies. The monitor prints one JSON line on stdout:
//   {"robots": N, "steps": S, "steps_per_s": ..., "matched_s": ..., "wall_s": ..., ...}
// Every wait is bounded (--timeout, default 60 s); on timeout the process names what it is
// missing and exits 3. Only dds/participant.hpp, dds/endpoint.hpp, dds/topics.hpp and the
// generated types are used: none of the project's process code.

#include <malloc.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "launcher/run.hpp"  // kServerFromRobots (a constant; nothing is linked)
#include "process/lockstep.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace msg = formation::msg;
using formation::dds::EndpointQos;
using formation::dds::Participant;
using formation::dds::Reader;
using formation::dds::Writer;

// The project's lockstep protocol constants (process/lockstep.hpp, header only: this
// reference shares the protocol's numbers, not the process code it is measuring).
constexpr long long kLeaderWindow = formation::process::lockstep::kLeaderWindow;
constexpr long long kProgressEvery = formation::process::lockstep::kProgressEvery;
constexpr std::size_t kResendHistory = formation::process::lockstep::kResendHistory;
constexpr double kDtS = 0.01;  // simulated step (only written into t_s)
// Match waits sleep on dds::MatchEvents this long at most (as process/node.cpp).
constexpr std::chrono::milliseconds kMatchWaitSlice{250};
constexpr double kResendAfterS = formation::process::lockstep::kResendAfterS;
constexpr long long kFinished =
    std::numeric_limits<long long>::max();  // working step after the last

// Status states and control kinds on the wire (as process/node.hpp numbers them).
constexpr std::uint32_t kStatusReady = 0;
constexpr std::uint32_t kStatusDone = 1;
constexpr std::uint32_t kStatusProgress = 3;
constexpr std::uint32_t kControlStart = 0;
constexpr std::uint32_t kControlStop = 1;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitTimeout = 3;

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int sig) { g_signal = sig; }

double steady_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Options {
  std::string role;
  int id = 0;
  int robots = 4;
  int domain = -1;
  long steps = 3000;
  std::string transport = "shm";
  double timeout_s = 60.0;
  double launch_time_s = -1.0;     // steady clock of the launch (the driver's), for matched_s
  std::string run_id;              // the run's partition: never matches another run on the domain
  std::string discovery = "auto";  // as formation run: simple | server | auto
  long long batch = formation::process::lockstep::kBatchSteps;  // steps per leader/record batch
  std::string delivery = "best-effort";  // lockstep data, as formation run --delivery
};

/// Participant ids as `formation run` gives them (0 ... 2 N + 2 on the bench domain, which
/// nothing else uses): the discovery server process (when there is one; it stands for the
/// launcher), the monitor, the leader, then plant i and agent i at 3 + 2 i and 4 + 2 i.
int participant_id(const Options& o) {
  if (o.role == "server") return 0;
  if (o.role == "monitor") return 1;
  if (o.role == "leader") return 2;
  return (o.role == "plant" ? 3 : 4) + 2 * o.id;
}

bool uses_server(const Options& o) {
  return o.discovery == "server" ||
         (o.discovery == "auto" && o.robots >= formation::cli::kServerFromRobots);
}

/// Ring in-neighbours of robot i (without i itself; one entry for N = 2, none for N = 1).
std::vector<int> ring_neighbours(int i, int n) {
  std::set<int> s{(i + n - 1) % n, (i + 1) % n};
  s.erase(i);
  return {s.begin(), s.end()};
}

formation::dds::ParticipantOptions participant_options(const Options& o, const std::string& name) {
  formation::dds::ParticipantOptions po;
  po.domain_id = o.domain;
  po.transport = formation::dds::parse_transport(o.transport);
  po.name = "bare-" + name;
  po.max_participants = 2 * o.robots + 4;
  po.run_id = o.run_id;
  // The same discovery as the project's run at this N (launcher/run.hpp kServerFromRobots).
  po.participant_id = participant_id(o);
  po.peer_first = 0;
  po.peer_count = 2 * o.robots + 3;
  po.server_id = uses_server(o) ? 0 : -1;
  if (!uses_server(o) && (o.role == "plant" || o.role == "agent")) {
    // As the launcher's --discovery-peers: the hubs (ids 0-2), and plant i <-> agent i, agent i
    // <-> its ring neighbours; the hubs announce themselves to every id of the block.
    po.discovery_peers = {0, 1, 2};
    if (o.role == "plant") {
      po.discovery_peers.push_back(4 + 2 * o.id);
    } else {
      po.discovery_peers.push_back(3 + 2 * o.id);
      for (int j : ring_neighbours(o.id, o.robots)) po.discovery_peers.push_back(4 + 2 * j);
    }
  }
  return po;
}

/// The discovery server alone, as in the launcher: a participant that serves until SIGTERM.
int serve_discovery(const Options& o) {
  formation::dds::Participant server(participant_options(o, "server"));
  while (g_signal == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return kExitOk;
}

/// The last step a sample or a batch holds.
template <class Msg>
long long last_step(const Msg& m) {
  return m.step();
}
long long last_step(const msg::LeaderBatch& b) {
  return b.step() + static_cast<long long>(b.states().size()) - 1;
}
long long last_step(const msg::RecordBatch& b) {
  return b.step() + static_cast<long long>(b.commands().size()) - 1;
}

/// Outputs of the last kResendHistory steps, re-published while the process waits: a reliable
/// sample lost for good (seen on Fast DDS 2.9.1 shared memory) would stall the run otherwise.
template <class PubSubType>
class History {
 public:
  using Msg = typename PubSubType::type;
  explicit History(Writer<PubSubType>& writer, std::size_t depth = kResendHistory)
      : writer_(writer), depth_(depth) {}
  bool publish(Msg& m) {
    const bool ok = writer_.write(m);
    recent_.push_back(m);
    if (recent_.size() > depth_) recent_.pop_front();
    return ok;
  }
  /// Re-sends the kept samples (batches) with a step > after.
  void resend(long long after = -1) {
    for (Msg& m : recent_) {
      if (last_step(m) > after) writer_.write(m);
    }
  }

 private:
  Writer<PubSubType>& writer_;
  std::size_t depth_;
  std::deque<Msg> recent_;
};

/// Samples of one lockstep input topic by step; re-sends of used steps are ignored.
template <class Msg>
struct StepBox {
  std::map<long long, Msg> by_step;
  long long used_through = -1;
  bool has(long long k) const { return by_step.count(k) != 0; }
  Msg take(long long k) {
    Msg m = by_step[k];
    by_step.erase(k);
    used_through = k;
    return m;
  }
};

/// What every bare process shares: the participant, the status and control endpoints, the
/// mailbox mutex and condition variable, the bounded waits and the start barrier.
class BareProcess {
 public:
  BareProcess(const Options& o, std::string name, std::uint32_t robot_id)
      : options_(o), name_(std::move(name)), robot_id_(robot_id) {
    participant_ = std::make_unique<Participant>(participant_options(o, name_));
    const int processes = 2 * o.robots + 8;
    status_writer_ = std::make_unique<Writer<msg::StatusPubSubType>>(
        *participant_, formation::dds::status_topic(), formation::dds::control_qos(processes));
    status_reader_ = std::make_unique<Reader<msg::StatusPubSubType>>(
        *participant_, formation::dds::status_topic(), formation::dds::control_qos(processes),
        [this](const msg::Status& s, const fdds::SampleInfo&) { on_status(s); });
    control_reader_ = std::make_unique<Reader<msg::ControlPubSubType>>(
        *participant_, formation::dds::control_topic(), formation::dds::control_qos(processes),
        [this](const msg::Control& c, const fdds::SampleInfo&) { on_control(c); });
  }
  virtual ~BareProcess() = default;
  BareProcess(const BareProcess&) = delete;
  BareProcess& operator=(const BareProcess&) = delete;

  /// The whole life of the process; returns its exit code.
  virtual int run() = 0;

 protected:
  Participant& participant() { return *participant_; }
  const Options& options() const { return options_; }
  /// The project's lockstep QoS at this N (the same heartbeat period as the processes).
  formation::dds::EndpointQos qos() const {
    formation::dds::EndpointQos q = formation::dds::lockstep_qos(
        1, formation::process::lockstep::heartbeat_period_s(options_.robots));
    q.reliable = options_.delivery == "reliable";
    return q;
  }
  /// ... for batches, as the processes' (process/node.hpp lockstep_batch_qos).
  formation::dds::EndpointQos batch_qos() const {
    formation::dds::EndpointQos q = qos();
    q.allocated_samples = 4;
    return q;
  }
  std::mutex& mutex() { return mutex_; }
  bool stopping() const { return stop_.load() || g_signal != 0; }

  /// Call after storing a sample of step k (mutex released): wakes the loop only for a step it
  /// may be waiting for, so samples published ahead cost no context switch.
  void notify_step(long long k) {
    if (k <= working_step_.load(std::memory_order_relaxed)) cv_.notify_all();
  }
  void set_working_step(long long k) { working_step_.store(k, std::memory_order_relaxed); }
  long long working_step() const { return working_step_.load(std::memory_order_relaxed); }

  /// Waits until ready() holds (evaluated under the mutex). After 1 s, and every second after,
  /// calls resend() (mutex released). False on timeout or stop.
  bool wait_until(const std::function<bool()>& ready, const std::function<void()>& resend = {}) {
    const double t0 = steady_now_s();
    double next_resend = t0 + kResendAfterS;
    std::unique_lock<std::mutex> lock(mutex_);
    while (!ready()) {
      if (stopping()) return false;
      const double now = steady_now_s();
      if (now - t0 > options_.timeout_s) return false;
      if (resend && now >= next_resend) {
        next_resend = now + kResendAfterS;
        ++resends_;
        lock.unlock();
        resend();
        lock.lock();
        continue;
      }
      cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
    return true;
  }

  /// Polls matched() (the listeners count matches outside the mutex), reports ready, waits for
  /// start. On timeout logs describe() and returns false.
  bool await_start(const std::function<bool()>& matched,
                   const std::function<std::string()>& describe) {
    const double t0 = steady_now_s();
    auto& events = formation::dds::MatchEvents::instance();  // as process/node.cpp
    for (std::uint64_t seen = events.count(); !matched();) {
      if (stopping()) return false;
      if (steady_now_s() - t0 > options_.timeout_s) {
        spdlog::error("timed out after {:.0f} s waiting for peers: {}", options_.timeout_s,
                      describe());
        return false;
      }
      seen = events.wait_change(seen, std::chrono::steady_clock::now() + kMatchWaitSlice);
    }
    report(kStatusReady, 0);
    if (!wait_until([this] { return started_; })) {
      if (!stopping())
        spdlog::error("timed out after {:.0f} s waiting for the start command", options_.timeout_s);
      return false;
    }
    return true;
  }

  /// After the last step: reports done and stays (its last samples must remain available, and
  /// re-sendable) until the monitor is done or a stop arrives. Bounded; exit code.
  int finish(long long last_step, const std::function<void()>& resend) {
    set_working_step(kFinished);
    report(kStatusDone, last_step);
    if (wait_until([this] { return monitor_progress_ == std::numeric_limits<long long>::max(); },
                   resend)) {
      return kExitOk;
    }
    if (stop_.load() || g_signal != 0) return kExitOk;
    spdlog::error("finished step {} but neither stop nor the monitor's done came within {:.0f} s",
                  last_step, options_.timeout_s);
    return kExitTimeout;
  }

  void report(std::uint32_t state, long long step) {
    msg::Status s;
    s.name(name_);
    s.robot_id(robot_id_);
    s.state(state);
    s.step(step);
    s.send_time_s(steady_now_s());
    status_writer_->write(s);
  }

  /// Times this process re-sent its recent outputs (inputs 1 s late).
  long resends() const { return resends_; }

  // Under the mutex.
  long long monitor_progress_ = -1;  // the monitor's reported step; max when done
  std::set<std::string> ready_;      // names that reported ready
  bool started_ = false;

 private:
  void on_status(const msg::Status& s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (s.state() == kStatusReady) {
        ready_.insert(s.name());
      } else if (s.name() == "monitor" && s.state() == kStatusProgress) {
        monitor_progress_ = std::max(monitor_progress_, static_cast<long long>(s.step()));
      } else if (s.name() == "monitor" && s.state() == kStatusDone) {
        monitor_progress_ = std::numeric_limits<long long>::max();
      }
    }
    cv_.notify_all();
  }
  void on_control(const msg::Control& c) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (c.kind() == kControlStart) {
        started_ = true;
      } else if (c.kind() == kControlStop) {
        stop_ = true;
      }
    }
    cv_.notify_all();
  }

  Options options_;
  std::string name_;
  std::uint32_t robot_id_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<Writer<msg::StatusPubSubType>> status_writer_;
  std::unique_ptr<Reader<msg::StatusPubSubType>> status_reader_;
  std::unique_ptr<Reader<msg::ControlPubSubType>> control_reader_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::atomic<long long> working_step_{0};
  std::atomic<bool> stop_{false};
  long resends_ = 0;
};

std::string count_text(const std::string& what, int have, int want) {
  return have < want ? " " + what + " " + std::to_string(have) + "/" + std::to_string(want) + ";"
                     : "";
}

class BareLeader : public BareProcess {
 public:
  explicit BareLeader(const Options& o) : BareProcess(o, "leader", formation::dds::kLeaderId) {}

  int run() override {
    Writer<msg::LeaderBatchPubSubType> writer(participant(), formation::dds::leader_batch_topic(),
                                              batch_qos());
    const long long batch = options().batch;
    History<msg::LeaderBatchPubSubType> history(
        writer, static_cast<std::size_t>((kLeaderWindow + kProgressEvery) / batch + 1));
    const int readers = options().robots + 1;  // every agent and the monitor
    if (!await_start([&] { return writer.matched() >= readers; },
                     [&] {
                       return "missing" +
                              count_text(writer.topic() + " readers", writer.matched(), readers);
                     })) {
      return stopping() ? kExitOk : kExitTimeout;
    }
    const auto resend = [&] {
      long long done = 0;
      {
        std::lock_guard<std::mutex> lock(mutex());
        done = monitor_progress_;
      }
      spdlog::warn("no progress from the monitor for 1 s (at {}): re-sending", done);
      history.resend(done);
    };
    const long steps = options().steps;
    msg::LeaderBatch b;
    b.robot_id(formation::dds::kLeaderId);
    for (long first = 0; first <= steps; first += batch) {
      // A batch goes out once its last step is within the window of the monitor's progress.
      const long long last = std::min<long long>(first + batch - 1, steps);
      if (!wait_until([&] { return monitor_progress_ >= last - kLeaderWindow; }, resend)) {
        if (stopping()) return kExitOk;
        std::lock_guard<std::mutex> lock(mutex());
        spdlog::error(
            "step {}: waiting for the monitor's progress to reach {} (it is at {}) for {:.0f} s",
            last, last - kLeaderWindow, monitor_progress_, options().timeout_s);
        return kExitTimeout;
      }
      b.step(first);
      b.states().clear();
      for (long long k = first; k <= last; ++k) {
        msg::LeaderState m;
        m.robot_id(formation::dds::kLeaderId);
        m.step(k);
        m.t_s(static_cast<double>(k) * kDtS);
        m.sample_time_s(steady_now_s());
        m.send_time_s(m.sample_time_s());
        m.x_m(static_cast<double>(k));
        b.states().push_back(m);
      }
      if (!history.publish(b)) return kExitFailure;
    }
    return finish(steps, resend);
  }
};

class BarePlant : public BareProcess {
 public:
  explicit BarePlant(const Options& o)
      : BareProcess(o, "plant" + std::to_string(o.id), static_cast<std::uint32_t>(o.id)) {}

  int run() override {
    const int id = options().id;
    const auto qos = this->qos();
    StepBox<msg::Command> commands;
    Writer<msg::PlantStatePubSubType> writer(participant(), formation::dds::plant_state_topic(id),
                                             qos);
    Reader<msg::CommandPubSubType> reader(participant(), formation::dds::command_topic(id), qos,
                                          [&](const msg::Command& c, const fdds::SampleInfo&) {
                                            {
                                              std::lock_guard<std::mutex> lock(mutex());
                                              if (c.step() <= commands.used_through) return;
                                              commands.by_step[c.step()] = c;
                                            }
                                            notify_step(c.step());
                                          });
    History<msg::PlantStatePubSubType> history(writer);
    // Read by agent i only: the monitor takes the plant outputs from agent i's record batches.
    if (!await_start([&] { return writer.matched() >= 1 && reader.matched() >= 1; },
                     [&] {
                       return "missing" +
                              count_text(writer.topic() + " readers", writer.matched(), 1) +
                              count_text(reader.topic() + " writers", reader.matched(), 1);
                     })) {
      return stopping() ? kExitOk : kExitTimeout;
    }
    const auto resend = [&] {
      if (working_step() != kFinished) {
        spdlog::warn("step {}: no {} for 1 s: re-sending the last states", working_step(),
                     reader.topic());
      }
      history.resend();
    };
    const long steps = options().steps;
    double x = static_cast<double>(id);
    msg::PlantState m;
    m.robot_id(static_cast<std::uint32_t>(id));
    m.state(std::vector<double>(5, 0.0));  // a dynamic WMR's state, as in configs/default.yaml
    for (long k = 0; k <= steps; ++k) {
      set_working_step(k);
      m.step(k);
      m.t_s(static_cast<double>(k) * kDtS);
      m.x_m(x);
      m.sample_time_s(steady_now_s());
      m.send_time_s(m.sample_time_s());
      if (!history.publish(m)) return kExitFailure;
      if (k == steps) break;
      if (!wait_until([&] { return commands.has(k); }, resend)) {
        if (stopping()) return kExitOk;
        spdlog::error("step {}: no {} within {:.0f} s", k, reader.topic(), options().timeout_s);
        return kExitTimeout;
      }
      std::lock_guard<std::mutex> lock(mutex());
      x = commands.take(k).ux();  // the "integration": copy a number
    }
    return finish(steps, resend);
  }
};

class BareAgent : public BareProcess {
 public:
  explicit BareAgent(const Options& o)
      : BareProcess(o, "agent" + std::to_string(o.id), static_cast<std::uint32_t>(o.id)) {}

  int run() override {
    namespace topics = formation::dds;
    const int id = options().id;
    const auto qos = this->qos();
    const std::vector<int> neighbours = ring_neighbours(id, options().robots);
    StepBox<msg::LeaderState> leader_box;
    StepBox<msg::PlantState> plant_box;
    std::vector<StepBox<msg::AgentState>> neighbour_box(neighbours.size());

    Reader<msg::LeaderBatchPubSubType> leader_reader(
        participant(), topics::leader_batch_topic(), batch_qos(),
        [&](const msg::LeaderBatch& b, const fdds::SampleInfo&) {
          {
            std::lock_guard<std::mutex> lock(mutex());
            for (const auto& m : b.states()) {
              if (m.step() > leader_box.used_through) leader_box.by_step[m.step()] = m;
            }
          }
          notify_step(b.step());
        });
    Reader<msg::PlantStatePubSubType> plant_reader(
        participant(), topics::plant_state_topic(id), qos,
        [&](const msg::PlantState& m, const fdds::SampleInfo&) { store(plant_box, m); });
    std::vector<std::unique_ptr<Reader<msg::AgentStatePubSubType>>> neighbour_readers;
    for (std::size_t j = 0; j < neighbours.size(); ++j) {
      neighbour_readers.push_back(std::make_unique<Reader<msg::AgentStatePubSubType>>(
          participant(), topics::agent_state_topic(neighbours[j]), qos,
          [&, j](const msg::AgentState& m, const fdds::SampleInfo&) {
            store(neighbour_box[j], m);
          }));
    }
    Writer<msg::AgentStatePubSubType> state_writer(participant(), topics::agent_state_topic(id),
                                                   qos);
    Writer<msg::CommandPubSubType> command_writer(participant(), topics::command_topic(id), qos);
    Writer<msg::RecordBatchPubSubType> record_writer(participant(), topics::record_topic(id),
                                                     batch_qos());
    History<msg::AgentStatePubSubType> states(state_writer);
    History<msg::CommandPubSubType> commands(command_writer);
    const long long batch = options().batch;
    History<msg::RecordBatchPubSubType> records(
        record_writer, static_cast<std::size_t>((kLeaderWindow + kProgressEvery) / batch + 1));

    // Ring: the out-neighbours are the in-neighbours; command is read by the plant, the record
    // batches by the monitor.
    const int state_readers = static_cast<int>(neighbours.size());
    const auto matched = [&] {
      if (leader_reader.matched() < 1 || plant_reader.matched() < 1) return false;
      for (const auto& r : neighbour_readers) {
        if (r->matched() < 1) return false;
      }
      return state_writer.matched() >= state_readers && command_writer.matched() >= 1 &&
             record_writer.matched() >= 1;
    };
    const auto missing = [&] {
      std::string s = "missing" +
                      count_text(leader_reader.topic() + " writers", leader_reader.matched(), 1) +
                      count_text(plant_reader.topic() + " writers", plant_reader.matched(), 1);
      for (const auto& r : neighbour_readers)
        s += count_text(r->topic() + " writers", r->matched(), 1);
      return s +
             count_text(state_writer.topic() + " readers", state_writer.matched(), state_readers) +
             count_text(command_writer.topic() + " readers", command_writer.matched(), 1) +
             count_text(record_writer.topic() + " readers", record_writer.matched(), 1);
    };
    if (!await_start(matched, missing)) return stopping() ? kExitOk : kExitTimeout;

    const auto resend = [&] {
      const long long k = working_step();
      std::string late;
      if (k != kFinished) {
        std::lock_guard<std::mutex> lock(mutex());
        if (!leader_box.has(k)) late += " " + leader_reader.topic();
        if (!plant_box.has(k)) late += " " + plant_reader.topic();
        for (std::size_t j = 0; j < neighbours.size(); ++j) {
          if (!neighbour_box[j].has(k)) late += " " + neighbour_readers[j]->topic();
        }
      }
      spdlog::warn(
          "step {}: inputs late by 1 s (waiting for{}): re-sending the last states and commands", k,
          late);
      states.resend();
      commands.resend();
      records.resend();
    };
    const long steps = options().steps;
    msg::AgentState sm;
    sm.robot_id(static_cast<std::uint32_t>(id));
    msg::Command cm;
    cm.robot_id(static_cast<std::uint32_t>(id));
    cm.input(std::vector<double>(2, 0.0));  // a dynamic WMR's input size
    msg::RecordBatch rb;
    rb.robot_id(static_cast<std::uint32_t>(id));
    for (long k = 0; k <= steps; ++k) {
      set_working_step(k);
      if (!wait_until([&] { return leader_box.has(k) && plant_box.has(k); }, resend)) {
        if (stopping()) return kExitOk;
        std::lock_guard<std::mutex> lock(mutex());
        spdlog::error("step {}: missing after {:.0f} s:{}{}", k, options().timeout_s,
                      leader_box.has(k) ? "" : " " + leader_reader.topic(),
                      plant_box.has(k) ? "" : " " + plant_reader.topic());
        return kExitTimeout;
      }
      msg::LeaderState lm;
      msg::PlantState pm;
      {
        std::lock_guard<std::mutex> lock(mutex());
        lm = leader_box.take(k);
        pm = plant_box.take(k);
      }
      sm.step(k);
      sm.t_s(lm.t_s());
      sm.sample_time_s(pm.sample_time_s());
      sm.px_m(pm.x_m());
      sm.send_time_s(steady_now_s());
      if (!states.publish(sm)) return kExitFailure;

      if (!wait_until(
              [&] {
                return std::all_of(neighbour_box.begin(), neighbour_box.end(),
                                   [k](const auto& b) { return b.has(k); });
              },
              resend)) {
        if (stopping()) return kExitOk;
        std::lock_guard<std::mutex> lock(mutex());
        std::string s;
        for (std::size_t j = 0; j < neighbours.size(); ++j) {
          if (!neighbour_box[j].has(k)) s += " " + neighbour_readers[j]->topic();
        }
        spdlog::error("step {}: missing after {:.0f} s:{}", k, options().timeout_s, s);
        return kExitTimeout;
      }
      double sum = 0.0;
      {
        std::lock_guard<std::mutex> lock(mutex());
        for (auto& b : neighbour_box) sum += b.take(k).px_m();
      }
      cm.step(k);
      cm.t_s(lm.t_s());
      cm.sample_time_s(pm.sample_time_s());
      cm.ux(lm.x_m());  // the "control law": copy a number
      cm.uy(sum);
      cm.x_m(pm.x_m());
      cm.send_time_s(steady_now_s());
      if (!commands.publish(cm)) return kExitFailure;
      if (k % batch == 0) {
        rb.step(k);
        rb.commands().clear();
      }
      rb.commands().push_back(cm);
      if ((k + 1) % batch == 0 || k == steps) {  // --batch may differ from kBatchSteps
        if (!records.publish(rb)) return kExitFailure;
      }
    }
    return finish(steps, resend);
  }

 private:
  template <class Msg>
  void store(StepBox<Msg>& box, const Msg& m) {
    {
      std::lock_guard<std::mutex> lock(mutex());
      if (m.step() <= box.used_through) return;  // a re-send of a used step
      box.by_step[m.step()] = m;
    }
    notify_step(m.step());
  }
};

class BareMonitor : public BareProcess {
 public:
  explicit BareMonitor(const Options& o) : BareProcess(o, "monitor", formation::dds::kLeaderId) {}

  int run() override {
    namespace topics = formation::dds;
    const double t_process = steady_now_s();
    const int n = options().robots;
    StepBox<msg::LeaderState> leader_box;
    std::vector<StepBox<msg::Command>> command_box(static_cast<std::size_t>(n));
    long long used_through = -1;
    Reader<msg::LeaderBatchPubSubType> leader_reader(
        participant(), topics::leader_batch_topic(), batch_qos(),
        [&](const msg::LeaderBatch& b, const fdds::SampleInfo&) {
          {
            std::lock_guard<std::mutex> lock(mutex());
            for (const auto& m : b.states()) {
              if (m.step() > used_through) leader_box.by_step[m.step()] = m;
            }
          }
          notify_step(b.step());
        });
    std::vector<std::unique_ptr<Reader<msg::RecordBatchPubSubType>>> command_readers;
    for (int i = 0; i < n; ++i) {
      command_readers.push_back(std::make_unique<Reader<msg::RecordBatchPubSubType>>(
          participant(), topics::record_topic(i), batch_qos(),
          [&, i](const msg::RecordBatch& b, const fdds::SampleInfo&) {
            {
              std::lock_guard<std::mutex> lock(mutex());
              for (const auto& m : b.commands()) {
                if (m.step() > used_through)
                  command_box[static_cast<std::size_t>(i)].by_step[m.step()] = m;
              }
            }
            notify_step(b.step());
          }));
    }
    Writer<msg::ControlPubSubType> control(participant(), topics::control_topic(),
                                           formation::dds::control_qos(2 * n + 8));

    // The barrier: own endpoints matched, then the readies of the 2N+1 others, then start.
    const double t_wait = steady_now_s();
    auto& events = formation::dds::MatchEvents::instance();
    std::uint64_t seen = events.count();
    while (!(leader_reader.matched() >= 1 &&
             std::all_of(command_readers.begin(), command_readers.end(),
                         [](const auto& r) { return r->matched() >= 1; }))) {
      if (stopping()) return kExitOk;
      if (steady_now_s() - t_wait > options().timeout_s) {
        std::string s = count_text(leader_reader.topic() + " writers", leader_reader.matched(), 1);
        for (const auto& r : command_readers)
          s += count_text(r->topic() + " writers", r->matched(), 1);
        spdlog::error("timed out after {:.0f} s waiting for peers: missing{}", options().timeout_s,
                      s);
        return kExitTimeout;
      }
      seen = events.wait_change(seen, std::chrono::steady_clock::now() + kMatchWaitSlice);
    }
    const std::size_t others = static_cast<std::size_t>(2 * n + 1);
    if (!wait_until([&] { return ready_.size() >= others; })) {
      if (stopping()) return kExitOk;
      std::lock_guard<std::mutex> lock(mutex());
      spdlog::error("timed out after {:.0f} s waiting for ready from:{}", options().timeout_s,
                    not_ready(n));
      return kExitTimeout;
    }
    const double matched_at = steady_now_s();
    const double matched_s =
        matched_at - (options().launch_time_s >= 0 ? options().launch_time_s : t_process);
    msg::Control start;
    start.robot_id(topics::kLeaderId);
    start.kind(kControlStart);
    start.send_time_s(steady_now_s());
    if (!control.write(start)) return kExitFailure;
    const double wall0 = steady_now_s();

    long long last_report = -1;
    const auto resend = [&] {
      // The start (a late joiner has been seen to miss a transient-local sample) and the last
      // progress report (the leader may have lost it).
      const long long k = working_step();
      std::string late;
      if (k != kFinished) {
        std::lock_guard<std::mutex> lock(mutex());
        if (!leader_box.has(k)) late += " " + leader_reader.topic();
        for (int i = 0; i < n; ++i) {
          if (!command_box[static_cast<std::size_t>(i)].has(k))
            late += " " + command_readers[static_cast<std::size_t>(i)]->topic();
        }
      }
      spdlog::warn("step {}: inputs late by 1 s (waiting for{}): re-sending start and progress {}",
                   k, late, last_report);
      control.write(start);
      if (last_report >= 0) report(kStatusProgress, last_report);
    };
    const long steps = options().steps;
    double checksum = 0.0;
    for (long k = 0; k <= steps; ++k) {
      set_working_step(k);
      const auto have_all = [&] {
        return leader_box.has(k) && std::all_of(command_box.begin(), command_box.end(),
                                                [k](const auto& b) { return b.has(k); });
      };
      if (!wait_until(have_all, resend)) {
        if (stopping()) return kExitOk;
        std::lock_guard<std::mutex> lock(mutex());
        std::string s = leader_box.has(k) ? "" : " " + leader_reader.topic();
        for (int i = 0; i < n; ++i) {
          if (!command_box[static_cast<std::size_t>(i)].has(k))
            s += " " + command_readers[static_cast<std::size_t>(i)]->topic();
        }
        spdlog::error("step {}: missing after {:.0f} s:{}", k, options().timeout_s, s);
        return kExitTimeout;
      }
      {
        std::lock_guard<std::mutex> lock(mutex());
        checksum += leader_box.take(k).x_m();
        for (auto& b : command_box) checksum += b.take(k).ux();
        used_through = k;
      }
      if (k % kProgressEvery == 0 || k == steps) {
        report(kStatusProgress, k);
        last_report = k;
      }
    }
    const double wall = steady_now_s() - wall0;
    std::printf(
        "{\"robots\": %d, \"steps\": %ld, \"steps_per_s\": %.6g, \"matched_s\": %.6g, \"wall_s\": "
        "%.6g, "
        "\"transport\": \"%s\", \"monitor_resends\": %ld}\n",
        n, steps, static_cast<double>(steps) / std::max(wall, 1e-9), matched_s, wall,
        options().transport.c_str(), resends());
    std::fflush(stdout);
    spdlog::info("done: {} steps in {:.3f} s ({:.0f} steps/s), checksum {:.6g}", steps, wall,
                 static_cast<double>(steps) / std::max(wall, 1e-9), checksum);

    // Done and stop, both kept until acknowledged, so every other process ends now.
    report(kStatusDone, steps);
    msg::Control stop = start;
    stop.kind(kControlStop);
    stop.send_time_s(steady_now_s());
    control.write(stop);
    const auto ack_s = static_cast<std::int32_t>(std::min(options().timeout_s, 10.0));
    if (control.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(ack_s, 0)) !=
        ReturnCode_t::RETCODE_OK) {
      spdlog::warn("stop not acknowledged by every process within {} s", ack_s);
    }
    return kExitOk;
  }

 private:
  std::string not_ready(int n) const {
    std::string s;
    std::vector<std::string> names{"leader"};
    for (int i = 0; i < n; ++i) {
      names.push_back("plant" + std::to_string(i));
      names.push_back("agent" + std::to_string(i));
    }
    for (const auto& name : names) {
      if (ready_.count(name) == 0) s += " " + name;
    }
    return s;
  }
};

void setup_process(const std::string& name) {
  // As the project's processes do (process/node.cpp): keep the heap instead of trimming it with
  // brk() every step (each trim is a TLB shootdown on every core), so that the ratio measures
  // the project's own overhead, not the allocator's.
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TOP_PAD, 16 * 1024 * 1024);
  mallopt(M_MMAP_THRESHOLD, 64 * 1024 * 1024);
  auto logger = spdlog::stderr_logger_mt(name);
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "formation-bare: bare Fast DDS lockstep reference (same processes, topics, types and QoS as "
      "formation run, trivial maths)"};
  Options o;
  app.add_option("--role", o.role, "Process role")
      ->required()
      ->check(CLI::IsMember({"leader", "plant", "agent", "monitor", "server"}));
  app.add_option("--id", o.id, "Robot index (plant, agent)")->check(CLI::NonNegativeNumber);
  app.add_option("--robots", o.robots, "Robots N")->required()->check(CLI::Range(1, 1000));
  app.add_option("--domain", o.domain, "DDS domain id (100-140, the bench range)")
      ->required()
      ->check(CLI::Range(100, 140));
  app.add_option("--steps", o.steps, "Steps S (k = 0 .. S)")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--transport", o.transport, "shm (default) | udp (loopback only)")
      ->check(CLI::IsMember({"shm", "udp"}));
  app.add_option("--timeout", o.timeout_s, "Seconds any wait may last (default 60)")
      ->check(CLI::PositiveNumber);
  app.add_option("--launch-time", o.launch_time_s,
                 "Steady-clock time of the launch (s), for matched_s");
  app.add_option("--run-id", o.run_id, "Run identity (DDS partition; default bare-<domain>)");
  app.add_option("--batch", o.batch,
                 "Steps per leader and record batch (default " +
                     std::to_string(formation::process::lockstep::kBatchSteps) +
                     ", as formation run; 1: a sample per step)")
      ->check(CLI::Range(1LL, formation::process::lockstep::kBatchSteps));
  app.add_option("--delivery", o.delivery,
                 "Lockstep data: best-effort (default, as formation run) | reliable")
      ->check(CLI::IsMember({"best-effort", "reliable"}));
  app.add_option("--discovery", o.discovery,
                 "simple | server (through the --role server process) | auto (server from " +
                     std::to_string(formation::cli::kServerFromRobots) +
                     " robots, as formation run)")
      ->check(CLI::IsMember({"auto", "simple", "server"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;  // --help: 0; bad input: 2
  }
  if (o.run_id.empty()) o.run_id = "bare-" + std::to_string(o.domain);
  if ((o.role == "plant" || o.role == "agent") && o.id >= o.robots) {
    std::fprintf(stderr, "formation-bare: --id %d is out of range for --robots %d\n", o.id,
                 o.robots);
    return kExitBadInput;
  }
  const std::string name =
      o.role == "plant" || o.role == "agent" ? o.role + std::to_string(o.id) : o.role;
  setup_process(name);
  try {
    if (o.role == "server") return serve_discovery(o);
    std::unique_ptr<BareProcess> process;
    if (o.role == "leader") {
      process = std::make_unique<BareLeader>(o);
    } else if (o.role == "plant") {
      process = std::make_unique<BarePlant>(o);
    } else if (o.role == "agent") {
      process = std::make_unique<BareAgent>(o);
    } else {
      process = std::make_unique<BareMonitor>(o);
    }
    return process->run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitFailure;
  }
}
