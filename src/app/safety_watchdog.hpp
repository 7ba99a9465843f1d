// SPDX-License-Identifier: GPL-3.0-or-later
// The safety watchdog thread of a run: it trips when no control step came for longer than the
// pose-age limit plus one control period (camera stalled, processing died) and clears when steps
// resume; it also has a failed capture reported and the robots' batteries polled (first after
// 0.5 s, then every 10 s). stop() wakes it at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include "morepucks/model/types.hpp"

namespace morepucks::app {

class SafetyWatchdog {
 public:
  struct Hooks {
    std::function<Timestamp()> clock;           ///< the run's clock
    std::function<Timestamp()> last_tick;       ///< when the last control step ended; 0 before the first
    std::function<void()> check_capture;        ///< every check: report a capture that failed
    std::function<void()> poll_batteries;       ///< every 10 s
    std::function<void(bool stale)> on_change;  ///< true: trip (stop every robot), false: clear
  };
  /// `limit`: the longest gap between two control steps that is not a stall.
  SafetyWatchdog(Timestamp limit, Hooks hooks);
  ~SafetyWatchdog();
  SafetyWatchdog(const SafetyWatchdog&) = delete;
  SafetyWatchdog& operator=(const SafetyWatchdog&) = delete;

  void start();
  /// Wakes the thread and joins it. Idempotent.
  void stop();

 private:
  void run();
  /// Waits one check period; false once stop() was called.
  bool waitPeriod();

  Timestamp limit_;
  Hooks hooks_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace morepucks::app
