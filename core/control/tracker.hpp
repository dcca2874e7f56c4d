#pragma once
/// Tracking controllers: turn the consensus output u_i into plant inputs.

#include <memory>
#include <string>

#include "core/model/plants.hpp"

namespace formation {

/// A tracker maps (plant state, consensus command) to a plant input. For single-integrator
/// consensus the command is the desired velocity of the controlled point (m/s); for
/// double-integrator consensus its desired acceleration (m/s^2).
class Tracker {
 public:
  virtual ~Tracker() = default;
  virtual const char* type_name() const = 0;
  virtual PlantInput compute(double t_s, const PlantState& x, const Vec2& command) const = 0;
};

/// Point plants: the command is the plant input.
class DirectTracker final : public Tracker {
 public:
  const char* type_name() const override { return "direct"; }
  PlantInput compute(double t_s, const PlantState& x, const Vec2& command) const override;
};

/// Seed 000 eq. (28): v = S^-1 u, S = [[c, -a s], [s, a c]], so p_G' = u.
class KinematicFlTracker final : public Tracker {
 public:
  explicit KinematicFlTracker(const UnicycleParams& model) : model_(model) {}
  const char* type_name() const override { return "kinematic_fl"; }
  PlantInput compute(double t_s, const PlantState& x, const Vec2& command) const override;

 private:
  UnicycleParams model_;
};

/// Seed 000 eq. (37), closed form (derivations section 1): tau = N^-1 S^-1 (u - (S' + S B) v),
/// so p_G'' = u exactly on the dynamic WMR.
class DynamicFlTracker final : public Tracker {
 public:
  explicit DynamicFlTracker(const DynamicWmrParams& model) : model_(model) {}
  const char* type_name() const override { return "dynamic_fl"; }
  PlantInput compute(double t_s, const PlantState& x, const Vec2& command) const override;

 private:
  DynamicWmrParams model_;
};

/// Dynamic feedback linearisation of the slip WMR's nominal (slip-free) model, the seed's
/// "traditional method" on that plant: p' = S v, p'' = S' v + S M^-1 (tau - B v), so
/// tau = M S^-1 (u - S' v) + B v. Slip and disturbance are not compensated.
class SlipWmrFlTracker final : public Tracker {
 public:
  explicit SlipWmrFlTracker(const SlipWmrParams& model) : model_(model) {}
  const char* type_name() const override { return "dynamic_fl"; }
  PlantInput compute(double t_s, const PlantState& x, const Vec2& command) const override;

 private:
  SlipWmrParams model_;
};

}  // namespace formation
