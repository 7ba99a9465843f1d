// SPDX-License-Identifier: GPL-3.0-or-later
// Cosine and sine of the small turns the pose estimator and its slip watch make every frame, by
// their series where the angle is small (exact to rounding there) and by std::cos/std::sin else:
// a heading kept as (cos, sin) and turned on, instead of one sincos per robot per measurement.
#pragma once

#include <cmath>
#include <utility>

#include "morepucks/model/angles.hpp"

namespace morepucks::app::small_turns {

constexpr double kPi = 3.14159265358979323846;

/// cos and sin of `a`, by their series below 0.05 rad (the next terms are below 1e-19 there).
inline std::pair<double, double> cosSin(double a) {
  if (std::abs(a) >= 0.05) {
    return {std::cos(a), std::sin(a)};
  }
  const double a2 = a * a;
  return {1.0 - a2 * (1.0 / 2.0) * (1.0 - a2 * (1.0 / 12.0) * (1.0 - a2 * (1.0 / 30.0) * (1.0 - a2 * (1.0 / 56.0)))),
          a * (1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0) * (1.0 - a2 * (1.0 / 42.0))))};
}

/// (c, s) of an angle turned on by `a`.
inline void turn(double& c, double& s, double a) {
  const auto [ca, sa] = cosSin(a);
  const double c2 = c * ca - s * sa;
  s = s * ca + c * sa;
  c = c2;
}

/// wrapToPi, without its division for the angles already in (-pi, pi].
inline double wrapped(double a) {
  return a > -kPi && a <= kPi ? a : wrapToPi(a);
}

}  // namespace morepucks::app::small_turns
