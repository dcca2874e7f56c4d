#pragma once
/// The robot models of seed 000 (implemented from ../shared/derivations/README.md, sections 1-2).

#include <array>

#include "core/model/plant.hpp"
#include "core/params.hpp"
#include "core/signal.hpp"

namespace formation {

/// Seed 000 eq. (24): p' = u. State [x, y] (m), input [v_x, v_y] (m/s).
class SingleIntegratorPlant final : public Plant {
 public:
  const char* model_name() const override { return "single_integrator"; }
  int state_dim() const override { return 2; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;
};

/// Seed 000 eq. (30): p' = v, v' = u. State [x, y, v_x, v_y], input [a_x, a_y] (m/s^2).
class DoubleIntegratorPlant final : public Plant {
 public:
  const char* model_name() const override { return "double_integrator"; }
  int state_dim() const override { return 4; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;
};

/// Seed 000 eq. (2)/(13): kinematic unicycle whose controlled point G is a (m) ahead of the
/// axle midpoint M. State [x_G, y_G, theta], input [Theta (m/s), Omega (rad/s)].
struct UnicycleParams {
  double a_m = 0.1;  // offset of G ahead of M; must be nonzero for eq. (28)
  void fields(FieldVisitor& v) {
    v.number("a_m", a_m, Bounds::positive(), "point G ahead of the axle midpoint M (m), eq. (2)");
  }
};
class UnicyclePlant final : public Plant {
 public:
  explicit UnicyclePlant(const UnicycleParams& params) : params_(params) {}
  const UnicycleParams& params() const { return params_; }
  const char* model_name() const override { return "unicycle"; }
  int state_dim() const override { return 3; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  UnicycleParams params_;
};

/// Seed 000 eq. (16)/(33): dynamic WMR without slip, M v0' + Bbar v0 = E tau, with the
/// corrected denominator I_G + m_G a^2. State [x_G, y_G, theta, Theta, Omega],
/// input [tau_R, tau_L] (N m).
struct DynamicWmrParams {
  double m_G_kg = 10.0;
  double I_G_kgm2 = 0.6;
  double a_m = 0.1;  // G ahead of M
  double b_m = 0.2;  // half track
  double r_m = 0.05;  // wheel radius
  void fields(FieldVisitor& v) {
    v.number("m_G_kg", m_G_kg, Bounds::positive(), "mass (kg), eq. (16)");
    v.number("I_G_kgm2", I_G_kgm2, Bounds::positive(), "inertia about G (kg m^2), eq. (16)");
    v.number("a_m", a_m, Bounds::positive(), "G ahead of the axle midpoint M (m)");
    v.number("b_m", b_m, Bounds::positive(), "half track (m)");
    v.number("r_m", r_m, Bounds::positive(), "wheel radius (m)");
  }
};
class DynamicWmrPlant final : public Plant {
 public:
  explicit DynamicWmrPlant(const DynamicWmrParams& params) : params_(params) {}
  const DynamicWmrParams& params() const { return params_; }
  const char* model_name() const override { return "dynamic_wmr"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  DynamicWmrParams params_;
};

/// Exogenous slip and disturbance of the slip WMR, all functions of time only.
struct SlipSignals {
  Signal gamma_rate_right;  // gamma_R' (m/s), longitudinal slip rate, right wheel
  Signal gamma_rate_left;   // gamma_L' (m/s)
  Signal eta_rate;          // eta' (m/s), lateral slip rate of M
  Signal torque_disturbance_right;  // tau_d (N m) of eq. (23): v' = M^-1 (tau - ... - tau_d)
  Signal torque_disturbance_left;
};

/// Seed 000 eq. (3)-(5), (23) as corrected (derivations section 2: D gamma' term, Q with
/// r/(4b^2) and m_W r, C = -(r/2)(m_G + 2 m_W) omega [1, 1]). State
/// [x_G, y_G, theta, phi_R', phi_L'] (m, m, rad, rad/s, rad/s), input [tau_R, tau_L] (N m).
struct SlipWmrParams {
  double m_G_kg = 10.0;
  double I_G_kgm2 = 0.5;
  double m_W_kg = 0.5;
  double I_W_kgm2 = 2.5e-3;  // wheel about its axle
  double I_D_kgm2 = 1.25e-3;  // wheel about its diameter
  double a_m = 0.05;
  double b_m = 0.15;
  double r_m = 0.05;
  void fields(FieldVisitor& v) {
    v.number("m_G_kg", m_G_kg, Bounds::positive(), "body mass (kg), eq. (23)");
    v.number("I_G_kgm2", I_G_kgm2, Bounds::positive(), "body inertia about G (kg m^2)");
    v.number("m_W_kg", m_W_kg, Bounds::non_negative(), "wheel mass (kg)");
    v.number("I_W_kgm2", I_W_kgm2, Bounds::non_negative(), "wheel inertia about its axle (kg m^2)");
    v.number("I_D_kgm2", I_D_kgm2, Bounds::non_negative(),
             "wheel inertia about its diameter (kg m^2)");
    v.number("a_m", a_m, Bounds::positive(), "G ahead of the axle midpoint M (m)");
    v.number("b_m", b_m, Bounds::positive(), "half track (m)");
    v.number("r_m", r_m, Bounds::positive(), "wheel radius (m)");
  }
};

/// What the scenario gives a slip WMR: the model and its slip and disturbance signals (each a
/// constant 0 unless configured; random ones are seeded per robot, scenario/build.cpp).
struct SlipWmrSetup {
  SlipWmrParams model;
  SignalSpec gamma_rate_right;
  SignalSpec gamma_rate_left;
  SignalSpec eta_rate;
  SignalSpec torque_right;
  SignalSpec torque_left;
  void fields(FieldVisitor& v) {
    model.fields(v);
    v.begin_group("slip",
                  "slip rates and torque disturbances, each a signal (constant 0 if absent)");
    v.signal("gamma_rate_right_mps", gamma_rate_right, "longitudinal slip rate gamma_R' (m/s)");
    v.signal("gamma_rate_left_mps", gamma_rate_left, "longitudinal slip rate gamma_L' (m/s)");
    v.signal("eta_rate_mps", eta_rate, "lateral slip rate eta' of M (m/s)");
    v.signal("torque_right_Nm", torque_right, "torque disturbance tau_d, right wheel (N m)");
    v.signal("torque_left_Nm", torque_left, "torque disturbance tau_d, left wheel (N m)");
    v.end_group();
  }
};

/// The matrices of eq. (23) at yaw rate omega (rad/s).
struct SlipWmrMatrices {
  Mat2 M;      // kg m^2
  Mat2 B;      // beta omega J
  Mat2 D;      // B / r
  Mat2 Q;      // kg m
  Vec2 C;      // times eta'
  Vec2 G;      // times eta''
};
SlipWmrMatrices slip_wmr_matrices(const SlipWmrParams& p, double omega_radps);

class SlipWmrPlant final : public Plant {
 public:
  SlipWmrPlant(const SlipWmrParams& params, SlipSignals signals)
      : params_(params), signals_(std::move(signals)) {}
  const SlipWmrParams& params() const { return params_; }
  const char* model_name() const override { return "slip_wmr"; }
  int state_dim() const override { return 5; }
  int input_dim() const override { return 2; }
  std::vector<std::string> state_names() const override;
  std::vector<std::string> input_names() const override;
  PlantState initial_state(const Pose2& pose) const override;
  PlantState derivative(double t_s, const PlantState& x, const PlantInput& u) const override;
  PlantOutput output(double t_s, const PlantState& x) const override;

 private:
  SlipWmrParams params_;
  SlipSignals signals_;
};

}  // namespace formation
