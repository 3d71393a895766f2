#pragma once
/// @file
/// Work sharing for independent jobs: whole runs of table1 and campaign, and the robots of one
/// simulation step (on a WorkerPool kept for the whole run).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace safeform {

/// The threads parallel_for uses for `count` jobs asked to run on `threads` (0: one per hardware
/// thread): at least 1, at most max(count, 1).
[[nodiscard]] std::size_t parallel_workers(std::size_t count, int threads);

/// Threads started once and reused by every run() call, so that a loop of many short parallel
/// stages (the steps of a simulation) pays a wake-up per stage, not a thread start. The calling
/// thread works too, as worker 0.
class WorkerPool {
 public:
  /// The job body: job index and worker index (for per-worker scratch).
  using Body = std::function<void(std::size_t job, std::size_t worker)>;

  /// parallel_workers(max_jobs, threads) workers: the caller and that many − 1 threads.
  WorkerPool(std::size_t max_jobs, int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  WorkerPool(WorkerPool&&) = delete;
  WorkerPool& operator=(WorkerPool&&) = delete;

  /// How many workers run() uses, ≥ 1; worker indices are in [0, workers()).
  [[nodiscard]] std::size_t workers() const { return threads_.size() + 1; }

  /// Calls body(i, worker) for every i in [0, count), each worker taking the next unclaimed
  /// index, and returns when all are done. If some calls threw, every other call still runs and
  /// then the exception of the lowest such i is rethrown (the same one for any thread count).
  /// Not reentrant: call it from one thread at a time, never from inside a body.
  void run(std::size_t count, const Body& body);

 private:
  void work(std::size_t worker);   // claims and runs indices of the current round
  void serve(std::size_t worker);  // a pool thread: waits for rounds until the pool is destroyed

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a new round, or the end
  std::condition_variable done_;  // a thread finished its part of the round
  const Body* body_ = nullptr;    // the current round's body
  std::size_t count_ = 0;         // and its job count
  // Its next unclaimed index: claimed without the mutex, reset by run() while no worker is in
  // work().
  std::atomic<std::size_t> next_ = 0;
  std::size_t round_ = 0;         // rounds started
  std::size_t busy_ = 0;          // pool threads still in the current round
  std::exception_ptr failure_;    // the round's exception of the lowest index, if any
  std::size_t failed_index_ = 0;  // and that index
  bool stopping_ = false;
};

/// Calls body(i, worker) for every i in [0, count) on parallel_workers(count, threads) threads
/// (a WorkerPool for this one call). Returns when all are done, or rethrows as WorkerPool::run.
void parallel_for(std::size_t count, int threads, const WorkerPool::Body& body);

/// parallel_for without the worker index.
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body);

}  // namespace safeform
