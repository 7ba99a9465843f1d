// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"

namespace morepucks {
namespace {

TEST(Angles, WrapToPiKeepsHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrapToPi(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrapToPi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapToPi(-kPi), kPi);
  EXPECT_NEAR(wrapToPi(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrapToPi(kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(wrapToPi(-kPi - 0.1), kPi - 0.1, 1e-12);
  EXPECT_NEAR(wrapToPi(100.0), std::remainder(100.0, kTwoPi), 1e-9);
  for (double a = -50.0; a < 50.0; a += 0.37) {
    const double w = wrapToPi(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-9);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-9);
  }
}

TEST(Angles, NonFiniteInputIsReturnedUnchanged) {
  EXPECT_TRUE(std::isnan(wrapToPi(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isinf(wrapToPi(std::numeric_limits<double>::infinity())));
}

TEST(Angles, WrapToTwoPi) {
  EXPECT_DOUBLE_EQ(wrapToTwoPi(0.0), 0.0);
  EXPECT_NEAR(wrapToTwoPi(-0.5), kTwoPi - 0.5, 1e-12);
  EXPECT_NEAR(wrapToTwoPi(kTwoPi + 0.25), 0.25, 1e-12);
}

TEST(Angles, DifferenceAndInterpolationTakeTheShortWay) {
  EXPECT_NEAR(angleDifference(degToRad(170), degToRad(-170)), degToRad(-20), 1e-12);
  EXPECT_NEAR(angleDifference(degToRad(-170), degToRad(170)), degToRad(20), 1e-12);
  EXPECT_NEAR(interpolateAngle(degToRad(170), degToRad(-170), 0.5), kPi, 1e-12);
  EXPECT_NEAR(radToDeg(degToRad(37.5)), 37.5, 1e-12);
}

}  // namespace
}  // namespace morepucks
