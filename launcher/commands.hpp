#pragma once
/// The subcommands of `formation`. Each returns the process exit code:
/// 0 success, 1 runtime failure, 2 bad input (scenario, flags).

#include <filesystem>
#include <string>
#include <vector>

#include "core/metrics/metrics.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

struct SimOptions {
  std::string scenario;
  std::string out;
  std::vector<std::string> overrides;
  bool quiet = false;
  bool plot = false;
  std::string command_line;
};
int run_sim(const SimOptions& options);

int run_validate(const std::string& scenario, const std::vector<std::string>& overrides,
                 bool print_resolved);

int run_graph(const std::string& scenario, const std::vector<std::string>& overrides);

int run_plot(const std::string& run_dir, int snapshots);

/// The directory of this executable (where formation-agent and the others are).
std::filesystem::path executable_dir();

/// Where the plot scripts are: <prefix>/share/formation/tools, found from this executable's
/// own path (<prefix>/bin/formation). The build tree has the same layout (build/bin,
/// build/share/formation), so no source path is compiled in and an installed `formation` works
/// from any directory.
std::filesystem::path tools_dir();

/// Runs tools_dir()/script with Debian's python3 (or $FORMATION_PYTHON) and returns its exit
/// code; `quiet` sends the script's standard output to /dev/null.
int run_python_tool(const std::string& script, std::vector<std::string> args, const char* command,
                    bool quiet = false);

/// Prints the catalogue's plant, tracker, trajectory and consensus-law kinds with their
/// parameter tables (markdown; configs/README.md holds the built-in ones' text), after loading
/// `plugins`.
int run_catalog(const std::vector<std::string>& plugins = {});

/// Prints the scenario's JSON Schema (scenario/schema.hpp) after loading `plugins`.
int run_schema(const std::vector<std::string>& plugins = {});

/// tools/plot_compare.py on a `formation compare` directory.
int run_compare_plot(const std::string& compare_dir);

/// Refuses a scenario whose estimated memory (formation::estimate_memory_bytes) exceeds what
/// the machine has available (MemAvailable in /proc/meminfo): prints the estimate and returns
/// false. True when it fits or the machine does not say.
bool memory_fits(const scenario::Scenario& scenario);

/// Loads a scenario, refuses it if it does not fit in memory (memory_fits) and builds its
/// simulator once (core constructors check what YAML cannot); prints the error and returns
/// false for bad input.
bool load_checked(const std::string& file, const std::vector<std::string>& overrides,
                  scenario::Scenario& out);

/// One in-process run of a validated scenario into a run directory (scenario.yaml,
/// manifest.json, states.csv, metrics.csv, summary.json, links.csv), with a progress line
/// on stderr unless quiet. Throws on I/O errors.
Summary simulate_to_dir(const scenario::Scenario& scenario, const std::filesystem::path& dir,
                        const std::string& command_line, bool quiet);

}  // namespace formation::cli
