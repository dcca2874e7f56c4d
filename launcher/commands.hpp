#pragma once
/// The subcommands of `formation`. Each returns the process exit code:
/// 0 success, 1 runtime failure, 2 bad input (scenario, flags).

#include <string>
#include <vector>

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

}  // namespace formation::cli
