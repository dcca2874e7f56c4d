#pragma once
/// `formation sweep`: runs a scenario over a grid of parameter values and seeds, in-process
/// (`--engine sim`, parallel threads) or distributed (`--engine run`, lockstep processes),
/// resumably, and writes sweep.csv, sweep.json and plots/sweep.png.

#include <string>
#include <vector>

namespace formation::cli {

struct SweepOptions {
  std::string scenario;
  std::vector<std::string> vary;       // key=start:step:stop or key=v1,v2,...
  std::vector<std::string> overrides;  // applied to every point
  int seeds = 1;
  int jobs = 2;
  std::string engine = "sim";
  std::string out;
  std::string metric = "rms_formation_error";
  int domain_base = -1;  // run engine: domains domain_base + job slot
  bool quiet = false;
  bool plot = true;
  bool keep_runs = false;
  /// "i/n" (1 <= i <= n): run only the points p with p % n == i - 1 and write no sweep.csv;
  /// the shards' point files are merged by a run without --shard (docs/deployment.md).
  std::string shard;
  /// Sweep directories (of shards) whose finished points are taken as done; with any, a point
  /// none of them has is an error, not run here.
  std::vector<std::string> merge;
};

/// Parses "i/n" (1 <= i <= n <= 100000). Throws std::invalid_argument.
std::pair<int, int> parse_shard(const std::string& spec);

int run_sweep(const SweepOptions& options);

/// Parses "key=start:step:stop" (inclusive, tolerant to rounding) or "key=v1,v2,...".
/// Throws std::invalid_argument with the offending text.
std::pair<std::string, std::vector<std::string>> parse_vary(const std::string& spec);

}  // namespace formation::cli
