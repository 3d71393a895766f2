#include "safeform/core/random.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace safeform {
namespace {

// SplitMix64 finaliser: decorrelates nearby seeds before they reach the Mersenne Twister.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

}  // namespace

Rng Rng::derive(std::uint64_t seed, std::uint64_t stream_id) {
  return Rng(mix(mix(seed) ^ mix(stream_id + 0x632BE59BD9B4E019ULL)));
}

double Rng::unit() {
  return static_cast<double>(engine_() >> 11U) * 0x1.0p-53;
}

double Rng::uniform(double lo, double hi) {
  return lo + (hi - lo) * unit();
}

std::int64_t Rng::uniform_int(std::int64_t lo, std::int64_t hi) {
  const auto span = static_cast<std::uint64_t>(hi - lo) + 1U;
  if (span == 0U) return static_cast<std::int64_t>(engine_());  // the full 64-bit range
  // Rejection sampling removes the modulo bias.
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % span;
  std::uint64_t draw = engine_();
  while (draw >= limit) draw = engine_();
  return lo + static_cast<std::int64_t>(draw % span);
}

double Rng::normal(double mean, double stddev) {
  // Box–Muller; 1 − unit() lies in (0, 1], so the logarithm is finite.
  const double radius = std::sqrt(-2.0 * std::log(1.0 - unit()));
  const double angle = 2.0 * std::numbers::pi * unit();
  return mean + stddev * radius * std::cos(angle);
}

bool Rng::bernoulli(double p) {
  return unit() < std::clamp(p, 0.0, 1.0);
}

}  // namespace safeform
