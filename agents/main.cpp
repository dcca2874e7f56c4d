// formation-agent --id I: robot I's controller (agents/agent.hpp).

#include <spdlog/spdlog.h>

#include "agents/agent.hpp"

int main(int argc, char** argv) {
  bool restore_state = false;
  return formation::process::node_main(
      argc, argv, "formation-agent: one robot's controller in a Formation run", "agent", true,
      [&](formation::process::NodeOptions options) {
        if (restore_state && options.mode != "realtime") {
          spdlog::error("--restore-state: only a realtime agent is restarted");
          return formation::process::kExitBadInput;
        }
        options.restore_state = restore_state;
        formation::process::Node node(options, "agent" + std::to_string(options.id),
                                      static_cast<std::uint32_t>(options.id));
        formation::agent::AgentIo io(node);
        if (!io.await_start()) {
          return node.stop_requested() ? formation::process::kExitOk
                                       : formation::process::kExitTimeout;
        }
        return node.lockstep() ? formation::agent::run_lockstep(io)
                               : formation::agent::run_realtime(io);
      },
      [&](CLI::App& app) {
        app.add_flag("--restore-state", restore_state,
                     "Realtime: start from the last controller state logged in "
                     "RUN_DIR/logs/agent<I>.controller_state.csv (a restart with "
                     "faults[].restore_state)");
      });
}
