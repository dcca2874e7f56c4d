#include "launcher/run.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/ids.hpp"
#include "dds/participant.hpp"
#include "dds/security.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "io/run_dir.hpp"
#include "launcher/commands.hpp"
#include "launcher/hosts.hpp"
#include "launcher/postprocess.hpp"
#include "launcher/supervisor.hpp"
#include "process/lockstep.hpp"
#include "process/node.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"
#include "view/server.hpp"

namespace formation::cli {

namespace fs = std::filesystem;
using process::ControlKind;
using process::StatusState;

namespace {

/// A fresh run id: 12 hex digits.
std::string make_run_id() {
  std::random_device rd;
  const std::uint64_t v =
      (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  char text[17];
  std::snprintf(text, sizeof text, "%012llx",
                static_cast<unsigned long long>(v & 0xffffffffffffULL));
  return text;
}

/// Sets the value of `--name` in a child's arguments (which must hold it).
void set_arg(std::vector<std::string>& args, const std::string& name, int value) {
  auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end() || std::next(it) == args.end())
    throw std::logic_error("no " + name + " in the child's arguments");
  *std::next(it) = std::to_string(value);
}

/// The block offsets a process shares a topic with, so simple discovery announces it to these
/// only (dds::ParticipantOptions::discovery_peers): the launcher, the monitor and the leader
/// talk to every process; plant i to agent i; agent i to plant i and to the agents it reads
/// (in-neighbours) or that read it (out-neighbours). A ring of 100 robots then has about 800
/// announcing pairs instead of 20 000.
std::vector<int> discovery_offsets(const std::string& name, const scenario::Scenario& sc) {
  const int n = static_cast<int>(sc.robot_count);
  std::vector<int> out{0, 1, 2};
  const int offset = process::layout_offset(name);
  if (offset < 3) {
    for (int k = 3; k < 3 + 2 * n; ++k) out.push_back(k);
  } else if (offset % 2 == 1) {
    out.push_back(offset + 1);  // plant i: agent i
  } else {
    const int i = (offset - 4) / 2;
    out.push_back(offset - 1);  // agent i: plant i
    for (int j = 0; j < n; ++j) {
      if (j != i && (sc.adjacency(i, j) != 0.0 || sc.adjacency(j, i) != 0.0)) {
        out.push_back(4 + 2 * j);
      }
    }
  }
  return out;
}

std::vector<Child> make_children(const RunOptions& o, const scenario::Scenario& sc,
                                 const fs::path& resolved, const fs::path& dir, int domain,
                                 const std::string& run_id, const dds::IdBlock* ids) {
  const int n = static_cast<int>(sc.robot_count);
  const fs::path bin = executable_dir();
  auto common = [&](const std::string& exe) {
    std::vector<std::string> a{(bin / exe).string(),
                               "--scenario",
                               resolved.string(),
                               "--domain",
                               std::to_string(domain),
                               "--run-id",
                               run_id,
                               "--mode",
                               o.mode,
                               "--transport",
                               o.transport,
                               "--delivery",
                               o.delivery,
                               "--run-dir",
                               dir.string(),
                               "--match-timeout",
                               std::to_string(o.match_timeout_s),
                               "--step-timeout",
                               std::to_string(o.step_timeout_s)};
    if (!o.interface.empty()) a.insert(a.end(), {"--interface", o.interface});
    // Several hosts: the run clock is the launcher host's CLOCK_REALTIME (`formation join`
    // puts its host's measured offset here).
    if (!sc.hosts.empty()) a.insert(a.end(), {"--clock-offset", "0"});
    if (ids == nullptr) {
      a.insert(a.end(), {"--max-participants", std::to_string(2 * n + 4)});
    } else {
      a.insert(a.end(), {"--peers", std::to_string(ids->first) + ":" + std::to_string(ids->count)});
      if (ids->server >= 0) a.insert(a.end(), {"--server-id", std::to_string(ids->server)});
    }
    return a;
  };
  std::vector<Child> children;
  Child m{"monitor", common("formation-monitor")};
  if (o.quiet) m.args.push_back("--quiet");
  if (o.view) {
    m.args.insert(m.args.end(),
                  {"--view-port", std::to_string(o.view_port), "--view-address", o.view_address});
    if (o.view_allow_remote) m.args.push_back("--view-allow-remote");
  }
  children.push_back(m);
  children.push_back({"leader", common("formation-leader")});
  for (int i = 0; i < n; ++i) {
    Child p{"plant" + std::to_string(i), common("formation-plant")};
    p.args.insert(p.args.end(), {"--id", std::to_string(i)});
    children.push_back(p);
    Child a{"agent" + std::to_string(i), common("formation-agent")};
    a.args.insert(a.args.end(), {"--id", std::to_string(i)});
    children.push_back(a);
  }
  for (auto& c : children) {  // a process loses only what it writes itself
    for (const std::string& d : o.test_drops) c.args.insert(c.args.end(), {"--test-drop", d});
  }
  if (ids != nullptr) {
    for (auto& c : children) {
      c.args.insert(c.args.end(), {"--participant-id",
                                   std::to_string(ids->first + process::layout_offset(c.name))});
      if (ids->server < 0) {
        std::vector<int> peers = discovery_offsets(c.name, sc);
        for (int& p : peers) p += ids->first;
        c.args.insert(c.args.end(), {"--discovery-peers", dds::format_id_list(peers)});
      }
    }
  }
  return children;
}

/// Why o.test_drops cannot be carried out in this run ("" if it can): lockstep only, a data topic
/// of the run, a step of the run (a batch topic: the first step of a batch).
std::string test_drops_error(const RunOptions& o, const scenario::Scenario& sc) {
  if (!o.test_drops.empty() && o.mode != "lockstep") return "lockstep only";
  for (const std::string& text : o.test_drops) {
    process::TestDrop d;
    try {
      d = process::TestDrop::parse(text);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    bool batch = d.topic == dds::leader_batch_topic();
    bool known = batch;
    for (int i = 0; i < static_cast<int>(sc.robot_count) && !known; ++i) {
      batch = d.topic == dds::record_topic(i);
      known = batch || d.topic == dds::agent_state_topic(i) || d.topic == dds::command_topic(i) ||
              d.topic == dds::plant_state_topic(i);
    }
    if (!known) return "'" + d.topic + "' is not a lockstep data topic of this run";
    if (d.step > sc.steps()) {
      return text + ": the run has steps 0 to " + std::to_string(sc.steps());
    }
    if (batch && d.step % process::lockstep::kBatchSteps != 0) {
      return text + ": batches start at multiples of " +
             std::to_string(process::lockstep::kBatchSteps);
    }
  }
  return "";
}

/// Loads the scenario and checks it against the options; nullopt (with the reason on stderr) if
/// the run cannot start.
std::optional<scenario::Scenario> load_checked(const RunOptions& o) {
  scenario::Scenario sc;
  try {
    sc = scenario::load_scenario(o.scenario, o.overrides);
    if (!memory_fits(sc)) return std::nullopt;
    (void)scenario::make_sim_setup(sc);
  } catch (const scenario::ScenarioError& e) {
    std::fprintf(stderr, "formation: %s\n", e.what());
    return std::nullopt;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation: %s: %s\n", o.scenario.c_str(), e.what());
    return std::nullopt;
  }
  if (sc.has_process_faults() && o.mode != "realtime") {
    std::fprintf(stderr,
                 "formation: %s: faults: kill / restart events need --mode realtime (lockstep "
                 "cannot step past a dead process)\n",
                 o.scenario.c_str());
    return std::nullopt;
  }
  if (const std::string bad = test_drops_error(o, sc); !bad.empty()) {
    std::fprintf(stderr, "formation run: --test-drop: %s\n", bad.c_str());
    return std::nullopt;
  }
  if (!sc.hosts.empty()) {
    std::string bad;
    if (o.transport != "udp")
      bad = "--transport " + o.transport + ": a run on several hosts is udp";
    if (sc.security_enabled) bad = "security: formation join has no identity of its own yet";
    if (!o.interface.empty()) bad = "--interface: each host's address is in the scenario's hosts";
    if (!bad.empty()) {
      std::fprintf(stderr, "formation run: %s: hosts: %s\n", o.scenario.c_str(), bad.c_str());
      return std::nullopt;
    }
  }
  if (o.view) {
    std::string bad;
    if (sc.security_enabled)
      bad =
          "security: the monitor's permissions do not let it publish the page's controls on "
          "formation/control";
    if (!sc.hosts.empty() && sc.host_of("monitor") != sc.host_of("launcher"))
      bad = "hosts: the monitor serves the view; place it on the launcher's host";
    if (!bad.empty()) {
      std::fprintf(stderr, "formation run: --view: %s\n", bad.c_str());
      return std::nullopt;
    }
    try {
      view::check_address({o.view_address, o.view_port, o.view_allow_remote},
                          "--view-allow-remote");
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "formation run: --view-address: %s\n", e.what());
      return std::nullopt;
    }
    if (o.view_port != 0) {  // the monitor binds it; a port in use is better said now
      if (const std::string why = view::port_problem(o.view_address, o.view_port); !why.empty()) {
        std::fprintf(stderr,
                     "formation run: --view: cannot serve the view on %s (give another "
                     "--view-port, or 0 for any free one)\n",
                     why.c_str());
        return std::nullopt;
      }
    }
  }
  if (o.discovery != "auto" && o.transport == "lan") {
    std::fprintf(stderr,
                 "formation run: --discovery is for shm and udp (lan: discovery is "
                 "multicast on the interface)\n");
    return std::nullopt;
  }
  if (sc.security_enabled) {  // every identity the run needs, before anything starts
    try {
      for (const std::string& name : dds::security_identities(static_cast<int>(sc.robot_count)))
        if (name != "formation-fault") dds::check_security_files(sc.security_dir, name);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "formation run: %s\n", e.what());
      return std::nullopt;
    }
  }
  return sc;
}

/// One `formation run` from the launch to summary.json: claims the ids and the run directory,
/// spawns the processes, starts them once all are ready, carries out the process faults, stops
/// them when the monitor is done, and judges how each one ended.
class Launch {
 public:
  Launch(const RunOptions& o, scenario::Scenario sc)
      : o_(o), sc_(std::move(sc)), n_(static_cast<int>(sc_.robot_count)) {}

