#include "process/rate_loop.hpp"

#include <time.h>

#include <cerrno>
#include <cmath>

#include "process/node.hpp"

namespace formation::process {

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

}  // namespace formation::process
