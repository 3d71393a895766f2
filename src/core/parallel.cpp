#include "safeform/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace safeform {

void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body) {
  const unsigned hardware = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t workers = std::min<std::size_t>(
      threads > 0 ? static_cast<std::size_t>(threads) : hardware, std::max<std::size_t>(count, 1));
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < count; i = next++) body(i);
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace safeform
