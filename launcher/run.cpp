#include "launcher/run.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/ids.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "io/run_dir.hpp"
#include "launcher/commands.hpp"
#include "launcher/postprocess.hpp"
#include "launcher/supervisor.hpp"
#include "process/lockstep.hpp"
#include "process/node.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

namespace fs = std::filesystem;
using process::ControlKind;
using process::StatusState;

namespace {

fs::path executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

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

/// Participant ids within the run's block: the launcher (and discovery server) first, then
/// the monitor, the leader, and plant i / agent i at 3 + 2 i / 4 + 2 i.
int id_offset(const std::string& name) {
  if (name == "monitor") return 1;
  if (name == "leader") return 2;
  if (name.rfind("plant", 0) == 0) return 3 + 2 * std::stoi(name.substr(5));
  return 4 + 2 * std::stoi(name.substr(5));  // agent<i>
}

/// The block offsets a process shares a topic with, so simple discovery announces it to these
/// only (dds::ParticipantOptions::discovery_peers): the launcher, the monitor and the leader
/// talk to every process; plant i to agent i; agent i to plant i and to the agents it reads
/// (in-neighbours) or that read it (out-neighbours). A ring of 100 robots then has about 800
/// announcing pairs instead of 20 000.
/// Sets the value of `--name` in a child's arguments (which must hold it).
void set_arg(std::vector<std::string>& args, const std::string& name, int value) {
  auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end() || std::next(it) == args.end())
    throw std::logic_error("no " + name + " in the child's arguments");
  *std::next(it) = std::to_string(value);
}

std::vector<int> discovery_offsets(const std::string& name, const scenario::Scenario& sc) {
  const int n = static_cast<int>(sc.robot_count);
  std::vector<int> out{0, 1, 2};
  const int offset = id_offset(name);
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
      c.args.insert(c.args.end(),
                    {"--participant-id", std::to_string(ids->first + id_offset(c.name))});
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

}  // namespace

