#pragma once
/// Exogenous scalar signals with analytic time derivatives (slip rates, disturbances).

#include <cstdint>
#include <vector>

#include "core/params.hpp"

namespace formation {

struct SignalSample {
  double value = 0.0;
  double rate = 0.0;  // d value / dt
};

/// value(t) = offset + sum_k amplitude_k sin(2 pi f_k t + phase_k).
/// constant: no terms; sinusoid: one term; random: terms drawn from a seed (see make_random).
class Signal {
 public:
  struct Term {
    double amplitude = 0.0;
    double frequency_hz = 0.0;
    double phase_rad = 0.0;
  };

  Signal() = default;
  static Signal constant(double value);
  static Signal sinusoid(double offset, double amplitude, double frequency_hz, double phase_rad);
  /// Band-limited random signal: `terms` sines with frequencies uniform in (0, max_frequency_hz],
  /// phases uniform, amplitudes scaled so the RMS of the oscillating part equals rms. A pure
  /// function of (seed, stream).
  static Signal random(double offset, double rms, double max_frequency_hz, int terms,
                       std::uint64_t seed, std::uint64_t stream);

  SignalSample eval(double t_s) const;
  bool is_zero() const { return offset_ == 0.0 && terms_.empty(); }

 private:
  double offset_ = 0.0;
  std::vector<Term> terms_;
};

/// The signal a configuration describes; random ones draw from (seed, stream).
Signal make_signal(const SignalSpec& spec, std::uint64_t seed, std::uint64_t stream);

}  // namespace formation
