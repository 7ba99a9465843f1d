// SPDX-License-Identifier: GPL-3.0-or-later
// The safety watchdog thread: stall detection, capture failure report, battery polling.
#include "safety_watchdog.hpp"

namespace morepucks::app {

SafetyWatchdog::SafetyWatchdog(Timestamp limit, Hooks hooks) : limit_(limit), hooks_(std::move(hooks)) {}

SafetyWatchdog::~SafetyWatchdog() {
  stop();
}

void SafetyWatchdog::start() {
  thread_ = std::thread([this]() { run(); });
}

void SafetyWatchdog::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

bool SafetyWatchdog::waitPeriod() {
  std::unique_lock<std::mutex> lock(mutex_);
  return !wake_.wait_for(lock, std::chrono::milliseconds(20), [this]() { return stopping_; });
}

void SafetyWatchdog::run() {
  bool tripped = false;
  auto next_battery = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (waitPeriod()) {
    if (std::chrono::steady_clock::now() >= next_battery) {
      hooks_.poll_batteries();
      next_battery += std::chrono::seconds(10);
    }
    hooks_.check_capture();
    const Timestamp last = hooks_.last_tick();
    if (last == Timestamp{0}) {
      continue;
    }
    const bool stale = hooks_.clock() - last > limit_;
    if (stale != tripped) {
      hooks_.on_change(stale);
    }
    tripped = stale;
  }
}

}  // namespace morepucks::app
