#include "core/control/consensus.hpp"

#include <stdexcept>

namespace formation {

ConsensusOrder parse_consensus_order(const std::string& name) {
  if (name == "single") return ConsensusOrder::kSingle;
  if (name == "double") return ConsensusOrder::kDouble;
  throw std::invalid_argument("unknown consensus order '" + name + "' (single | double)");
}

const char* consensus_order_name(ConsensusOrder order) {
  return order == ConsensusOrder::kSingle ? "single" : "double";
}

ReferenceStart parse_reference_start(const std::string& name) {
  if (name == "robot") return ReferenceStart::kRobot;
  if (name == "desired") return ReferenceStart::kDesired;
  throw std::invalid_argument("unknown reference start '" + name + "' (robot | desired)");
}

const char* reference_start_name(ReferenceStart start) {
  return start == ReferenceStart::kRobot ? "robot" : "desired";
}

ReferenceMode parse_reference_mode(const std::string& name) {
  if (name == "filtered") return ReferenceMode::kFiltered;
  if (name == "raw") return ReferenceMode::kRaw;
  throw std::invalid_argument("unknown reference mode '" + name + "' (filtered | raw)");
}

const char* reference_mode_name(ReferenceMode mode) {
  return mode == ReferenceMode::kFiltered ? "filtered" : "raw";
}

Vec2 consensus_input(const ConsensusParams& params, const ConsensusSelf& self,
                     std::span<const NeighbourTerm> neighbours) {
  const Vec2 e_i = self.p - self.desired.p;
  Vec2 coupling = Vec2::Zero();
  for (const NeighbourTerm& n : neighbours) {
    coupling += n.weight * (n.formation_error - (n.own_error ? *n.own_error : e_i));
  }

  if (params.order == ConsensusOrder::kSingle) {
    // seed 000 eq. (25)
    return self.desired.v - params.kp * e_i + coupling;
  }
  // seed 000 eq. (31), with the optional desired-acceleration feed-forward
  Vec2 u = -params.kp * e_i + coupling - params.kv * (self.v - self.desired.v);
  if (params.acceleration_feedforward) u += self.desired.a;
  return u;
}

}  // namespace formation
