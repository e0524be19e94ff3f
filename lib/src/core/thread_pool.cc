#include "convexstitch/core/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "convexstitch/core/status.h"

namespace convexstitch {

// One loop at a time is open for the workers to join. A worker that wakes after the caller
// closed it (every index handed out) does not join, so the caller waits only for the workers
// that did.
struct ThreadPool::State {
  std::mutex mutex;
  std::condition_variable work_ready;
  std::condition_variable work_done;
  std::vector<std::thread> workers;
  bool stop = false;
  // Set while a loop runs; a second loop started meanwhile runs inline.
  std::atomic<bool> busy{false};

  // The open loop (guarded by `mutex`, except `next`).
  const std::function<void(int)>* fn = nullptr;
  int count = 0;
  bool open = false;
  int wanted = 0;    // Workers that may join.
  int joined = 0;    // Workers that joined.
  int finished = 0;  // Joined workers that returned.
  std::atomic<int> next{0};
  int error_index = std::numeric_limits<int>::max();
  std::exception_ptr error;

  // Hands out indices until none is left; records the lowest failing index's exception.
  void Drain() {
    for (int i = next.fetch_add(1); i < count; i = next.fetch_add(1)) {
      try {
        (*fn)(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
      }
    }
  }

  void WorkerLoop() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      work_ready.wait(lock, [this] { return stop || (open && joined < wanted); });
      if (stop) return;
      ++joined;
      lock.unlock();
      Drain();
      lock.lock();
      ++finished;
      work_done.notify_all();
    }
  }
};

ThreadPool::ThreadPool(int num_threads) : num_threads_(num_threads) {
  CONVEXSTITCH_CHECK(num_threads >= 1,
                     "ThreadPool: num_threads must be >= 1, got " + std::to_string(num_threads));
  state_ = std::make_unique<State>();
  state_->workers.reserve(static_cast<std::size_t>(num_threads - 1));
  for (int t = 1; t < num_threads; ++t) {
    state_->workers.emplace_back([state = state_.get()] { state->WorkerLoop(); });
  }
}

ThreadPool::~ThreadPool() {
  {
    const std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stop = true;
  }
  state_->work_ready.notify_all();
  for (std::thread& worker : state_->workers) worker.join();
}

void ThreadPool::ParallelFor(int count, const std::function<void(int)>& fn, int max_threads) {
  if (count <= 0) return;
  int threads = std::min(num_threads_, count);
  if (max_threads > 0) threads = std::min(threads, max_threads);
  bool expected = false;
  if (threads <= 1 || !state_->busy.compare_exchange_strong(expected, true)) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  State& s = *state_;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.fn = &fn;
    s.count = count;
    s.next.store(0);
    s.wanted = threads - 1;
    s.joined = 0;
    s.finished = 0;
    s.error_index = std::numeric_limits<int>::max();
    s.error = nullptr;
    s.open = true;
  }
  s.work_ready.notify_all();
  s.Drain();
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(s.mutex);
    s.open = false;
    s.work_done.wait(lock, [&s] { return s.finished == s.joined; });
    s.fn = nullptr;
    error = s.error;
    s.error = nullptr;
  }
  s.busy.store(false);
  if (error) std::rethrow_exception(error);
}

}  // namespace convexstitch
