#include "safeform/core/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace safeform {
namespace {

// One pool over many rounds of different sizes: every index of a round runs exactly once, on a
// worker index in range, and the round is over when run() returns.
TEST(WorkerPool, RunsEveryIndexOnceARoundOverManyRounds) {
  for (const int threads : {1, 2, 3, 8}) {
    WorkerPool pool(100, threads);
    EXPECT_EQ(pool.workers(), static_cast<std::size_t>(threads));
    for (std::size_t round = 0; round < 200; ++round) {
      const std::size_t count = round % 37;
      std::vector<std::atomic<int>> runs(count);
      std::atomic<bool> worker_in_range{true};
      pool.run(count, [&](std::size_t i, std::size_t worker) {
        runs[i].fetch_add(1);
        if (worker >= pool.workers()) worker_in_range = false;
      });
      for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(runs[i].load(), 1) << round << " " << i;
      ASSERT_TRUE(worker_in_range.load());
    }
  }
}

TEST(WorkerPool, NeverMoreWorkersThanJobs) {
  EXPECT_EQ(WorkerPool(2, 8).workers(), 2U);
  EXPECT_EQ(WorkerPool(0, 8).workers(), 1U);
  EXPECT_GE(WorkerPool(1000, 0).workers(), 1U);
}

TEST(ParallelFor, RunsEveryIndexOnce) {
  std::vector<std::atomic<int>> runs(1000);
  parallel_for(runs.size(), 4, [&](std::size_t i) { runs[i].fetch_add(1); });
  for (const std::atomic<int>& r : runs) ASSERT_EQ(r.load(), 1);
}

}  // namespace
}  // namespace safeform
