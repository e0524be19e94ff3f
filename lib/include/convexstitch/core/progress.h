// A progress callback that can cancel, shared by the stitching stages (StitchProgress),
// alignment (AlignmentProgress) and compositing (ComposeResources::progress).
#pragma once

#include <atomic>
#include <concepts>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

namespace convexstitch {

// Called as progress(stage, done, total) on the calling thread of the stage. The function it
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
  // itself: the stages call it from one thread.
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

}  // namespace convexstitch
