#pragma once
/// Seed 004 (Boubaker et al., Mathematics 13(19) 3178, 2025): the Pioneer velocity-input model
/// (1)-(3), feedback linearisation + SMC (14) and FL + SMC + FLNN (21)-(37). Implemented from
/// ../shared/derivations/README.md, section 7 (corrected Lie derivatives and B(x)).

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/control/tracker.hpp"
#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/signal.hpp"

namespace formation {

/// Dynamic parameters theta_1..6 of seed 004 eq. (2) and the offset a (m) of the controlled point
/// h ahead of the wheel-axle centre. Units: th1, th2 (s), th3 (s m/rad^2), th4 (1), th5 (s/m),
/// th6 (1). Default: seed 004 Table 1 (Pioneer 2DX) with th5 = -0.003818 as printed (public
/// Pioneer simulators list +0.003818; the derivations keep the seed's sign, and the sign moves
/// the FL + SMC path by ~2e-5 m, tests/test_seed004.cpp). The published Pioneer 3-DX set,
/// selectable as the plant's `theta`, is kPioneer3dxTheta.
struct PioneerModel {
  std::array<double, 6> theta = {0.3037, 0.2768, -0.0004018, 0.9835, -0.003818, 1.0725};
  double a_m = 0.2;  // not in the seed: assumed (the value used with these parameters)
};

/// Pioneer 3-DX identified set, an alternative value of the plant's `theta`.
inline constexpr std::array<double, 6> kPioneer3dxTheta = {0.2604, 0.2509,  -0.000499,
                                                           0.9965, 0.00263, 1.0768};

/// The simulated robot: the nominal model and a payload that multiplies theta entry-wise by
/// payload_theta_scale from payload_at_s on (the tracker does not know it). Seed 004 section
/// 7.1: the added weight raises the mass (th1, th2, and th3, th5 ~ M b R_t, App. B), moves the
/// centre of gravity and raises the friction (th4, th6).
struct PioneerParams {
  PioneerModel model;
  double payload_at_s = 0.0;
  std::array<double, 6> payload_theta_scale = {1.5, 1.5, 1.5, 1.2, 1.5, 1.2};
  // seed 004 eq. (1)-(2): the disturbances delta_r = [delta_r1, delta_r2], delta_v, delta_w
  // (constant 0 unless configured; random ones draw from stream 16 * robot + 0..3).
  SignalSpec delta_r1;
  SignalSpec delta_r2;
  SignalSpec delta_v;
  SignalSpec delta_w;
  void fields(FieldVisitor& v) {
    v.vector("theta", model.theta, {-100.0, 100.0},
             "theta_1..6 (s, s, s m/rad^2, 1, s/m, 1), seed 004 Table 1 (th5 sign as printed); "
             "Pioneer 3-DX: [0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768]; th1, th2 > 0");
    v.number(
        "a_m", model.a_m, {0.0, 2.0, true},
        "offset (m) of the controlled point h ahead of the axle centre; not in seed 004, assumed");
    v.number("payload_at_s", payload_at_s, {0.0, 1e7},
             "time (s) from which the payload acts (seed 004 section 7.1: present the whole run)");
    v.vector(
        "payload_theta_scale", payload_theta_scale, {0.0, 100.0, true},
        "factors on theta_1..6 with the payload (mass: th1, th2, th3, th5; friction: th4, th6; "
        "seed 004 section 7.1, App. B); all 1 = no payload; unknown to the tracker");
    v.begin_group(
        "disturbance",
        "seed 004 eq. (1)-(2) disturbances, each a signal (constant 0 if absent); unknown to "
        "the tracker");
    v.signal("delta_r1_mps", delta_r1, "delta_r1 on r_x' (m/s)");
    v.signal("delta_r2_mps", delta_r2, "delta_r2 on r_y' (m/s)");
    v.signal("delta_v_mps2", delta_v, "delta_v on v' (m/s^2)");
    v.signal("delta_w_radps2", delta_w, "delta_omega on w' (rad/s^2)");
    v.end_group();
  }
};

/// The disturbance signals of seed 004 eq. (1)-(2): delta_r1, delta_r2, delta_v, delta_w.
struct PioneerDisturbance {
  Signal r1, r2, v, w;
};

/// Seed 004 eq. (1)-(3): state [r_x, r_y, Psi, v, w] (m, m, rad, m/s, rad/s), where h = (r_x, r_y)
/// is the point a ahead of the axle centre; input [u_v, u_w] (velocity commands, m/s and rad/s).
/// Output: position and velocity of h, heading Psi.
class PioneerPlant final : public Plant {
 public:
  explicit PioneerPlant(const PioneerParams& params, PioneerDisturbance disturbance = {})
      : params_(params), disturbance_(std::move(disturbance)) {}
  const PioneerParams& params() const { return params_; }
  /// theta the simulated robot has at time t (nominal, or scaled by the payload).
  std::array<double, 6> theta_at(double t_s) const;
  const char* model_name() const override { return "pioneer"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  /// h and its velocity (delta_r included), heading Psi.
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  PioneerParams params_;
  PioneerDisturbance disturbance_;
};

/// Seed 004 eq. (4) with theta and a of `model`: x' = f(x) + g u.
PlantState pioneer_derivative(const PioneerModel& model, const PlantState& x, const Vec2& u);

/// Velocity of h: L_f h = [x4 c - a x5 s, x4 s + a x5 c] (m/s).
Vec2 pioneer_point_velocity(const PioneerModel& model, const PlantState& x);

/// y'' = L_f^2 h + B(x) u (seed 004 eq. (8), App. A as corrected in the derivations).
struct PioneerLieTerms {
  Vec2 lf2h = Vec2::Zero();  // L_f^2 h (m/s^2)
  Mat2 b = Mat2::Zero();     // decoupling matrix [[c/th1, -a s/th2], [s/th1, a c/th2]]
};
PioneerLieTerms pioneer_lie_terms(const PioneerModel& model, const PlantState& x);

/// Gains of the sliding surface (10) and the SMC law (14), per output axis.
struct SmcGains {
  Vec2 kappa = Vec2(2.0, 2.0);          // 1/s; seed 004 section 7.1: kappa_1 = kappa_2 = 2
  Vec2 gamma = Vec2(1.0, 1.0);          // 1/s; not legible in the seed (derivations: 1)
  Vec2 kappa_sigma = Vec2(0.02, 0.02);  // m/s^2; not given (derivations' check value)
  void fields(FieldVisitor& v) {
    v.vec2("kappa_per_s", kappa, {0.0, 1e3, true},
           "kappa_1, kappa_2 (1/s): sigma' = -kappa sigma, seed 004 eq. (14); section 7.1: 2");
    v.vec2(
        "gamma_per_s", gamma, {0.0, 1e3, true},
        "gamma_1, gamma_2 (1/s): sigma = e' + gamma e, seed 004 eq. (10); not legible, assumed 1");
    v.vec2("kappa_sigma_mps2", kappa_sigma, {0.0, 1e3},
           "kappa_sigma_1, _2 (m/s^2): switching gain, seed 004 Definition 1; not given, assumed "
           "0.02");
  }
};

/// e = y - y_ref, e', sigma = e' + Gamma e (seed 004 eq. (9)-(10)).
struct SlidingError {
  Vec2 e = Vec2::Zero();
  Vec2 e_dot = Vec2::Zero();
  Vec2 sigma = Vec2::Zero();
};
SlidingError sliding_error(const PioneerModel& model, const SmcGains& gains, const PlantState& x,
                           const TrackingReference& ref);

/// Seed 004 eq. (21) (eq. (14) when nu_hat = 0):
/// u = B^-1 [-kappa sigma - L_f^2 h + y_ref'' - Gamma e' - nu_hat - kappa_sigma sign(sigma)].
/// With the exact model: sigma' = -kappa sigma - nu_hat - kappa_sigma sign(sigma).
Vec2 fl_smc_input(const PioneerModel& model, const SmcGains& gains, const PlantState& x,
                  const TrackingReference& ref, const SlidingError& err, const Vec2& nu_hat);

/// FL + SMC, seed 004 eq. (14) on the nominal model.
class FlSmcTracker final : public Tracker {
 public:
  FlSmcTracker(const PioneerModel& model, const SmcGains& gains) : model_(model), gains_(gains) {}
  const char* type_name() const override { return "fl_smc"; }
  bool follows_reference() const override { return true; }
  PlantInput compute(const TrackerInput& in, ControllerState& state) const override;

