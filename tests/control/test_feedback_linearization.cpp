// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/epuck_model.hpp"

namespace morepucks::control {
namespace {

constexpr double kL = 0.03;

// The point ahead moves with the requested velocity, whatever the heading.
class FeedbackLinearizationAtHeading : public ::testing::TestWithParam<double> {};

TEST_P(FeedbackLinearizationAtHeading, PointAheadMovesWithTheRequestedVelocity) {
  const double theta = GetParam();
  for (const Vec2 u : {Vec2{0.05, 0.0}, Vec2{0.0, 0.05}, Vec2{-0.03, 0.04}, Vec2{-0.05, 0.0}}) {
    const UnicycleVelocity uv = feedbackLinearize(u, theta, kL);
    // d/dt of p = (x, y) + l (cos, sin): (v cos - l w sin, v sin + l w cos)
    const Vec2 pdot{uv.v_m_s * std::cos(theta) - kL * uv.omega_rad_s * std::sin(theta),
                    uv.v_m_s * std::sin(theta) + kL * uv.omega_rad_s * std::cos(theta)};
    EXPECT_NEAR(pdot.x, u.x, 1e-12);
    EXPECT_NEAR(pdot.y, u.y, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Headings, FeedbackLinearizationAtHeading, ::testing::Values(0.0, kPi / 2, kPi, -kPi / 2, 2.5));

TEST(FeedbackLinearization, KnownValuesAtZeroHalfPiAndPi) {
  // At theta = 0 a velocity along +x is pure forward motion.
  auto a = feedbackLinearize({0.1, 0.0}, 0.0, kL);
  EXPECT_NEAR(a.v_m_s, 0.1, 1e-12);
  EXPECT_NEAR(a.omega_rad_s, 0.0, 1e-12);
  // At theta = pi/2, +x is to the robot's right: no forward speed, turn clockwise.
  auto b = feedbackLinearize({0.1, 0.0}, kPi / 2, kL);
  EXPECT_NEAR(b.v_m_s, 0.0, 1e-12);
  EXPECT_NEAR(b.omega_rad_s, -0.1 / kL, 1e-12);
  // At theta = pi, +x is behind: reverse.
  auto c = feedbackLinearize({0.1, 0.0}, kPi, kL);
  EXPECT_NEAR(c.v_m_s, -0.1, 1e-12);
  EXPECT_NEAR(c.omega_rad_s, 0.0, 1e-9);
  EXPECT_THROW(feedbackLinearize({0.1, 0.0}, 0.0, 0.0), InvalidArgument);
}

TEST(FeedbackLinearization, WheelConversionRoundTrips) {
  const EpuckGeometry g;
  const UnicycleVelocity u{0.05, 1.2};
  const WheelSpeeds w = unicycleToWheels(u, g);
  EXPECT_GT(w.right_steps_s, w.left_steps_s);  // positive omega turns left: right wheel faster
  const UnicycleVelocity back = wheelsToUnicycle(w, g);
  EXPECT_NEAR(back.v_m_s, u.v_m_s, 1e-12);
  EXPECT_NEAR(back.omega_rad_s, u.omega_rad_s, 1e-12);
  // 1000 steps/s is one revolution per second: pi * 41 mm per second.
  EXPECT_NEAR(wheelsToUnicycle({1000, 1000}, g).v_m_s, kPi * 0.041, 1e-12);
}

TEST(FeedbackLinearization, SaturationKeepsTheDirectionOfThePoint) {
  const EpuckGeometry g;
  const double theta = 0.7;
  const Vec2 u{0.5, -0.3};  // far beyond what the wheels can do
  const WheelSpeeds w = pointVelocityToWheels(u, theta, kL, g);
  EXPECT_LE(std::max(std::abs(w.left_steps_s), std::abs(w.right_steps_s)), g.max_speed_steps_s + 1e-9);
  EXPECT_NEAR(std::max(std::abs(w.left_steps_s), std::abs(w.right_steps_s)), g.max_speed_steps_s, 1e-9);
  const UnicycleVelocity uv = wheelsToUnicycle(w, g);
  const Vec2 pdot{uv.v_m_s * std::cos(theta) - kL * uv.omega_rad_s * std::sin(theta),
                  uv.v_m_s * std::sin(theta) + kL * uv.omega_rad_s * std::cos(theta)};
  EXPECT_NEAR(std::atan2(pdot.y, pdot.x), std::atan2(u.y, u.x), 1e-12);
  EXPECT_LT(norm(pdot), norm(u));
  const WheelSpeeds nan = saturateWheels({std::nan(""), 1.0}, 1000);
  EXPECT_EQ(nan.left_steps_s, 0.0);
  EXPECT_EQ(nan.right_steps_s, 0.0);
}

TEST(FeedbackLinearization, ClosedLoopDrivesThePointToAGoal) {
  // Integrate a real e-puck body with the adapter and a proportional law on the point ahead.
  const EpuckGeometry g;
  for (double theta0 : {0.0, kPi / 2, kPi}) {
    sim::EpuckBody body(g, {0.5, 0.5, theta0});
    const Vec2 goal{1.0, 0.8};
    for (int k = 0; k < 400; ++k) {  // 20 s at 20 Hz
      const Vec2 p = lookaheadPoint(body.pose(), kL);
      const WheelSpeeds w = pointVelocityToWheels((goal - p) * 1.0, body.pose().theta_rad, kL, g);
      body.setSpeedCommand(w.left_steps_s, w.right_steps_s);
      for (int s = 0; s < 50; ++s) {
        body.advance(0.001);
      }
    }
    EXPECT_LT(distance(lookaheadPoint(body.pose(), kL), goal), 0.005) << "theta0 = " << theta0;
  }
}

}  // namespace
}  // namespace morepucks::control
