#pragma once
/// Topic names (DESIGN.md "Processes and topics"). Per-robot topics make the graph visible in
/// DDS discovery: agent i reads formation/robot<j>/agent_state only for in-neighbours j.

#include <cstdint>
#include <string>

namespace formation::dds {

inline constexpr std::uint32_t kLeaderId = 0xFFFFFFFFu;  // robot_id of the leader and "all"

inline std::string leader_topic() { return "formation/leader"; }
/// Lockstep: the leader's states in batches (process/lockstep.hpp kBatchSteps).
inline std::string leader_batch_topic() { return "formation/leader_batch"; }
inline std::string control_topic() { return "formation/control"; }
inline std::string status_topic() { return "formation/status"; }
inline std::string robot_topic(int robot, const char* leaf) {
  return "formation/robot" + std::to_string(robot) + "/" + leaf;
}
inline std::string plant_state_topic(int robot) { return robot_topic(robot, "plant_state"); }
inline std::string command_topic(int robot) { return robot_topic(robot, "command"); }
inline std::string agent_state_topic(int robot) { return robot_topic(robot, "agent_state"); }
/// Lockstep: agent i's record batches (commands, true plant states) for the monitor.
inline std::string record_topic(int robot) { return robot_topic(robot, "record"); }

}  // namespace formation::dds
