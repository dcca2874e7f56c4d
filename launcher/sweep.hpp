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
};

int run_sweep(const SweepOptions& options);

/// Parses "key=start:step:stop" (inclusive, tolerant to rounding) or "key=v1,v2,...".
/// Throws std::invalid_argument with the offending text.
std::pair<std::string, std::vector<std::string>> parse_vary(const std::string& spec);

}  // namespace formation::cli
