#include "safeform/core/parallel.hpp"

#include <algorithm>
#include <utility>

namespace safeform {

std::size_t parallel_workers(std::size_t count, int threads) {
  const unsigned hardware = std::max(1U, std::thread::hardware_concurrency());
  return std::min<std::size_t>(threads > 0 ? static_cast<std::size_t>(threads) : hardware,
                               std::max<std::size_t>(count, 1));
}

WorkerPool::WorkerPool(std::size_t max_jobs, int threads) {
  const std::size_t workers = parallel_workers(max_jobs, threads);
  threads_.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) threads_.emplace_back([this, w] { serve(w); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::work(std::size_t worker) {
  for (;;) {
    const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= count_) return;
    try {
      (*body_)(i, worker);
    } catch (...) {
      const std::lock_guard lock(mutex_);
      if (!failure_ || i < failed_index_) {
        failure_ = std::current_exception();
        failed_index_ = i;
      }
    }
  }
}

void WorkerPool::serve(std::size_t worker) {
  std::size_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || round_ != seen; });
      if (stopping_) return;
      seen = round_;
    }
    work(worker);
    {
      const std::lock_guard lock(mutex_);
      --busy_;
    }
    done_.notify_one();
  }
}

void WorkerPool::run(std::size_t count, const Body& body) {
  {
    const std::lock_guard lock(mutex_);
    body_ = &body;
    count_ = count;
    next_ = 0;
    failure_ = nullptr;
    busy_ = count > 1 ? threads_.size() : 0;  // one job runs on the caller alone
    if (busy_ > 0) ++round_;
  }
  wake_.notify_all();
  work(0);
  std::exception_ptr failure;
  {
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
    body_ = nullptr;
    failure = std::exchange(failure_, nullptr);
  }
  if (failure) std::rethrow_exception(failure);
}

void parallel_for(std::size_t count, int threads, const WorkerPool::Body& body) {
  WorkerPool pool(count, threads);
  pool.run(count, body);
}

void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body) {
  parallel_for(count, threads, [&](std::size_t i, std::size_t) { body(i); });
}

}  // namespace safeform
