#include "core/seeds/seed004_pioneer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/catalog.hpp"
#include "core/random.hpp"

namespace formation {
namespace {

double sign_of(double z) { return z > 0.0 ? 1.0 : (z < 0.0 ? -1.0 : 0.0); }  // Definition 1

Vec2 sign_of(const Vec2& z) { return Vec2(sign_of(z(0)), sign_of(z(1))); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Model

PlantState pioneer_derivative(const PioneerModel& model, const PlantState& x, const Vec2& u) {
  const auto& th = model.theta;
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = model.a_m;
  PlantState dx = PlantState::Zero(5);
  // seed 004 eq. (1)/(4), delta_r = 0
  dx(0) = x(3) * c - a * x(4) * s;
  dx(1) = x(3) * s + a * x(4) * c;
  dx(2) = x(4);
  // seed 004 eq. (2)/(4): g = [0; 0; 0; [1/th1, 0]; [0, 1/th2]], u = [u_v, u_w] (the text's
  // u = [u_w, u_v] contradicts its own g; derivations section 7)
  dx(3) = (th[2] / th[0]) * x(4) * x(4) - (th[3] / th[0]) * x(3) + u(0) / th[0];
  dx(4) = -(th[4] / th[1]) * x(3) * x(4) - (th[5] / th[1]) * x(4) + u(1) / th[1];
  return dx;
}

Vec2 pioneer_point_velocity(const PioneerModel& model, const PlantState& x) {
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = model.a_m;
  return Vec2(x(3) * c - a * x(4) * s, x(3) * s + a * x(4) * c);
}

PioneerLieTerms pioneer_lie_terms(const PioneerModel& model, const PlantState& x) {
  // seed 004 App. A, corrected (derivations section 7): the text's L_f^2 h2 has
  // x5 (x4 sin + a x5 cos) for x5 (x4 cos - a x5 sin) and "th5/th2 x5 x3" for x5 x4, and its
  // final B lost a minus sign.
  const auto& th = model.theta;
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = model.a_m;
  const double f_v = (th[2] / th[0]) * x(4) * x(4) - (th[3] / th[0]) * x(3);
  const double f_w = -(th[4] / th[1]) * x(3) * x(4) - (th[5] / th[1]) * x(4);
  const Vec2 lfh = pioneer_point_velocity(model, x);
  PioneerLieTerms terms;
  terms.lf2h(0) = -x(4) * lfh(1) + f_v * c - a * f_w * s;
  terms.lf2h(1) = x(4) * lfh(0) + f_v * s + a * f_w * c;
  terms.b << c / th[0], -a * s / th[1], s / th[0], a * c / th[1];
  return terms;
}

std::array<double, 6> PioneerPlant::theta_at(double t_s) const {
  std::array<double, 6> th = params_.model.theta;
  if (t_s >= params_.payload_at_s) {
    for (int i = 0; i < 6; ++i) th[i] *= params_.payload_theta_scale[i];
  }
  return th;
}

std::vector<std::string> PioneerPlant::state_names() const {
  return {"rx_m", "ry_m", "Psi_rad", "v_mps", "w_radps"};
}

std::vector<std::string> PioneerPlant::input_names() const { return {"u_v_mps", "u_w_radps"}; }

PlantState PioneerPlant::initial_state(const Pose2& pose) const {
  PlantState x = PlantState::Zero(5);
  x(0) = pose.x;
  x(1) = pose.y;
  x(2) = pose.theta;
  return x;
}

PlantState PioneerPlant::derivative(double t_s, const PlantState& x, const PlantInput& u) const {
  PioneerModel actual = params_.model;
  actual.theta = theta_at(t_s);
  PlantState dx = pioneer_derivative(actual, x, Vec2(u(0), u(1)));
  // seed 004 eq. (1)-(2): + delta_r, delta_v, delta_omega (an absent one adds nothing, not
  // even the sign of a zero)
  auto add = [&](int i, const Signal& d) {
    if (!d.is_zero()) dx(i) += d.eval(t_s).value;
  };
  add(0, disturbance_.r1);
  add(1, disturbance_.r2);
  add(3, disturbance_.v);
  add(4, disturbance_.w);
  return dx;
}

PlantOutput PioneerPlant::output(double t_s, const PlantState& x) const {
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  // kinematics (a does not change) plus delta_r: the velocity h has
  out.velocity = pioneer_point_velocity(params_.model, x);
  if (!disturbance_.r1.is_zero()) out.velocity(0) += disturbance_.r1.eval(t_s).value;
  if (!disturbance_.r2.is_zero()) out.velocity(1) += disturbance_.r2.eval(t_s).value;
  out.heading_rad = x(2);
  return out;
}

// ---------------------------------------------------------------------------------------------
// FL + SMC

SlidingError sliding_error(const PioneerModel& model, const SmcGains& gains, const PlantState& x,
                           const TrackingReference& ref) {
  SlidingError err;
  err.e = Vec2(x(0), x(1)) - ref.p;  // seed 004 eq. (9)
  err.e_dot = pioneer_point_velocity(model, x) - ref.v;
  err.sigma = err.e_dot + gains.gamma.cwiseProduct(err.e);  // seed 004 eq. (10)
  return err;
}

Vec2 fl_smc_input(const PioneerModel& model, const SmcGains& gains, const PlantState& x,
                  const TrackingReference& ref, const SlidingError& err, const Vec2& nu_hat) {
  // seed 004 eq. (14)/(21); (25) prints kappa_i e_i' where gamma_i e_i' is meant (derivations).
  const PioneerLieTerms terms = pioneer_lie_terms(model, x);
  const Vec2 u_sigma = gains.kappa_sigma.cwiseProduct(sign_of(err.sigma));  // Definition 1
  const Vec2 desired = -gains.kappa.cwiseProduct(err.sigma) - terms.lf2h + ref.a -
                       gains.gamma.cwiseProduct(err.e_dot) - nu_hat - u_sigma;
  // B^-1 = [[th1 c, th1 s], [-th2 s/a, th2 c/a]], det B = a/(th1 th2) (derivations section 7)
  const auto& th = model.theta;
  const double c = std::cos(x(2));
  const double s = std::sin(x(2));
  const double a = model.a_m;
  return Vec2(th[0] * (c * desired(0) + s * desired(1)),
              th[1] * (-s * desired(0) + c * desired(1)) / a);
}

PlantInput FlSmcTracker::compute(const TrackerInput& in, ControllerState&) const {
  const PlantState& x = *in.x;
  const SlidingError err = sliding_error(model_, gains_, x, in.reference);
  return make_plant_input(fl_smc_input(model_, gains_, x, in.reference, err, Vec2::Zero()));
}

// ---------------------------------------------------------------------------------------------
// FLNN

FlnnWeights flnn_initial_weights(const FlnnParams& params) {
  const int m = params.hidden;
  FlnnWeights weights;
  weights.w.resize(m, 2);
  weights.W.resize(kFlnnInputs, m);
  std::uint64_t k = 0;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < m; ++i)
      weights.w(i, j) = params.w_init_std * random_normal(params.seed, 0, k++);
  }
  k = 0;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < kFlnnInputs; ++i) {
      weights.W(i, j) = params.W_init_std * random_normal(params.seed, 1, k++);
    }
  }
  return weights;
}

