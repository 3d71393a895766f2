#pragma once
/// @file
/// A small work-sharing loop for independent jobs (whole runs of table1 and campaign).

#include <cstddef>
#include <functional>

namespace safeform {

/// Calls body(i) for every i in [0, count) on up to `threads` threads (0: one per hardware
/// thread), each taking the next unclaimed index; returns when all are done. Exceptions must not
/// leave `body`: catch them there and record them.
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body);

}  // namespace safeform
