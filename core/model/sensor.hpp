#pragma once
/// What a robot's sensors make of its true state: seeded Gaussian noise, then quantisation, on
/// every state entry a controller reads (DESIGN.md "Plants": optional sensor noise).
///
/// An entry's kind comes from the unit suffix of its name in Plant::state_names(): `_m` a
/// position, `_rad` an angle, `_mps` a linear velocity, `_radps` an angular velocity (a body
/// rate or a wheel speed). Entries with another unit are read as they are. The output the
/// controller reads (PlantOutput) is the plant's output of the measured state, so a noisy
/// heading moves a point ahead of the axle as it would on the robot.
///
/// Every draw is a pure function of (scenario seed, robot, entry, step): `formation sim`, the
/// lockstep processes and a restarted process measure alike.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/model/plant.hpp"

namespace formation {

/// One number per kind of state entry (m, rad, m/s, rad/s).
struct SensorChannels {
  double position_m = 0.0;
  double angle_rad = 0.0;
  double velocity_mps = 0.0;
  double angular_velocity_radps = 0.0;
  bool is_zero() const {
    return position_m == 0.0 && angle_rad == 0.0 && velocity_mps == 0.0 &&
           angular_velocity_radps == 0.0;
  }
};

struct SensorConfig {
  SensorChannels noise_std;     // standard deviation of the added Gaussian noise
  SensorChannels quantization;  // step q: the reading is q round(x / q); 0 = none
  bool is_ideal() const { return noise_std.is_zero() && quantization.is_zero(); }
};

enum class SensorKind { kPosition, kAngle, kVelocity, kAngularVelocity, kOther };

/// The kind of a state entry from its name's unit suffix (`x_m`, `theta_rad`, `v_mps`,
/// `omega_radps`, ...).
SensorKind sensor_kind(const std::string& state_name);

class SensorModel {
 public:
  /// plant: robot `robot`'s model (its state names and output). Precondition: c's numbers >= 0.
  SensorModel(std::unique_ptr<Plant> plant, const SensorConfig& c, std::uint64_t seed, int robot);

  /// The measured state of step k: x + noise, quantised.
  PlantState measure(long k, const PlantState& x) const;
  /// The plant's output of a (measured) state.
  PlantOutput output(double t_s, const PlantState& x) const { return plant_->output(t_s, x); }

 private:
  std::unique_ptr<Plant> plant_;
  std::uint64_t seed_;
  std::vector<std::uint64_t> streams_;  // one random stream per state entry
  std::vector<double> std_;             // per entry
  std::vector<double> step_;            // per entry, 0 = not quantised
};

}  // namespace formation
