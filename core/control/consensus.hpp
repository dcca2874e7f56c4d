#pragma once
/// Consensus layer of each agent (seed 000, section 4B-C).

#include <optional>
#include <span>
#include <string>

#include "core/control/state.hpp"
#include "core/formation.hpp"
#include "core/types.hpp"

namespace formation {

enum class ConsensusOrder { kSingle, kDouble };
ConsensusOrder parse_consensus_order(const std::string& name);  // "single" | "double"
const char* consensus_order_name(ConsensusOrder order);

/// Where a reference tracker's virtual double integrator (seed 000 eq. 30) starts: at the
/// robot's measured point and velocity, or at its desired state (then a pinned single robot's
/// reference is the leader's trajectory from the first step).
enum class ReferenceStart { kRobot, kDesired };
ReferenceStart parse_reference_start(const std::string& name);  // "robot" | "desired"
const char* reference_start_name(ReferenceStart start);

/// What a reference tracker follows: the consensus layer's virtual double integrator (seed 000
/// eq. 30, which rounds a path's corners) or its slot on the leader's path as given (p_d, v_d,
/// a_d of eq. 39, corners and all; the consensus command then does not shape the reference).
enum class ReferenceMode { kFiltered, kRaw };
ReferenceMode parse_reference_mode(const std::string& name);  // "filtered" | "raw"
const char* reference_mode_name(ReferenceMode mode);

struct ConsensusParams {
  ConsensusOrder order = ConsensusOrder::kSingle;
  double kp = 1.0;  // leader pinning gain (1/s for single, 1/s^2 for double)
  double kv = 2.0;  // velocity damping (1/s), double-integrator law only
  /// Adds the desired acceleration p_i^d'' to eq. (31). The seed's law has no such term and
  /// then lags any accelerating reference (circle, curve) by a constant error; with it the
  /// formation error of every agent obeys e'' = -kv e' - ((kp I + L) (x) I2) e exactly.
  bool acceleration_feedforward = true;
  ReferenceStart reference_start = ReferenceStart::kRobot;
  ReferenceMode reference = ReferenceMode::kFiltered;
};

/// What agent i knows of itself at step k: its consensus state (position and, for the
/// double-integrator law, velocity) and its desired state from eq. (39).
struct ConsensusSelf {
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  DesiredState desired;
};

/// One in-neighbour's contribution: weight a_ij, its formation error e_j = p_rj - p_rj^d, and
/// the agent's own error to pair it with in a_ij (e_j - e_i) (empty: the current e_i; the
/// symmetric-delay model pairs a delayed e_j with e_i of the same step).
struct NeighbourTerm {
  double weight = 0.0;
  Vec2 formation_error = Vec2::Zero();
  std::optional<Vec2> own_error;
};

/// Seed 000 eq. (25) (single) or eq. (31) (double, plus the optional feed-forward):
///   single: u_i = p_i^d' - kp e_i + sum_j a_ij (e_j - e_i)
///   double: u_i = [p_i^d''] - kp e_i + sum_j a_ij (e_j - e_i) - kv (v_ri - p_i^d')
/// with e_i = p_ri - p_ri^d (inside the sum: each term's own_error when given).
Vec2 consensus_input(const ConsensusParams& params, const ConsensusSelf& self,
                     std::span<const NeighbourTerm> neighbours);

/// A consensus law (a catalogue kind, consensus.law): u_i from the agent's own state and its
/// in-neighbours' terms. `common` holds the scenario's consensus parameters, with kp this
/// robot's pinning gain; a law's own parameters are its kind's. Like a tracker, a law is const
/// and keeps what changes between steps (an integral of the error, a filter) in its explicit
/// State (core/control/state.hpp), which input() advances; it is called once per step, except
/// on steps where the robot halts. The seeds' laws are stateless (an empty state).
class ConsensusLaw {
 public:
  virtual ~ConsensusLaw() = default;
  virtual ControllerState initial_state() const { return {}; }
  virtual Vec2 input(const ConsensusParams& common, const ConsensusSelf& self,
                     std::span<const NeighbourTerm> neighbours, ControllerState& state) const = 0;
};

/// The seeds' law, seed 000 eq. (25) / (31): consensus_input.
class LinearConsensusLaw final : public ConsensusLaw {
 public:
  Vec2 input(const ConsensusParams& common, const ConsensusSelf& self,
             std::span<const NeighbourTerm> neighbours, ControllerState&) const override {
    return consensus_input(common, self, neighbours);
  }
};

}  // namespace formation
