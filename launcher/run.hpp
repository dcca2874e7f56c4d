#pragma once
/// `formation run`: launches the distributed system (N plants, N agents, leader, monitor) as
/// child processes, waits until every process has matched its peers, starts the run,
/// supervises the children and cleans up after them.

#include <string>
#include <vector>

namespace formation::cli {

struct RunOptions {
  std::string scenario;
  std::string out;
  std::string mode = "lockstep";
  std::string transport;  // shm | udp | lan; empty: shm, or udp for a scenario with hosts
  std::string delivery = "best-effort";  // lockstep data: best-effort | reliable
  std::string interface;
  int domain = -1;  // -1: random
  std::vector<std::string> overrides;
  /// shm/udp: "simple" (each process announces itself to the processes it shares a topic
  /// with), "server" (through a Fast DDS discovery server in the launcher) or "auto" (server
  /// from kServerFromRobots).
  std::string discovery = "auto";
  bool quiet = false;
  bool plot = false;
  double match_timeout_s = 60.0;
  double step_timeout_s = 30.0;
  std::string command_line;
  std::vector<std::string> test_drops;  // "TOPIC:STEP": that sample is lost on the wire once
  /// The live view (docs/view.md), served by the monitor: off unless view; port 0 any free one.
  bool view = false;
  int view_port = 8080;
  std::string view_address = "127.0.0.1";
  bool view_allow_remote = false;
};

/// Restarts a live view's page can ask for beyond the scenario's (each needs a participant id).
inline constexpr int kViewRestarts = 8;

/// From this many robots `--discovery auto` uses a discovery server (docs/performance.md,
/// "Discovery at scale"): below it, simple discovery limited to the graph matches as fast or
/// faster; at 100 robots it left processes unmatched where the server did not.
inline constexpr int kServerFromRobots = 50;

int run_distributed(const RunOptions& options);

}  // namespace formation::cli
