#pragma once
/// Formation metrics, shared by `formation sim` and the monitor process.
///
/// Per step: tracking error |p_i - p_i^d| of every robot; formation error over every graph
/// edge (i, j) with a_ij != 0: |(p_i - p_j) - (p_i^d - p_j^d)|; consensus disagreement
/// sqrt(mean_i |e_i - mean(e)|^2) of the formation errors e_i = p_i - p_i^d.
/// Over the run (seed 002 Table II, on the robot-averaged tracking error e(t)):
/// MSE = mean_k mean_i |e_i|^2, IAE = int mean_i |e_i| dt, ISE = int mean_i |e_i|^2 dt,
/// ITAE = int t mean_i |e_i| dt (trapezoidal rule over the recorded samples).

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "core/model/plant.hpp"
#include "core/types.hpp"

namespace formation {

struct StepMetrics {
  double formation_rms_m = 0.0;
  double formation_max_m = 0.0;
  double tracking_mean_m = 0.0;  // mean_i |e_i|
  double tracking_rms_m = 0.0;
  double tracking_max_m = 0.0;
  double consensus_disagreement_m = 0.0;
  /// RMS over robots of |p_i - r_i|, r_i the point robot i's tracker followed (its virtual
  /// reference for a filtered reference tracker, else its desired point): the error against
  /// the tracked reference, where tracking_* is against the raw path's desired points.
  double reference_rms_m = 0.0;
};

/// Directed edges (i, j) with a_ij != 0 and i != j, row-major order.
std::vector<std::pair<int, int>> graph_edges(const Eigen::MatrixXd& adjacency);

/// Precondition: positions, desired and references have the same size n; edges index into
/// them. references: the points the trackers followed (reference_rms_m).
StepMetrics compute_step_metrics(std::span<const Vec2> positions, std::span<const Vec2> desired,
                                 std::span<const Vec2> references,
                                 std::span<const std::pair<int, int>> edges);
/// The same with every robot's reference at its desired point.
StepMetrics compute_step_metrics(std::span<const Vec2> positions, std::span<const Vec2> desired,
                                 std::span<const std::pair<int, int>> edges);

/// Samples above the floor the growth-rate fit needs; with fewer it reports NaN.
inline constexpr long kMinGrowthFitSamples = 10;

struct Summary {
  long steps = 0;
  double sim_time_s = 0.0;
  double rms_formation_error = 0.0;  // sqrt(mean over steps of formation_rms^2), m
  double max_formation_error = 0.0;  // m
  double final_formation_error = 0.0;  // formation_rms at the last step, m
  double rms_tracking_error = 0.0;   // m
  double max_tracking_error = 0.0;   // m
  double final_tracking_error = 0.0;  // m
  /// The same errors against the tracked reference (StepMetrics::reference_rms_m): rms over
  /// steps, max over steps of the robot RMS, and at the last step (m).
  double rms_reference_error = 0.0;
  double max_reference_error = 0.0;
  double final_reference_error = 0.0;
  double mse = 0.0;   // m^2
  double iae = 0.0;   // m s
  double ise = 0.0;   // m^2 s
  double itae = 0.0;  // m s^2
  /// First time after which tracking_rms stays within 2 % of its peak; empty if it never does.
  std::optional<double> settling_time_s;
  std::optional<double> formation_settling_time_s;  // same on formation_rms
  /// sum_i int |plant input_i|^2 dt, in the plant's input units squared times s.
  double control_effort = 0.0;
  /// sum_i sum_k |u_i(k) - u_i(k-1)| over plant inputs (chattering).
  double chattering = 0.0;
  /// Robot-steps whose input asked for more than an actuator limit (the plant applied the
  /// limit); 0 without limits.
  long saturated_steps = 0;
  /// Exponential growth rate (1/s) of the formation error: least-squares slope of
  /// ln(formation_rms) against t over the last three quarters of the span in which the error
  /// is above the numerical floor (1e-10 of its peak). < 0: decaying, > 0: diverging (the sign
  /// change locates a stability boundary in a sweep). NaN when fewer than
  /// kMinGrowthFitSamples samples were left to fit (for instance an error that is 0 throughout).
  double formation_growth_rate = std::numeric_limits<double>::quiet_NaN();
  /// The fit's window and how many samples in it were above the floor (0 and 0 s if none).
  double formation_growth_fit_from_s = 0.0;
  double formation_growth_fit_to_s = 0.0;
  long formation_growth_fit_samples = 0;
};

class MetricsAccumulator {
 public:
  /// dt_s is the step between samples; n_robots fixes the input bookkeeping.
  MetricsAccumulator(double dt_s, int n_robots);

  /// Adds the sample of step k (samples must come in order, k = 0, 1, ...). inputs[i] is robot
  /// i's plant input applied over [t_k, t_k + dt] (zero-order hold); pass an empty span for the
  /// final state, whose input is never applied.
  void add(double t_s, const StepMetrics& m, std::span<const PlantInput> inputs);
  /// steps = number of applied input intervals; sim_time_s = time of the last sample.
  Summary summary() const;
  /// Robot i's actuator limits (empty: none), for saturated_steps.
  void set_input_max(int robot, const PlantInput& max) {
    input_max_.at(static_cast<std::size_t>(robot)) = max;
  }

 private:
  double dt_;
  std::vector<double> times_;
  std::vector<double> tracking_mean_;
  std::vector<double> tracking_rms_;
  std::vector<double> formation_rms_;
  std::vector<double> reference_rms_;
  double max_reference_ = 0.0;
  std::vector<PlantInput> last_inputs_;
  std::vector<PlantInput> input_max_;
  long saturated_steps_ = 0;
  std::vector<bool> has_last_input_;
  long applied_steps_ = 0;
  double max_formation_ = 0.0;
  double max_tracking_ = 0.0;
  double control_effort_ = 0.0;
  double chattering_ = 0.0;
};

}  // namespace formation
