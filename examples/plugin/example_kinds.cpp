// An example plugin: one tracker and one consensus law, each with its parameters declared
// once. `formation catalog --plugin libexample_kinds.so` lists them; scenario.yaml uses them.
#include <memory>

#include "core/plugin.hpp"  // installed in <prefix>/include/formation

namespace {

using formation::Bounds;
using formation::FieldVisitor;
using formation::Vec2;

/// PD tracking of the agent's virtual double-integrator reference on a double-integrator
/// robot: u = a_r + kp (p_r - p) + kd (v_r - v). The tracking error then obeys
/// e'' + kd e' + kp e = 0, stable for kp, kd > 0.
struct PdParams {
  double kp_1ps2 = 9.0;
  double kd_1ps = 6.0;
  void fields(FieldVisitor& v) {
    v.number("kp_1ps2", kp_1ps2, Bounds::positive(), "position gain (1/s^2)");
    v.number("kd_1ps", kd_1ps, Bounds::positive(), "velocity gain (1/s)");
  }
};

class PdTracker final : public formation::Tracker {
 public:
  explicit PdTracker(const PdParams& p) : p_(p) {}
  const char* type_name() const override { return "pd_reference"; }
  bool follows_reference() const override { return true; }
  // Stateless: the state argument is empty (see StatefulTracker for a tracker with state).
  formation::PlantInput compute(const formation::TrackerInput& in,
                                formation::ControllerState&) const override {
    const formation::TrackingReference& r = in.reference;
    const Vec2 u =
        r.a + p_.kp_1ps2 * (r.p - in.output.position) + p_.kd_1ps * (r.v - in.output.velocity);
    return formation::make_plant_input(u);
  }

 private:
  PdParams p_;
};

/// The linear law (seed 000 eq. 25 / 31) with its output limited to a norm: an actuator
/// limit on the consensus command.
struct SaturatedParams {
  double max_norm = 0.5;
  void fields(FieldVisitor& v) {
    v.number("max_norm", max_norm, Bounds::positive(),
             "largest |u_i| (m/s with single-integrator consensus, m/s^2 with double)");
  }
};

class SaturatedLaw final : public formation::ConsensusLaw {
 public:
  explicit SaturatedLaw(const SaturatedParams& p) : p_(p) {}
  Vec2 input(const formation::ConsensusParams& common, const formation::ConsensusSelf& self,
             std::span<const formation::NeighbourTerm> neighbours,
             formation::ControllerState&) const override {
    const Vec2 u = formation::consensus_input(common, self, neighbours);
    const double norm = u.norm();
    return norm > p_.max_norm ? Vec2(u * (p_.max_norm / norm)) : u;
  }

 private:
  SaturatedParams p_;
};

}  // namespace

FORMATION_PLUGIN(catalog) {
  catalog.trackers.push_back(formation::typed_tracker_kind<PdParams>(
      "pd_reference", "example plugin: PD tracking of the virtual reference, u = a + kp e + kd e'",
      {"double_integrator"}, [](const PdParams& p, const formation::TrackerContext&) {
        return std::make_unique<PdTracker>(p);
      }));
  catalog.laws.push_back(formation::typed_consensus_law_kind<SaturatedParams>(
      "saturated", "example plugin: the linear law with |u_i| limited to max_norm",
      [](const SaturatedParams& p) { return std::make_unique<SaturatedLaw>(p); }));
}
