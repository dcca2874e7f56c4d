#pragma once
/// What every Formation process shares (STYLE 7-8), above dds/ and scenario/: the common
/// command line, the scenario, the participant with the run's identity, the start/stop
/// protocol (status reports to the launcher, its start and stop commands), waiting on
/// inputs, and the counters reported during the run. The process-specific loop lives in each
/// executable, one class per process and time mode.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "formationPubSubTypes.h"
#include "process/counters.hpp"
#include "scenario/scenario.hpp"

namespace formation::process {

enum class TimeMode { kLockstep, kRealtime };
TimeMode parse_time_mode(const std::string& name);  // lockstep | realtime

/// Status states on formation/status.
enum class StatusState : std::uint32_t { kReady = 0, kDone = 1, kFailed = 2, kProgress = 3 };
/// Control kinds on formation/control.
enum class ControlKind : std::uint32_t {
  kStart = 0,
  kStop = 1,
  kFault = 2,
  kResendRequest = 3,
  kProcess = 4,  // for the launcher: "kill NAME" | "restart NAME" (realtime)
};

/// A live fault command or process action as received on formation/control.
struct FaultMessage {
  ControlKind kind = ControlKind::kFault;
  std::string text;    // the fault specification (scenario/fault.hpp) or "kill agent3"
  std::string source;  // who sent it: "formation fault", "view", ...
};

/// A lockstep resend request: the sample of `step` on `topic` (docs/lockstep-protocol.md).
struct ResendRequest {
  std::string topic;
  long long step = 0;
};

/// Exit codes of the processes: 0 done, 1 runtime failure, 2 bad input, 3 timed out waiting.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitTimeout = 3;

struct NodeOptions {
  std::string scenario;
  int id = 0;
  int domain = -1;
  std::string run_id;  // the run's identity (partition, user data); the launcher makes one
  std::string mode = "lockstep";
  std::string transport = "shm";
  /// Lockstep data: "best-effort" (a lost sample is asked for again, process/resend.hpp) or
  /// "reliable" (Fast DDS repairs it, with heartbeats and acknowledgements).
  std::string delivery = "best-effort";
  std::string interface;         // lan only
  std::string discovery_server;  // lan only: ip:port
  int participant_id = -1;       // the launcher's choice (dds/ids.hpp); -1: Fast DDS picks
  std::string peers;             // FIRST:COUNT, the run's participant ids
  std::string discovery_peers;   // "0-2,7": the ids to announce to; empty: the whole block
  int server_id = -1;            // the run's discovery server (a participant id); -1: none
  /// A run on several hosts: this host's CLOCK_REALTIME minus the launcher host's (measured by
  /// `formation join`); NaN: one host, the run clock is CLOCK_MONOTONIC.
  double clock_offset_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> overrides;
  std::string run_dir;       // monitor: where to write; others: where to write their stats
  int max_participants = 0;  // 0: 2 N + 4
  double match_timeout_s = 60.0;
  double step_timeout_s = 30.0;
  /// Agent, realtime (its --restore-state): start from the last controller state this robot's
  /// agent logged in the run directory (a restart with faults[].restore_state).
  bool restore_state = false;
  /// Test only: "TOPIC:STEP", the sample (batch: starting at STEP) this process would write on
  /// TOPIC is lost on the wire once (Node::data_writer); the protocol must recover it.
  std::vector<std::string> test_drops;
};

/// A parsed --test-drop: the topic and step of one sample to lose once. Throws
/// std::invalid_argument unless text is TOPIC:STEP with a step >= 0.
struct TestDrop {
  std::string topic;
  long long step = 0;
  static TestDrop parse(const std::string& text);
};

/// Adds --scenario, --id, --domain, --run-id, --mode, --transport, ... to app.
void add_node_options(CLI::App& app, NodeOptions& options, bool with_id);

/// SIGINT/SIGTERM set the process-wide stop flag.
void install_signal_handlers();
bool signal_received();

/// The run's clock (s), which every time stamp, start instant and deadline of a run is on.
/// One host: CLOCK_MONOTONIC (comparable between its processes, immune to clock steps). A run
/// on several hosts (scenario hosts): CLOCK_REALTIME less this host's offset to the launcher
/// host's CLOCK_REALTIME, as `formation join` measured it, so stamps compare across hosts.
double run_clock_s();
/// Puts this process's run clock on CLOCK_REALTIME - offset_s (a run on several hosts).
void use_realtime_run_clock(double offset_s);
/// "CLOCK_MONOTONIC" or "CLOCK_REALTIME".
const char* run_clock_name();
/// Sleeps until the run clock reads due_s (absolute; a signal ends the sleep).
void sleep_until_run_clock(double due_s);

/// A run's participant ids, as offsets in its block (dds/ids.hpp): the launcher (and discovery
/// server) 0, the monitor 1, the leader 2, plant i 3 + 2 i, agent i 4 + 2 i; restarted
/// processes and guests past them.
int layout_offset(const std::string& process);
/// A run on several hosts (scenario hosts): the address of every id of the block [first,
/// first + count), each that of the host running it (ids past the processes, restarts: the
/// launcher's host). Empty without hosts.
std::map<int, std::string> layout_addresses(const scenario::Scenario& sc, int first, int count);

/// Which status reports a process listens to (only the leader and the monitor need any: the
/// status topic would otherwise cost every process a sample per report of every other).
enum class StatusReader { kNone, kAll };

class Node {
 public:
  /// Throws scenario::ScenarioError for a bad scenario, std::exception for DDS failures.
  Node(const NodeOptions& options, std::string name, std::uint32_t robot_id,
       StatusReader status = StatusReader::kNone);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const std::string& name() const { return name_; }
  const scenario::Scenario& scenario() const { return scenario_; }
  const NodeOptions& options() const { return options_; }
  TimeMode mode() const { return mode_; }
  bool lockstep() const { return mode_ == TimeMode::kLockstep; }
  /// Lockstep data QoS for this run: best effort or reliable (--delivery; the heartbeat period
  /// of reliable writers from lockstep::heartbeat_period_s).
  dds::EndpointQos lockstep_qos() const;
  /// The requests of process/resend.hpp: reliable whatever --delivery says (they are few).
  dds::EndpointQos request_qos() const;
  /// The lockstep QoS for batches (process/lockstep.hpp kBatchSteps): few in flight at once.
  dds::EndpointQos lockstep_batch_qos() const;
  /// A data writer on topic (lockstep or realtime QoS, as given), losing on the wire the
  /// samples --test-drop names for it (lockstep only; each once: a re-send of it goes out).
  template <class PubSubType>
  std::unique_ptr<dds::Writer<PubSubType>> data_writer(const std::string& topic,
                                                       const dds::EndpointQos& qos) {
    auto writer = std::make_unique<dds::Writer<PubSubType>>(participant(), topic, qos);
    std::vector<long long> steps;
    for (const TestDrop& d : test_drops_) {
      if (d.topic == topic) steps.push_back(d.step);
    }
    if (!steps.empty()) {
      writer->set_loss([topic, steps](const typename PubSubType::type& m) mutable {
        auto it = std::find(steps.begin(), steps.end(), static_cast<long long>(m.step()));
        if (it == steps.end()) return false;
        steps.erase(it);
        spdlog::warn("--test-drop: {} sample of step {} lost on the wire", topic, m.step());
        return true;
      });
    }
    return writer;
  }
  dds::Participant& participant() { return *participant_; }

