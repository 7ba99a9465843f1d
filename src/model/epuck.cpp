// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/epuck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "morepucks/model/angles.hpp"

namespace morepucks {

double EpuckGeometry::metresPerStep() const {
  return kPi * wheel_diameter_m / steps_per_revolution;
}

int clampSpeedCommand(double requested_steps_s, double max_speed_steps_s) {
  if (!std::isfinite(requested_steps_s)) {
    return 0;
  }
  const double clamped = std::clamp(requested_steps_s, -max_speed_steps_s, max_speed_steps_s);
  return static_cast<int>(std::lround(clamped));
}

double firmwareRealSpeed(int command_steps_s) {
  if (command_steps_s == 0) {
    return 0.0;
  }
  const int magnitude = std::abs(command_steps_s);
  const int ticks = 10000 / magnitude;  // integer division == floor for positive values
  const double rate = 10000.0 / std::max(ticks, 1);
  return command_steps_s > 0 ? rate : -rate;
}

double firmwareRealSpeed(int command_steps_s, double resend_period_s) {
  const double once = firmwareRealSpeed(command_steps_s);
  constexpr int kPowerSaveBelow = 601;  // steps/s: the motor library's POWERSAVE threshold
  if (resend_period_s <= 0.0 || command_steps_s == 0 || std::abs(command_steps_s) >= kPowerSaveBelow) {
    return once;
  }
  const int period_ticks = std::max(10000 / std::abs(command_steps_s), 1);
  const auto resend_ticks = static_cast<long>(std::floor(resend_period_s * 10000.0 + 1e-9));
  const double steps_per_resend = std::floor(static_cast<double>(resend_ticks) / period_ticks);
  const double rate = std::min(std::abs(once), steps_per_resend / resend_period_s);
  return command_steps_s > 0 ? rate : -rate;
}

}  // namespace morepucks
