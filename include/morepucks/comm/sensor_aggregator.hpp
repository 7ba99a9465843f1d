// SPDX-License-Identifier: GPL-3.0-or-later
// The latest sensor values of one robot, merged from the partial replies and stream frames as they
// come, each with the time it was received, and the 16-bit step counters unwrapped into totals.
// Pure (no port, no clock, no lock).
#pragma once

#include <array>
#include <cstdint>

#include "morepucks/comm/codec.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::comm {

/// Latest sensor values, each with the steady-clock time it was received (Timestamp since the
/// steady_clock epoch; zero = never).
struct SensorSnapshot {
  SensorValues values;
  Timestamp proximity_time{0};
  Timestamp steps_time{0};
  /// When the robot read the step counters of steps_time's reply: the middle of the request's
  /// round trip for a polled reply, the arrival less half the mean round trip for a streamed one
  /// (docs/protocol.md §4.3).
  Timestamp steps_sampled{0};
  Timestamp ambient_time{0};
  Timestamp speed_time{0};
  Timestamp accel_time{0};
  Timestamp battery_time{0};
  /// Step counters unwrapped from the 16-bit values since the link first saw them (steps).
  std::int64_t left_steps_total = 0;
  std::int64_t right_steps_total = 0;
  std::uint64_t updates = 0;
};

class SensorAggregator {
 public:
  /// Merges the values present in `v`, received at `now` (the counters read by the robot at
  /// `sampled`); returns the merged snapshot.
  const SensorSnapshot& update(const SensorValues& v, Timestamp now, Timestamp sampled);
  const SensorSnapshot& update(const SensorValues& v, Timestamp now) { return update(v, now, now); }
  const SensorSnapshot& snapshot() const { return snapshot_; }

 private:
  void updateSteps(const std::array<std::int16_t, 2>& steps);

  SensorSnapshot snapshot_;
  bool have_steps_ = false;
  std::int16_t last_left_ = 0;
  std::int16_t last_right_ = 0;
};

}  // namespace morepucks::comm
