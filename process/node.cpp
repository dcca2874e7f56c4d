#include "process/node.hpp"

#include <malloc.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "dds/topics.hpp"
#include "process/lockstep.hpp"

namespace formation::process {

namespace {
volatile std::sig_atomic_t g_signal = 0;
void on_signal(int sig) { g_signal = sig; }
}  // namespace

TimeMode parse_time_mode(const std::string& name) {
  if (name == "lockstep") return TimeMode::kLockstep;
  if (name == "realtime") return TimeMode::kRealtime;
  throw std::invalid_argument("unknown mode '" + name + "' (lockstep | realtime)");
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool signal_received() { return g_signal != 0; }

namespace {
std::atomic<bool> g_realtime_clock{false};
std::atomic<double> g_clock_offset_s{0.0};
}  // namespace

double run_clock_s() {
  const bool realtime = g_realtime_clock.load(std::memory_order_relaxed);
  timespec ts{};
  clock_gettime(realtime ? CLOCK_REALTIME : CLOCK_MONOTONIC, &ts);
  const double t = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  return realtime ? t - g_clock_offset_s.load(std::memory_order_relaxed) : t;
}

void use_realtime_run_clock(double offset_s) {
  g_clock_offset_s.store(offset_s);
  g_realtime_clock.store(true);
}

void sleep_until_run_clock(double due_s) {
  const bool realtime = g_realtime_clock.load(std::memory_order_relaxed);
  const double due = realtime ? due_s + g_clock_offset_s.load(std::memory_order_relaxed) : due_s;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(std::floor(due));
  ts.tv_nsec = static_cast<long>((due - std::floor(due)) * 1e9);
  while (clock_nanosleep(realtime ? CLOCK_REALTIME : CLOCK_MONOTONIC, TIMER_ABSTIME, &ts,
                         nullptr) == EINTR) {
    if (signal_received()) break;
  }
}

const char* run_clock_name() {
  return g_realtime_clock.load() ? "CLOCK_REALTIME" : "CLOCK_MONOTONIC";
}

int layout_offset(const std::string& name) {
  if (name == "launcher") return 0;
  if (name == "monitor") return 1;
  if (name == "leader") return 2;
  if (name.rfind("plant", 0) == 0) return 3 + 2 * std::stoi(name.substr(5));
  if (name.rfind("agent", 0) == 0) return 4 + 2 * std::stoi(name.substr(5));
  throw std::invalid_argument("no participant id for process '" + name + "'");
}

std::map<int, std::string> layout_addresses(const scenario::Scenario& sc, int first, int count) {
  std::map<int, std::string> out;
  if (sc.hosts.empty()) return out;
  const std::string& launcher = sc.hosts[sc.host_of("launcher")].address;
  for (int id = first; id < first + count; ++id) out[id] = launcher;
  for (const auto& h : sc.hosts) {
    for (const std::string& p : h.runs) {
      const int id = first + layout_offset(p);
      if (id < first + count) out[id] = h.address;
    }
  }
  return out;
}

void add_node_options(CLI::App& app, NodeOptions& o, bool with_id) {
  app.add_option("--scenario", o.scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  if (with_id)
    app.add_option("--id", o.id, "Robot index (0-based)")
        ->required()
        ->check(CLI::NonNegativeNumber);
  app.add_option("--domain", o.domain, "DDS domain id (0-232)")
      ->required()
      ->check(CLI::Range(0, 232));
  app.add_option("--run-id", o.run_id,
                 "The run's identity: processes of other runs on the domain are never matched "
                 "(default: none)");
  app.add_option("--mode", o.mode, "Time mode")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--transport", o.transport,
                 "shm (default) | udp (loopback) | lan (needs --interface)")
      ->check(CLI::IsMember({"shm", "udp", "lan"}));
  app.add_option("--delivery", o.delivery,
                 "Lockstep data: best-effort (default; a lost sample is asked for again) | "
                 "reliable (Fast DDS repairs it)")
      ->check(CLI::IsMember({"best-effort", "reliable"}));
  app.add_option("--interface", o.interface, "lan transport: address of the interface to use");
  app.add_option("--discovery-server", o.discovery_server,
                 "lan transport: Fast DDS discovery server ip:port");
  app.add_option("--participant-id", o.participant_id,
                 "shm/udp: this process's DDS participant id (its ports follow from it)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--peers", o.peers,
                 "shm/udp: FIRST:COUNT, the run's participant ids (unicast discovery to these)");
  app.add_option("--discovery-peers", o.discovery_peers,
                 "shm/udp, simple discovery: the participant ids to announce this process to, "
                 "e.g. 0-2,7 (default: the whole block of --peers)");
  app.add_option("--server-id", o.server_id,
                 "shm/udp: participant id of the run's discovery server (default: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock-offset", o.clock_offset_s,
                 "A run on several hosts: this host's CLOCK_REALTIME minus the launcher host's "
                 "(s); the run clock is then CLOCK_REALTIME less it");
  app.add_option("--set", o.overrides, "Override a scenario key: key.path=value (repeatable)");
  app.add_option("--run-dir", o.run_dir, "Run directory (monitor output; stats of the others)");
  app.add_option("--max-participants", o.max_participants,
                 "Participants of the run (udp initial-peer range; default 2 N + 4)");
  app.add_option("--match-timeout", o.match_timeout_s, "Seconds to wait for peers and start");
  app.add_option("--step-timeout", o.step_timeout_s,
                 "Seconds to wait for the inputs of one lockstep step");
  app.add_option("--test-drop", o.test_drops,
                 "Test only (lockstep): TOPIC:STEP, lose this process's sample of that step on "
                 "TOPIC once on the wire (repeatable)");
}

void setup_logging(const std::string& name) {
  // Lockstep allocates and frees small messages every step; glibc would then grow and trim
  // the heap top with brk() each time, and every trim flushes the TLB of every core (an IPI,
  // expensive in a VM). Keep the heap instead.
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TOP_PAD, 16 * 1024 * 1024);
  mallopt(M_MMAP_THRESHOLD, 64 * 1024 * 1024);
  auto logger = spdlog::stderr_logger_mt(name);
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

void write_stats(const std::string& run_dir, const std::string& name, const nlohmann::json& stats) {
  if (run_dir.empty()) return;
  const std::filesystem::path path =
      std::filesystem::path(run_dir) / "logs" / (name + ".stats.json");
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << stats.dump() << "\n";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
}

TestDrop TestDrop::parse(const std::string& text) {
  const auto colon = text.rfind(':');
  const std::string step = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (colon == 0 || step.empty() || step.find_first_not_of("0123456789") != std::string::npos ||
      step.size() > 12) {
    throw std::invalid_argument("--test-drop must be TOPIC:STEP, got '" + text + "'");
  }
  return {text.substr(0, colon), std::stoll(step)};
}

Node::Node(const NodeOptions& options, std::string name, std::uint32_t robot_id,
           StatusReader status)
    : options_(options), name_(std::move(name)), robot_id_(robot_id) {
  scenario_ = scenario::load_scenario(options.scenario, options.overrides);
  mode_ = parse_time_mode(options.mode);
  for (const std::string& text : options.test_drops) test_drops_.push_back(TestDrop::parse(text));
  if (options.id < 0 || (robot_id != dds::kLeaderId && options.id >= scenario_.robot_count)) {
    throw std::invalid_argument("--id " + std::to_string(options.id) +
                                " is out of range: the scenario has " +
                                std::to_string(scenario_.robot_count) + " robots");
  }
  if (!std::isnan(options.clock_offset_s)) use_realtime_run_clock(options.clock_offset_s);
  dds::ParticipantOptions po;
  po.domain_id = options.domain;
  po.transport = dds::parse_transport(options.transport);
  po.name = name_;
  po.max_participants = options.max_participants > 0
                            ? options.max_participants
                            : static_cast<int>(2 * scenario_.robot_count + 4);
  po.lan_interface = options.interface;
  po.discovery_server = options.discovery_server;
  po.participant_id = options.participant_id;
  po.server_id = options.server_id;
  if (!options.peers.empty()) {
    const auto colon = options.peers.find(':');
    if (colon == std::string::npos) {
      throw std::invalid_argument("--peers must be FIRST:COUNT, got '" + options.peers + "'");
    }
    po.peer_first = std::stoi(options.peers.substr(0, colon));
    po.peer_count = std::stoi(options.peers.substr(colon + 1));
  }
  if (!options.discovery_peers.empty()) {
    po.discovery_peers = dds::parse_id_list(options.discovery_peers);
  }
  if (!scenario_.hosts.empty()) {  // a run on several hosts: udp on this host's address
    if (po.transport != dds::Transport::kUdp || po.peer_count <= 0) {
      throw std::invalid_argument("a scenario with hosts runs over --transport udp with --peers");
    }
    const int host = scenario_.host_of(name_);
    if (host < 0) throw std::invalid_argument(name_ + " is on no host of the scenario's hosts");
    po.address = scenario_.hosts[host].address;
    po.id_addresses = layout_addresses(scenario_, po.peer_first, po.peer_count);
    po.server_key = "domain-" + std::to_string(options.domain);
  }
  po.run_id = options.run_id;
  if (scenario_.security_enabled) po.security_dir = scenario_.security_dir;
  po.ros2_naming = scenario_.dds_naming == "ros2";
  participant_ = std::make_unique<dds::Participant>(po);

  const int processes = static_cast<int>(2 * scenario_.robot_count + 8);
  status_writer_ = std::make_unique<dds::Writer<msg::StatusPubSubType>>(
      *participant_, dds::status_topic(), dds::control_qos(processes));
  control_reader_ = std::make_unique<dds::Reader<msg::ControlPubSubType>>(
      *participant_, dds::control_topic(), dds::control_qos(processes),
      [this](const msg::Control& c, const eprosima::fastdds::dds::SampleInfo&) {
        if (c.robot_id() != dds::kLeaderId && c.robot_id() != robot_id_) return;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          switch (static_cast<ControlKind>(c.kind())) {
            case ControlKind::kStart:
              started_ = true;
              // The steady-clock time at which the run starts (one host: one CLOCK_MONOTONIC).
              start_time_s_ = c.send_time_s();
              break;
            case ControlKind::kStop:
              stop_ = true;
              break;
            case ControlKind::kFault:
            case ControlKind::kProcess:  // the launcher acts; the monitor logs it
              faults_.push_back({static_cast<ControlKind>(c.kind()), c.text(), c.source()});
              break;
            case ControlKind::kResendRequest:  // travels on formation/resend/<name> only
              break;
          }
        }
        cv_.notify_all();
      });
  if (status == StatusReader::kAll) {
    status_reader_ = std::make_unique<dds::Reader<msg::StatusPubSubType>>(
        *participant_, dds::status_topic(), dds::control_qos(processes),
        [this](const msg::Status& s, const eprosima::fastdds::dds::SampleInfo&) {
          const auto state = static_cast<StatusState>(s.state());
          if (state != StatusState::kProgress && state != StatusState::kDone) return;
          {
            std::lock_guard<std::mutex> lock(mutex_);
            progress_[s.name()] =
                state == StatusState::kDone ? std::numeric_limits<long long>::max() : s.step();
            if (!s.text().empty()) {
              const nlohmann::json j = nlohmann::json::parse(s.text(), nullptr, false);
              if (!j.is_discarded()) {
                Report& r = reports_[s.name()];
                if (!r.done) {
                  nlohmann::json links = j.value("links", r.links);  // a final report has none
                  r = Report{Counters::from_json(j), state == StatusState::kDone, run_clock_s(),
                             std::move(links)};
                }
              }
            }
          }
          cv_.notify_all();
        });
  }
}

Node::~Node() = default;

void Node::report(StatusState state, long long step, const std::string& text) {
  msg::Status s;
  s.name(name_);
  s.robot_id(robot_id_);
  s.state(static_cast<std::uint32_t>(state));
  s.step(step);
  s.send_time_s(run_clock_s());
  s.text(text);
  status_writer_->write(s);
}

void Node::report_counters_every_second(long long step, const Counters& counters,
                                        const std::function<nlohmann::json()>& links) {
  const double now = run_clock_s();
  if (now - last_counters_s_ < 1.0) return;
  last_counters_s_ = now;
  nlohmann::json j = counters.to_json();
  if (links) j["links"] = links();
  report(StatusState::kProgress, step, j.dump());
}

bool Node::wait_until(const std::function<bool()>& pred, double timeout_s) {
  return wait_until(pred, timeout_s, {}, timeout_s);
}

bool Node::wait_until(const std::function<bool()>& pred, double timeout_s,
                      const std::function<void()>& resend, double resend_every_s) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(timeout_s);
  const auto every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(resend ? request_delay_s(resend_every_s) : resend_every_s));
  auto next_resend = start + every;
  std::unique_lock<std::mutex> lock(mutex_);
  bool waited = false;
  while (!pred()) {
    waited = true;
    if (stop_ || signal_received()) return false;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    if (resend && now >= next_resend) {
      next_resend = now + every;
      lock.unlock();
      resend();
      lock.lock();
      continue;
    }
    cv_.wait_for(lock, std::chrono::milliseconds(20));
  }
  if (resend && waited) {
    // Only waits that blocked: an input already there says nothing about the step time.
    const double w = std::chrono::duration<double>(Clock::now() - start).count();
    mean_wait_s_ = mean_wait_s_ == 0.0 ? w : 0.95 * mean_wait_s_ + 0.05 * w;
  }
  return true;
}

