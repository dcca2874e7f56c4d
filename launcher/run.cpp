#include "launcher/run.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>
#include <limits>
#include <set>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/node.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "io/run_dir.hpp"
#include "launcher/commands.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

namespace fs = std::filesystem;
using dds::StatusState;

namespace {

struct Child {
  std::string name;
  std::vector<std::string> args;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  bool killed_on_purpose = false;
};

fs::path executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

/// Starts a child with stdout/stderr to its log (stdout to the terminal when keep_stdout).
pid_t spawn(const Child& c, const fs::path& log, bool keep_stdout) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // Child: die with the launcher, whatever kills it.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(127);
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd >= 0) {
    if (!keep_stdout) dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
  }
  const int devnull = open("/dev/null", O_RDONLY);
  if (devnull >= 0) dup2(devnull, STDIN_FILENO);
  std::vector<char*> argv;
  for (const auto& a : c.args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  std::fprintf(stderr, "cannot exec %s: %s\n", argv[0], std::strerror(errno));
  _exit(127);
}

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    std::string why;
    switch (code) {
      case dds::kExitFailure: why = " (runtime failure)"; break;
      case dds::kExitBadInput: why = " (bad input)"; break;
      case dds::kExitTimeout: why = " (timed out waiting for peers or inputs)"; break;
      case 127: why = " (could not be started)"; break;
      default: break;
    }
    return "exited with code " + std::to_string(code) + why;
  }
  return "ended with status " + std::to_string(status);
}

void clean_shared_memory(const fs::path& log) {
  // Fast DDS can leave /dev/shm/fastrtps_* segments behind after a crash; `fastdds shm clean`
  // removes only those no live process holds (safe next to other runs).
  if (!fs::exists("/usr/bin/fastdds")) return;
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    execl("/usr/bin/fastdds", "fastdds", "shm", "clean", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  if (pid > 0) waitpid(pid, &status, 0);
}

/// Paths under /dev/shm that some live process has mapped or open.
std::set<std::string> shm_in_use() {
  std::set<std::string> used;
  std::error_code ec;
  for (const auto& proc : fs::directory_iterator("/proc", ec)) {
    const std::string pid = proc.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0]))) continue;
    std::ifstream maps(proc.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto pos = line.find("/dev/shm/");
      if (pos != std::string::npos) used.insert(line.substr(pos, line.find(" (deleted)") == std::string::npos ? std::string::npos : line.find(" (deleted)") - pos));
    }
    std::error_code fd_ec;
    for (const auto& fd : fs::directory_iterator(proc.path() / "fd", fd_ec)) {
      std::error_code link_ec;
      const std::string target = fs::read_symlink(fd.path(), link_ec).string();
      if (!link_ec && target.rfind("/dev/shm/", 0) == 0) used.insert(target);
    }
  }
  return used;
}

/// Removes this domain's Fast DDS shared-memory port files (fastrtps_port<P>, its _sl lock and
/// its sem.*_mutex; P in the domain's port range 7400 + 250 d ...) that no live process uses.
/// The domain is this run's own, so what is left of it after the run is ours. Returns the
/// number of files removed.
int clean_domain_shm(int domain) {
  const int base = 7400 + 250 * domain;
  const std::set<std::string> used = shm_in_use();
  int removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev/shm", ec)) {
    const std::string name = e.path().filename().string();
    std::string rest;
    if (name.rfind("fastrtps_port", 0) == 0) {
      rest = name.substr(13);
    } else if (name.rfind("sem.fastrtps_port", 0) == 0) {
      rest = name.substr(17);
    } else {
      continue;
    }
    const int port = std::atoi(rest.c_str());
    if (port < base || port >= base + 250) continue;
    if (used.count(e.path().string()) != 0) continue;
    std::error_code rm_ec;
    if (fs::remove(e.path(), rm_ec)) ++removed;
  }
  return removed;
}

