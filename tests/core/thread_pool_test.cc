#include "convexstitch/core/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convexstitch/core/status.h"

namespace convexstitch {
namespace {

TEST(ThreadPool, EveryIndexRunsExactlyOnceForEveryThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.num_threads(), threads);
    for (int count : {0, 1, 2, 7, 1000}) {
      std::vector<int> calls(static_cast<size_t>(count), 0);
      pool.ParallelFor(count, [&calls](int i) { ++calls[static_cast<size_t>(i)]; });
      for (int i = 0; i < count; ++i) EXPECT_EQ(calls[static_cast<size_t>(i)], 1) << i;
    }
  }
}

TEST(ThreadPool, UsesAtMostMaxThreadsAndTheCallersThread) {
  ThreadPool pool(4);
  const std::thread::id caller = std::this_thread::get_id();
  for (int max_threads : {1, 2, 4, 0}) {
    std::mutex mutex;
    std::set<std::thread::id> seen;
    std::atomic<int> running{0}, most{0};
    pool.ParallelFor(
        64,
        [&](int) {
          const int now = ++running;
          for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
          }
          std::this_thread::sleep_for(std::chrono::microseconds(200));
          --running;
          const std::lock_guard<std::mutex> lock(mutex);
          seen.insert(std::this_thread::get_id());
        },
        max_threads);
    const int limit = max_threads > 0 ? max_threads : 4;
    EXPECT_LE(most.load(), limit) << max_threads;
    EXPECT_LE(static_cast<int>(seen.size()), limit) << max_threads;
    if (max_threads == 1) {
      EXPECT_EQ(*seen.begin(), caller);
    }
  }
}

TEST(ThreadPool, RethrowsTheLowestFailingIndexAfterEveryIndexRan) {
  ThreadPool pool(3);
  for (int repeat = 0; repeat < 20; ++repeat) {
    std::atomic<int> ran{0};
    try {
      pool.ParallelFor(200, [&ran](int i) {
        ++ran;
        if (i % 50 == 17) throw std::runtime_error("index " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 17");
    }
    EXPECT_EQ(ran.load(), 200);
  }
  // The pool is usable after a failed loop.
  std::atomic<int> sum{0};
  pool.ParallelFor(10, [&sum](int i) { sum += i; });
  EXPECT_EQ(sum.load(), 45);
}

TEST(ThreadPool, NestedLoopsRunInlineWithoutDeadlock) {
  ThreadPool pool(2);
  std::vector<int> cells(8 * 8, 0);
  pool.ParallelFor(8, [&](int row) {
    pool.ParallelFor(8,
                     [&](int col) { cells[static_cast<size_t>(row * 8 + col)] = row * 8 + col; });
  });
  for (int k = 0; k < 64; ++k) EXPECT_EQ(cells[static_cast<size_t>(k)], k);
}

TEST(ThreadPool, TwoCallerThreadsSharingOnePoolBothComplete) {
  ThreadPool pool(3);
  std::vector<long> totals(2, 0);
  std::vector<std::thread> callers;
  for (int c = 0; c < 2; ++c) {
    callers.emplace_back([&pool, &totals, c] {
      for (int repeat = 0; repeat < 50; ++repeat) {
        std::vector<long> slots(100, 0);
        pool.ParallelFor(100, [&slots](int i) { slots[static_cast<size_t>(i)] = i; });
        for (long v : slots) totals[static_cast<size_t>(c)] += v;
      }
    });
  }
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(totals[0], 50 * 4950);
  EXPECT_EQ(totals[1], 50 * 4950);
}

TEST(ThreadPool, RejectsFewerThanOneThread) {
  EXPECT_THROW(ThreadPool(0), PreconditionError);
  EXPECT_THROW(ThreadPool(-3), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