  /// Publishes this process's status.
  void report(StatusState state, long long step, const std::string& text = "");
  /// Publishes the counters (a progress report) if a second has passed since the last one;
  /// an agent adds its links' live rows (links(): [[from, sent, delivered, age_s], ...], the
  /// counts since its start, age_s the age of information of the newest state it holds).
  void report_counters_every_second(long long step, const Counters& counters,
                                    const std::function<nlohmann::json()>& links = {});

  /// Blocks until pred() holds (checked under the node mutex whenever a sample arrives, and
  /// every 20 ms), a stop is requested, or timeout_s passes. Returns pred().
  bool wait_until(const std::function<bool()>& pred, double timeout_s);
  /// The same; while pred() is false, calls resend() (without the mutex held) every
  /// request_delay_s(resend_every_s) (see lockstep::kRequestAfterS).
  bool wait_until(const std::function<bool()>& pred, double timeout_s,
                  const std::function<void()>& resend, double resend_every_s);
  /// The delay before the first and between later resend() calls of a wait: at least
  /// min_s, else lockstep::kRequestAfterWaits times the mean of this process's past waits
  /// (exponential average), at most lockstep::kRequestAfterMaxS.
  double request_delay_s(double min_s) const;
  std::mutex& mutex() { return mutex_; }
  /// Call after storing a sample (with the mutex released).
  void notify() { cv_.notify_all(); }
  /// Lockstep: wakes the loop only for a sample it may be waiting for (step <= the step it
  /// works on). Samples published ahead (the leader's window) cost no context switch.
  void notify_step(long long step) {
    if (step <= working_step_.load(std::memory_order_relaxed)) cv_.notify_all();
  }
  void set_working_step(long long step) { working_step_.store(step, std::memory_order_relaxed); }

