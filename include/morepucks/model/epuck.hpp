// SPDX-License-Identifier: GPL-3.0-or-later
// Physical facts of the e-puck (version 1) that the simulator, the emulator and the dynamics
// adapters share. Sources: e-puck.org and the firmware's motor code, summarised in docs/protocol.md.
#pragma once

#include <cstdint>

namespace morepucks {

struct EpuckGeometry {
  double wheel_diameter_m = 0.041;     ///< about 41 mm
  double axle_m = 0.053;               ///< distance between the wheels, about 53 mm
  double steps_per_revolution = 1000;  ///< 20-step motor with a 50:1 gear
  double max_speed_steps_s = 1000;     ///< the firmware clamps commands to +-1000
  double body_radius_m = 0.035;        ///< for collisions

  double metresPerStep() const;
  double maxWheelSpeed_m_s() const { return max_speed_steps_s * metresPerStep(); }
};

/// The integer speed command the firmware accepts for a requested speed: rounded and clamped to
/// +-max_speed_steps_s.
int clampSpeedCommand(double requested_steps_s, double max_speed_steps_s = 1000);

/// The speed the e-puck 1 firmware really produces for an integer command: the step period is a
/// whole number of 0.1 ms ticks, floor(10000 / |v|), so the rate is 10000 / floor(10000 / |v|)
/// steps/s with the command's sign (700 -> 714.29, 600 -> 625, 300 -> 303.03). 0 -> 0.
double firmwareRealSpeed(int command_steps_s);

/// The speed an e-puck 1 wheel really runs at when the same command is re-sent every
/// resend_period_s. Below 601 steps/s the motor library (power-save stepping) restarts the step
/// period at every D without counting the step in progress, so only floor(T / P) steps happen per
/// re-send period T, with P the step period (both in 0.1 ms ticks): 300 steps/s re-sent every 5 ms
/// runs at 200. Derived from the library's code (docs/protocol.md). resend_period_s <= 0 (the
/// command sent once, as the link does) or |command| >= 601 gives firmwareRealSpeed(command).
double firmwareRealSpeed(int command_steps_s, double resend_period_s);

/// Wraps a step count the way the firmware's 16-bit counters do.
inline std::int16_t wrapStepCounter(std::int64_t steps) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(static_cast<std::uint64_t>(steps) & 0xFFFFU));
}

/// Difference new - old of two 16-bit counters, assuming fewer than 32768 steps between them.
inline std::int32_t unwrapStepDelta(std::int16_t old_value, std::int16_t new_value) {
  return static_cast<std::int16_t>(
      static_cast<std::uint16_t>(static_cast<std::uint16_t>(new_value) - static_cast<std::uint16_t>(old_value)));
}

}  // namespace morepucks
