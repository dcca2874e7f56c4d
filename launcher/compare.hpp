#pragma once
/// `formation compare DIR`: run every scenario in a directory through the in-process
/// simulator and print one table of their summaries (tracker, formation and tracking errors,
/// IAE / ISE / ITAE, control effort, chattering).

#include <string>
#include <vector>

namespace formation::cli {

struct CompareOptions {
  std::string dir;                     // directory of *.yaml scenarios (sorted by name)
  std::vector<std::string> overrides;  // --set, applied to every scenario
  std::string out;   // where runs and compare.{csv,md} go ("" = <output.dir>/compare-<utc>)
  bool plot = true;  // plots/compare.png (formation and tracking error over time)
  bool quiet = false;
  std::string command_line;
};
int run_compare(const CompareOptions& options);

}  // namespace formation::cli
