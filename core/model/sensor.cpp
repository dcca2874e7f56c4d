#include "core/model/sensor.hpp"

#include <cmath>
#include <stdexcept>

#include "core/random.hpp"

namespace formation {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

double channel(const SensorChannels& c, SensorKind kind) {
  switch (kind) {
    case SensorKind::kPosition:
      return c.position_m;
    case SensorKind::kAngle:
      return c.angle_rad;
    case SensorKind::kVelocity:
      return c.velocity_mps;
    case SensorKind::kAngularVelocity:
      return c.angular_velocity_radps;
    case SensorKind::kOther:
      break;
  }
  return 0.0;
}

// Keeps the sensor's streams apart from the links' and the signals'.
constexpr std::uint64_t kSaltSensor = 0x53454e534f52ULL;  // "SENSOR"

}  // namespace

SensorKind sensor_kind(const std::string& name) {
  // Longest suffix first: "_radps" also ends in "ps", "_rad" is not "_radps".
  if (ends_with(name, "_radps")) return SensorKind::kAngularVelocity;
  if (ends_with(name, "_mps")) return SensorKind::kVelocity;
  if (ends_with(name, "_rad")) return SensorKind::kAngle;
  if (ends_with(name, "_m")) return SensorKind::kPosition;
  return SensorKind::kOther;
}

SensorModel::SensorModel(std::unique_ptr<Plant> plant, const SensorConfig& c, std::uint64_t seed,
                         int robot)
    : plant_(std::move(plant)), seed_(seed) {
  if (!plant_) throw std::invalid_argument("SensorModel: no plant");
  const std::vector<std::string> names = plant_->state_names();
  for (std::size_t e = 0; e < names.size(); ++e) {
    const SensorKind kind = sensor_kind(names[e]);
    const double sd = channel(c.noise_std, kind);
    const double q = channel(c.quantization, kind);
    if (!(sd >= 0.0) || !(q >= 0.0))
      throw std::invalid_argument("SensorModel: noise and quantization must be >= 0");
    std_.push_back(sd);
    step_.push_back(q);
    streams_.push_back(mix64(kSaltSensor ^ (static_cast<std::uint64_t>(robot) << 8 | e)));
  }
}

PlantState SensorModel::measure(long k, const PlantState& x) const {
  PlantState m = x;
  const auto index = static_cast<std::uint64_t>(k);
  for (Eigen::Index e = 0; e < m.size() && e < static_cast<Eigen::Index>(std_.size()); ++e) {
    const auto i = static_cast<std::size_t>(e);
    if (std_[i] > 0.0) m(e) += std_[i] * random_normal(seed_, streams_[i], index);
    if (step_[i] > 0.0) m(e) = step_[i] * std::round(m(e) / step_[i]);
  }
  return m;
}

}  // namespace formation