dds::EndpointQos Node::lockstep_qos() const {
  dds::EndpointQos q = request_qos();
  q.reliable = options_.delivery == "reliable";
  return q;
}

dds::EndpointQos Node::request_qos() const {
  return dds::lockstep_qos(1,
                           lockstep::heartbeat_period_s(static_cast<int>(scenario_.robot_count)));
}

dds::EndpointQos Node::lockstep_batch_qos() const {
  dds::EndpointQos q = lockstep_qos();
  q.allocated_samples = 4;
  return q;
}

double Node::request_delay_s(double min_s) const {
  return std::clamp(lockstep::kRequestAfterWaits * mean_wait_s_, min_s,
                    std::max(min_s, lockstep::kRequestAfterMaxS));
}

namespace {
constexpr std::chrono::milliseconds kMatchWaitSlice{250};
}  // namespace

bool Node::await_start(const std::function<bool()>& matched,
                       const std::function<std::string()>& describe_missing) {
  const double t0 = run_clock_s();
  // Matches are counted by the listeners outside the node mutex; each one bumps MatchEvents.
  // Sleep until one does (or a quarter second passes: a stop signal cannot notify).
  auto& events = dds::MatchEvents::instance();
  double next_note = t0 + 5.0;
  for (std::uint64_t seen = events.count(); !matched();) {
    if (stop_requested()) return false;
    if (run_clock_s() >= next_note) {
      next_note += 5.0;
      spdlog::info("still waiting after {:.0f} s for: {}", run_clock_s() - t0, describe_missing());
    }
    if (run_clock_s() - t0 > options_.match_timeout_s) {
      spdlog::error("timed out after {:.1f} s waiting for peers: {}", options_.match_timeout_s,
                    describe_missing());
      return false;
    }
    seen = events.wait_change(seen, std::chrono::steady_clock::now() + kMatchWaitSlice);
  }
  if (options_.participant_id >= 0) {
    spdlog::info("all expected peers matched after {:.3f} s (participant id {})",
                 run_clock_s() - t0, options_.participant_id);
  } else {
    spdlog::info("all expected peers matched after {:.3f} s", run_clock_s() - t0);
  }
  report(StatusState::kReady, 0);
  const double remaining = options_.match_timeout_s - (run_clock_s() - t0);
  if (!wait_until([this] { return started_; }, std::max(remaining, 1.0))) {
    if (!stop_requested()) spdlog::error("timed out waiting for the start command");
    return false;
  }
  last_counters_s_ = run_clock_s();
  return true;
}

