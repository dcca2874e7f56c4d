#pragma once
/// controller_state.csv (output.controller_state_every = k > 0): every agent's explicit state
/// (core/control/state.hpp) after its step, for the steps j < steps with j % k = 0, one row per
/// number: step, t_s, robot, variable, value, ordered by step, then robot, then the agent's
/// state_names() (reference.*, law.*, tracker.*). Row j holds the state the agent carries into
/// step j + 1 (a halted step leaves it as it was). `formation sim` writes it directly; in
/// `formation run` each agent appends its rows to logs/agent<i>.controller_state.csv (flushed per
/// step, so it is also the checkpoint a restarted agent restores) and the launcher merges them.

#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/control/agent.hpp"

namespace formation::io {

inline constexpr const char* kControllerStateHeader = "step,t_s,robot,variable,value";

/// Whether step k's state is written: every > 0, k < steps, k % every == 0.
inline bool controller_state_due(long k, long steps, long every) {
  return every > 0 && k < steps && k % every == 0;
}

/// Appends rows to one file (created with its header if new or empty).
class ControllerStateWriter {
 public:
  explicit ControllerStateWriter(const std::filesystem::path& file);
  ~ControllerStateWriter();
  ControllerStateWriter(const ControllerStateWriter&) = delete;
  ControllerStateWriter& operator=(const ControllerStateWriter&) = delete;

  /// The rows of one agent's state after step k; flushed when flush is true.
  void write(long k, double t_s, int robot, const AgentController& agent, bool flush = false);
  /// The rows of any named numbers (plant_state.csv: io/plant_state.hpp). Precondition:
  /// names.size() == values.size().
  void write_values(long k, double t_s, int robot, std::span<const std::string> names,
                    std::span<const double> values, bool flush = false);

 private:
  std::FILE* file_ = nullptr;
  std::vector<std::vector<std::string>> names_;  // per robot, on first use
  std::vector<double> values_;
  std::string line_;
};

/// The per-agent file of a run directory.
std::filesystem::path agent_controller_state_file(const std::filesystem::path& run_dir, int robot);

/// Merges the agents' files into run_dir/controller_state.csv in `formation sim`'s order
/// (missing files contribute nothing). Returns the number of rows written.
long merge_controller_state(const std::filesystem::path& run_dir, int robots);
/// The same for any per-robot files of these rows: file_of(i) for robots 0..robots-1 into
/// run_dir/out_name, with the header if any file exists.
long merge_robot_rows(const std::filesystem::path& run_dir, int robots, const std::string& out_name,
                      const std::function<std::filesystem::path(int)>& file_of);

/// The last complete state in an agent's file: the values of the highest step whose rows name
/// exactly `names`, in order (a block cut short by a kill is skipped). Nothing if none.
struct LoggedState {
  long step = 0;
  std::vector<double> values;
};
std::optional<LoggedState> last_logged_state(const std::filesystem::path& file,
                                             const std::vector<std::string>& names);

}  // namespace formation::io
