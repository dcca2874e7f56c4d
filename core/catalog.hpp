#pragma once
/// The catalogue of every plant, tracker, trajectory, consensus-law and shape kind: each has a
/// name, its parameters (declared once, core/params.hpp) and a factory. The scenario reader and
/// writer, `formation sim`, the processes, `formation catalog` and configs/README.md all go
/// through it. Plugins (core/plugin.hpp) add kinds of their own.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/control/consensus.hpp"
#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/trajectory.hpp"

namespace formation {

/// What a plant factory gets: its parameters, and the scenario seed and robot index that seed
/// its random signals (seed 000's slip), so that every robot's disturbance is its own.
struct PlantContext {
  const Params& params;
  std::uint64_t seed = 1;
  int robot = 0;
};

struct PlantKind {
  std::string name;     // robots.plant.model
  std::string summary;  // one line, with the seed and equations
  /// The consensus order a robot with this plant needs under a tracker that makes the plant
  /// itself the integrator (seed 000's direct / feedback-linearising trackers).
  ConsensusOrder order = ConsensusOrder::kDouble;
  Params defaults;
  std::function<std::unique_ptr<Plant>(const PlantContext& context)> make;
};

/// What a tracker factory gets: its own parameters, the plant's parameters as configured (a
/// tracker uses the nominal ones and never the plant's perturbation/payload fields: the
/// controller does not know them), the plant object, and the control period. The references
/// are valid only during make(): a factory copies what it keeps.
struct TrackerContext {
  const Params& params;
  const Params& plant_params;
  const Plant& plant;
  double dt_s;
  /// The actuators' limits |u_j| <= input_max_j (robots.plant.input_max; empty: none). The
  /// plant saturates whatever the tracker asks; a tracker that integrates uses them for
  /// anti-windup.
  PlantInput input_max = PlantInput();
};

struct TrackerKind {
  std::string name;                 // robots.tracker.type
  std::string summary;              // one line, with the seed and equations
  std::vector<std::string> plants;  // plant models it can drive, the first being its default
  /// True: the robot follows a virtual double-integrator reference (consensus.order double).
  /// False: the tracker makes the plant itself the integrator (PlantKind::order).
  bool follows_reference = true;
  Params defaults;
  std::function<std::unique_ptr<Tracker>(const TrackerContext& context)> make;
};

struct TrajectoryKind {
  std::string name;  // leader.trajectory
  std::string summary;
  Params defaults;
  std::function<std::unique_ptr<Trajectory>(const Params& params)> make;
};

/// A consensus law (consensus.law). Every law gets the scenario's common consensus parameters
/// (order, kp per robot, kv, feed-forward) and adds its own; `orders` lists the consensus
/// orders it implements.
struct ConsensusLawKind {
  std::string name;  // consensus.law
  std::string summary;
  std::vector<ConsensusOrder> orders = {ConsensusOrder::kSingle, ConsensusOrder::kDouble};
  Params defaults;
  std::function<std::unique_ptr<ConsensusLaw>(const Params& params)> make;
};

/// A formation shape (formation.shape): the offsets p_iF^d of seed 000 eq. (39) for n robots.
/// make throws std::invalid_argument (the message names what is wrong) for a robot count or
/// parameters the shape does not allow.
struct ShapeKind {
  std::string name;  // formation.shape
  std::string summary;
  Params defaults;
  std::function<std::vector<Vec2>(const Params& params, int robots)> make;
};

/// The consensus order a robot with this plant and tracker needs.
ConsensusOrder required_order(const PlantKind& plant, const TrackerKind& tracker);
bool drives(const TrackerKind& tracker, const std::string& plant);

/// Kinds whose parameters are a struct P (core/params.hpp). make gets the P:
/// plant (const P&, const PlantContext&), tracker (const P&, const TrackerContext&),
/// trajectory (const P&).
template <class P, class Make>
PlantKind typed_plant_kind(std::string name, std::string summary, Make make,
                           ConsensusOrder order = ConsensusOrder::kDouble) {
  PlantKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.order = order;
  k.defaults = Params::of(P{});
  k.make = [make](const PlantContext& c) -> std::unique_ptr<Plant> {
    return make(c.params.as<P>(), c);
  };
  return k;
}

template <class P, class Make>
TrackerKind typed_tracker_kind(std::string name, std::string summary,
                               std::vector<std::string> plants, Make make) {
  TrackerKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.plants = std::move(plants);
  k.defaults = Params::of(P{});
  k.make = [make](const TrackerContext& c) -> std::unique_ptr<Tracker> {
    return make(c.params.as<P>(), c);
  };
  return k;
}

template <class P, class Make>
TrajectoryKind typed_trajectory_kind(std::string name, std::string summary, Make make) {
  TrajectoryKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.defaults = Params::of(P{});
  k.make = [make](const Params& p) -> std::unique_ptr<Trajectory> { return make(p.as<P>()); };
  return k;
}

template <class P, class Make>
ConsensusLawKind typed_consensus_law_kind(std::string name, std::string summary, Make make,
                                          std::vector<ConsensusOrder> orders = {
                                              ConsensusOrder::kSingle, ConsensusOrder::kDouble}) {
  ConsensusLawKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.orders = std::move(orders);
  k.defaults = Params::of(P{});
  k.make = [make](const Params& p) -> std::unique_ptr<ConsensusLaw> { return make(p.as<P>()); };
  return k;
}

template <class P, class Make>
ShapeKind typed_shape_kind(std::string name, std::string summary, Make make) {
  ShapeKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.defaults = Params::of(P{});
  k.make = [make](const Params& p, int robots) { return make(p.as<P>(), robots); };
  return k;
}

/// A set of kinds: what each seed module (core/seeds/seed00N_*.cpp) and each plugin adds.
/// Deques: adding kinds never moves the ones already there, so a found kind stays valid.
struct Catalog {
  std::deque<PlantKind> plants;
  std::deque<TrackerKind> trackers;
  std::deque<TrajectoryKind> trajectories;
  std::deque<ConsensusLawKind> laws;
  std::deque<ShapeKind> shapes;
};

/// Every kind: the built-in ones in a fixed order, then those of each plugin in load order.
/// Lookups return nullptr for an unknown name.
const std::deque<PlantKind>& plant_kinds();
const std::deque<TrackerKind>& tracker_kinds();
const std::deque<TrajectoryKind>& trajectory_kinds();
const std::deque<ConsensusLawKind>& consensus_law_kinds();
const std::deque<ShapeKind>& shape_kinds();
const PlantKind* find_plant_kind(const std::string& name);
const TrackerKind* find_tracker_kind(const std::string& name);
const TrajectoryKind* find_trajectory_kind(const std::string& name);
const ConsensusLawKind* find_consensus_law_kind(const std::string& name);
const ShapeKind* find_shape_kind(const std::string& name);

/// Adds kinds to the catalogue (a plugin's). All or nothing: throws std::invalid_argument,
/// naming `origin`, if a name is taken or empty, a factory is missing, a tracker names a plant
/// that does not exist, or a law implements no consensus order.
void extend_catalog(Catalog kinds, const std::string& origin);

/// Built-in kinds register themselves: a module of core/ adds its kinds in a function and ends
/// with FORMATION_BUILTIN_KINDS(rank, function); the catalogue calls every such function once,
/// by rank (then name), before its first use. The seeds' modules use ranks 0-50; a new module
/// needs only its file (and its line in core/CMakeLists.txt).
using AddKinds = void (*)(Catalog&);
bool register_builtin_kinds(int rank, const char* name, AddKinds add);
#define FORMATION_BUILTIN_KINDS(rank, add)                     \
  [[maybe_unused]] static const bool formation_builtin_##add = \
      ::formation::register_builtin_kinds(rank, #add, add)

// The seeds' modules (core/seeds/), also called by their tests on a catalogue of their own.
void add_seed000_robot_kinds(Catalog& catalog);  // point robots, unicycle, WMRs, their
                                                 // trackers, the trajectories, the linear law
void add_seed000_kinds(Catalog& catalog);        // the ADP + DOB tracker on the slip WMR
void add_seed001_kinds(Catalog& catalog);  // platform, SMC / PFSMC (+ Kanayama)
void add_seed002_kinds(Catalog& catalog);  // DC-motor WMR, MRAC / LQI
void add_seed003_kinds(Catalog& catalog);  // two-wheeled robot, computed torque, programmed motion
void add_seed003_roller_racer_kinds(Catalog& catalog);  // roller-racer, its PFL heading tracker
void add_seed004_kinds(Catalog& catalog);  // Pioneer, FL + SMC / FL + SMC + FLNN

}  // namespace formation
