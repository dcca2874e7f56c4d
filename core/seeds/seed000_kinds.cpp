// The seed-000 kinds: point robots, the unicycle and the two wheeled mobile robots, the
// trackers that feedback-linearise them, and the leader trajectories of seed 000 section 5
// (plus the square, hexagon and growing circle that seeds 002-004 use).
#include <stdexcept>

#include "core/catalog.hpp"
#include "core/formation.hpp"
#include "core/model/plants.hpp"

namespace formation {
namespace {

/// A seed-000 tracker: no parameters of its own; it makes the plant the consensus integrator.
TrackerKind tracker(std::string name, std::string summary, std::vector<std::string> plants,
                    std::function<std::unique_ptr<Tracker>(const Plant&)> make) {
  TrackerKind k;
  k.name = std::move(name);
  k.summary = std::move(summary);
  k.plants = std::move(plants);
  k.follows_reference = false;
  k.make = [make](const TrackerContext& c) { return make(c.plant); };
  return k;
}

template <class PlantType>
const PlantType& plant_as(const Plant& plant, const char* tracker) {
  const auto* p = dynamic_cast<const PlantType*>(&plant);
  if (p == nullptr) {
    throw std::invalid_argument(std::string(tracker) + " cannot drive plant " + plant.model_name());
  }
  return *p;
}

/// triangle, square, polygon: every robot at radius_m from the centre.
struct RingShapeParams {
  double radius_m = 1.0;
  void fields(FieldVisitor& v) {
    v.number("radius_m", radius_m, Bounds::positive(),
             "distance l_i of every robot from the formation centre (m), eq. (39)");
  }
};

struct LineShapeParams {
  double spacing_m = 1.0;
  void fields(FieldVisitor& v) {
    v.number("spacing_m", spacing_m, Bounds::positive(), "distance between neighbours (m)");
  }
};

struct ExplicitShapeParams {
  std::vector<Vec2> offsets;
  void fields(FieldVisitor& v) {
    v.points("offsets", offsets, 1,
             "one offset p_iF^d [x, y] per robot (m), formation frame (x along the leader's "
             "heading)");
  }
};

/// A ring shape that needs exactly `count` robots (0: any number).
ShapeKind ring_shape(const char* name, const char* summary, Shape shape, int count) {
  return typed_shape_kind<RingShapeParams>(
      name, summary, [name, shape, count](const RingShapeParams& p, int n) {
        if (count > 0 && n != count) {
          throw std::invalid_argument(std::string(name) + " needs robots.count = " +
                                      std::to_string(count) + ", got " + std::to_string(n));
        }
        return formation_offsets(shape, n, p.radius_m, 0.0);
      });
}

}  // namespace

void add_seed000_robot_kinds(Catalog& c) {
  const auto kSingle = ConsensusOrder::kSingle;
  const auto kDouble = ConsensusOrder::kDouble;
  c.plants.push_back(typed_plant_kind<NoParams>(
      "single_integrator", "seed 000 eq. (24): p' = u (m/s)",
      [](const NoParams&, const PlantContext&) {
        return std::make_unique<SingleIntegratorPlant>();
      },
      kSingle));
  c.plants.push_back(typed_plant_kind<NoParams>(
      "double_integrator", "seed 000 eq. (30): p'' = u (m/s^2)",
      [](const NoParams&, const PlantContext&) {
        return std::make_unique<DoubleIntegratorPlant>();
      },
      kDouble));
  c.plants.push_back(typed_plant_kind<UnicycleParams>(
      "unicycle", "seed 000 eq. (2), (13): kinematic WMR, point G a_m ahead, input (Theta, Omega)",
      [](const UnicycleParams& p, const PlantContext&) {
        return std::make_unique<UnicyclePlant>(p);
      },
      kSingle));
  c.plants.push_back(typed_plant_kind<DynamicWmrParams>(
      "dynamic_wmr", "seed 000 eq. (16), (33): dynamic WMR, input wheel torques (N m)",
      [](const DynamicWmrParams& p, const PlantContext&) {
        return std::make_unique<DynamicWmrPlant>(p);
      },
      kDouble));
  c.plants.push_back(typed_plant_kind<SlipWmrSetup>(
      "slip_wmr",
      "seed 000 eq. (3)-(5), (23) corrected: dynamic WMR with wheel slip and torque disturbances",
      [](const SlipWmrSetup& p, const PlantContext& ctx) {
        // Each robot's signals draw from their own streams (16 per robot).
        const std::uint64_t base = 16u * static_cast<std::uint64_t>(ctx.robot);
        SlipSignals s;
        s.gamma_rate_right = make_signal(p.gamma_rate_right, ctx.seed, base + 0);
        s.gamma_rate_left = make_signal(p.gamma_rate_left, ctx.seed, base + 1);
        s.eta_rate = make_signal(p.eta_rate, ctx.seed, base + 2);
        s.torque_disturbance_right = make_signal(p.torque_right, ctx.seed, base + 3);
        s.torque_disturbance_left = make_signal(p.torque_left, ctx.seed, base + 4);
        return std::make_unique<SlipWmrPlant>(p.model, std::move(s));
      },
      kDouble));

  c.trackers.push_back(tracker("direct", "the command is the plant input (point robots)",
                               {"single_integrator", "double_integrator"},
                               [](const Plant&) { return std::make_unique<DirectTracker>(); }));
  c.trackers.push_back(tracker("kinematic_fl", "seed 000 eq. (28): feedback linearisation of G",
                               {"unicycle"}, [](const Plant& p) {
                                 return std::make_unique<KinematicFlTracker>(
                                     plant_as<UnicyclePlant>(p, "kinematic_fl").params());
                               }));
  c.trackers.push_back(tracker("dynamic_fl",
                               "seed 000 eq. (37): dynamic feedback linearisation (on slip_wmr: "
                               "the slip-free nominal model)",
                               {"dynamic_wmr", "slip_wmr"},
                               [](const Plant& p) -> std::unique_ptr<Tracker> {
                                 if (const auto* slip = dynamic_cast<const SlipWmrPlant*>(&p)) {
                                   return std::make_unique<SlipWmrFlTracker>(slip->params());
                                 }
                                 return std::make_unique<DynamicFlTracker>(
                                     plant_as<DynamicWmrPlant>(p, "dynamic_fl").params());
                               }));

  c.trajectories.push_back(typed_trajectory_kind<LineParams>(
      "line", "seed 000 section 5: p(t) = p0 + v t", [](const LineParams& p) {
        return std::make_unique<LineTrajectory>(p.start_m, p.velocity_mps);
      }));
  c.trajectories.push_back(typed_trajectory_kind<CircleParams>(
      "circle", "seed 000 section 5: p(t) = c + r [cos(w t + phase), sin(w t + phase)]",
      [](const CircleParams& p) {
        return std::make_unique<CircleTrajectory>(p.centre_m, p.radius_m, p.rate_radps,
                                                  p.phase_rad);
      }));
  c.trajectories.push_back(typed_trajectory_kind<NoParams>(
      "curve", "seed 000 section 5B: x = -t, y = sin(0.5 t) + 0.5 t + 1",
      [](const NoParams&) { return std::make_unique<SeedCurveTrajectory>(); }));
  c.trajectories.push_back(typed_trajectory_kind<SquareParams>(
      "square", "seed 002: square traversed counter-clockwise from its lower-left corner",
      [](const SquareParams& p) {
        return make_square_trajectory(p.centre_m, p.side_m, p.speed_mps);
      }));
  c.trajectories.push_back(typed_trajectory_kind<HexagonParams>(
      "hexagon", "seed 004: regular hexagon, first vertex at angle 0", [](const HexagonParams& p) {
        return make_hexagon_trajectory(p.centre_m, p.radius_m, p.speed_mps);
      }));
  c.trajectories.push_back(typed_trajectory_kind<GrowingCircleParams>(
      "growing_circle", "seed 003: spiral on x^2 + y^2 = c0 + c1 t",
      [](const GrowingCircleParams& p) {
        return std::make_unique<GrowingCircleTrajectory>(p.c0_m2, p.c1_m2ps, p.rate_radps,
                                                         p.phase_rad);
      }));
  c.trajectories.push_back(typed_trajectory_kind<WaypointsParams>(
      "waypoints", "constant speed along straight segments through the waypoints",
      [](const WaypointsParams& p) {
        return std::make_unique<PolylineTrajectory>(p.points_m, p.speed_mps, p.closed);
      }));

  c.shapes.push_back(ring_shape("triangle", "seed 000 eq. (39): 3 robots at phi_i = 2 pi (i-1)/3",
                                Shape::kTriangle, 3));
  c.shapes.push_back(
      ring_shape("square", "seed 000 eq. (39): 4 robots at phi_i = pi/2 (i-1)", Shape::kSquare, 4));
  c.shapes.push_back(ring_shape("polygon", "seed 000 eq. (39): n robots at phi_i = 2 pi (i-1)/n",
                                Shape::kPolygon, 0));
  c.shapes.push_back(typed_shape_kind<LineShapeParams>(
      "line", "n robots abreast along the formation y axis, centred on the leader",
      [](const LineShapeParams& p, int n) {
        return formation_offsets(Shape::kLine, n, 0.0, p.spacing_m);
      }));
  c.shapes.push_back(typed_shape_kind<ExplicitShapeParams>(
      "explicit", "the offsets as given, one per robot", [](const ExplicitShapeParams& p, int n) {
        if (static_cast<int>(p.offsets.size()) != n) {
          throw std::invalid_argument("expected " + std::to_string(n) +
                                      " offsets (robots.count), got " +
                                      std::to_string(p.offsets.size()));
        }
        return p.offsets;
      }));

  c.laws.push_back(typed_consensus_law_kind<NoParams>(
      "linear",
      "seed 000 eq. (25) (single) / (31) (double): leader pinning, neighbour coupling, damping",
      [](const NoParams&) { return std::make_unique<LinearConsensusLaw>(); }));
}

FORMATION_BUILTIN_KINDS(0, add_seed000_robot_kinds);

}  // namespace formation
