// SPDX-License-Identifier: GPL-3.0-or-later
// RateMeter: how often something happens (frames per second), over the last window of time.
#pragma once

#include <deque>
#include <mutex>

namespace morepucks {

/// Counts events stamped on one clock (seconds) and gives their rate over the last `window_s`:
/// (n - 1) / (last - first) of the n events within the window before `now_s`, 0 with fewer than
/// two. An event source that stalls for a window reads 0. Thread-safe: one thread ticks, others read.
class RateMeter {
 public:
  explicit RateMeter(double window_s = 1.0);
  /// An event at `t_s` (non-decreasing).
  void tick(double t_s);
  /// Events per second over (now_s - window_s, now_s].
  double rate_hz(double now_s) const;

 private:
  void forget(double now_s) const;

  const double window_s_;
  mutable std::mutex mutex_;
  mutable std::deque<double> stamps_;
};

}  // namespace morepucks
