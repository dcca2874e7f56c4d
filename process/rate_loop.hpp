#pragma once
/// Fixed-rate loop on the steady clock (absolute schedule, no drift) with deadline accounting.

namespace formation::process {

class RateLoop {
 public:
  /// Tick k is due at start_s + phase_s + k period_s (steady clock, s).
  RateLoop(double start_s, double period_s, double phase_s);
  /// Sleeps until tick k is due. Returns false if the tick is already late by more than one
  /// period (counted as a deadline miss; the tick still runs).
  bool wait_for_tick(long k);
  /// Call when the work of tick k is done: a finish past the next tick is a deadline miss.
  void finished_tick(long k);
  long deadline_misses() const { return misses_; }
  long ticks() const { return ticks_; }
  double due_s(long k) const { return start_ + phase_ + static_cast<double>(k) * period_; }

 private:
  double start_;
  double period_;
  double phase_;
  long misses_ = 0;
  long ticks_ = 0;
  bool missed_this_tick_ = false;
};

}  // namespace formation::process