  int run() {
    if (const int code = prepare(); code >= 0) return code;
    std::vector<Child> local;
    for (Child& c : make_children(o_, sc_, resolved_, dir_, domain_, run_id_, ids_)) {
      (hosts_ && sc_.host_of(c.name) != launcher_host_ ? remote_ : local).push_back(std::move(c));
    }
    if (!supervisor_->spawn_all(std::move(local), 16, 0.05)) {
      std::fprintf(stderr, "formation run: cannot fork: %s\n", std::strerror(errno));
      return kExitFailure;
    }
    if (hosts_) {
      for (const Child& c : remote_)
        remote_hosts_[sc_.hosts[sc_.host_of(c.name)].name].processes.push_back(c.name);
      publish_run_info();
    }
    announce();
    schedule_faults();
    while (true) {
      for (Child* c : supervisor_->reap()) on_exit(*c);
      if (hosts_) remote_events();
      if (supervisor_->all_exited() && remote_finished(process::run_clock_s())) break;
      const double now = process::run_clock_s();
      if (process::signal_received() && phase_ != Phase::kStopping) {
        failure_ = "interrupted";
        exit_code_ = 130;
        begin_stop();
        supervisor_->signal_all(SIGTERM);
      }
      watch_foreign_runs(now);
      if (phase_ == Phase::kStarting) starting(now);
      if (phase_ == Phase::kRunning) running(now);
      if (phase_ == Phase::kStopping) stopping(now);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return finish();
  }

 private:
  enum class Phase { kStarting, kRunning, kStopping };
  struct ProcessEvent {  // a scheduled kill or restart (realtime)
    double at_s;
    std::string action;
    std::string process;
    bool restore_state = false;
    bool done = false;
  };

  /// The ids, the run directory, the supervisor and the launcher's participant; an exit code
  /// if the run cannot go on, else -1.
  int prepare() {
    // A restarted process gets a participant id of its own, one past the block's processes:
    // its ports are then new to everybody. With its predecessor's id it would reuse the dead
    // process's shared-memory port, and a peer that had that port open keeps pushing into the
    // unlinked old one (Fast DDS 2.9.1 SharedMemTransport::find_port caches an opened port
    // until a push throws): the restarted agent never heard the leader again (seen once in a
    // suite run).
    const int restarts = static_cast<int>(std::count_if(
        sc_.faults.begin(), sc_.faults.end(), [](const auto& f) { return f.action == "restart"; }));
    // The processes, the launcher, the restarts (those a live view may ask for too).
    const int participants =
        2 * n_ + 3 + restarts + (o_.view && o_.mode == "realtime" ? kViewRestarts : 0);
    if (hosts_) process::use_realtime_run_clock(0.0);  // the launcher's clock is the run's
    domain_ = o_.domain >= 0 ? o_.domain : dds::random_domain_id(participants);
    run_id_ = make_run_id();
    server_ = o_.transport != "lan" &&
              (o_.discovery == "server" || (o_.discovery == "auto" && n_ >= kServerFromRobots));
    if (o_.transport != "lan") {  // shm and udp: a block of ids of its own (dds/ids.hpp)
      try {
        claim_ = std::make_unique<dds::IdClaim>(domain_, participants, run_id_, server_ ? 0 : -1,
                                                o_.transport == "udp", hosts_);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "formation run: %s\n", e.what());
        return kExitBadInput;
      }
      ids_ = &claim_->block();
      next_restart_id_ = ids_->first + 2 * n_ + 3;
      // ROS 2 names have no run partition: another run on the domain would hear this one.
      if (sc_.dds_naming == "ros2") {
        for (const auto& b : dds::live_blocks(domain_)) {
          if (b.run_id == run_id_) continue;
          std::fprintf(stderr,
                       "formation run: dds.naming ros2 isolates runs by domain only, and domain "
                       "%d holds run %s: give this run a --domain of its own\n",
                       domain_, b.run_id.c_str());
          return kExitBadInput;
        }
      }
    }
    try {
      dir_ = io::create_run_dir(sc_.output_dir, sc_.name, o_.out);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation run: %s\n", e.what());
      return kExitBadInput;
    }
    // Every child loads the same resolved scenario (the round trip is exact).
    resolved_ = dir_ / "scenario.yaml";
    {
      std::ofstream out(resolved_);
      out << scenario::to_yaml(sc_);
    }
    process::install_signal_handlers();
    port_lo_ = ids_ ? dds::metatraffic_port(domain_, ids_->first)
                    : dds::kPortBase + dds::kDomainGain * domain_;
    port_hi_ = ids_ ? dds::user_port(domain_, ids_->first + ids_->count - 1)
                    : port_lo_ + dds::kDomainGain - 1;
    supervisor_ =
        std::make_unique<Supervisor>(dir_ / "logs", port_lo_, port_hi_, o_.quiet ? "" : "monitor");
    // A crashed earlier run on this domain can leave a locked discovery port behind, after
    // which nobody discovers anybody: clear what no live process uses and nobody touched for a
    // minute (another run starting on the same domain right now is creating its files).
    supervisor_->clean_shared_memory(false, 60.0);
    launch_t0_ = process::run_clock_s();
    next_match_line_ = launch_t0_ + 2.0;
    try {
      make_participant();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation run: %s\n", e.what());
      return kExitFailure;
    }
    return -1;
  }

