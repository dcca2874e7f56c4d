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
  return pioneer_derivative(actual, x, Vec2(u(0), u(1)));
}

PlantOutput PioneerPlant::output(double /*t_s*/, const PlantState& x) const {
  PlantOutput out;
  out.position = Vec2(x(0), x(1));
  out.velocity = pioneer_point_velocity(params_.model, x);  // kinematics: a does not change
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

PlantInput FlSmcTracker::compute(const TrackerInput& in) {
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
    : model_(model), gains_(gains), nn_(nn), weights_(flnn_initial_weights(nn)) {}

PlantInput FlSmcNnTracker::compute(const TrackerInput& in) {
  const PlantState& x = *in.x;
  const SlidingError err = sliding_error(model_, gains_, x, in.reference);

  // x' by backward difference of the measured state (heading difference wrapped).
  Eigen::Matrix<double, 5, 1> x_dot = Eigen::Matrix<double, 5, 1>::Zero();
  if (has_prev_ && in.dt_s > 0.0) {
    for (int i = 0; i < 5; ++i) x_dot(i) = (x(i) - x_prev_(i)) / in.dt_s;
    x_dot(2) = wrap_angle(x(2) - x_prev_(2)) / in.dt_s;
  }
  x_prev_ = x;
  has_prev_ = true;

  nu_hat_ = Vec2::Zero();
  if (in.t_s >= nn_.on_s) {
    FlnnInput xbar;
    xbar << x(0), x(1), wrap_angle(x(2)), x(3), x(4), x_dot, err.sigma;
    nu_hat_ = flnn_output(weights_, xbar);
    weights_ = flnn_step(weights_, nn_, xbar, err.sigma, in.dt_s);
  }
  return make_plant_input(fl_smc_input(model_, gains_, x, in.reference, err, nu_hat_));
}

// ---------------------------------------------------------------------------------------------
// Catalogue

namespace {

std::array<double, 6> six(const std::vector<double>& v, const char* key) {
  if (v.size() != 6) {
    throw std::invalid_argument(std::string("seed 004: ") + key + " needs 6 values, got " +
                                std::to_string(v.size()));
  }
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

Vec2 two(const std::vector<double>& v, const char* key) {
  if (v.size() != 2) {
    throw std::invalid_argument(std::string("seed 004: ") + key + " needs 2 values, got " +
                                std::to_string(v.size()));
  }
  return Vec2(v[0], v[1]);
}

// Only the nominal fields: the tracker does not know the payload.
PioneerModel nominal_model(const ParamValues& plant_params) {
  PioneerModel model;
  model.theta = six(plant_params.list("theta"), "theta");
  model.a_m = plant_params.get("a_m");
  if (!(model.theta[0] > 0.0) || !(model.theta[1] > 0.0) || !(model.a_m > 0.0)) {
    throw std::invalid_argument("seed 004 pioneer: theta_1 = " + std::to_string(model.theta[0]) +
                                ", theta_2 = " + std::to_string(model.theta[1]) +
                                ", a_m = " + std::to_string(model.a_m) + " must all be > 0");
  }
  return model;
}

SmcGains smc_gains(const ParamValues& p) {
  SmcGains g;
  g.kappa = two(p.list("kappa_per_s"), "kappa_per_s");
  g.gamma = two(p.list("gamma_per_s"), "gamma_per_s");
  g.kappa_sigma = two(p.list("kappa_sigma_mps2"), "kappa_sigma_mps2");
  return g;
}

std::vector<ParamField> smc_fields() {
  return {
      {"kappa_per_s",
       {2.0, 2.0},
       0.0,
       1e3,
       true,
       "kappa_1, kappa_2 (1/s): sigma' = -kappa sigma, seed 004 eq. (14); section 7.1: 2"},
      {"gamma_per_s",
       {1.0, 1.0},
       0.0,
       1e3,
       true,
       "gamma_1, gamma_2 (1/s): sigma = e' + gamma e, seed 004 eq. (10); not legible, assumed 1"},
      {"kappa_sigma_mps2",
       {0.02, 0.02},
       0.0,
       1e3,
       false,
       "kappa_sigma_1, _2 (m/s^2): switching gain, seed 004 Definition 1; not given, assumed 0.02"},
  };
}

}  // namespace

void add_seed004_kinds(Catalog& catalog) {
  const PioneerParams defaults;
  PlantKind pioneer;
  pioneer.name = "pioneer";
  pioneer.summary =
      "seed 004 eq. (1)-(3): Pioneer velocity-input model, h a ahead of the axle, payload scales "
      "theta";
  const std::vector<ParamField> pioneer_fields = {
      {"theta",
       {defaults.model.theta.begin(), defaults.model.theta.end()},
       -100.0,
       100.0,
       false,
       "theta_1..6 (s, s, s m/rad^2, 1, s/m, 1), seed 004 Table 1 (th5 sign as printed); "
       "Pioneer 3-DX: [0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768]; th1, th2 > 0"},
      {"a_m",
       {defaults.model.a_m},
       0.0,
       2.0,
       true,
       "offset (m) of the controlled point h ahead of the axle centre; not in seed 004, assumed"},
      {"payload_at_s",
       {defaults.payload_at_s},
       0.0,
       1e7,
       false,
       "time (s) from which the payload acts (seed 004 section 7.1: present the whole run)"},
      {"payload_theta_scale",
       {defaults.payload_theta_scale.begin(), defaults.payload_theta_scale.end()},
       0.0,
       100.0,
       true,
       "factors on theta_1..6 with the payload (mass: th1, th2, th3, th5; friction: th4, th6; "
       "seed 004 section 7.1, App. B); all 1 = no payload; unknown to the tracker"},
  };
  pioneer.make = [](const PlantContext& c) -> std::unique_ptr<Plant> {
    const ParamValues& p = c.params.as<ParamValues>();
    PioneerParams params;
    params.model = nominal_model(p);
    params.payload_at_s = p.get("payload_at_s");
    params.payload_theta_scale = six(p.list("payload_theta_scale"), "payload_theta_scale");
    for (double k : params.payload_theta_scale) {
      if (!(k > 0.0)) {
        throw std::invalid_argument(
            "seed 004 pioneer: payload_theta_scale entries must be > 0, got " + std::to_string(k));
      }
    }
    return std::make_unique<PioneerPlant>(params);
  };
  pioneer.defaults = Params::of(ParamValues(pioneer_fields));
  catalog.plants.push_back(std::move(pioneer));

  TrackerKind fl_smc;
  fl_smc.name = "fl_smc";
  fl_smc.summary = "seed 004 eq. (9)-(14): feedback linearisation of h + SMC on the nominal model";
  fl_smc.plants = {"pioneer"};
  fl_smc.defaults = Params::of(ParamValues(smc_fields()));
  fl_smc.make = [](const TrackerContext& ctx) -> std::unique_ptr<Tracker> {
    return std::make_unique<FlSmcTracker>(nominal_model(ctx.plant_table()), smc_gains(ctx.table()));
  };
  catalog.trackers.push_back(std::move(fl_smc));

  const FlnnParams nn_defaults;
  TrackerKind fl_smc_nn;
  fl_smc_nn.name = "fl_smc_nn";
  fl_smc_nn.summary =
      "seed 004 eq. (21)-(37): FL + SMC + two-layer tanh FLNN with e-modification, on at nn_on_s";
  fl_smc_nn.plants = {"pioneer"};
  const std::vector<ParamField> nn_fields = {
      {"nn_on_s",
       {nn_defaults.on_s},
       0.0,
       1e7,
       false,
       "time (s) the FLNN is switched on (seed 004 section 7.1: 75 s)"},
      {"hidden_neurons",
       {double(nn_defaults.hidden)},
       1.0,
       double(kFlnnMaxHidden),
       false,
       "m, hidden tanh neurons (integer; seed 004 section 7.1: 5)"},
      {"Gamma_w",
       {nn_defaults.gamma_w},
       0.0,
       1e6,
       true,
       "Gamma_w = value * I, output-layer adaptation gain, seed 004 eq. (37); not given, 20"},
      {"H",
       {nn_defaults.h_gain},
       0.0,
       1e6,
       true,
       "H = value * I, input-layer adaptation gain, seed 004 eq. (37); not given, 2"},
      {"eta",
       {nn_defaults.eta},
       0.0,
       1e3,
       false,
       "e-modification gain, seed 004 eq. (37) (\"very small\"); not given, 0.01"},
      {"w_init_std",
       {nn_defaults.w_init_std},
       0.0,
       1e3,
       false,
       "std of the random initial output weights w (seed 004: \"set randomly\")"},
      {"W_init_std",
       {nn_defaults.W_init_std},
       0.0,
       1e3,
       false,
       "std of the random initial input weights W"},
      {"nn_seed",
       {double(nn_defaults.seed)},
       0.0,
       9007199254740992.0,
       false,
       "integer seed of the initial weights (core/random.hpp)"},
  };
  std::vector<ParamField> fl_smc_nn_fields = smc_fields();
  fl_smc_nn_fields.insert(fl_smc_nn_fields.end(), nn_fields.begin(), nn_fields.end());
  fl_smc_nn.defaults = Params::of(ParamValues(fl_smc_nn_fields));
  fl_smc_nn.make = [](const TrackerContext& ctx) -> std::unique_ptr<Tracker> {
    const ParamValues& p = ctx.table();
    FlnnParams nn;
    const double hidden = p.get("hidden_neurons");
    const double seed = p.get("nn_seed");
    if (hidden != std::floor(hidden) || hidden < 1 || hidden > kFlnnMaxHidden ||
        seed != std::floor(seed) || seed < 0) {
      throw std::invalid_argument("seed 004 fl_smc_nn: hidden_neurons = " + std::to_string(hidden) +
                                  " (integer in [1, " + std::to_string(kFlnnMaxHidden) +
                                  "]), nn_seed = " + std::to_string(seed) + " (integer >= 0)");
    }
    nn.hidden = static_cast<int>(hidden);
    nn.seed = static_cast<std::uint64_t>(seed);
    nn.on_s = p.get("nn_on_s");
    nn.gamma_w = p.get("Gamma_w");
    nn.h_gain = p.get("H");
    nn.eta = p.get("eta");
    nn.w_init_std = p.get("w_init_std");
    nn.W_init_std = p.get("W_init_std");
    return std::make_unique<FlSmcNnTracker>(nominal_model(ctx.plant_table()),
                                            smc_gains(ctx.table()), nn);
  };
  catalog.trackers.push_back(std::move(fl_smc_nn));
}

}  // namespace formation
