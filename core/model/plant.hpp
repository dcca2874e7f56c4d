#pragma once
/// Plant interface and the fixed-step RK4 integrator.
///
/// A plant is a pure description x' = f(t, x, u): no state inside the object. The state and
/// input vectors have a small fixed capacity, so stepping never allocates.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace formation {

inline constexpr int kMaxPlantState = 12;  // idl/formation.idl PlantState.state bound
inline constexpr int kMaxPlantInput = 5;   // idl/formation.idl Command.input bound
using PlantState = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxPlantState, 1>;
using PlantInput = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxPlantInput, 1>;

/// What a robot's sensors report about its controlled point.
struct PlantOutput {
  Vec2 position = Vec2::Zero();  // controlled point (m), world frame
  Vec2 velocity = Vec2::Zero();  // its velocity (m/s), world frame
  double heading_rad = 0.0;      // body heading (0 for point plants)
};

/// A 2-entry plant input (the wheeled plants' two inputs).
inline PlantInput make_plant_input(double u0, double u1) {
  PlantInput in(2);
  in << u0, u1;
  return in;
}
inline PlantInput make_plant_input(const Vec2& u) { return make_plant_input(u(0), u(1)); }

class Plant {
 public:
  virtual ~Plant() = default;
  virtual const char* model_name() const = 0;
  virtual int state_dim() const = 0;
  virtual int input_dim() const = 0;
  /// Column names for states.csv, one per state entry / input entry, with units.
  virtual std::vector<std::string> state_names() const = 0;
  virtual std::vector<std::string> input_names() const = 0;
  /// State at rest with the controlled point at (pose.x, pose.y) and heading pose.theta.
  virtual PlantState initial_state(const Pose2& pose) const = 0;
  virtual PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const = 0;
  virtual PlantOutput output(double t_s, const PlantState& x) const = 0;
};

/// Actuator limits: each entry of u clamped to [-max_j, max_j]. An empty max is no limit.
/// Returns whether any entry was clamped. Precondition: max empty or of u's size, entries >= 0.
inline bool saturate(PlantInput& u, const PlantInput& max) {
  bool clamped = false;
  for (Eigen::Index j = 0; j < max.size() && j < u.size(); ++j) {
    if (u(j) > max(j)) {
      u(j) = max(j);
      clamped = true;
    } else if (u(j) < -max(j)) {
      u(j) = -max(j);
      clamped = true;
    }
  }
  return clamped;
}

/// Classic RK4 over [t, t + dt] in `substeps` equal sub-steps, u held constant (zero-order
/// hold). Precondition: dt > 0, substeps >= 1, sizes match the plant.
PlantState rk4_step(const Plant& plant, double t_s, const PlantState& x, const PlantInput& u,
                    double dt_s, int substeps);

}  // namespace formation
