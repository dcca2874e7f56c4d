#pragma once
/// Counter-based randomness: every draw is a pure function of (seed, stream, index), so a run
/// repeats exactly and two components that agree on the key make the same decision.

#include <cmath>
#include <cstdint>

namespace formation {

/// SplitMix64 finaliser (Steele, Lea and Flood, OOPSLA 2014): a bijective 64-bit mixer.
inline constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// 64 random bits for (seed, stream, index).
inline constexpr std::uint64_t random_bits(std::uint64_t seed, std::uint64_t stream,
                                           std::uint64_t index) {
  return mix64(mix64(mix64(seed) ^ stream) ^ index);
}

/// Uniform in [0, 1) with 53 random bits.
inline double random_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return static_cast<double>(random_bits(seed, stream, index) >> 11) * 0x1.0p-53;
}

/// Standard normal by Box-Muller on two counter draws (2 index, 2 index + 1).
inline double random_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const double u1 = 1.0 - random_uniform(seed, stream, 2 * index);  // (0, 1]
  const double u2 = random_uniform(seed, stream, 2 * index + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace formation
