#pragma once
/// What a realtime process does with inputs that are late, missing or stale (DESIGN.md "Two
/// time modes"): the decision the agent and the plant take at every tick, from the ages of
/// their newest inputs alone, so it is tested here without DDS.

#include <string>
#include <vector>

namespace formation {

/// A stale neighbour: keep using its last state, leave its term out, or halt the robot.
enum class StaleNeighbourPolicy { kHold, kDrop, kHalt };
/// hold | drop | halt; throws std::invalid_argument otherwise.
StaleNeighbourPolicy parse_stale_neighbour_policy(const std::string& name);

/// Ages (now - release time, s) of an agent's newest inputs at a control tick; a negative age:
/// never received.
struct RealtimeInputAges {
  double leader_s = -1.0;
  double plant_s = -1.0;
  bool plant_in_time = true;         // the plant's state of this tick came within its deadline
  std::vector<double> neighbours_s;  // per in-neighbour
  std::vector<bool> neighbour_held;  // per in-neighbour: an earlier fresh state exists
};

enum class NeighbourUse { kFresh, kHeld, kLeftOut };

struct RealtimeInputDecision {
  bool halt = false;  // zero input this tick
  std::vector<NeighbourUse> neighbours;
  int stale_neighbours = 0;
};

/// The robot halts without a reference or a plant state, when either is older than
/// stale_timeout_s, or when this tick's state did not come in time; each neighbour older than
/// stale_timeout_s (or never heard) is stale and handled by the policy (hold needs an earlier
/// fresh state, otherwise the term is left out).
RealtimeInputDecision decide_realtime_inputs(const RealtimeInputAges& ages, double stale_timeout_s,
                                             StaleNeighbourPolicy policy);

/// The plant: after its first command, a command older than stale_timeout_s is not trusted
/// (the robot halts); before any command the robot stands still (not a halt).
inline bool command_is_stale(bool any_command, double command_age_s, double stale_timeout_s) {
  return any_command && command_age_s > stale_timeout_s;
}

/// A realtime agent that skipped steps (it catches up with its plant's newest state) advances
/// its tracker and virtual reference over at most kMaxCatchUpSteps periods, not over the whole
/// gap. Over a long gap the held consensus command integrates open loop: the sampled PD loop
/// of eq. (30) with kp = 1, kv = 2 loses stability from a step of about 1 s, and an overloaded
/// N = 50 run at 20 Hz diverged to 1e107 m that way. The reference then lags the wall clock by
/// the rest of the gap, and the pinning to the leader pulls it back.
inline constexpr long kMaxCatchUpSteps = 2;
inline double realtime_step_elapsed_s(long skipped_steps, double dt_s) {
  const long steps = skipped_steps < 1                  ? 1
                     : skipped_steps > kMaxCatchUpSteps ? kMaxCatchUpSteps
                                                        : skipped_steps;
  return static_cast<double>(steps) * dt_s;
}

}  // namespace formation
