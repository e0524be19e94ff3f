// Deterministic parallel loop: each index writes only its own output slot, so results do not
// depend on the thread count or the scheduling. Exceptions are rethrown on the caller's thread.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace convexstitch::internal {

template <typename Function>
void ParallelFor(int count, int num_threads, const Function& function) {
  const int threads = std::max(1, std::min(num_threads, count));
  if (threads <= 1) {
    for (int i = 0; i < count; ++i) function(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&]() {
    for (int i = next++; i < count; i = next++) {
      try {
        function(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace convexstitch::internal
