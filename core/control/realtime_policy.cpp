#include "core/control/realtime_policy.hpp"

#include <stdexcept>

namespace formation {

StaleNeighbourPolicy parse_stale_neighbour_policy(const std::string& name) {
  if (name == "hold") return StaleNeighbourPolicy::kHold;
  if (name == "drop") return StaleNeighbourPolicy::kDrop;
  if (name == "halt") return StaleNeighbourPolicy::kHalt;
  throw std::invalid_argument("unknown stale-neighbour policy '" + name + "' (hold | drop | halt)");
}

RealtimeInputDecision decide_realtime_inputs(const RealtimeInputAges& a, double stale_timeout_s,
                                             StaleNeighbourPolicy policy) {
  RealtimeInputDecision d;
  const auto stale = [&](double age) { return age < 0.0 || age > stale_timeout_s; };
  d.halt = stale(a.leader_s) || stale(a.plant_s) || !a.plant_in_time;
  d.neighbours.resize(a.neighbours_s.size(), NeighbourUse::kLeftOut);
  for (std::size_t j = 0; j < a.neighbours_s.size(); ++j) {
    if (!stale(a.neighbours_s[j])) {
      d.neighbours[j] = NeighbourUse::kFresh;
      continue;
    }
    ++d.stale_neighbours;
    if (policy == StaleNeighbourPolicy::kHalt) d.halt = true;
    const bool held = j < a.neighbour_held.size() && a.neighbour_held[j];
    d.neighbours[j] = policy != StaleNeighbourPolicy::kDrop && held ? NeighbourUse::kHeld
                                                                    : NeighbourUse::kLeftOut;
  }
  return d;
}

}  // namespace formation