  /// Waits until matched() holds, then reports ready and waits for the start command. False
  /// on timeout or stop (with a log line naming what is missing, from describe_missing()).
  bool await_start(const std::function<bool()>& matched,
                   const std::function<std::string()>& describe_missing);
  /// Steady-clock time at which the run starts (realtime: the launcher's start time).
  double start_time_s() const { return start_time_s_; }

  bool stop_requested() const;
  /// Fault commands (kFault) received since the last call, and with with_actions the process
  /// actions (kProcess) too (the monitor logs both).
  std::vector<FaultMessage> take_fault_commands(bool with_actions = false);

  /// End of a process's work: reports done with its final counters, then waits (bounded by
  /// the match timeout) for the launcher's stop, so that its last samples stay available to
  /// late readers. Lockstep: resend (if given) re-publishes the last outputs meanwhile.
  void finish(long long step, const Counters& counters, const std::function<void()>& on_wait = {},
              double every_s = 1.0);

  /// The last step another process reported (-1: none; done: the largest long long). Call
  /// with mutex() held. Needs StatusReader::kAll.
  long long progress_of(const std::string& name) const;
  /// The counters every other process reported last (the monitor sums them), and whether
  /// that report was its final one. Call with mutex() held.
  struct Report {
    Counters counters;
    bool done = false;
    double received_s = 0.0;
    nlohmann::json links;  // an agent's live link rows (report_counters_every_second)
  };
  const std::map<std::string, Report>& reports() const { return reports_; }

 private:
  NodeOptions options_;
  std::string name_;
  std::uint32_t robot_id_;
  scenario::Scenario scenario_;
  TimeMode mode_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::StatusPubSubType>> status_writer_;
  std::unique_ptr<dds::Reader<msg::ControlPubSubType>> control_reader_;
  std::unique_ptr<dds::Reader<msg::StatusPubSubType>> status_reader_;
  std::vector<TestDrop> test_drops_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::atomic<long long> working_step_{0};
  bool started_ = false;
  std::atomic<bool> stop_{false};
  double start_time_s_ = 0.0;
  double last_counters_s_ = 0.0;
  double mean_wait_s_ = 0.0;  // of the waits with a resend callback that ended in pred()
  std::vector<FaultMessage> faults_;
  std::map<std::string, long long> progress_;
  std::map<std::string, Report> reports_;
};

/// main() of every process: parses the common options (and those `extra` adds), installs the
/// signal handlers and logging (name: name_prefix, plus the robot id when with_id), runs `run`
/// and maps a scenario error to exit 2 and any other exception to exit 1.
int node_main(int argc, char** argv, const std::string& description, const std::string& name_prefix,
              bool with_id, const std::function<int(const NodeOptions&)>& run,
              const std::function<void(CLI::App&)>& extra = {});

/// spdlog to stderr (the launcher redirects it to RUN_DIR/logs/<name>.log).
void setup_logging(const std::string& name);

/// Writes a process's stats file (RUN_DIR/logs/<name>.stats.json) atomically.
void write_stats(const std::string& run_dir, const std::string& name, const nlohmann::json& stats);

}  // namespace formation::process
