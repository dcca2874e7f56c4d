#include "launcher/supervisor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <thread>

#include "process/node.hpp"

namespace formation::cli {

namespace fs = std::filesystem;

namespace {

/// In a forked child, before exec: every descriptor above stderr closes at exec, so the
/// launcher's DDS sockets (the discovery server's ports) and shared-memory files do not live on
/// in the processes it starts.
void close_inherited_descriptors() {
  if (close_range(3, ~0U, CLOSE_RANGE_CLOEXEC) == 0) return;
  for (int fd = 3; fd < 65536; ++fd) fcntl(fd, F_SETFD, FD_CLOEXEC);  // kernels before 5.11
}

}  // namespace

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    std::string why;
    switch (code) {
      case process::kExitFailure:
        why = " (runtime failure)";
        break;
      case process::kExitBadInput:
        why = " (bad input)";
        break;
      case process::kExitTimeout:
        why = " (timed out waiting for peers or inputs)";
        break;
      case 127:
        why = " (could not be started)";
        break;
      default:
        break;
    }
    return "exited with code " + std::to_string(code) + why;
  }
  return "ended with status " + std::to_string(status);
}

namespace {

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
      if (pos == std::string::npos) continue;
      const auto deleted = line.find(" (deleted)");
      used.insert(
          line.substr(pos, deleted == std::string::npos ? std::string::npos : deleted - pos));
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

long pss_of(pid_t pid) {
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

}  // namespace

Supervisor::Supervisor(fs::path log_dir, long port_lo, long port_hi, std::string keep_stdout_of)
    : log_dir_(std::move(log_dir)),
      port_lo_(port_lo),
      port_hi_(port_hi),
      keep_stdout_of_(std::move(keep_stdout_of)) {}

Supervisor::~Supervisor() {
  for (auto& c : children_) {
    if (c.exited || c.pid <= 0) continue;
    kill(c.pid, SIGKILL);
    waitpid(c.pid, &c.status, 0);
    c.exited = true;
  }
}

bool Supervisor::spawn(Child& c) {
  const fs::path log = log_dir_ / (c.name + ".log");
  const bool keep_stdout = c.name == keep_stdout_of_;
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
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
    close_inherited_descriptors();
    std::vector<char*> argv;
    for (const auto& a : c.args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "cannot exec %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  c.pid = pid;
  c.exited = false;
  return true;
}

bool Supervisor::spawn_all(std::vector<Child> children, std::size_t batch, double pause_s) {
  children_ = std::move(children);
  for (std::size_t i = 0; i < children_.size(); ++i) {
    if (i > 0 && batch > 0 && i % batch == 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(pause_s));
    }
    if (!spawn(children_[i])) return false;
  }
  return true;
}

std::vector<Child*> Supervisor::reap() {
  std::vector<Child*> out;
  for (auto& c : children_) {
    if (c.exited) continue;
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
      c.exited = true;
      c.status = st;
      out.push_back(&c);
    }
  }
  return out;
}

bool Supervisor::all_exited() const {
  for (const auto& c : children_) {
    if (!c.exited) return false;
  }
  return true;
}

void Supervisor::signal_all(int sig) {
  for (auto& c : children_) {
    if (!c.exited) kill(c.pid, sig);
  }
}

void Supervisor::kill_child(Child& c, bool restart) {
  if (!c.exited) {
    c.killed_on_purpose = true;
    kill(c.pid, SIGKILL);
    if (restart) {
      waitpid(c.pid, &c.status, 0);
      c.exited = true;
    }
  }
  if (!restart) return;
  c.killed_on_purpose = false;
  // The caller gives the new process a participant id of its own (launcher/run.cpp), so it
  // opens new ports: the dead process's port files stay untouched (peers may still push into
  // them) until the run's clean-up at the end.
  spawn(c);
}

Child* Supervisor::find(const std::string& name) {
  for (auto& c : children_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::map<std::string, long> Supervisor::pss_kib() const {
  std::map<std::string, long> out;
  for (const auto& c : children_) {
    if (c.exited) continue;
    const long kib = pss_of(c.pid);
    if (kib >= 0) out[c.name] = kib;
  }
  return out;
}

int Supervisor::clean_shared_memory(bool segments, double min_age_s) {
  // `fastdds shm clean` removes the segments no live process holds (safe next to other runs).
  if (segments && fs::exists("/usr/bin/fastdds")) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int fd = open((log_dir_ / "launcher.log").c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
      }
      close_inherited_descriptors();
      execl("/usr/bin/fastdds", "fastdds", "shm", "clean", static_cast<char*>(nullptr));
      _exit(127);
    }
    int status = 0;
    if (pid > 0) waitpid(pid, &status, 0);
  }
  // The run's port files (fastrtps_port<P>, its locks, sem.*_mutex) that no live process
  // uses: the ports are this run's own (dds/ids.hpp), so what is left of them is ours.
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
    if (port < port_lo_ || port > port_hi_ || used.count(e.path().string()) != 0) continue;
    std::error_code time_ec;
    const auto modified = fs::last_write_time(e.path(), time_ec);
    if (time_ec ||
        fs::file_time_type::clock::now() - modified < std::chrono::duration<double>(min_age_s))
      continue;
    std::error_code rm_ec;
    if (fs::remove(e.path(), rm_ec)) ++removed;
  }
  return removed;
}

}  // namespace formation::cli