  /// The launcher's participant (with a discovery server, it is the server; loopback only), its
  /// control writer and its status reader, which keeps the furthest state of each process.
  void make_participant() {
    dds::ParticipantOptions po;
    po.domain_id = domain_;
    po.transport = dds::parse_transport(o_.transport);
    po.name = "launcher";
    if (sc_.security_enabled) po.security_dir = sc_.security_dir;
    po.ros2_naming = sc_.dds_naming == "ros2";
    po.max_participants = 2 * n_ + 4;
    po.lan_interface = o_.interface;
    po.run_id = run_id_;
    if (ids_ != nullptr) {
      po.participant_id = ids_->first;
      po.peer_first = ids_->first;
      po.peer_count = ids_->count;
      po.server_id = ids_->server;
    }
    if (hosts_) {
      po.address = sc_.hosts[launcher_host_].address;
      po.id_addresses = process::layout_addresses(sc_, ids_->first, ids_->count);
      po.server_key = "domain-" + std::to_string(domain_);
    }
    participant_ = std::make_unique<dds::Participant>(po);
    if (hosts_) make_join_endpoints();
    control_ = std::make_unique<dds::Writer<msg::ControlPubSubType>>(
        *participant_, dds::control_topic(), dds::control_qos(processes() + 8));
    if (o_.view && o_.mode == "realtime") {
      // The live view's kill and restart requests (the monitor publishes them).
      actions_ = std::make_unique<dds::Reader<msg::ControlPubSubType>>(
          *participant_, dds::control_topic(), dds::control_qos(processes() + 8),
          [this](const msg::Control& c, const auto&) {
            if (c.kind() != static_cast<std::uint32_t>(ControlKind::kProcess)) return;
            std::lock_guard<std::mutex> lock(mutex_);
            live_actions_.push_back(c.text());
          });
    }
    status_ = std::make_unique<dds::Reader<msg::StatusPubSubType>>(
        *participant_, dds::status_topic(), dds::control_qos(processes() + 8),
        [this](const msg::Status& s, const auto&) {
          std::lock_guard<std::mutex> lock(mutex_);
          auto& st = states_[s.name()];
          // Keep the furthest state: ready < progress < done; failed overrides.
          if (s.state() == static_cast<std::uint32_t>(StatusState::kProgress)) {
            if (st != static_cast<std::uint32_t>(StatusState::kDone)) st = s.state();
          } else {
            st = s.state();
          }
        });
  }

