#pragma once
/// The catalogue of the seeds' plants, trackers and trajectories beyond seed 000's
/// feedback-linearised robots: each kind has a name, a parameter table and a factory. The
/// scenario reader, `formation sim`, the processes and configs/README.md all go through it.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/trajectory.hpp"

namespace formation {

struct PlantKind {
  std::string name;     // robots.plant.model
  std::string summary;  // one line, with the seed and equations
  std::vector<ParamField> fields;
  std::function<std::unique_ptr<Plant>(const ParamValues& params)> make;
};

/// What a tracker factory gets: its own parameters, the plant's parameters as configured (a
/// tracker uses the nominal ones and never the plant's perturbation/payload fields: the
/// controller does not know them), the plant object, and the control period. The references
/// are valid only during make(): a factory copies what it keeps.
struct TrackerContext {
  const ParamValues& params;
  const ParamValues& plant_params;  // empty for the seed-000 plants
  const Plant& plant;
  double dt_s;
};

struct TrackerKind {
  std::string name;                 // robots.tracker.type
  std::string summary;              // one line, with the seed and equations
  std::vector<std::string> plants;  // plant models it can drive
  std::vector<ParamField> fields;
  std::function<std::unique_ptr<Tracker>(const TrackerContext& context)> make;
};

struct TrajectoryKind {
  std::string name;  // leader.trajectory
  std::string summary;
  std::vector<ParamField> fields;
  std::function<std::unique_ptr<Trajectory>(const ParamValues& params)> make;
};

/// Every kind, in a fixed order. Lookups return nullptr for an unknown name.
const std::vector<PlantKind>& plant_kinds();
const std::vector<TrackerKind>& tracker_kinds();
const std::vector<TrajectoryKind>& trajectory_kinds();
const PlantKind* find_plant_kind(const std::string& name);
const TrackerKind* find_tracker_kind(const std::string& name);
const TrajectoryKind* find_trajectory_kind(const std::string& name);

/// Each seed module adds its kinds (core/seeds/seed00N_*.cpp).
struct Catalog {
  std::vector<PlantKind> plants;
  std::vector<TrackerKind> trackers;
  std::vector<TrajectoryKind> trajectories;
};
void add_seed000_kinds(Catalog& catalog);  // ADP + DOB tracker on the slip WMR
void add_seed001_kinds(Catalog& catalog);  // platform, SMC / PFSMC (+ Kanayama)
void add_seed002_kinds(Catalog& catalog);  // DC-motor WMR, MRAC / LQI
void add_seed003_kinds(Catalog& catalog);  // two-wheeled robot, computed torque, programmed motion
void add_seed004_kinds(Catalog& catalog);  // Pioneer, FL + SMC / FL + SMC + FLNN

}  // namespace formation