Vec2 flnn_output(const FlnnWeights& weights, const FlnnInput& xbar) {
  // seed 004 eq. (24)
  const Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kFlnnMaxHidden, 1> phi =
      (weights.W.transpose() * xbar).array().tanh().matrix();
  return weights.w.transpose() * phi;
}

FlnnWeights flnn_step(const FlnnWeights& weights, const FlnnParams& params, const FlnnInput& xbar,
                      const Vec2& sigma, double dt_s) {
  // seed 004 eq. (37) as read in the derivations (section 7), Gamma_w = gamma_w I, H = h_gain I.
  using Hidden = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kFlnnMaxHidden, 1>;
  const Hidden z = weights.W.transpose() * xbar;
  const Hidden phi = z.array().tanh().matrix();
  const Hidden dphi = (1.0 - phi.array().square()).matrix();  // diagonal of phi'
  const double sigma_norm = sigma.norm();

  const Hidden phi_term = phi - dphi.cwiseProduct(z);  // phi - phi' W^T xbar
  const FlnnOutWeights w_dot =
      params.gamma_w * (phi_term * sigma.transpose() - params.eta * sigma_norm * weights.w);
  const Hidden back = dphi.cwiseProduct(weights.w * sigma);  // phi'^T w sigma
  const FlnnInWeights W_dot =
      params.h_gain * (xbar * back.transpose() - params.eta * sigma_norm * weights.W);

  FlnnWeights next;
  next.w = weights.w + dt_s * w_dot;
  next.W = weights.W + dt_s * W_dot;
  return next;
}

FlSmcNnTracker::FlSmcNnTracker(const PioneerModel& model, const SmcGains& gains,
                               const FlnnParams& nn)
    : model_(model), gains_(gains), nn_(nn) {}

FlSmcNnState FlSmcNnTracker::initial() const {
  FlSmcNnState s;
  s.weights = flnn_initial_weights(nn_);
  return s;
}

