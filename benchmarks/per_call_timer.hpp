#pragma once
/// @file
/// Per-call timing for Google Benchmark loops, so benchmarks can report the median and the worst
/// case of single calls rather than only the mean.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace safeform::bench {

/// Collects the duration of each timed call [ns] and publishes median, p99 and max as counters.
class PerCallTimer {
 public:
  PerCallTimer() { samples_ns_.reserve(1 << 20); }

  /// Times one call of `fn` and stores it (samples beyond the reserve are dropped, not resized).
  template <class Fn>
  void time(Fn&& fn) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    const auto stop = std::chrono::steady_clock::now();
    if (samples_ns_.size() < samples_ns_.capacity()) {
      samples_ns_.push_back(std::chrono::duration<double, std::nano>(stop - start).count());
    }
  }

  /// Median of the samples [ns].
  [[nodiscard]] double median_ns() { return quantile(0.5); }

  /// Largest sample [ns].
  [[nodiscard]] double max_ns() const {
    return samples_ns_.empty() ? 0.0 : *std::max_element(samples_ns_.begin(), samples_ns_.end());
  }

  /// Mean of the samples [ns].
  [[nodiscard]] double mean_ns() const {
    if (samples_ns_.empty()) return 0.0;
    double sum = 0.0;
    for (const double s : samples_ns_) sum += s;
    return sum / static_cast<double>(samples_ns_.size());
  }

  /// Writes mean_us, median_us, p99_us and max_us counters into the benchmark state.
  void publish(benchmark::State& state) {
    state.counters["mean_us"] = mean_ns() * 1e-3;
    state.counters["median_us"] = median_ns() * 1e-3;
    state.counters["p99_us"] = quantile(0.99) * 1e-3;
    state.counters["max_us"] = max_ns() * 1e-3;
  }

 private:
  double quantile(double q) {
    if (samples_ns_.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(q * static_cast<double>(samples_ns_.size() - 1));
    std::nth_element(samples_ns_.begin(), samples_ns_.begin() + static_cast<std::ptrdiff_t>(k),
                     samples_ns_.end());
    return samples_ns_[k];
  }

  std::vector<double> samples_ns_;
};

}  // namespace safeform::bench
