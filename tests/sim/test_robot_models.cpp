// SPDX-License-Identifier: GPL-3.0-or-later
// The simulated bodies, driven through their model's command adapter, against closed-form motion.
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/control/command_adapter.hpp"
#include "morepucks/sim/robot_models.hpp"

namespace morepucks::sim {
namespace {

/// Adapts `command` for the body's model and applies it (what the simulator does at a control tick).
void drive(RobotBody& b, control::CommandAdapter& adapter, const control::Command& command, double dt_s = 0.05) {
  const control::Adapted a = adapter.adapt(command, b.pose(), dt_s);
  if (a.refused) {
    b.halt();
  } else {
    b.apply(a.actuation);
  }
}

void advanceFor(RobotBody& b, double seconds, double dt_s) {
  const auto steps = static_cast<int>(std::llround(seconds / dt_s));
  for (int i = 0; i < steps; ++i) {
    b.advance(dt_s);
  }
}

TEST(RobotModels, SingleIntegratorFollowsVelocityWithSaturation) {
  ModelConfig c;
  c.kind = ModelKind::single_integrator;
  c.max_speed_m_s = 0.1;
  RobotBody b(c, {0.5, 0.5, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::velocity({0.3, 0.4}));  // |u| = 0.5 -> 0.1
  advanceFor(b, 1.0, 0.001);
  EXPECT_NEAR(b.pose().x_m, 0.5 + 0.06, 1e-12);
  EXPECT_NEAR(b.pose().y_m, 0.5 + 0.08, 1e-12);
  EXPECT_NEAR(b.pose().theta_rad, std::atan2(0.4, 0.3), 1e-12);
}

TEST(RobotModels, DoubleIntegratorMatchesTheAnalyticSolution) {
  // p'' = a - c p' from rest: v(t) = a/c (1 - e^{-ct}), p(t) = a/c (t - (1 - e^{-ct})/c)
  ModelConfig c;
  c.kind = ModelKind::double_integrator;
  c.damping_1_s = 2.0;
  c.max_accel_m_s2 = 10.0;
  RobotBody b(c, {0.0, 0.0, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::acceleration({0.5, 0.0}));
  advanceFor(b, 1.0, 0.01);
  const double k = 0.5 / 2.0;
  EXPECT_NEAR(b.pose().x_m, k * (1.0 - (1 - std::exp(-2.0)) / 2.0), 1e-9);
  EXPECT_NEAR(b.twist().vx_m_s, k * (1 - std::exp(-2.0)), 1e-9);
}

TEST(RobotModels, DoubleIntegratorTakesAccelerationsFarAboveTheOldCapAndForcesThroughItsMass) {
  ModelConfig c;
  c.kind = ModelKind::double_integrator;
  c.damping_1_s = 0.0;
  c.max_accel_m_s2 = 1e4;
  c.mass_kg = 2.0;
  RobotBody b(c, {0.0, 0.0, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::acceleration({500.0, 0.0}));
  advanceFor(b, 0.01, 0.001);
  EXPECT_NEAR(b.twist().vx_m_s, 5.0, 1e-9) << "500 m/s² for 10 ms, undamped";
  drive(b, adapter, control::Command::force({0.0, 100.0}));  // 100 N on 2 kg
  advanceFor(b, 0.01, 0.001);
  EXPECT_NEAR(b.twist().vy_m_s, 0.5, 1e-9);
}

ModelConfig lagrangian() {
  ModelConfig c;
  c.kind = ModelKind::lagrangian;
  c.mass_kg = 2.0;
  c.max_force_n = 1e6;
  return c;
}

TEST(RobotModels, LagrangianFallsLikeADampedSpringUnderItsGravityTerm) {
  // With nu' = nu'' = 0, u = 0 and D = d I: m x'' + d x' + m_f (mu/r^3) x = 0 on each axis.
  ModelConfig c = lagrangian();
  c.lagrangian = {1.5, 0.0, 0.0, 0.5, 0.4, {1.0, 0.75}};  // m_f, nu', nu'', mu/r^3, d, origin
  RobotBody b(c, {1.3, 0.75, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::force({0.0, 0.0}));
  advanceFor(b, 4.0, 0.001);
  const double m = 2.0, d = 0.4, k = 1.5 * 0.5;
  const double zeta = d / (2.0 * m), w = std::sqrt(k / m - zeta * zeta);
  const double t = 4.0, x0 = 0.3;
  const double x = std::exp(-zeta * t) * (x0 * std::cos(w * t) + x0 * zeta / w * std::sin(w * t));
  EXPECT_NEAR(b.pose().x_m - 1.0, x, 1e-9);
  EXPECT_NEAR(b.pose().y_m, 0.75, 1e-12);
}

TEST(RobotModels, LagrangianCoriolisTermTurnsTheVelocityAtTwiceTheOrbitalRate) {
  // Only C: m v' = -2 m nu' J v, so v turns clockwise at 2 nu' with constant speed (closed form).
  ModelConfig c = lagrangian();
  c.lagrangian = {0.0, 0.25, 0.0, 0.0, 0.0, {1.0, 0.75}};
  RobotBody b(c, {1.0, 0.75, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::acceleration({1.0, 0.0}));  // computed force: exactly 1 m/s² at rest
  advanceFor(b, 0.1, 0.001);
  drive(b, adapter, control::Command::force({0.0, 0.0}));
  const Vec2 v0 = b.twist().linear();
  advanceFor(b, 2.0, 0.001);
  const double angle = -2.0 * 0.25 * 2.0;
  const Vec2 v = b.twist().linear();
  EXPECT_NEAR(v.x, v0.x * std::cos(angle) - v0.y * std::sin(angle), 1e-9);
  EXPECT_NEAR(v.y, v0.x * std::sin(angle) + v0.y * std::cos(angle), 1e-9);
}

TEST(RobotModels, LagrangianAccelerationCommandIsRealisedByTheComputedForce) {
  // Gravity and Coriolis on: the computed force makes the body accelerate as commanded over a
  // short hold (held force, so only to first order in the hold time).
  ModelConfig c = lagrangian();
  RobotBody b(c, {1.5, 1.0, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::acceleration({0.2, -0.1}));
  advanceFor(b, 0.01, 0.001);
  EXPECT_NEAR(b.twist().vx_m_s, 0.002, 2e-5);
  EXPECT_NEAR(b.twist().vy_m_s, -0.001, 2e-5);
}

TEST(RobotModels, EpuckVelocityCommandGoesThroughFeedbackLinearisation) {
  ModelConfig c;  // e-puck by default
  RobotBody b(c, {1.0, 0.75, 0.0});
  control::CommandAdapter adapter(c);
  drive(b, adapter, control::Command::velocity({0.05, 0.0}));
  const auto w = b.wheelCommands();
  EXPECT_EQ(w.left_steps_s, w.right_steps_s);
  EXPECT_NEAR(w.left_steps_s, std::round(0.05 / c.epuck.metresPerStep()), 1e-9);
  drive(b, adapter, control::Command::velocity({0.0, 0.05}));  // sideways: turn left on the spot
  const auto t = b.wheelCommands();
  EXPECT_LT(t.left_steps_s, 0.0);
  EXPECT_GT(t.right_steps_s, 0.0);
}

TEST(RobotModels, EveryHaltedModelStopsAtOnce) {
  for (ModelKind kind :
       {ModelKind::single_integrator, ModelKind::double_integrator, ModelKind::lagrangian, ModelKind::epuck}) {
    ModelConfig c = lagrangian();
    c.kind = kind;
    c.damping_1_s = 0.0;  // an undamped point mass would coast forever
    c.max_speed_m_s = 1.0;
    c.max_accel_m_s2 = 100.0;
    RobotBody b(c, {0.4, 0.4, 0.0});
    control::CommandAdapter adapter(c);
    drive(b, adapter, control::Command::velocity({0.1, 0.05}));
    advanceFor(b, 0.5, 0.001);
    ASSERT_GT(norm(b.twist().linear()), 0.01) << toString(kind);
    b.halt();
    const Pose2D at_halt = b.pose();
    advanceFor(b, 2.0, 0.001);
    EXPECT_NEAR(distance(b.pose().position(), at_halt.position()), 0.0, 1e-12) << toString(kind);
    EXPECT_EQ(norm(b.twist().linear()), 0.0) << toString(kind);
  }
}

}  // namespace
}  // namespace morepucks::sim
