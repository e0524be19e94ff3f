// The library's one way to run work on several threads. The caller owns the threads (as with
// Ceres' Context): it makes a ThreadPool once and hands it to every stage, which never starts
// threads of its own. Results never depend on the thread count, because every parallel loop
// writes each index's result to that index's own slot and combines slots in index order.
#pragma once

#include <functional>
#include <memory>

namespace convexstitch {

class ThreadPool {
 public:
  // `num_threads` >= 1 counts the calling thread: a pool of 1 starts no thread and runs every
  // loop inline; a pool of N starts N - 1 workers, which wait for loops until destruction.
  // Throws PreconditionError for num_threads < 1.
  explicit ThreadPool(int num_threads = 1);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  // Runs fn(i) once for every i in [0, count), on the calling thread and up to
  // min(num_threads(), max_threads, count) - 1 workers (max_threads <= 0: no extra limit; a
  // stage passes its memory bound here), and returns when all calls have returned. Indices are
  // handed out one at a time in increasing order, so a slow index does not hold up a whole
  // chunk. If calls throw, the exception of the lowest such index is rethrown here after
  // every index ran (which exception surfaces does not depend on the scheduling).
  // A loop started while the pool runs another (from inside a call, or from a second thread
  // sharing the pool) runs inline on its caller's thread: nesting never deadlocks, and the
  // outer loop keeps the workers.
  void ParallelFor(int count, const std::function<void(int)>& fn, int max_threads = 0);

 private:
  struct State;
  int num_threads_ = 1;
  std::unique_ptr<State> state_;
};

}  // namespace convexstitch
