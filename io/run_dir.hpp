#pragma once
/// The run directory (DESIGN.md "Outputs"): scenario.yaml (resolved), manifest.json,
/// states.csv, metrics.csv, summary.json, logs/, plots/. `formation sim` and the monitor of
/// `formation run` both write it through RunRecorder, so every tool reads either.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/metrics/metrics.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/scenario.hpp"

namespace formation::io {

/// runs/<name>-<utc>/ under base (a numeric suffix avoids collisions), or exactly `out` when
/// given. Refuses a directory that already holds a run (manifest.json). Creates logs/, plots/.
std::filesystem::path create_run_dir(const std::string& base, const std::string& name,
                                     const std::string& out);

/// UTC time as 20261213T001500Z.
std::string utc_stamp(std::chrono::system_clock::time_point t);

/// Shortest decimal text that reads back to the same double (std::to_chars).
std::string format_double(double v);

struct RunInfo {
  std::string mode;     // sim | lockstep | realtime
  std::string command;  // the command line
  std::vector<std::string> plant_models;
  std::vector<std::vector<std::string>> input_names;
  std::vector<std::vector<std::string>> state_names;
};

/// Writes one run. Lifetime: construct (writes scenario.yaml, manifest.json, CSV headers),
/// record() every step, finish() once (writes summary.json).
class RunRecorder {
 public:
  RunRecorder(std::filesystem::path dir, const scenario::Scenario& scenario, const RunInfo& info);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  /// Adds a step to the metrics; writes its CSV rows when write_rows. `applied` is false for
  /// the final state, whose inputs are never applied.
  void record(const StepRecord& step, bool write_rows, bool applied);
  /// Flushes the CSVs and writes summary.json with wall_time_s; returns the summary.
  Summary finish(double wall_time_s);

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::FILE* states_ = nullptr;
  std::FILE* metrics_ = nullptr;
  MetricsAccumulator accumulator_;
  std::vector<PlantInput> inputs_;
  std::string line_;
};

/// One row of links.csv: an in-link of an agent (a neighbour's agent_state).
struct LinkRow {
  int from = 0;
  int to = 0;
  std::uint64_t sent = 0;
  std::uint64_t delivered = 0;
  std::uint64_t dropped = 0;
  std::uint64_t delayed = 0;
  double age_mean_s = 0.0;
  double age_p50_s = 0.0;
  double age_p99_s = 0.0;
};
/// Writes links.csv and returns the aggregate {delivery_ratio, age_mean_s, age_p99_s} for
/// summary.json (age_p99_s: the worst link's p99).
struct LinkTotals {
  double delivery_ratio = 1.0;
  double age_mean_s = 0.0;
  double age_p99_s = 0.0;
};
LinkTotals write_links_csv(const std::filesystem::path& dir, const std::vector<LinkRow>& rows);
/// The same for every in-link of a finished simulation, row by row (no row is kept: a complete
/// graph of 1000 robots has a million links).
LinkTotals write_links_csv(const std::filesystem::path& dir, const Simulator& sim, double dt_s);
/// Adds delivery_ratio, age_mean_s, age_p99_s to RUN_DIR/summary.json.
void add_link_totals(const std::filesystem::path& dir, const LinkTotals& totals);
/// Rows of every in-link of a finished simulation.
std::vector<LinkRow> link_rows(const Simulator& sim, double dt_s);

/// summary.json text for a summary (keys documented in configs/README.md).
std::string summary_json(const Summary& summary, double wall_time_s);

}  // namespace formation::io