 private:
  PioneerModel model_;
  SmcGains gains_;
};

// ---------------------------------------------------------------------------------------------
// FLNN (seed 004 section 5-6)

inline constexpr int kFlnnInputs = 12;     // xbar = [x (5); x' (5); sigma (2)]
inline constexpr int kFlnnMaxHidden = 16;  // capacity, so that adaptation never allocates
using FlnnOutWeights = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::ColMajor, kFlnnMaxHidden, 2>;
using FlnnInWeights = Eigen::Matrix<double, kFlnnInputs, Eigen::Dynamic, Eigen::ColMajor,
                                    kFlnnInputs, kFlnnMaxHidden>;
using FlnnInput = Eigen::Matrix<double, kFlnnInputs, 1>;

/// w (m x 2, output layer) and W (b x m, input layer) of nu_hat = w^T tanh(W^T xbar) (eq. (24)).
struct FlnnWeights {
  FlnnOutWeights w;
  FlnnInWeights W;
};

struct FlnnParams {
  int hidden = 5;            // m; seed 004 section 7.1
  double gamma_w = 20.0;     // Gamma_w = gamma_w I (m x m); not given (derivations' check)
  double h_gain = 2.0;       // H = h_gain I (b x b); not given (derivations' check)
  double eta = 0.01;         // e-modification; "very small" (seed), 0.01 (derivations)
  double w_init_std = 0.01;  // initial w ~ N(0, std^2); "set randomly" (seed)
  double W_init_std = 0.1;   // initial W ~ N(0, std^2)
  std::uint64_t seed = 1;    // core/random.hpp seed of the initial weights
  double on_s = 75.0;        // FLNN switched on (seed 004 section 7.1: 75 s)
  void fields(FieldVisitor& v);  // seed004_pioneer.cpp
};

/// fl_smc_nn: the SMC gains and the network's.
struct FlSmcNnParams {
  SmcGains smc;
  FlnnParams nn;
  void fields(FieldVisitor& v) {
    smc.fields(v);
    nn.fields(v);
  }
};

/// Random initial weights from (seed, stream 0 for w, stream 1 for W).
FlnnWeights flnn_initial_weights(const FlnnParams& params);

/// nu_hat = w^T tanh(W^T xbar), seed 004 eq. (24).
Vec2 flnn_output(const FlnnWeights& weights, const FlnnInput& xbar);

/// One Euler step of the tuning laws (37) (derivations section 7, Lewis-Yesildirek-Liu with
/// e-modification), phi' = diag(1 - tanh^2(W^T xbar)):
///   w' = Gamma_w (phi - phi' W^T xbar) sigma^T - eta Gamma_w |sigma| w
///   W' = H xbar sigma^T w^T phi' - eta H |sigma| W
FlnnWeights flnn_step(const FlnnWeights& weights, const FlnnParams& params, const FlnnInput& xbar,
                      const Vec2& sigma, double dt_s);

/// FL + SMC + FLNN, seed 004 eq. (21)-(37): the NN estimate nu_hat of the lumped uncertainty
/// Delta enters (21) and adapts from params.on_s on (before: the FL + SMC law, weights frozen).
/// The NN input xbar = [x with Psi wrapped to (-pi, pi]; x' by backward difference of the
/// measured state; sigma].
/// State: the network's weights (start: flnn_initial_weights), the previous measured state for
/// the backward difference, and the last estimate nu_hat (logged; not used by the next step).
struct FlSmcNnState {
  FlnnWeights weights;
  Eigen::Matrix<double, 5, 1> x_prev = Eigen::Matrix<double, 5, 1>::Zero();
  bool has_prev = false;
  Vec2 nu_hat = Vec2::Zero();
  void fields(StateVisitor& v) {
    v.matrix("nn_w", weights.w);
    v.matrix("nn_W", weights.W);
    v.vector("x_prev", x_prev);
    v.flag("has_prev", has_prev);
    v.vector("nu_hat", nu_hat);
  }
};

class FlSmcNnTracker final : public StatefulTracker<FlSmcNnState> {
 public:
  FlSmcNnTracker(const PioneerModel& model, const SmcGains& gains, const FlnnParams& nn);
  const char* type_name() const override { return "fl_smc_nn"; }
  bool follows_reference() const override { return true; }
  FlSmcNnState initial() const override;
  PlantInput step(const TrackerInput& in, FlSmcNnState& state) const override;

 private:
  PioneerModel model_;
  SmcGains gains_;
  FlnnParams nn_;
};

}  // namespace formation
