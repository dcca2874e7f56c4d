#pragma once
/// The process supervisor of `formation run`: spawns the children (each logging to its own
/// file, dying with the launcher), reaps them, kills and restarts them by PID, measures their
/// memory, and removes the shared-memory files Fast DDS leaves behind on the run's ports.

#include <sys/types.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace formation::cli {

struct Child {
  std::string name;  // plant3, agent3, leader, monitor
  std::vector<std::string> args;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  bool killed_on_purpose = false;
  bool robot() const { return name.rfind("agent", 0) == 0 || name.rfind("plant", 0) == 0; }
};

/// "was killed by signal 9 (Killed)", "exited with code 3 (timed out ...)".
std::string describe_exit(int status);

class Supervisor {
 public:
  /// log_dir: RUN_DIR/logs (child <name> logs to <name>.log); keep_stdout_of: the child whose
  /// stdout stays on the terminal (the monitor's progress lines), empty for none.
  /// ports: the range [lo, hi] of the run's Fast DDS ports (its shared-memory files).
  Supervisor(std::filesystem::path log_dir, long port_lo, long port_hi, std::string keep_stdout_of);
  ~Supervisor();  // SIGKILLs and reaps whatever still runs
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts every child in `batch`-sized groups, `pause_s` apart (no thundering herd of
  /// participants announcing at once). Returns false if a fork failed.
  bool spawn_all(std::vector<Child> children, std::size_t batch, double pause_s);
  /// Reaps exited children (non-blocking); returns the ones that exited since the last call.
  std::vector<Child*> reap();
  bool all_exited() const;
  /// Signals every live child.
  void signal_all(int sig);
  /// SIGKILLs a child (marked as on purpose) and, with restart, reaps it and starts it again
  /// with its (possibly changed) arguments.
  void kill_child(Child& c, bool restart);
  Child* find(const std::string& name);
  std::vector<Child>& children() { return children_; }
  /// PSS (KiB) of every live child, from /proc/<pid>/smaps_rollup.
  std::map<std::string, long> pss_kib() const;
  /// Removes the run's Fast DDS shared-memory port files that no live process uses (and,
  /// with segments, runs `fastdds shm clean` for the segments no process holds); returns how
  /// many port files were removed.
  /// min_age_s: leave files modified less than that long ago (another run on the same domain
  /// may be creating them this very moment).
  int clean_shared_memory(bool segments = true, double min_age_s = 0.0);

 private:
  bool spawn(Child& c);
  std::filesystem::path log_dir_;
  long port_lo_;
  long port_hi_;
  std::string keep_stdout_of_;
  std::vector<Child> children_;
};

}  // namespace formation::cli
