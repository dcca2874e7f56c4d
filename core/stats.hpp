#pragma once
/// Sample statistics: the one percentile definition of the project (nearest rank), used for
/// latencies, ages of information and their summaries.

#include <algorithm>
#include <cmath>
#include <vector>

namespace formation {

/// Nearest-rank percentile p in [0, 100] of values (sorted in place); 0 for none.
inline double percentile(std::vector<double>& values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(values.size()));
  const auto idx =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
  return values[idx];
}

/// Keeps samples and reports their percentiles, mean and maximum.
class Samples {
 public:
  void add(double v) { values_.push_back(v); }
  std::size_t size() const { return values_.size(); }
  double percentile(double p) const { return formation::percentile(values_, p); }
  double mean() const {
    if (values_.empty()) return 0.0;
    double s = 0.0;
    for (double v : values_) s += v;
    return s / static_cast<double>(values_.size());
  }
  double max() const {
    return values_.empty() ? 0.0 : *std::max_element(values_.begin(), values_.end());
  }

 private:
  mutable std::vector<double> values_;
};

}  // namespace formation