int run_distributed(const RunOptions& o) {
  scenario::Scenario sc;
  try {
    sc = scenario::load_scenario(o.scenario, o.overrides);
    if (!memory_fits(sc)) return kExitBadInput;
    (void)scenario::make_sim_setup(sc);
  } catch (const scenario::ScenarioError& e) {
    std::fprintf(stderr, "formation: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation: %s: %s\n", o.scenario.c_str(), e.what());
    return kExitBadInput;
  }
  const int n = static_cast<int>(sc.robot_count);
  if (sc.has_process_faults() && o.mode != "realtime") {
    std::fprintf(stderr,
                 "formation: %s: faults: kill / restart events need --mode realtime (lockstep "
                 "cannot step past a dead process)\n",
                 o.scenario.c_str());
    return kExitBadInput;
  }
  if (const std::string bad = test_drops_error(o, sc); !bad.empty()) {
    std::fprintf(stderr, "formation run: --test-drop: %s\n", bad.c_str());
    return kExitBadInput;
  }
  if (o.discovery != "auto" && o.transport == "lan") {
    std::fprintf(stderr,
                 "formation run: --discovery is for shm and udp (lan: discovery is "
                 "multicast on the interface)\n");
    return kExitBadInput;
  }
  // A restarted process gets a participant id of its own, one past the block's processes:
  // its ports are then new to everybody. With its predecessor's id it would reuse the dead
  // process's shared-memory port, and a peer that had that port open keeps pushing into the
  // unlinked old one (Fast DDS 2.9.1 SharedMemTransport::find_port caches an opened port until a
  // push throws): the restarted agent never heard the leader again (seen once in a suite run).
  const int restarts = static_cast<int>(std::count_if(
      sc.faults.begin(), sc.faults.end(), [](const auto& f) { return f.action == "restart"; }));
  const int participants = 2 * n + 3 + restarts;  // the processes, the launcher, the restarts
  const int domain = o.domain >= 0 ? o.domain : dds::random_domain_id(participants);
  const std::string run_id = make_run_id();
  // shm and udp: a block of participant ids of its own on the domain (dds/ids.hpp).
  const bool server = o.transport != "lan" && (o.discovery == "server" ||
                                               (o.discovery == "auto" && n >= kServerFromRobots));
  std::unique_ptr<dds::IdClaim> claim;
  if (o.transport != "lan") {
    try {
      claim = std::make_unique<dds::IdClaim>(domain, participants, run_id, server ? 0 : -1,
                                             o.transport == "udp");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation run: %s\n", e.what());
      return kExitBadInput;
    }
  }
  const dds::IdBlock* ids = claim ? &claim->block() : nullptr;

  fs::path dir;
  try {
    dir = io::create_run_dir(sc.output_dir, sc.name, o.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation run: %s\n", e.what());
    return kExitBadInput;
  }
  // Every child loads the same resolved scenario (the round trip is exact).
  const fs::path resolved = dir / "scenario.yaml";
  {
    std::ofstream out(resolved);
    out << scenario::to_yaml(sc);
  }

  process::install_signal_handlers();
  const long port_lo =
      ids ? dds::metatraffic_port(domain, ids->first) : dds::kPortBase + dds::kDomainGain * domain;
  const long port_hi =
      ids ? dds::user_port(domain, ids->first + ids->count - 1) : port_lo + dds::kDomainGain - 1;
  Supervisor supervisor(dir / "logs", port_lo, port_hi, o.quiet ? "" : "monitor");
  // A crashed earlier run on this domain can leave a locked discovery port behind, after
  // which nobody discovers anybody: clear what no live process uses and nobody touched for a
  // minute (another run starting on the same domain right now is creating its files).
  supervisor.clean_shared_memory(false, 60.0);
  const double launch_t0 = process::steady_now_s();
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.transport = dds::parse_transport(o.transport);
  po.name = "launcher";
  po.max_participants = 2 * n + 4;
  po.lan_interface = o.interface;
  po.run_id = run_id;
  if (ids != nullptr) {
    // With a discovery server, the launcher's participant is that server (loopback only).
    po.participant_id = ids->first;
    po.peer_first = ids->first;
    po.peer_count = ids->count;
    po.server_id = ids->server;
  }
  std::unique_ptr<dds::Participant> participant;
  try {
    participant = std::make_unique<dds::Participant>(po);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation run: %s\n", e.what());
    return kExitFailure;
  }
  const int processes = 2 * n + 2;
  std::mutex mutex;
  std::map<std::string, std::uint32_t> states;  // the furthest status of each process
  auto control = std::make_unique<dds::Writer<msg::ControlPubSubType>>(
      *participant, dds::control_topic(), dds::control_qos(processes + 8));
  auto status = std::make_unique<dds::Reader<msg::StatusPubSubType>>(
      *participant, dds::status_topic(), dds::control_qos(processes + 8),
      [&](const msg::Status& s, const auto&) {
        std::lock_guard<std::mutex> lock(mutex);
        auto& st = states[s.name()];
        // Keep the furthest state: ready < progress < done; failed overrides.
        if (s.state() == static_cast<std::uint32_t>(StatusState::kProgress)) {
          if (st != static_cast<std::uint32_t>(StatusState::kDone)) st = s.state();
        } else {
          st = s.state();
        }
      });
  auto state_of = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = states.find(name);
    return it == states.end() ? -1 : static_cast<int>(it->second);
  };

  // Spawned in groups of 16, 50 ms apart: participants announce themselves in waves rather
  // than all at once.
  if (!supervisor.spawn_all(make_children(o, sc, resolved, dir, domain, run_id, ids), 16, 0.05)) {
    std::fprintf(stderr, "formation run: cannot fork: %s\n", std::strerror(errno));
    return kExitFailure;
  }
  if (!o.quiet) {
    std::printf(
        "formation run: %d processes (%d plants, %d agents, leader, monitor), %s over %s, domain "
        "%d, run %s%s\n",
        processes, n, n, o.mode.c_str(), o.transport.c_str(), domain, run_id.c_str(),
        server ? ", discovery server" : "");
    if (ids != nullptr && (ids->first + ids->count > dds::kIdsPerDomain)) {
      std::printf(
          "formation run: participant ids %d-%d: ports %ld-%ld, past domain %d's range "
          "(a run on domain %d would find them taken)\n",
          ids->first, ids->first + ids->count - 1, port_lo, port_hi, domain, domain + 1);
    }
    std::fflush(stdout);
  }

  RunFacts facts;
  facts.domain = domain;
  facts.run_id = run_id;
  facts.steps = sc.steps();
  facts.robots = n;
  // Process faults (realtime): scheduled kills and restarts.
  struct ProcessEvent {
    double at_s;
    std::string action;
    std::string process;
    bool done = false;
  };
  std::vector<ProcessEvent> schedule;
  for (const auto& f : sc.faults) {
    if (!f.action.empty()) schedule.push_back({f.at_s, f.action, f.process});
  }
  std::vector<double> restart_starts;  // times at which to repeat the start command
  int next_restart_id = ids ? ids->first + 2 * n + 3 : -1;
  double start_steady_s = 0.0;
  enum class Phase { kStarting, kRunning, kStopping };
  Phase phase = Phase::kStarting;
  int exit_code = kExitOk;
  std::string failure;
  double stop_sent_s = 0.0;
  double next_match_line = launch_t0 + 2.0;
  bool termed = false;
  std::set<std::string> foreign_reported;
  std::set<std::string> foreign_blocks;
  double next_foreign_scan = 0.0;
  auto send = [&](ControlKind kind, double t) {
    msg::Control c;
    c.robot_id(dds::kLeaderId);
    c.kind(static_cast<std::uint32_t>(kind));
    c.send_time_s(t);
    control->write(c);
  };
  auto begin_stop = [&] {
    if (phase == Phase::kStopping) return;
    phase = Phase::kStopping;
    send(ControlKind::kStop, process::steady_now_s());
    stop_sent_s = process::steady_now_s();
  };
  auto fail = [&](const std::string& why) {
    if (failure.empty()) {
      failure = why;
      exit_code = kExitFailure;
    }
    begin_stop();
  };

  while (true) {
    for (Child* c : supervisor.reap()) {
      const int st = c->status;
      const bool clean = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      const double now = process::steady_now_s();
      if (phase == Phase::kRunning && o.mode == "realtime" && c->robot()) {
        // Realtime: the formation keeps running without it (stale-input policies).
        if (!c->killed_on_purpose) {
          std::fprintf(stderr, "formation run: %s (pid %d) %s; the run continues without it\n",
                       c->name.c_str(), c->pid, describe_exit(st).c_str());
        }
        facts.process_events.push_back(
            {{"process", c->name},
             {"action", c->killed_on_purpose ? "killed (scheduled)" : "died"},
             {"how", describe_exit(st)},
             {"t_s", now - start_steady_s},
             {"steady_s", now}});
        continue;
      }
      if (clean) {
        if (phase != Phase::kStopping)
          fail(c->name + " (pid " + std::to_string(c->pid) + ") exited before the end");
        continue;
      }
      if (phase == Phase::kStopping && state_of(c->name) == static_cast<int>(StatusState::kDone)) {
        // It finished every step and wrote its results, then died tearing down (Fast DDS 2.9.1
        // asserts there): reported, not a failure of the run.
        facts.teardown_aborts.push_back({{"process", c->name}, {"how", describe_exit(st)}});
        std::fprintf(stderr, "formation run: warning: %s %s after it finished (teardown)\n",
                     c->name.c_str(), describe_exit(st).c_str());
        continue;
      }
      fail(c->name + " (pid " + std::to_string(c->pid) + ") " + describe_exit(st) + "; see " +
           (dir / "logs" / (c->name + ".log")).string());
    }
    if (supervisor.all_exited()) break;

    const double now = process::steady_now_s();
    if (process::signal_received() && phase != Phase::kStopping) {
      failure = "interrupted";
      exit_code = 130;
      begin_stop();
      supervisor.signal_all(SIGTERM);
    }
    std::set<std::string> foreign = participant->foreign_runs();
    if (now >= next_foreign_scan) {
      // Runs on the domain with their own blocks of ids are not discovered over DDS at all:
      // their lock files say they are there.
      next_foreign_scan = now + 1.0;
      for (const auto& b : dds::live_blocks(domain, run_id)) foreign_blocks.insert(b.run_id);
    }
    foreign.insert(foreign_blocks.begin(), foreign_blocks.end());
    for (const std::string& run : foreign) {
      if (foreign_reported.insert(run).second) {
        std::fprintf(stderr,
                     "formation run: another run (%s) is on domain %d; the two are isolated from "
                     "each other\n",
                     run.c_str(), domain);
        facts.foreign_runs.push_back(run);
      }
    }
    if (phase == Phase::kStarting) {
      std::vector<std::string> not_ready;
      for (const auto& c : supervisor.children()) {
        if (state_of(c.name) < 0) not_ready.push_back(c.name);
      }
      if (not_ready.empty()) {
        facts.matched_s = now - launch_t0;
        // Realtime processes start their clocks half a second from now (steady clock).
        start_steady_s = now + (o.mode == "realtime" ? 0.5 : 0.0);
        send(ControlKind::kStart, start_steady_s);
        phase = Phase::kRunning;
      } else if (now - launch_t0 > o.match_timeout_s) {
        std::string names;
        for (const auto& s : not_ready) names += (names.empty() ? "" : ", ") + s;
        fail("timed out after " + std::to_string(static_cast<int>(o.match_timeout_s)) +
             " s waiting for peers to match; not ready: " + names + " (see their logs in " +
             (dir / "logs").string() + ")");
      } else if (now >= next_match_line && !o.quiet) {
        next_match_line += 2.0;
        std::printf("formation run: %zu of %d processes matched\n", processes - not_ready.size(),
                    processes);
        std::fflush(stdout);
      }
    }
    if (phase == Phase::kRunning) {
      for (auto& ev : schedule) {
        if (ev.done || now < start_steady_s + ev.at_s) continue;
        ev.done = true;
        Child* c = supervisor.find(ev.process);
        if (c == nullptr) continue;
        const bool restart = ev.action == "restart";
        if (restart && next_restart_id >= 0)
          set_arg(c->args, "--participant-id", next_restart_id++);
        supervisor.kill_child(*c, restart);
        if (restart) {
          // The start command is transient-local, but a late joiner has been seen to miss it:
          // repeat it (same start time; a running process ignores a repeated start).
          for (double d = 0.5; d <= 4.0; d += 0.5) restart_starts.push_back(now + d);
          facts.process_events.push_back({{"process", c->name},
                                          {"action", "restarted"},
                                          {"t_s", now - start_steady_s},
                                          {"steady_s", now}});
        }
        if (!o.quiet) {
          std::printf("formation run: t = %.2f s: %s %s\n", ev.at_s,
                      restart ? "restarted" : "killed", c->name.c_str());
          std::fflush(stdout);
        }
      }
      while (!restart_starts.empty() && now >= restart_starts.front()) {
        send(ControlKind::kStart, start_steady_s);
        restart_starts.erase(restart_starts.begin());
      }
      if (state_of("monitor") == static_cast<int>(StatusState::kDone)) {
        facts.pss_kib = supervisor.pss_kib();  // memory of every process before teardown
        begin_stop();
      }
    }
    if (phase == Phase::kStopping) {
      const double since = now - stop_sent_s;
      if (since > 1.0 && !termed) {
        supervisor.signal_all(SIGTERM);
        termed = true;
      }
      if (since > 10.0) supervisor.signal_all(SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  status.reset();  // endpoints before their participant
  control.reset();
  participant.reset();
  {
    const int removed = supervisor.clean_shared_memory();
    std::ofstream log(dir / "logs" / "launcher.log", std::ios::app);
    log << "removed " << removed << " shared-memory port files of domain " << domain << "\n";
  }

  if (!failure.empty()) {
    std::fprintf(stderr, "formation run: %s\n", failure.c_str());
    for (const auto& c : supervisor.children()) {
      if (c.status != 0)
        std::fprintf(stderr, "  %s %s\n", c.name.c_str(), describe_exit(c.status).c_str());
    }
    return exit_code;
  }
  std::string why;
  if (!finish_run_dir(dir, o, facts, &why)) {
    std::fprintf(stderr, "formation run: %s (%s)\n", why.c_str(), dir.c_str());
    return kExitFailure;
  }
  if (!o.quiet) print_run_summary(dir);
  std::fflush(stdout);
  if (o.plot) return run_plot(dir.string(), 5);
  return kExitOk;
}

}  // namespace formation::cli
