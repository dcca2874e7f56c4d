#include "core/catalog.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace formation {
namespace {

struct Builtin {
  int rank;
  std::string name;
  AddKinds add;
};

std::vector<Builtin>& builtins() {
  static std::vector<Builtin> modules;
  return modules;
}

Catalog& catalog() {
  static Catalog c = [] {
    std::vector<Builtin> modules = builtins();
    std::sort(modules.begin(), modules.end(), [](const Builtin& a, const Builtin& b) {
      return a.rank != b.rank ? a.rank < b.rank : a.name < b.name;
    });
    Catalog k;
    for (const Builtin& m : modules) m.add(k);
    return k;
  }();
  return c;
}

template <class T>
const T* find_by_name(const std::deque<T>& kinds, const std::string& name) {
  for (const T& k : kinds) {
    if (k.name == name) return &k;
  }
  return nullptr;
}

/// Throws unless every kind of `added` has a factory and a name that neither `existing` nor
/// another of `added` has.
template <class T>
void check_new_kinds(const std::deque<T>& existing, const std::deque<T>& added, const char* what,
                     const std::string& origin) {
  std::set<std::string> names;
  for (const T& k : added) {
    const std::string where = origin + ": " + what + " '" + k.name + "'";
    if (k.name.empty()) throw std::invalid_argument(origin + ": a " + what + " kind has no name");
    if (find_by_name(existing, k.name) != nullptr || !names.insert(k.name).second) {
      throw std::invalid_argument(where + " is already in the catalogue");
    }
    if (!k.make) throw std::invalid_argument(where + " has no factory (make)");
  }
}

template <class T>
void append(std::deque<T>& to, std::deque<T>& from) {
  for (T& k : from) to.push_back(std::move(k));
}

}  // namespace

const std::deque<PlantKind>& plant_kinds() { return catalog().plants; }
const std::deque<TrackerKind>& tracker_kinds() { return catalog().trackers; }
const std::deque<TrajectoryKind>& trajectory_kinds() { return catalog().trajectories; }
const std::deque<ConsensusLawKind>& consensus_law_kinds() { return catalog().laws; }
const std::deque<ShapeKind>& shape_kinds() { return catalog().shapes; }
const PlantKind* find_plant_kind(const std::string& name) {
  return find_by_name(plant_kinds(), name);
}
const TrackerKind* find_tracker_kind(const std::string& name) {
  return find_by_name(tracker_kinds(), name);
}
const TrajectoryKind* find_trajectory_kind(const std::string& name) {
  return find_by_name(trajectory_kinds(), name);
}
const ConsensusLawKind* find_consensus_law_kind(const std::string& name) {
  return find_by_name(consensus_law_kinds(), name);
}
const ShapeKind* find_shape_kind(const std::string& name) {
  return find_by_name(shape_kinds(), name);
}

bool register_builtin_kinds(int rank, const char* name, AddKinds add) {
  builtins().push_back({rank, name, add});
  return true;
}

void extend_catalog(Catalog kinds, const std::string& origin) {
  Catalog& c = catalog();
  check_new_kinds(c.plants, kinds.plants, "plant", origin);
  check_new_kinds(c.trackers, kinds.trackers, "tracker", origin);
  check_new_kinds(c.trajectories, kinds.trajectories, "trajectory", origin);
  check_new_kinds(c.laws, kinds.laws, "consensus law", origin);
  check_new_kinds(c.shapes, kinds.shapes, "shape", origin);
  for (const TrackerKind& t : kinds.trackers) {
    if (t.plants.empty()) {
      throw std::invalid_argument(origin + ": tracker '" + t.name + "' drives no plant");
    }
    for (const std::string& p : t.plants) {
      if (find_plant_kind(p) == nullptr && find_by_name(kinds.plants, p) == nullptr) {
        throw std::invalid_argument(origin + ": tracker '" + t.name + "' drives plant '" + p +
                                    "', which is not in the catalogue");
      }
    }
  }
  for (const ConsensusLawKind& l : kinds.laws) {
    if (l.orders.empty()) {
      throw std::invalid_argument(origin + ": consensus law '" + l.name +
                                  "' implements no consensus order");
    }
  }
  append(c.plants, kinds.plants);
  append(c.trackers, kinds.trackers);
  append(c.trajectories, kinds.trajectories);
  append(c.laws, kinds.laws);
  append(c.shapes, kinds.shapes);
}

ConsensusOrder required_order(const PlantKind& plant, const TrackerKind& tracker) {
  return tracker.follows_reference ? ConsensusOrder::kDouble : plant.order;
}

bool drives(const TrackerKind& tracker, const std::string& plant) {
  return std::find(tracker.plants.begin(), tracker.plants.end(), plant) != tracker.plants.end();
}

}  // namespace formation
