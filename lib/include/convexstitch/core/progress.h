// A progress callback that can cancel, shared by the stitching stages (StitchProgress),
// alignment (AlignmentProgress) and compositing (ComposeResources::progress).
#pragma once

#include <atomic>
#include <concepts>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <type_traits>
#include <utility>

namespace convexstitch {

// Called as progress(stage, done, total), never twice at once: on the calling thread of the
// stage, or, for the stages that work on several items in parallel (loading, matching), on the
// worker thread that finished an item, serialized by StageProgress. The function it
// wraps may return bool: false asks the work to stop (cancel); a function returning void never
// cancels (so every existing void callback still converts). Cancellation is sticky and shared
// by every copy: once the function returned false (or Cancel() was called, from any thread),
// operator() returns false without calling it again and cancelled() is true, so the stages can
// check it between their items (images, pairs, bundle-adjustment iterations, rows of tiles)
// without calling back into the caller. A cancelled stage returns Status::kCancelled.
class ProgressCallback {
 public:
  ProgressCallback() = default;
  ProgressCallback(std::nullptr_t) {}  // NOLINT(google-explicit-constructor): as std::function.
  template <typename F>
  requires(!std::same_as<std::remove_cvref_t<F>, ProgressCallback> &&
           std::invocable<F&, const std::string&, int, int>)
      ProgressCallback(F f) {  // NOLINT(google-explicit-constructor): a callable, as std::function.
    if constexpr (requires { static_cast<bool>(f); }) {
      if (!static_cast<bool>(f)) return;  // An empty std::function or null function pointer.
    }
    using R = std::invoke_result_t<F&, const std::string&, int, int>;
    auto state = std::make_shared<State>();
    if constexpr (std::is_void_v<R>) {
      state->fn = [f = std::move(f)](const std::string& s, int d, int t) mutable {
        f(s, d, t);
        return true;
      };
    } else {
      static_assert(std::is_convertible_v<R, bool>, "a progress callback returns void or bool");
      state->fn = [f = std::move(f)](const std::string& s, int d, int t) mutable {
        return static_cast<bool>(f(s, d, t));
      };
    }
    state_ = std::move(state);
  }

  // True if a function is set (an empty callback neither reports nor cancels, except by
  // Cancel()).
  explicit operator bool() const { return state_ != nullptr && static_cast<bool>(state_->fn); }
  // Reports progress; false if the work should stop (now or earlier). Not thread-safe with
  // itself: the stages never call it twice at once (StageProgress).
  bool operator()(const std::string& stage, int done, int total) const {
    if (state_ == nullptr) return true;
    if (state_->cancelled.load(std::memory_order_relaxed)) return false;
    if (state_->fn && !state_->fn(stage, done, total)) {
      state_->cancelled.store(true, std::memory_order_relaxed);
      return false;
    }
    return true;
  }
  // Thread-safe: has the work been asked to stop?
  bool cancelled() const {
    return state_ != nullptr && state_->cancelled.load(std::memory_order_relaxed);
  }
  // Thread-safe: asks the work to stop (e.g. from a UI thread); the stages notice at their
  // next check. No effect on a default-constructed callback (it has no shared state): use
  // MakeCancellable() for a callback that is only cancelled.
  void Cancel() const {
    if (state_ != nullptr) state_->cancelled.store(true, std::memory_order_relaxed);
  }
  // A callback without a function that can still be cancelled with Cancel().
  static ProgressCallback MakeCancellable() {
    ProgressCallback callback;
    callback.state_ = std::make_shared<State>();
    return callback;
  }

 private:
  struct State {
    std::function<bool(const std::string&, int, int)> fn;
    std::atomic<bool> cancelled{false};
  };
  std::shared_ptr<State> state_;
};

// The progress of a stage over `total` items done in parallel: reports (stage, 0, total) when
// made, then (stage, k, total) with k = 1, 2, ..., total as ItemDone() is called from any
// thread, one call at a time (so the callback needs no locking of its own, and done only
// rises). Reporting does not cancel by itself: the items check callback.cancelled().
class StageProgress {
 public:
  StageProgress(const ProgressCallback& callback, std::string stage, int total)
      : callback_(callback), stage_(std::move(stage)), total_(total) {
    if (callback_) callback_(stage_, 0, total_);
  }
  // Thread-safe.
  void ItemDone() {
    if (!callback_) return;
    const std::lock_guard<std::mutex> lock(mutex_);
    callback_(stage_, ++done_, total_);
  }

 private:
  const ProgressCallback& callback_;
  const std::string stage_;
  const int total_;
  std::mutex mutex_;
  int done_ = 0;
};

}  // namespace convexstitch
