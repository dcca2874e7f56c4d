#include "core/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace formation {

std::vector<std::pair<int, int>> graph_edges(const Eigen::MatrixXd& adjacency) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < adjacency.rows(); ++i) {
    for (int j = 0; j < adjacency.cols(); ++j) {
      if (i != j && adjacency(i, j) != 0.0) edges.emplace_back(i, j);
    }
  }
  return edges;
}

StepMetrics compute_step_metrics(std::span<const Vec2> positions, std::span<const Vec2> desired,
                                 std::span<const std::pair<int, int>> edges) {
  return compute_step_metrics(positions, desired, desired, edges);
}

StepMetrics compute_step_metrics(std::span<const Vec2> positions, std::span<const Vec2> desired,
                                 std::span<const Vec2> references,
                                 std::span<const std::pair<int, int>> edges) {
  StepMetrics m;
  const std::size_t n = positions.size();
  if (n == 0) return m;

  Vec2 mean_error = Vec2::Zero();
  double sum_abs = 0.0;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 e = positions[i] - desired[i];
    const double norm = e.norm();
    mean_error += e;
    sum_abs += norm;
    sum_sq += norm * norm;
    m.tracking_max_m = std::max(m.tracking_max_m, norm);
  }
  const double nd = static_cast<double>(n);
  mean_error /= nd;
  m.tracking_mean_m = sum_abs / nd;
  m.tracking_rms_m = std::sqrt(sum_sq / nd);
  double reference_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) reference_sq += (positions[i] - references[i]).squaredNorm();
  m.reference_rms_m = std::sqrt(reference_sq / nd);

  double disagreement_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    disagreement_sq += (positions[i] - desired[i] - mean_error).squaredNorm();
  }
  m.consensus_disagreement_m = std::sqrt(disagreement_sq / nd);

  if (!edges.empty()) {
    double edge_sq = 0.0;
    for (const auto& [i, j] : edges) {
      const double err = ((positions[i] - positions[j]) - (desired[i] - desired[j])).norm();
      edge_sq += err * err;
      m.formation_max_m = std::max(m.formation_max_m, err);
    }
    m.formation_rms_m = std::sqrt(edge_sq / static_cast<double>(edges.size()));
  }
  return m;
}

MetricsAccumulator::MetricsAccumulator(double dt_s, int n_robots)
    : dt_(dt_s),
      last_inputs_(static_cast<std::size_t>(n_robots)),
      input_max_(static_cast<std::size_t>(n_robots)),
      has_last_input_(static_cast<std::size_t>(n_robots), false) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("MetricsAccumulator: dt must be > 0");
}

void MetricsAccumulator::add(double t_s, const StepMetrics& m, std::span<const PlantInput> inputs) {
  times_.push_back(t_s);
  tracking_mean_.push_back(m.tracking_mean_m);
  tracking_rms_.push_back(m.tracking_rms_m);
  formation_rms_.push_back(m.formation_rms_m);
  reference_rms_.push_back(m.reference_rms_m);
  max_reference_ = std::max(max_reference_, m.reference_rms_m);
  max_formation_ = std::max(max_formation_, m.formation_max_m);
  max_tracking_ = std::max(max_tracking_, m.tracking_max_m);

  if (inputs.empty()) return;
  ++applied_steps_;
  for (std::size_t i = 0; i < inputs.size() && i < last_inputs_.size(); ++i) {
    control_effort_ += inputs[i].squaredNorm() * dt_;  // exact for a held input
    if (has_last_input_[i] && last_inputs_[i].size() == inputs[i].size()) {
      chattering_ += (inputs[i] - last_inputs_[i]).lpNorm<1>();
    }
    last_inputs_[i] = inputs[i];
    has_last_input_[i] = true;
    const PlantInput& max = input_max_[i];
    for (Eigen::Index j = 0; j < max.size() && j < inputs[i].size(); ++j) {
      if (std::abs(inputs[i](j)) > max(j)) {
        ++saturated_steps_;
        break;
      }
    }
  }
}

