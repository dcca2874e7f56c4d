#pragma once
/// After a `formation run`: composes summary.json from the monitor's metrics, every process's
/// stats (or, for a process that died, its last counters as the monitor heard them), the
/// links, the process events and the launcher's own facts, and writes it once; writes
/// links.csv; prints the summary.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "launcher/run.hpp"

namespace formation::cli {

struct RunFacts {
  int domain = 0;
  std::string run_id;
  long steps = 0;
  int robots = 0;
  double matched_s = 0.0;
  std::map<std::string, long> pss_kib;                       // per process, at the end of the run
  nlohmann::json process_events = nlohmann::json::array();   // kills, deaths, restarts
  nlohmann::json teardown_aborts = nlohmann::json::array();  // finished, then died in teardown
  std::vector<std::string> foreign_runs;                     // other runs seen on the domain
  /// The run clock (process/node.hpp run_clock_s) every stamp and age is on, and (several
  /// hosts) each host's measured offset to the launcher's clock.
  nlohmann::json clock = nlohmann::json::object();
};

/// A realtime run that missed more than this share of its deadlines is reported as overloaded
/// (summary.json "overloaded", and a warning on stderr).
inline constexpr double kOverloadedMissRatio = 0.05;

/// Writes summary.json and links.csv. False (with the reason) when the run produced no
/// results: no summary from the monitor, or no recorded step.
bool finish_run_dir(const std::filesystem::path& dir, const RunOptions& options,
                    const RunFacts& facts, std::string* why);

void print_run_summary(const std::filesystem::path& dir);

}  // namespace formation::cli
