#include "safeform/core/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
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

// Jobs that throw do not stop the others, and run() rethrows the lowest index's exception, the
// same one for any thread count; the pool is usable afterwards.
TEST(WorkerPool, RethrowsTheLowestIndexsExceptionAfterEveryJob) {
  for (const int threads : {1, 2, 4}) {
    WorkerPool pool(64, threads);
    for (int round = 0; round < 20; ++round) {
      std::vector<std::atomic<int>> runs(64);
      try {
        pool.run(runs.size(), [&](std::size_t i, std::size_t) {
          runs[i].fetch_add(1);
          if (i == 41 || i == 17 || i == 63) throw std::runtime_error(std::to_string(i));
        });
        ADD_FAILURE() << "no exception";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "17") << threads;
      }
      for (const std::atomic<int>& r : runs) ASSERT_EQ(r.load(), 1);
    }
    std::atomic<int> after{0};
    pool.run(10, [&](std::size_t, std::size_t) { after.fetch_add(1); });
    EXPECT_EQ(after.load(), 10);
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
