#pragma once
/// @file
/// Seeded random numbers. Every random draw in safeform comes from an Rng derived from the run's
/// seed, so the same seed gives the same draws on one build.

#include <cstdint>
#include <random>

namespace safeform {

/// A deterministic random generator (64-bit Mersenne Twister) with its own distribution code, so
/// draws do not depend on the standard library's distribution implementations.
class Rng {
 public:
  /// Starts the stream at `seed`.
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// An independent stream for a sub-component (a robot, a sensor): same seed and id, same stream.
  [[nodiscard]] static Rng derive(std::uint64_t seed, std::uint64_t stream_id);

  /// Uniform draw in [lo, hi).
  [[nodiscard]] double uniform(double lo, double hi);

  /// Uniform integer in [lo, hi], both inclusive. @pre lo <= hi.
  [[nodiscard]] std::int64_t uniform_int(std::int64_t lo, std::int64_t hi);

  /// Normal draw with the given mean and standard deviation (≥ 0).
  [[nodiscard]] double normal(double mean, double stddev);

  /// True with probability p, clamped to [0, 1].
  [[nodiscard]] bool bernoulli(double p);

 private:
  [[nodiscard]] double unit();  // uniform in [0, 1) with 53 random bits

  std::mt19937_64 engine_;
};

}  // namespace safeform