  int processes() const { return 2 * n_ + 2; }

  // --- a run on several hosts (launcher/hosts.hpp) ---

  struct RemoteHost {
    std::string address;
    std::vector<std::string> processes;
    bool joined = false;
    nlohmann::json joined_info;  // offset_s, rtt_s, probes
    std::set<std::string> exited;
    bool files_sent = false, files_done = false;
    int files = 0;
    std::string failed;
  };

  void make_join_endpoints() {
    const int h = static_cast<int>(sc_.hosts.size());
    for (const auto& host : sc_.hosts) {
      if (host.name == sc_.hosts[launcher_host_].name) continue;
      remote_hosts_[host.name].address = host.address;
    }
    sink_ = std::make_unique<hosts::FileSink>(dir_);
    join_ = std::make_unique<dds::Writer<msg::ControlPubSubType>>(
        *participant_, hosts::join_topic(), hosts::join_qos(h), true);
    join_status_ = std::make_unique<dds::Reader<msg::StatusPubSubType>>(
        *participant_, hosts::join_status_topic(), hosts::join_qos(h),
        [this](const msg::Status& s, const auto&) {
          if (s.state() == static_cast<std::uint32_t>(hosts::JoinState::kClockProbe)) {
            const double t2 = hosts::realtime_now_s();  // answered at once, on the DDS thread
            char text[128];
            std::snprintf(text, sizeof text, " %.9f %.9f", s.send_time_s(), t2);
            msg::Control c;
            c.robot_id(dds::kLeaderId);
            c.kind(static_cast<std::uint32_t>(hosts::JoinCommand::kClockReply));
            c.step(s.step());
            c.text(s.name() + text);
            c.send_time_s(hosts::realtime_now_s());
            join_->write(c);
            return;
          }
          std::lock_guard<std::mutex> lock(mutex_);
          remote_events_.push_back(s);
        },
        true);
    join_files_ = std::make_unique<dds::Reader<msg::StatusPubSubType>>(
        *participant_, hosts::join_file_topic(), hosts::join_qos(h),
        [this](const msg::Status& s, const auto&) { sink_->add(s); }, true);
  }

  void send_join(hosts::JoinCommand kind, const std::string& text) {
    msg::Control c;
    c.robot_id(dds::kLeaderId);
    c.kind(static_cast<std::uint32_t>(kind));
    c.send_time_s(process::run_clock_s());
    c.text(text);
    join_->write(c);
  }

