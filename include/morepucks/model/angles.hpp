// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

namespace morepucks {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

/// Wraps an angle to (-pi, pi]. Non-finite input is returned unchanged.
double wrapToPi(double angle_rad);
/// Wraps an angle to [0, 2 pi).
double wrapToTwoPi(double angle_rad);
/// Smallest signed difference a - b, in (-pi, pi].
double angleDifference(double a_rad, double b_rad);
/// Circular mean of two angles weighted (1-w, w); w in [0, 1].
double interpolateAngle(double a_rad, double b_rad, double w);

constexpr double degToRad(double deg) {
  return deg * kPi / 180.0;
}
constexpr double radToDeg(double rad) {
  return rad * 180.0 / kPi;
}

}  // namespace morepucks
