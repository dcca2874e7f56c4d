#include "process/rate_loop.hpp"

#include "process/node.hpp"

namespace formation::process {

RateLoop::RateLoop(double start_s, double period_s, double phase_s)
    : start_(start_s), period_(period_s), phase_(phase_s) {}

bool RateLoop::wait_for_tick(long k) {
  ++ticks_;
  missed_this_tick_ = false;
  const double due = due_s(k);
  const double now = run_clock_s();
  if (now > due + period_) {
    ++misses_;
    missed_this_tick_ = true;
    return false;
  }
  if (now < due) sleep_until_run_clock(due);
  return true;
}

void RateLoop::finished_tick(long k) {
  if (!missed_this_tick_ && run_clock_s() > due_s(k + 1)) ++misses_;
}

}  // namespace formation::process