  /// The run, for the joiners: its id, the resolved scenario and every remote process's
  /// command line ("{scenario}", "{run_dir}" and the executable's directory left to them).
  void publish_run_info() {
    nlohmann::json children = nlohmann::json::array();
    for (const Child& c : remote_) {
      std::vector<std::string> args = c.args;
      args[0] = fs::path(args[0]).filename().string();
      for (std::size_t k = 1; k + 1 < args.size(); ++k) {
        if (args[k] == "--scenario") args[k + 1] = "{scenario}";
        if (args[k] == "--run-dir") args[k + 1] = "{run_dir}";
      }
      children.push_back(
          {{"name", c.name}, {"host", sc_.hosts[sc_.host_of(c.name)].name}, {"args", args}});
    }
    std::ifstream in(resolved_);
    std::stringstream text;
    text << in.rdbuf();
    const nlohmann::json info = {{"run_id", run_id_},
                                 {"domain", domain_},
                                 {"mode", o_.mode},
                                 {"quiet", o_.quiet},
                                 {"scenario", text.str()},
                                 {"run_dir", dir_.filename().string()},
                                 {"block", {{"first", ids_->first}, {"count", ids_->count}}},
                                 {"children", children}};
    send_join(hosts::JoinCommand::kRunInfo, info.dump());
  }

  /// What the joiners reported since the last call (their processes' exits go to on_exit).
  void remote_events() {
    std::vector<msg::Status> events;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      events.swap(remote_events_);
    }
    for (const msg::Status& s : events) {
      auto it = remote_hosts_.find(s.name());
      if (it == remote_hosts_.end()) continue;  // a host of another run, or none of ours
      RemoteHost& h = it->second;
      const nlohmann::json j = nlohmann::json::parse(s.text(), nullptr, false);
      switch (static_cast<hosts::JoinState>(s.state())) {
        case hosts::JoinState::kJoined:
          h.joined = true;
          h.joined_info = j;
          if (!o_.quiet) {
            std::printf(
                "formation run: host %s (%s) joined: clock offset %+.3f ms (round trip "
                "%.3f ms)\n",
                s.name().c_str(), h.address.c_str(), 1e3 * j.value("offset_s", 0.0),
                1e3 * j.value("rtt_s", 0.0));
            std::fflush(stdout);
          }
          break;
        case hosts::JoinState::kChildExit: {
          if (j.is_discarded()) break;
          Child c{j.value("name", std::string()), {}};
          c.pid = j.value("pid", -1);
          c.exited = true;
          c.status = j.value("status", 0);
          h.exited.insert(c.name);
          on_exit(c);
          break;
        }
        case hosts::JoinState::kFilesSent:
          h.files_sent = true;
          h.files = j.value("files", 0);
          break;
        case hosts::JoinState::kFailed:
          h.failed = s.text();
          fail("host " + s.name() + ": " + s.text());
          break;
        default:
          break;
      }
    }
    for (auto& [name, h] : remote_hosts_) {
      if (h.files_sent && !h.files_done && sink_->files_of(name) >= h.files) h.files_done = true;
    }
  }

  /// Every joined host's processes have exited and its files are in (or it is too late).
  bool remote_finished(double now) {
    if (!hosts_) return true;
    if (phase_ != Phase::kStopping) return false;
    bool done = true;
    for (const auto& [name, h] : remote_hosts_) {
      if (h.joined && !h.failed.empty()) continue;
      if (h.joined && (!h.files_done || h.exited.size() < h.processes.size())) done = false;
    }
    if (done) return true;
    if (now - stop_sent_s_ < (failure_.empty() ? 60.0 : 20.0)) return false;
    for (const auto& [name, h] : remote_hosts_) {
      if (h.joined && !h.files_done) {
        fail("host " + name + " sent " + std::to_string(sink_->files_of(name)) + " of " +
             (h.files_sent ? std::to_string(h.files) : std::string("its")) +
             " files within 60 s of the stop");
      }
    }
    return true;
  }

  /// ", not joined: host field (run `formation join ...` there)" for hosts that never joined.
  std::string missing_hosts() const {
    std::string out;
    for (const auto& [name, h] : remote_hosts_) {
      if (!h.joined) out += (out.empty() ? "" : ", ") + name;
    }
    if (out.empty()) return "";
    return "; hosts not joined: " + out + " (run " + join_command("ADDRESS") + " on each)";
  }

  std::string join_command(const std::string& address) const {
    return "formation join --launcher " + sc_.hosts[launcher_host_].address + " --address " +
           address + " --domain " + std::to_string(domain_) +
           (server_ ? " --discovery-server" : "");
  }

