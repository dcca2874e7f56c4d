// formation-agent --id I: robot I's controller (agents/agent.hpp).

#include "agents/agent.hpp"

int main(int argc, char** argv) {
  return formation::process::node_main(
      argc, argv, "formation-agent: one robot's controller in a Formation run", "agent", true,
      [&](const formation::process::NodeOptions& options) {
        formation::process::Node node(options, "agent" + std::to_string(options.id),
                                      static_cast<std::uint32_t>(options.id));
        formation::agent::AgentIo io(node);
        if (!io.await_start()) {
          return node.stop_requested() ? formation::process::kExitOk
                                       : formation::process::kExitTimeout;
        }
        return node.lockstep() ? formation::agent::run_lockstep(io)
                               : formation::agent::run_realtime(io);
      });
}
