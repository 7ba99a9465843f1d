// SPDX-License-Identifier: GPL-3.0-or-later
// The time window of an emulated radio blackout, shared by the Bluetooth and the Wi-Fi emulators.
#pragma once

#include <algorithm>
#include <chrono>

namespace morepucks::comm {

class BlackoutWindow {
 public:
  using Clock = std::chrono::steady_clock;
  /// Out from `from` for `seconds` (none for seconds <= 0).
  void set(Clock::time_point from, double seconds) {
    from_ = from;
    until_ = from + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::max(0.0, seconds)));
  }
  /// Whether the radio is out at `t`.
  bool dark(Clock::time_point t) const { return t >= from_ && t < until_; }

 private:
  Clock::time_point from_{};
  Clock::time_point until_{};
};

}  // namespace morepucks::comm