  nlohmann::json clock_facts() const {
    nlohmann::json j = {{"run_clock", process::run_clock_name()}};
    if (!hosts_) {
      j["note"] = "one host: every stamp and age on its CLOCK_MONOTONIC";
      return j;
    }
    j["note"] =
        "every stamp and age on the launcher host's CLOCK_REALTIME; each host's offset (its "
        "clock minus the launcher's) measured by NTP-style probes, the shortest round trip's";
    nlohmann::json list = nlohmann::json::array();
    list.push_back({{"name", sc_.hosts[launcher_host_].name},
                    {"address", sc_.hosts[launcher_host_].address},
                    {"offset_s", 0.0},
                    {"launcher", true}});
    for (const auto& [name, h] : remote_hosts_) {
      nlohmann::json e = {{"name", name}, {"address", h.address}, {"joined", h.joined}};
      if (h.joined) {
        e["offset_s"] = h.joined_info.value("offset_s", 0.0);
        e["rtt_s"] = h.joined_info.value("rtt_s", 0.0);
        e["probes"] = h.joined_info.value("probes", 0);
      }
      list.push_back(e);
    }
    j["hosts"] = list;
    return j;
  }

  int state_of(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = states_.find(name);
    return it == states_.end() ? -1 : static_cast<int>(it->second);
  }

  void announce() const {
    if (o_.quiet) return;
    for (const auto& [name, h] : remote_hosts_) {
      std::printf("formation run: host %s runs %zu processes: on it, run  %s\n", name.c_str(),
                  h.processes.size(), join_command(h.address).c_str());
    }
    std::printf(
        "formation run: %d processes (%d plants, %d agents, leader, monitor), %s over %s, domain "
        "%d, run %s%s\n",
        processes(), n_, n_, o_.mode.c_str(), o_.transport.c_str(), domain_, run_id_.c_str(),
        server_ ? ", discovery server" : "");
    if (ids_ != nullptr && (ids_->first + ids_->count > dds::kIdsPerDomain)) {
      std::printf(
          "formation run: participant ids %d-%d: ports %ld-%ld, past domain %d's range "
          "(a run on domain %d would find them taken)\n",
          ids_->first, ids_->first + ids_->count - 1, port_lo_, port_hi_, domain_, domain_ + 1);
    }
    std::fflush(stdout);
  }

  void schedule_faults() {
    facts_.domain = domain_;
    facts_.run_id = run_id_;
    facts_.steps = sc_.steps();
    facts_.robots = n_;
    for (const auto& f : sc_.faults) {
      if (!f.action.empty()) schedule_.push_back({f.at_s, f.action, f.process, f.restore_state});
    }
  }

  void send(ControlKind kind, double t) {
    msg::Control c;
    c.robot_id(dds::kLeaderId);
    c.kind(static_cast<std::uint32_t>(kind));
    c.send_time_s(t);
    control_->write(c);
  }

  void begin_stop() {
    if (phase_ == Phase::kStopping) return;
    phase_ = Phase::kStopping;
    send(ControlKind::kStop, process::run_clock_s());
    stop_sent_s_ = process::run_clock_s();
    if (hosts_) send_join(hosts::JoinCommand::kStop, "");
  }

  void fail(const std::string& why) {
    if (failure_.empty()) {
      failure_ = why;
      exit_code_ = kExitFailure;
    }
    begin_stop();
  }

  /// Judges how a child ended: a robot process dying in a realtime run is an event the run
  /// survives; one that finished all its steps and then aborted in Fast DDS teardown is
  /// reported, not a failure; anything else before the stop fails the run.
  void on_exit(const Child& c) {
    const int st = c.status;
    const bool clean = WIFEXITED(st) && WEXITSTATUS(st) == 0;
    const double now = process::run_clock_s();
    if (phase_ == Phase::kRunning && o_.mode == "realtime" && c.robot()) {
      // Realtime: the formation keeps running without it (stale-input policies).
      if (!c.killed_on_purpose) {
        std::fprintf(stderr, "formation run: %s (pid %d) %s; the run continues without it\n",
                     c.name.c_str(), c.pid, describe_exit(st).c_str());
      }
      const auto source = kill_source_.find(c.name);
      facts_.process_events.push_back(
          {{"process", c.name},
           {"action", !c.killed_on_purpose ? "died"
                      : source != kill_source_.end() && source->second == "view"
                          ? "killed (view)"
                          : "killed (scheduled)"},
           {"how", describe_exit(st)},
           {"t_s", now - start_steady_s_},
           {"steady_s", now}});
      return;
    }
    if (clean) {
      if (phase_ != Phase::kStopping)
        fail(c.name + " (pid " + std::to_string(c.pid) + ") exited before the end");
      return;
    }
    if (phase_ == Phase::kStopping && state_of(c.name) == static_cast<int>(StatusState::kDone)) {
      // It finished every step and wrote its results, then died tearing down (Fast DDS 2.9.1
      // asserts there): reported, not a failure of the run.
      facts_.teardown_aborts.push_back({{"process", c.name}, {"how", describe_exit(st)}});
      std::fprintf(stderr, "formation run: warning: %s %s after it finished (teardown)\n",
                   c.name.c_str(), describe_exit(st).c_str());
      return;
    }
    fail(c.name + " (pid " + std::to_string(c.pid) + ") " + describe_exit(st) + "; see " +
         (dir_ / "logs" / (c.name + ".log")).string());
  }