namespace {

/// First recorded time after which the signal stays within 2 % of its peak.
std::optional<double> settling_time(const std::vector<double>& times,
                                    const std::vector<double>& signal) {
  if (signal.empty()) return std::nullopt;
  const double peak = *std::max_element(signal.begin(), signal.end());
  if (peak <= 0.0) return times.front();
  const double band = 0.02 * peak;
  std::size_t k = signal.size();
  while (k > 0 && signal[k - 1] <= band) --k;
  if (k == signal.size()) return std::nullopt;  // still outside the band at the end
  return times[k];
}

}  // namespace

Summary MetricsAccumulator::summary() const {
  Summary s;
  s.steps = applied_steps_;
  s.max_formation_error = max_formation_;
  s.max_tracking_error = max_tracking_;
  s.control_effort = control_effort_;
  s.chattering = chattering_;
  s.saturated_steps = saturated_steps_;
  const std::size_t n = times_.size();
  if (n == 0) return s;

  double sum_formation_sq = 0.0;
  double sum_tracking_sq = 0.0;
  double sum_reference_sq = 0.0;
  for (const double e : reference_rms_) sum_reference_sq += e * e;
  for (std::size_t k = 0; k < n; ++k) {
    sum_formation_sq += formation_rms_[k] * formation_rms_[k];
    sum_tracking_sq += tracking_rms_[k] * tracking_rms_[k];
    // Trapezoidal weights: half at both ends.
    const double w = (n > 1 && (k == 0 || k + 1 == n)) ? 0.5 * dt_ : (n > 1 ? dt_ : 0.0);
    const double e = tracking_mean_[k];
    const double e2 = tracking_rms_[k] * tracking_rms_[k];
    s.iae += w * e;
    s.ise += w * e2;
    s.itae += w * times_[k] * e;
  }
  const double nd = static_cast<double>(n);
  s.rms_formation_error = std::sqrt(sum_formation_sq / nd);
  s.rms_tracking_error = std::sqrt(sum_tracking_sq / nd);
  s.mse = sum_tracking_sq / nd;
  s.final_formation_error = formation_rms_.back();
  s.final_tracking_error = tracking_rms_.back();
  s.rms_reference_error = std::sqrt(sum_reference_sq / nd);
  s.max_reference_error = max_reference_;
  s.final_reference_error = reference_rms_.back();
  s.sim_time_s = times_.back();
  s.settling_time_s = settling_time(times_, tracking_rms_);
  s.formation_settling_time_s = settling_time(times_, formation_rms_);

  // Growth rate: least-squares slope of ln(formation_rms) against t over the last three
  // quarters of the span in which the error is above the numerical floor (1e-10 of its peak;
  // rounding leaves about 1e-14 of it). A run that converges to rounding level early is fitted
  // up to where it got there, not over the floor (fitting a fixed window of the run read the
  // last few steps above the floor, a fraction of one oscillation, as the rate). With fewer
  // than kMinGrowthFitSamples samples left to fit, the rate is NaN: too little to say.
  const double peak = *std::max_element(formation_rms_.begin(), formation_rms_.end());
  const double floor = 1e-10 * (std::isfinite(peak) ? peak : 1.0);
  auto usable = [&](std::size_t k) {
    const double e = formation_rms_[k];
    return std::isfinite(e) && e > floor && e > 0.0;
  };
  std::size_t last = n;  // one past the last usable sample
  while (last > 0 && !usable(last - 1)) --last;
  if (last > 0) {
    const double t0 = times_.front();
    const double from = t0 + (times_[last - 1] - t0) / 4.0;
    double st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0;
    long m = 0;
    for (std::size_t k = 0; k < last; ++k) {
      if (times_[k] < from || !usable(k)) continue;
      const double y = std::log(formation_rms_[k]);
      st += times_[k];
      sy += y;
      stt += times_[k] * times_[k];
      sty += times_[k] * y;
      ++m;
    }
    const double md = static_cast<double>(m);
    const double den = md * stt - st * st;
    s.formation_growth_fit_from_s = from;
    s.formation_growth_fit_to_s = times_[last - 1];
    s.formation_growth_fit_samples = m;
    if (m >= kMinGrowthFitSamples && den > 0.0)
      s.formation_growth_rate = (md * sty - st * sy) / den;
  }
  return s;
}

}  // namespace formation
