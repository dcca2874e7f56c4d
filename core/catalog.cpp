#include "core/catalog.hpp"

#include <algorithm>

namespace formation {
namespace {

const Catalog& catalog() {
  static const Catalog c = [] {
    Catalog k;
    add_seed000_robot_kinds(k);
    add_seed000_kinds(k);
    add_seed001_kinds(k);
    add_seed002_kinds(k);
    add_seed003_kinds(k);
    add_seed004_kinds(k);
    return k;
  }();
  return c;
}

template <class T>
const T* find_by_name(const std::vector<T>& kinds, const std::string& name) {
  for (const T& k : kinds) {
    if (k.name == name) return &k;
  }
  return nullptr;
}

}  // namespace

const std::vector<PlantKind>& plant_kinds() { return catalog().plants; }
const std::vector<TrackerKind>& tracker_kinds() { return catalog().trackers; }
const std::vector<TrajectoryKind>& trajectory_kinds() { return catalog().trajectories; }
const PlantKind* find_plant_kind(const std::string& name) {
  return find_by_name(plant_kinds(), name);
}
const TrackerKind* find_tracker_kind(const std::string& name) {
  return find_by_name(tracker_kinds(), name);
}
const TrajectoryKind* find_trajectory_kind(const std::string& name) {
  return find_by_name(trajectory_kinds(), name);
}

ConsensusOrder required_order(const PlantKind& plant, const TrackerKind& tracker) {
  return tracker.follows_reference ? ConsensusOrder::kDouble : plant.order;
}

bool drives(const TrackerKind& tracker, const std::string& plant) {
  return std::find(tracker.plants.begin(), tracker.plants.end(), plant) != tracker.plants.end();
}

PlantKind table_plant_kind(std::string name, std::string summary, std::vector<ParamField> fields,
                           std::function<std::unique_ptr<Plant>(const ParamValues&)> make) {
  PlantKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.defaults = Params::of(ParamValues(fields));
  k.make = [make = std::move(make)](const PlantContext& c) {
    return make(c.params.as<ParamValues>());
  };
  return k;
}

TrackerKind table_tracker_kind(
    std::string name, std::string summary, std::vector<std::string> plants,
    std::vector<ParamField> fields,
    std::function<std::unique_ptr<Tracker>(const TrackerContext&)> make) {
  TrackerKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.plants = std::move(plants);
  k.defaults = Params::of(ParamValues(fields));
  k.make = std::move(make);
  return k;
}

TrajectoryKind table_trajectory_kind(
    std::string name, std::string summary, std::vector<ParamField> fields,
    std::function<std::unique_ptr<Trajectory>(const ParamValues&)> make) {
  TrajectoryKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.defaults = Params::of(ParamValues(fields));
  k.make = [make = std::move(make)](const Params& p) { return make(p.as<ParamValues>()); };
  return k;
}

}  // namespace formation