  /// Says once per run when another run is on the domain: heard over DDS, or (runs with blocks
  /// of ids of their own, never discovered at all) seen through their lock files.
  void watch_foreign_runs(double now) {
    std::set<std::string> foreign = participant_->foreign_runs();
    if (now >= next_foreign_scan_) {
      next_foreign_scan_ = now + 1.0;
      for (const auto& b : dds::live_blocks(domain_, run_id_)) foreign_blocks_.insert(b.run_id);
    }
    foreign.insert(foreign_blocks_.begin(), foreign_blocks_.end());
    for (const std::string& run : foreign) {
      if (foreign_reported_.insert(run).second) {
        std::fprintf(stderr,
                     "formation run: another run (%s) is on domain %d; the two are isolated from "
                     "each other\n",
                     run.c_str(), domain_);
        facts_.foreign_runs.push_back(run);
      }
    }
  }

  /// Until every process is ready: "x of y matched" every 2 s, the start command once all are,
  /// the names of the missing ones on timeout.
  void starting(double now) {
    std::vector<std::string> not_ready;
    for (const auto& c : supervisor_->children()) {
      if (state_of(c.name) < 0) not_ready.push_back(c.name);
    }
    for (const auto& c : remote_) {
      if (state_of(c.name) < 0) not_ready.push_back(c.name);
    }
    if (not_ready.empty()) {
      facts_.matched_s = now - launch_t0_;
      // Realtime processes start their clocks half a second from now on the run clock (two
      // seconds with other hosts: the command must reach them ahead of the instant).
      start_steady_s_ = now + (o_.mode == "realtime" ? (hosts_ ? 2.0 : 0.5) : 0.0);
      send(ControlKind::kStart, start_steady_s_);
      phase_ = Phase::kRunning;
    } else if (now - launch_t0_ > o_.match_timeout_s) {
      std::string names;
      for (const auto& s : not_ready) names += (names.empty() ? "" : ", ") + s;
      names += missing_hosts();
      fail("timed out after " + std::to_string(static_cast<int>(o_.match_timeout_s)) +
           " s waiting for peers to match; not ready: " + names + " (see their logs in " +
           (dir_ / "logs").string() + ")");
    } else if (now >= next_match_line_ && !o_.quiet) {
      next_match_line_ += 2.0;
      // A process reports ready only once all its peers are matched; until then the
      // launcher's own discovery tells how far the processes have got.
      std::printf("formation run: %zu of %d processes matched (%d discovered by the launcher)\n",
                  processes() - not_ready.size(), processes(),
                  std::min(participant_->discovered_of_own_run(), processes()));
      std::fflush(stdout);
    }
  }

