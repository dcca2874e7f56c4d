#include "core/signal.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/random.hpp"
#include "core/types.hpp"

namespace formation {
namespace {

// Counter indices of the three draws of term k.
constexpr std::uint64_t kDrawsPerTerm = 3;
constexpr std::uint64_t kFrequencyDraw = 0;
constexpr std::uint64_t kPhaseDraw = 1;
constexpr std::uint64_t kAmplitudeDraw = 2;

void require_finite(double value, const char* what) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string(what) + " = " + std::to_string(value) +
                                " must be finite");
  }
}

}  // namespace

Signal Signal::constant(double value) {
  require_finite(value, "Signal::constant: value");
  Signal signal;
  signal.offset_ = value;
  return signal;
}

Signal Signal::sinusoid(double offset, double amplitude, double frequency_hz, double phase_rad) {
  require_finite(offset, "Signal::sinusoid: offset");
  require_finite(amplitude, "Signal::sinusoid: amplitude");
  require_finite(frequency_hz, "Signal::sinusoid: frequency_hz");
  require_finite(phase_rad, "Signal::sinusoid: phase_rad");
  Signal signal;
  signal.offset_ = offset;
  signal.terms_.push_back({amplitude, frequency_hz, phase_rad});
  return signal;
}

Signal Signal::random(double offset, double rms, double max_frequency_hz, int terms,
                      std::uint64_t seed, std::uint64_t stream) {
  require_finite(offset, "Signal::random: offset");
  if (!std::isfinite(rms) || rms < 0.0) {
    throw std::invalid_argument("Signal::random: rms = " + std::to_string(rms) +
                                " must be finite and >= 0");
  }
  if (!std::isfinite(max_frequency_hz) || max_frequency_hz <= 0.0) {
    throw std::invalid_argument("Signal::random: max_frequency_hz = " +
                                std::to_string(max_frequency_hz) + " must be finite and > 0");
  }
  if (terms < 1) {
    throw std::invalid_argument("Signal::random: terms = " + std::to_string(terms) +
                                " must be >= 1");
  }
  Signal signal;
  signal.offset_ = offset;
  if (rms == 0.0) return signal;  // no oscillation: keep is_zero() meaningful

  double sum_squares = 0.0;
  for (int k = 0; k < terms; ++k) {
    const std::uint64_t base = kDrawsPerTerm * static_cast<std::uint64_t>(k);
    Term term;
    // 1 - u maps [0, 1) onto (0, 1], so no term is a constant.
    term.frequency_hz =
        max_frequency_hz * (1.0 - random_uniform(seed, stream, base + kFrequencyDraw));
    term.phase_rad = 2.0 * kPi * random_uniform(seed, stream, base + kPhaseDraw);
    term.amplitude = 0.5 + random_uniform(seed, stream, base + kAmplitudeDraw);
    sum_squares += term.amplitude * term.amplitude;
    signal.terms_.push_back(term);
  }
  // Sines of distinct frequencies are orthogonal on average: RMS = sqrt(sum A_k^2 / 2).
  const double scale = rms / std::sqrt(0.5 * sum_squares);
  for (Term& term : signal.terms_) term.amplitude *= scale;
  return signal;
}

SignalSample Signal::eval(double t_s) const {
  SignalSample sample;
  sample.value = offset_;
  for (const Term& term : terms_) {
    const double omega = 2.0 * kPi * term.frequency_hz;
    const double angle = omega * t_s + term.phase_rad;
    sample.value += term.amplitude * std::sin(angle);
    sample.rate += term.amplitude * omega * std::cos(angle);
  }
  return sample;
}

}  // namespace formation

namespace formation {

Signal make_signal(const SignalSpec& c, std::uint64_t seed, std::uint64_t stream) {
  if (c.kind == "constant") return Signal::constant(c.offset);
  if (c.kind == "sinusoid")
    return Signal::sinusoid(c.offset, c.amplitude, c.frequency_hz, c.phase_rad);
  if (c.kind == "random") {
    return Signal::random(c.offset, c.rms, c.max_frequency_hz, static_cast<int>(c.terms), seed,
                          stream);
  }
  throw std::invalid_argument("unknown signal kind '" + c.kind + "'");
}

}  // namespace formation
