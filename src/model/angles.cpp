// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/angles.hpp"

#include <cmath>

namespace morepucks {

double wrapToPi(double angle_rad) {
  if (!std::isfinite(angle_rad)) {
    return angle_rad;
  }
  double a = std::fmod(angle_rad + kPi, kTwoPi);
  if (a < 0.0) {
    a += kTwoPi;
  }
  a -= kPi;
  // fmod maps +pi to -pi; keep the documented half-open interval (-pi, pi].
  return a <= -kPi ? kPi : a;
}

double wrapToTwoPi(double angle_rad) {
  if (!std::isfinite(angle_rad)) {
    return angle_rad;
  }
  double a = std::fmod(angle_rad, kTwoPi);
  if (a < 0.0) {
    a += kTwoPi;
  }
  return a >= kTwoPi ? 0.0 : a;
}

double angleDifference(double a_rad, double b_rad) {
  return wrapToPi(a_rad - b_rad);
}

double interpolateAngle(double a_rad, double b_rad, double w) {
  return wrapToPi(a_rad + w * angleDifference(b_rad, a_rad));
}

}  // namespace morepucks