/// Proportional set size of a process (KiB), from /proc/<pid>/smaps_rollup; -1 if unknown.
long pss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/smaps_rollup");
  std::string key;
  long value = -1;
  while (in >> key) {
    if (key == "Pss:") {
      in >> value;
      return value;
    }
    in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  return -1;
}

/// Adds process_events to summary.json with, for every kill, how long the monitor took to see
/// the robot's writers lose liveliness, and the formation's recovery time: from the restart
/// (or the kill, if never restarted) until formation_rms is back within max(1.5 x its value at
/// the kill, 2 cm) for good.
void record_process_events(const fs::path& dir, nlohmann::json events) {
  nlohmann::json summary;
  {
    std::ifstream in(dir / "summary.json");
    summary = nlohmann::json::parse(in, nullptr, false);
  }
  if (summary.is_discarded()) return;
  nlohmann::json liveliness = nlohmann::json::array();
  {
    std::ifstream in(dir / "logs" / "monitor.stats.json");
    const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
    if (!m.is_discarded() && m.contains("liveliness_events")) liveliness = m["liveliness_events"];
  }
  std::vector<std::pair<double, double>> metrics;  // (t, formation_rms)
  {
    std::ifstream in(dir / "metrics.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string cell;
      std::vector<std::string> cells;
      while (std::getline(ss, cell, ',')) cells.push_back(cell);
      if (cells.size() >= 6) metrics.emplace_back(std::stod(cells[1]), std::stod(cells[5]));
    }
  }
  auto rms_at = [&](double t) {
    double v = 0.0;
    for (const auto& [tt, e] : metrics) {
      if (tt > t) break;
      v = e;
    }
    return v;
  };
  std::optional<double> recovery;
  for (auto& ev : events) {
    const std::string action = ev["action"];
    if (action.rfind("killed", 0) != 0 && action != "died") continue;
    const double kill_steady = ev["steady_s"];
    for (const auto& l : liveliness) {
      if (l["event"] == "lost" && l["process"] == ev["process"] && l["steady_s"].get<double>() >= kill_steady - 0.05) {
        ev["detected_after_s"] = std::max(0.0, l["steady_s"].get<double>() - kill_steady);
        break;
      }
    }
    const double t_kill = ev["t_s"];
    double t_from = t_kill;
    for (const auto& r : events) {
      if (r["action"] == "restarted" && r["process"] == ev["process"] && r["t_s"].get<double>() > t_kill) {
        t_from = r["t_s"];
        break;
      }
    }
    const double band = std::max(1.5 * rms_at(t_kill), 0.02);
    std::optional<double> back;
    for (const auto& [t, e] : metrics) {
      if (t < t_from) continue;
      if (e <= band) {
        if (!back) back = t;
      } else {
        back.reset();
      }
    }
    if (back) {
      ev["recovery_time_s"] = *back - t_from;
      recovery = std::max(recovery.value_or(0.0), *back - t_from);
    } else {
      ev["recovery_time_s"] = nullptr;
    }
    double peak = 0.0;
    for (const auto& [t, e] : metrics) {
      if (t >= t_kill) peak = std::max(peak, e);
    }
    ev["peak_formation_error_m"] = peak;
  }
  summary["process_events"] = events;
  summary["recovery_time_s"] = recovery ? nlohmann::json(*recovery) : nlohmann::json();
  std::ofstream out(dir / "summary.json");
  out << summary.dump(2) << "\n";
}

double percentile_of(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t idx = static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(p / 100.0 * v.size())));
  return v[idx];
}

