#include "dds/realtime.hpp"

#include <time.h>

#include <fstream>

#include "dds/node.hpp"

namespace formation::dds {

RateLoop::RateLoop(double start_s, double period_s, double phase_s)
    : start_(start_s), period_(period_s), phase_(phase_s) {}

bool RateLoop::wait_for_tick(long k) {
  ++ticks_;
  missed_this_tick_ = false;
  const double due = due_s(k);
  const double now = steady_now_s();
  if (now > due + period_) {
    ++misses_;
    missed_this_tick_ = true;
    return false;
  }
  if (now < due) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(std::floor(due));
    ts.tv_nsec = static_cast<long>((due - std::floor(due)) * 1e9);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      if (signal_received()) break;
    }
  }
  return true;
}

void RateLoop::finished_tick(long k) {
  if (!missed_this_tick_ && steady_now_s() > due_s(k + 1)) ++misses_;
}

double Samples::percentile(double p) const {
  if (values_.empty()) return 0.0;
  std::sort(values_.begin(), values_.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(values_.size()));
  const std::size_t idx = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values_.size()))) - 1;
  return values_[idx];
}

double Samples::mean() const {
  if (values_.empty()) return 0.0;
  double s = 0.0;
  for (double v : values_) s += v;
  return s / static_cast<double>(values_.size());
}

double Samples::max() const {
  return values_.empty() ? 0.0 : *std::max_element(values_.begin(), values_.end());
}

void write_stats(const std::string& path, const std::string& json_text) {
  std::ofstream out(path);
  out << json_text << "\n";
}

}  // namespace formation::dds
