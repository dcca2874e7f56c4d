#include "core/catalog.hpp"

namespace formation {
namespace {

const Catalog& catalog() {
  static const Catalog c = [] {
    Catalog k;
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

}  // namespace formation
