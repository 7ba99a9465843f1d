// SPDX-License-Identifier: GPL-3.0-or-later
// A value behind its own mutex: every access is one call that holds the lock for the duration of
// a function, and waiters can block until the value satisfies a condition.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

namespace morepucks {

template <class T>
class Guarded {
 public:
  template <class... Args>
  explicit Guarded(Args&&... args) : value_(std::forward<Args>(args)...) {}

  /// Runs `f(value)` under the lock and returns what it returns.
  template <class F>
  auto with(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(value_);
  }
  template <class F>
  auto with(F&& f) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(value_);
  }
  /// Blocks until `done(value)` or the timeout; returns done's last answer. Changes announce
  /// themselves with notify().
  template <class P>
  bool waitFor(P&& done, std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, timeout, [&]() { return done(value_); });
  }
  void notify() const { changed_.notify_all(); }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  T value_;
};

}  // namespace morepucks