void Node::finish(long long step, const Counters& counters, const std::function<void()>& on_wait,
                  double every_s) {
  report(StatusState::kDone, step, counters.to_json().dump());
  wait_until([] { return false; }, options_.match_timeout_s, on_wait, every_s);
}

int node_main(int argc, char** argv, const std::string& description, const std::string& name_prefix,
              bool with_id, const std::function<int(const NodeOptions&)>& run,
              const std::function<void(CLI::App&)>& extra) {
  CLI::App app{description};
  NodeOptions options;
  add_node_options(app, options, with_id);
  if (extra) extra(app);
  CLI11_PARSE(app, argc, argv);
  install_signal_handlers();
  setup_logging(with_id ? name_prefix + std::to_string(options.id) : name_prefix);
  try {
    return run(options);
  } catch (const scenario::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitFailure;
  }
}

bool Node::stop_requested() const { return stop_ || signal_received(); }

std::vector<FaultMessage> Node::take_fault_commands(bool with_actions) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<FaultMessage> out;
  out.swap(faults_);
  if (!with_actions) {
    out.erase(std::remove_if(out.begin(), out.end(),
                             [](const FaultMessage& f) { return f.kind != ControlKind::kFault; }),
              out.end());
  }
  return out;
}

long long Node::progress_of(const std::string& name) const {
  auto it = progress_.find(name);
  return it == progress_.end() ? -1 : it->second;
}

}  // namespace formation::process
