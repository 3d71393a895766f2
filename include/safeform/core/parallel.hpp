#pragma once
/// @file
/// A small work-sharing loop for independent jobs (whole runs of table1 and campaign, the robots
/// of one simulation step).

#include <cstddef>
#include <functional>

namespace safeform {

/// The threads parallel_for uses for `count` jobs asked to run on `threads` (0: one per hardware
/// thread): at least 1, at most max(count, 1).
[[nodiscard]] std::size_t parallel_workers(std::size_t count, int threads);

/// Calls body(i, worker) for every i in [0, count) on parallel_workers(count, threads) threads,
/// each taking the next unclaimed index; worker in [0, parallel_workers) names the calling thread
/// (for per-thread scratch). Returns when all are done. Exceptions must not leave `body`: catch
/// them there and record them.
void parallel_for(std::size_t count, int threads,
                  const std::function<void(std::size_t, std::size_t)>& body);

/// parallel_for without the worker index.
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body);

}  // namespace safeform