  /// While running: the scheduled kills and restarts, the repeated start for a restarted
  /// process, and the stop once the monitor is done.
  void running(double now) {
    for (auto& ev : schedule_) {
      if (ev.done || now < start_steady_s_ + ev.at_s) continue;
      ev.done = true;
      act(now, ev.action, ev.process, ev.restore_state, "scheduled");
    }
    std::vector<std::string> live;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      live.swap(live_actions_);
    }
    for (const std::string& text : live) {  // "kill agent3" | "restart plant1", from the view
      const auto space = text.find(' ');
      const std::string action = text.substr(0, space);
      const std::string name = space == std::string::npos ? "" : text.substr(space + 1);
      if ((action != "kill" && action != "restart") || supervisor_->find(name) == nullptr) {
        std::fprintf(stderr, "formation run: ignored the view's request '%s'\n", text.c_str());
        continue;
      }
      if (action == "restart" && next_restart_id_ >= ids_->first + ids_->count) {
        std::fprintf(stderr,
                     "formation run: cannot restart %s: the %d participant ids kept for the "
                     "view's restarts are used up\n",
                     name.c_str(), kViewRestarts);
        continue;
      }
      act(now, action, name, false, "view");
    }
    while (!restart_starts_.empty() && now >= restart_starts_.front()) {
      send(ControlKind::kStart, start_steady_s_);
      restart_starts_.erase(restart_starts_.begin());
    }
    if (state_of("monitor") == static_cast<int>(StatusState::kDone)) {
      facts_.pss_kib = supervisor_->pss_kib();  // memory of every process before teardown
      begin_stop();
    }
  }

  /// Kills process `name`, or kills and restarts it (with a participant id of its own); source
  /// says who asked (summary.json process_events): "scheduled" (faults:) or "view".
  void act(double now, const std::string& action, const std::string& name, bool restore_state,
           const std::string& source) {
    Child* c = supervisor_->find(name);
    if (c == nullptr) return;
    const bool restart = action == "restart";
    kill_source_[name] = source;
    if (restart && next_restart_id_ >= 0) set_arg(c->args, "--participant-id", next_restart_id_++);
    if (restart && restore_state &&
        std::find(c->args.begin(), c->args.end(), "--restore-state") == c->args.end())
      c->args.push_back("--restore-state");
    supervisor_->kill_child(*c, restart);
    if (restart) {
      // The start command is transient-local, but a late joiner has been seen to miss it:
      // repeat it (same start time; a running process ignores a repeated start).
      for (double d = 0.5; d <= 4.0; d += 0.5) restart_starts_.push_back(now + d);
      std::sort(restart_starts_.begin(), restart_starts_.end());
      facts_.process_events.push_back({{"process", c->name},
                                       {"action", "restarted"},
                                       {"source", source},
                                       {"t_s", now - start_steady_s_},
                                       {"steady_s", now}});
    }
    if (!o_.quiet) {
      std::printf("formation run: t = %.2f s: %s %s\n", now - start_steady_s_,
                  restart ? "restarted" : "killed", c->name.c_str());
      std::fflush(stdout);
    }
  }

  /// After the stop command: SIGTERM after 1 s, SIGKILL after 10 s.
  void stopping(double now) {
    const double since = now - stop_sent_s_;
    if (since > 1.0 && !termed_) {
      supervisor_->signal_all(SIGTERM);
      termed_ = true;
    }
    if (since > 10.0) supervisor_->signal_all(SIGKILL);
  }

  /// Every child has exited: clean up, then report the failure or write summary.json.
  int finish() {
    if (hosts_) {
      for (const auto& [name, h] : remote_hosts_) {
        if (h.files_done) send_join(hosts::JoinCommand::kFilesReceived, name);
      }
      join_->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    }
    facts_.clock = clock_facts();
    join_files_.reset();
    join_status_.reset();
    join_.reset();
    status_.reset();  // endpoints before their participant
    actions_.reset();
    control_.reset();
    participant_.reset();
    {
      const int removed = supervisor_->clean_shared_memory();
      std::ofstream log(dir_ / "logs" / "launcher.log", std::ios::app);
      log << "removed " << removed << " shared-memory port files of domain " << domain_ << "\n";
    }
    if (!failure_.empty()) {
      std::fprintf(stderr, "formation run: %s\n", failure_.c_str());
      for (const auto& c : supervisor_->children()) {
        if (c.status != 0)
          std::fprintf(stderr, "  %s %s\n", c.name.c_str(), describe_exit(c.status).c_str());
      }
      return exit_code_;
    }
    std::string why;
    if (!finish_run_dir(dir_, o_, facts_, &why)) {
      std::fprintf(stderr, "formation run: %s (%s)\n", why.c_str(), dir_.c_str());
      return kExitFailure;
    }
    if (!o_.quiet) print_run_summary(dir_);
    std::fflush(stdout);
    if (o_.plot) return run_plot(dir_.string(), 5);
    return kExitOk;
  }

  const RunOptions& o_;
  const scenario::Scenario sc_;
  const int n_;
  const bool hosts_ = !sc_.hosts.empty();
  const int launcher_host_ = sc_.host_of("launcher");
  std::vector<Child> remote_;  // the processes of the other hosts (their command lines)
  std::map<std::string, RemoteHost> remote_hosts_;
  std::vector<msg::Status> remote_events_;  // from the joiners, under mutex_
  std::unique_ptr<hosts::FileSink> sink_;
  std::unique_ptr<dds::Writer<msg::ControlPubSubType>> join_;
  std::unique_ptr<dds::Reader<msg::StatusPubSubType>> join_status_;
  std::unique_ptr<dds::Reader<msg::StatusPubSubType>> join_files_;
  int domain_ = 0;
  std::string run_id_;
  bool server_ = false;
  std::unique_ptr<dds::IdClaim> claim_;
  const dds::IdBlock* ids_ = nullptr;
  fs::path dir_, resolved_;
  long port_lo_ = 0, port_hi_ = 0;
  std::unique_ptr<Supervisor> supervisor_;
  double launch_t0_ = 0.0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::ControlPubSubType>> control_;
  std::unique_ptr<dds::Reader<msg::StatusPubSubType>> status_;
  std::unique_ptr<dds::Reader<msg::ControlPubSubType>> actions_;  // the view's (realtime)
  std::vector<std::string> live_actions_;                         // under mutex_
  std::map<std::string, std::string> kill_source_;  // process -> who asked for its last kill
  std::mutex mutex_;
  std::map<std::string, std::uint32_t> states_;  // the furthest status of each process
  RunFacts facts_;
  std::vector<ProcessEvent> schedule_;
  std::vector<double> restart_starts_;  // times at which to repeat the start command
  int next_restart_id_ = -1;
  double start_steady_s_ = 0.0;
  Phase phase_ = Phase::kStarting;
  int exit_code_ = kExitOk;
  std::string failure_;
  double stop_sent_s_ = 0.0;
  double next_match_line_ = 0.0;
  bool termed_ = false;
  std::set<std::string> foreign_reported_, foreign_blocks_;
  double next_foreign_scan_ = 0.0;
};

}  // namespace

int run_distributed(const RunOptions& options) {
  RunOptions o = options;
  if (o.transport.empty()) {  // shm, or udp for a run on several hosts
    scenario::Scenario sc;
    try {
      sc = scenario::load_scenario(o.scenario, o.overrides);
    } catch (const std::exception&) {
    }
    o.transport = sc.hosts.empty() ? "shm" : "udp";
  }
  std::optional<scenario::Scenario> sc = load_checked(o);
  if (!sc) return kExitBadInput;
  return Launch(o, std::move(*sc)).run();
}

}  // namespace formation::cli
