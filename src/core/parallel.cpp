#include "safeform/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace safeform {

std::size_t parallel_workers(std::size_t count, int threads) {
  const unsigned hardware = std::max(1U, std::thread::hardware_concurrency());
  return std::min<std::size_t>(threads > 0 ? static_cast<std::size_t>(threads) : hardware,
                               std::max<std::size_t>(count, 1));
}

void parallel_for(std::size_t count, int threads,
                  const std::function<void(std::size_t, std::size_t)>& body) {
  const std::size_t workers = parallel_workers(count, threads);
  std::atomic<std::size_t> next{0};
  const auto work = [&](std::size_t worker) {
    for (std::size_t i = next++; i < count; i = next++) body(i, worker);
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& t : pool) t.join();
}

void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body) {
  parallel_for(count, threads, [&](std::size_t i, std::size_t) { body(i); });
}

}  // namespace safeform