/// Merges the processes' stats files into summary.json.
void merge_stats(const fs::path& dir, const RunOptions& o, int domain, double matched_s,
                 long steps, const std::map<std::string, long>& pss) {
  const fs::path summary_path = dir / "summary.json";
  nlohmann::json summary;
  {
    std::ifstream in(summary_path);
    if (!in) return;
    summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_discarded()) return;
  }
  long ticks = 0;
  long misses = 0;
  long halted = 0;
  long invalid = 0;
  std::vector<double> lat50, lat99, age50, age99;
  long received = 0;
  double monitor_wall = 0.0;
  for (const auto& entry : fs::directory_iterator(dir / "logs")) {
    const std::string fname = entry.path().filename().string();
    if (fname.size() < 11 || fname.substr(fname.size() - 11) != ".stats.json") continue;
    std::ifstream in(entry.path());
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded()) continue;
    ticks += j.value("ticks", 0L);
    misses += j.value("deadline_misses", 0L);
    halted += j.value("halted_steps", 0L);
    invalid += j.value("invalid_samples", 0L) + j.value("invalid_commands", 0L);
    if (j.value("latency_count", 0L) > 0) {
      lat50.push_back(j["latency_p50_s"]);
      lat99.push_back(j["latency_p99_s"]);
    }
    if (j.contains("links")) {
      for (const auto& l : j["links"]) {
        received += l.value("received", 0L);
        if (o.mode == "realtime") {
          age50.push_back(l.value("age_p50_s", 0.0));
          age99.push_back(l.value("age_p99_s", 0.0));
        }
      }
    }
    if (j.value("name", "") == "monitor") monitor_wall = j.value("wall_time_s", 0.0);
  }
  summary["mode"] = o.mode;
  summary["transport"] = o.transport;
  summary["domain"] = domain;
  summary["launch_to_matched_s"] = matched_s;
  summary["halted_steps"] = halted;
  summary["invalid_samples_dropped"] = invalid;
  summary["neighbour_samples_received"] = received;
  if (!pss.empty()) {
    long total = 0;
    long max = 0;
    for (const auto& [name, kib] : pss) {
      total += kib;
      max = std::max(max, kib);
    }
    summary["pss_kib_mean"] = static_cast<double>(total) / static_cast<double>(pss.size());
    summary["pss_kib_max"] = max;
    summary["pss_kib_total"] = total;
  }
  if (o.mode == "lockstep") {
    summary["steps_per_s"] = monitor_wall > 0 ? steps / monitor_wall : 0.0;
  } else {
    summary["deadline_misses"] = misses;
    summary["deadline_miss_ratio"] = ticks > 0 ? static_cast<double>(misses) / ticks : 0.0;
    // Per-plant percentiles: the median of the p50s and the worst p99.
    summary["latency_p50_s"] = percentile_of(lat50, 50);
    summary["latency_p99_s"] = lat99.empty() ? 0.0 : *std::max_element(lat99.begin(), lat99.end());
    summary["age_p50_s"] = percentile_of(age50, 50);
    summary["age_p99_s"] = age99.empty() ? 0.0 : *std::max_element(age99.begin(), age99.end());
  }
  std::ofstream out(summary_path);
  out << summary.dump(2) << "\n";
}

void print_run_summary(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  if (s.is_discarded()) return;
  auto num = [&](const char* k) { return s.contains(k) && s[k].is_number() ? s[k].get<double>() : 0.0; };
  std::printf("run directory        %s\n", dir.c_str());
  std::printf("mode                 %s over %s, domain %d\n", s.value("mode", "?").c_str(),
              s.value("transport", "?").c_str(), s.value("domain", -1));
  std::printf("steps                %ld (%.6g s simulated, %.3f s wall)\n", s.value("steps", 0L),
              num("sim_time_s"), num("wall_time_s"));
  std::printf("formation error      rms %.6g m, max %.6g m, final %.6g m\n", num("rms_formation_error"),
              num("max_formation_error"), num("final_formation_error"));
  std::printf("tracking error       rms %.6g m, max %.6g m, final %.6g m\n", num("rms_tracking_error"),
              num("max_tracking_error"), num("final_tracking_error"));
  std::printf("indices              MSE %.6g m^2, IAE %.6g m s, ISE %.6g m^2 s, ITAE %.6g m s^2\n",
              num("mse"), num("iae"), num("ise"), num("itae"));
  if (s.value("mode", "") == "lockstep") {
    std::printf("throughput           %.0f steps/s, all matched %.3f s after launch\n", num("steps_per_s"),
                num("launch_to_matched_s"));
  } else {
    std::printf("realtime             deadline misses %.0f (ratio %.3g), latency p50 %.3g ms p99 %.3g ms\n",
                num("deadline_misses"), num("deadline_miss_ratio"), 1e3 * num("latency_p50_s"),
                1e3 * num("latency_p99_s"));
  }
  std::printf("halted steps         %.0f, invalid samples dropped %.0f\n", num("halted_steps"),
              num("invalid_samples_dropped"));
}

}  // namespace