PlantInput FlSmcNnTracker::step(const TrackerInput& in, FlSmcNnState& s) const {
  const PlantState& x = *in.x;
  const SlidingError err = sliding_error(model_, gains_, x, in.reference);

  // x' by backward difference of the measured state (heading difference wrapped).
  Eigen::Matrix<double, 5, 1> x_dot = Eigen::Matrix<double, 5, 1>::Zero();
  if (s.has_prev && in.dt_s > 0.0) {
    for (int i = 0; i < 5; ++i) x_dot(i) = (x(i) - s.x_prev(i)) / in.dt_s;
    x_dot(2) = wrap_angle(x(2) - s.x_prev(2)) / in.dt_s;
  }
  s.x_prev = x.head<5>();
  s.has_prev = true;

  s.nu_hat = Vec2::Zero();
  if (in.t_s >= nn_.on_s) {
    FlnnInput xbar;
    xbar << x(0), x(1), wrap_angle(x(2)), x(3), x(4), x_dot, err.sigma;
    s.nu_hat = flnn_output(s.weights, xbar);
    s.weights = flnn_step(s.weights, nn_, xbar, err.sigma, in.dt_s);
  }
  return make_plant_input(fl_smc_input(model_, gains_, x, in.reference, err, s.nu_hat));
}

void FlnnParams::fields(FieldVisitor& v) {
  v.number("nn_on_s", on_s, {0.0, 1e7},
           "time (s) the FLNN is switched on (seed 004 section 7.1: 75 s)");
  long m = hidden;  // int and uint64 members, visited as long
  v.integer("hidden_neurons", m, {1.0, double(kFlnnMaxHidden)},
            "m, hidden tanh neurons (integer; seed 004 section 7.1: 5)");
  hidden = static_cast<int>(m);
  v.number("Gamma_w", gamma_w, {0.0, 1e6, true},
           "Gamma_w = value * I, output-layer adaptation gain, seed 004 eq. (37); not given, 20");
  v.number("H", h_gain, {0.0, 1e6, true},
           "H = value * I, input-layer adaptation gain, seed 004 eq. (37); not given, 2");
  v.number("eta", eta, {0.0, 1e3},
           "e-modification gain, seed 004 eq. (37) (\"very small\"); not given, 0.01");
  v.number("w_init_std", w_init_std, {0.0, 1e3},
           "std of the random initial output weights w (seed 004: \"set randomly\")");
  v.number("W_init_std", W_init_std, {0.0, 1e3}, "std of the random initial input weights W");
  long s = static_cast<long>(seed);
  v.integer("nn_seed", s, {0.0, 9007199254740992.0},
            "integer seed of the initial weights (core/random.hpp)");
  seed = static_cast<std::uint64_t>(s);
}

// ---------------------------------------------------------------------------------------------
// Catalogue

namespace {

// Only the nominal fields: the tracker does not know the payload.
PioneerModel nominal_model(const PioneerParams& p) {
  const PioneerModel& model = p.model;
  if (!(model.theta[0] > 0.0) || !(model.theta[1] > 0.0) || !(model.a_m > 0.0)) {
    throw std::invalid_argument("seed 004 pioneer: theta_1 = " + std::to_string(model.theta[0]) +
                                ", theta_2 = " + std::to_string(model.theta[1]) +
                                ", a_m = " + std::to_string(model.a_m) + " must all be > 0");
  }
  return model;
}

}  // namespace

void add_seed004_kinds(Catalog& catalog) {
  catalog.plants.push_back(typed_plant_kind<PioneerParams>(
      "pioneer",
      "seed 004 eq. (1)-(3): Pioneer velocity-input model, h a ahead of the axle, payload scales "
      "theta",
      [](const PioneerParams& p, const PlantContext& ctx) {
        nominal_model(p);  // checks theta_1, theta_2, a_m
        for (double k : p.payload_theta_scale) {
          if (!(k > 0.0)) {
            throw std::invalid_argument(
                "seed 004 pioneer: payload_theta_scale entries must be > 0, got " +
                std::to_string(k));
          }
        }
        const std::uint64_t base = 16u * static_cast<std::uint64_t>(ctx.robot);
        PioneerDisturbance d{make_signal(p.delta_r1, ctx.seed, base + 0),
                             make_signal(p.delta_r2, ctx.seed, base + 1),
                             make_signal(p.delta_v, ctx.seed, base + 2),
                             make_signal(p.delta_w, ctx.seed, base + 3)};
        return std::make_unique<PioneerPlant>(p, std::move(d));
      }));
  catalog.trackers.push_back(typed_tracker_kind<SmcGains>(
      "fl_smc", "seed 004 eq. (9)-(14): feedback linearisation of h + SMC on the nominal model",
      {"pioneer"}, [](const SmcGains& g, const TrackerContext& ctx) {
        return std::make_unique<FlSmcTracker>(nominal_model(ctx.plant_params.as<PioneerParams>()),
                                              g);
      }));
  catalog.trackers.push_back(typed_tracker_kind<FlSmcNnParams>(
      "fl_smc_nn",
      "seed 004 eq. (21)-(37): FL + SMC + two-layer tanh FLNN with e-modification, on at nn_on_s",
      {"pioneer"}, [](const FlSmcNnParams& p, const TrackerContext& ctx) {
        return std::make_unique<FlSmcNnTracker>(nominal_model(ctx.plant_params.as<PioneerParams>()),
                                                p.smc, p.nn);
      }));
}

FORMATION_BUILTIN_KINDS(50, add_seed004_kinds);

}  // namespace formation
