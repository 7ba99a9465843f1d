// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/sim/robot_models.hpp"

namespace morepucks::sim {
namespace {

TEST(RobotModels, SingleIntegratorFollowsVelocityWithSaturation) {
  ModelConfig c;
  c.kind = ModelKind::SingleIntegrator;
  c.max_speed_m_s = 0.1;
  RobotBody b(c, {0.5, 0.5, 0.0});
  b.applyCommand(control::Command::velocity({0.3, 0.4}), 0.05);  // |u| = 0.5 -> 0.1
  for (int i = 0; i < 1000; ++i) {
    b.advance(0.001);
  }
  EXPECT_NEAR(b.pose().x_m, 0.5 + 0.06, 1e-12);
  EXPECT_NEAR(b.pose().y_m, 0.5 + 0.08, 1e-12);
  EXPECT_NEAR(b.pose().theta_rad, std::atan2(0.4, 0.3), 1e-12);
}

TEST(RobotModels, DoubleIntegratorMatchesTheAnalyticSolution) {
  // p'' = a - c p' from rest: v(t) = a/c (1 - e^{-ct}), p(t) = a/c (t - (1 - e^{-ct})/c)
  ModelConfig c;
  c.kind = ModelKind::DoubleIntegrator;
  c.damping_1_s = 2.0;
  c.max_accel_m_s2 = 10.0;
  RobotBody b(c, {0.0, 0.0, 0.0});
  b.applyCommand(control::Command::acceleration({0.5, 0.0}), 0.05);
  const double t = 1.0;
  for (int i = 0; i < 100; ++i) {
    b.advance(0.01);
  }
  const double k = 0.5 / 2.0;
  EXPECT_NEAR(b.pose().x_m, k * (t - (1 - std::exp(-2.0 * t)) / 2.0), 1e-9);
  EXPECT_NEAR(b.twist().vx_m_s, k * (1 - std::exp(-2.0 * t)), 1e-9);
}

TEST(RobotModels, EpuckVelocityCommandGoesThroughFeedbackLinearisation) {
  ModelConfig c;  // e-puck by default
  RobotBody b(c, {1.0, 0.75, 0.0});
  b.applyCommand(control::Command::velocity({0.05, 0.0}), 0.05);
  const auto w = b.wheelCommands();
  EXPECT_EQ(w.left_steps_s, w.right_steps_s);
  EXPECT_NEAR(w.left_steps_s, std::round(0.05 / c.epuck.metresPerStep()), 1e-9);
  b.applyCommand(control::Command::velocity({0.0, 0.05}), 0.05);  // sideways: turn left on the spot
  const auto t = b.wheelCommands();
  EXPECT_LT(t.left_steps_s, 0.0);
  EXPECT_GT(t.right_steps_s, 0.0);
}

TEST(RobotModels, NonFiniteCommandHalts) {
  ModelConfig c;
  RobotBody b(c, {1.0, 0.75, 0.0});
  b.applyCommand(control::Command::wheels(500, 500), 0.05);
  b.applyCommand(control::Command::velocity({std::nan(""), 0.0}), 0.05);
  EXPECT_EQ(b.wheelCommands().left_steps_s, 0.0);
  EXPECT_EQ(b.wheelCommands().right_steps_s, 0.0);
}

}  // namespace
}  // namespace morepucks::sim