int run_distributed(const RunOptions& o) {
  scenario::Scenario sc;
  try {
    sc = scenario::load_scenario(o.scenario, o.overrides);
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
    std::fprintf(stderr, "formation: %s: faults: kill / restart events need --mode realtime (lockstep "
                 "cannot step past a dead process)\n", o.scenario.c_str());
    return kExitBadInput;
  }
  const int domain = o.domain >= 0 ? o.domain : dds::random_domain_id();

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
  const fs::path launcher_log = dir / "logs" / "launcher.log";

  dds::install_signal_handlers();
  // A crashed earlier run on this domain can leave a locked discovery port behind, after
  // which nobody discovers anybody: clear what no live process uses.
  clean_domain_shm(domain);
  const double launch_t0 = dds::steady_now_s();
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.transport = dds::parse_transport(o.transport);
  po.name = "launcher";
  po.max_participants = 2 * n + 4;
  po.lan_interface = o.interface;
  // With --discovery-server the launcher's participant is the discovery server of the run
  // (loopback only); every child is its client.
  std::string server_address;
  if (o.discovery_server) {
    if (o.transport != "udp") {
      std::fprintf(stderr, "formation run: --discovery-server needs --transport udp\n");
      return kExitBadInput;
    }
    po.is_discovery_server = true;
    po.discovery_port = 11811 + domain;  // one port per domain: concurrent runs do not clash
    server_address = "127.0.0.1:" + std::to_string(po.discovery_port);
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
  std::map<std::string, std::uint32_t> states;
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

  const fs::path bin = executable_dir();
  std::vector<Child> children;
  auto common = [&](const std::string& exe) {
    return std::vector<std::string>{(bin / exe).string(), "--scenario", resolved.string(),
                                    "--domain", std::to_string(domain), "--mode", o.mode,
                                    "--transport", o.transport, "--run-dir", dir.string(),
                                    "--max-participants", std::to_string(2 * n + 4),
                                    "--match-timeout", std::to_string(o.match_timeout_s),
                                    "--step-timeout", std::to_string(o.step_timeout_s)};
  };
  {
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
    if (!o.interface.empty()) {
      for (auto& c : children) c.args.insert(c.args.end(), {"--interface", o.interface});
    }
    if (!server_address.empty()) {
      for (auto& c : children) c.args.insert(c.args.end(), {"--discovery-server", server_address});
    }
  }
  for (auto& c : children) {
    c.pid = spawn(c, dir / "logs" / (c.name + ".log"), c.name == "monitor" && !o.quiet);
    if (c.pid < 0) {
      std::fprintf(stderr, "formation run: cannot fork: %s\n", std::strerror(errno));
      return kExitFailure;
    }
  }
  if (!o.quiet) {
    std::printf("formation run: %d processes (%d plants, %d agents, leader, monitor), %s over %s, domain %d\n",
                processes, n, n, o.mode.c_str(), o.transport.c_str(), domain);
    std::fflush(stdout);
  }

  std::map<std::string, long> pss;
  // Process faults (realtime): scheduled kills and restarts, and what happened to whom.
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
  nlohmann::json process_events = nlohmann::json::array();
  std::vector<double> restart_starts;  // times at which to repeat the start command
  double start_steady_s = 0.0;
  const bool survivable = o.mode == "realtime";
  enum class Phase { kStarting, kRunning, kStopping };
  Phase phase = Phase::kStarting;
  int exit_code = kExitOk;
  std::string failure;
  double matched_s = 0.0;
  double stop_sent_s = 0.0;
  bool killed = false;
  auto send = [&](dds::ControlKind kind, double t) {
    msg::Control c;
    c.robot_id(dds::kLeaderId);
    c.kind(static_cast<std::uint32_t>(kind));
    c.send_time_s(t);
    control->write(c);
  };
  auto begin_stop = [&] {
    if (phase == Phase::kStopping) return;
    phase = Phase::kStopping;
    send(dds::ControlKind::kStop, dds::steady_now_s());
    stop_sent_s = dds::steady_now_s();
  };

  while (true) {
    // Reap.
    for (auto& c : children) {
      if (c.exited) continue;
      int st = 0;
      const pid_t r = waitpid(c.pid, &st, WNOHANG);
      if (r == c.pid) {
        c.exited = true;
        c.status = st;
        const bool clean = WIFEXITED(st) && WEXITSTATUS(st) == 0;
        const bool robot = c.name.rfind("agent", 0) == 0 || c.name.rfind("plant", 0) == 0;
        if (phase == Phase::kRunning && survivable && robot) {
          // Realtime: the formation keeps running without it (stale-input policies).
          const bool scheduled = c.killed_on_purpose;
          if (!scheduled) {
            std::fprintf(stderr, "formation run: %s (pid %d) %s; the run continues without it\n", c.name.c_str(),
                         c.pid, describe_exit(st).c_str());
          }
          process_events.push_back({{"process", c.name}, {"action", scheduled ? "killed (scheduled)" : "died"},
                                    {"how", describe_exit(st)}, {"t_s", dds::steady_now_s() - start_steady_s},
                                    {"steady_s", dds::steady_now_s()}});
          continue;
        }
        if (phase != Phase::kStopping || !clean) {
          if (failure.empty() && !(phase == Phase::kStopping && clean)) {
            failure = c.name + " (pid " + std::to_string(c.pid) + ") " + describe_exit(st) +
                      "; see " + (dir / "logs" / (c.name + ".log")).string();
            exit_code = kExitFailure;
          }
          begin_stop();
        }
      }
    }
    const bool all_exited = std::all_of(children.begin(), children.end(), [](const Child& c) { return c.exited; });
    if (all_exited) break;

    const double now = dds::steady_now_s();
    if (dds::signal_received() && phase != Phase::kStopping) {
      failure = "interrupted";
      exit_code = 130;
      begin_stop();
      for (auto& c : children) {
        if (!c.exited) kill(c.pid, SIGTERM);
      }
    }
    if (phase == Phase::kStarting) {
      std::vector<std::string> not_ready;
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& c : children) {
          if (!states.count(c.name)) not_ready.push_back(c.name);
        }
      }
      if (not_ready.empty()) {
        matched_s = now - launch_t0;
        // Realtime processes start their clocks half a second from now (steady clock).
        start_steady_s = now + (o.mode == "realtime" ? 0.5 : 0.0);
        send(dds::ControlKind::kStart, start_steady_s);
        phase = Phase::kRunning;
      } else if (now - launch_t0 > o.match_timeout_s) {
        std::string names;
        for (const auto& s : not_ready) names += (names.empty() ? "" : ", ") + s;
        failure = "timed out after " + std::to_string(static_cast<int>(o.match_timeout_s)) +
                  " s waiting for peers to match; not ready: " + names +
                  " (see their logs in " + (dir / "logs").string() + ")";
        exit_code = kExitFailure;
        begin_stop();
      }
    } else if (phase == Phase::kRunning) {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = states.find("monitor");
      if (it != states.end() && it->second == static_cast<std::uint32_t>(StatusState::kDone)) {
        phase = Phase::kRunning;  // stop below, outside the lock
      }
    }
    if (phase == Phase::kRunning) {
      for (auto& ev : schedule) {
        if (ev.done || now < start_steady_s + ev.at_s) continue;
        ev.done = true;
        for (auto& c : children) {
          if (c.name != ev.process) continue;
          if (ev.action == "kill" && !c.exited) {
            c.killed_on_purpose = true;
            kill(c.pid, SIGKILL);
            if (!o.quiet) std::printf("formation run: t = %.2f s: killed %s (scheduled)\n", ev.at_s, c.name.c_str());
          } else if (ev.action == "restart") {
            if (!c.exited) {
              c.killed_on_purpose = true;
              kill(c.pid, SIGKILL);
              waitpid(c.pid, &c.status, 0);
            }
            c.exited = false;
            c.killed_on_purpose = false;
            // The killed process left its shared-memory port files behind (locked by a dead
            // owner); clear them before the new process opens ports of the same domain.
            clean_shared_memory(launcher_log);
            clean_domain_shm(domain);
            c.pid = spawn(c, dir / "logs" / (c.name + ".log"), false);
            // The start command is transient-local, but a late joiner has been seen to miss it:
            // repeat it (same start time; a running process ignores a repeated start).
            for (double d = 0.5; d <= 4.0; d += 0.5) restart_starts.push_back(now + d);
            process_events.push_back({{"process", c.name}, {"action", "restarted"}, {"t_s", now - start_steady_s},
                                      {"steady_s", now}});
            if (!o.quiet) std::printf("formation run: t = %.2f s: restarted %s\n", ev.at_s, c.name.c_str());
          }
          std::fflush(stdout);
        }
      }
    }
    while (!restart_starts.empty() && now >= restart_starts.front() && phase == Phase::kRunning) {
      send(dds::ControlKind::kStart, start_steady_s);
      restart_starts.erase(restart_starts.begin());
    }
    bool monitor_done = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = states.find("monitor");
      monitor_done = it != states.end() && it->second == static_cast<std::uint32_t>(StatusState::kDone);
    }
    if (phase == Phase::kRunning && monitor_done) {
      // Memory of every process at the end of the run, before they tear down.
      for (const auto& c : children) {
        if (!c.exited) {
          const long kib = pss_kib(c.pid);
          if (kib >= 0) pss[c.name] = kib;
        }
      }
      begin_stop();
    }
    if (phase == Phase::kStopping) {
      const double since = now - stop_sent_s;
      if (since > 0.5 && !killed) {
        for (auto& c : children) {
          if (!c.exited) kill(c.pid, SIGTERM);
        }
        killed = true;
      }
      if (since > 2.0) {
        for (auto& c : children) {
          if (!c.exited) kill(c.pid, SIGKILL);
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  status.reset();  // endpoints before their participant
  control.reset();
  participant.reset();
  clean_shared_memory(launcher_log);
  {
    std::ofstream log(launcher_log, std::ios::app);
    log << "removed " << clean_domain_shm(domain) << " shared-memory port files of domain " << domain << "\n";
  }

  if (!failure.empty()) {
    std::fprintf(stderr, "formation run: %s\n", failure.c_str());
    for (const auto& c : children) {
      if (c.status != 0) std::fprintf(stderr, "  %s %s\n", c.name.c_str(), describe_exit(c.status).c_str());
    }
    return exit_code;
  }
  merge_stats(dir, o, domain, matched_s, sc.steps(), pss);
  if (!process_events.empty()) record_process_events(dir, process_events);
  {
    // links.csv from the agents' link rows, in the order `formation sim` writes them.
    std::vector<io::LinkRow> rows;
    for (int i = 0; i < n; ++i) {
      std::ifstream in(dir / "logs" / ("agent" + std::to_string(i) + ".stats.json"));
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_discarded() || !j.contains("link_rows")) continue;
      for (const auto& r : j["link_rows"]) {
        rows.push_back({r["from"], r["to"], r["sent"], r["delivered"], r["dropped"], r["delayed"],
                        r["age_mean_s"], r["age_p50_s"], r["age_p99_s"]});
      }
    }
    io::add_link_totals(dir, io::write_links_csv(dir, rows));
  }
  if (!o.quiet) print_run_summary(dir);
  std::fflush(stdout);
  if (o.plot) return run_plot(dir.string(), 5);
  return kExitOk;
}

}  // namespace formation::cli
