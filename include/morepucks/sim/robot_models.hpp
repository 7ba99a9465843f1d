// SPDX-License-Identifier: GPL-3.0-or-later
// Simulated robot bodies: they integrate the actuation the command adapter (control/command_adapter)
// derived from a control function's command, at the physics step.
#pragma once

#include "morepucks/control/command_adapter.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/sim/epuck_model.hpp"

namespace morepucks::sim {

using control::ModelConfig;
using control::ModelKind;
using control::toString;

/// One simulated robot. Actuation is applied at the control rate and held (zero-order hold);
/// advance() integrates the body at the physics step: RK4 for the continuous models, the exact arc
/// for the e-puck.
class RobotBody {
 public:
  RobotBody(const ModelConfig& config, const Pose2D& pose);

  /// Drives the body with `actuation` until the next call. A velocity set-point is tracked by the
  /// body's own loop (velocity_gain_1_s); an acceleration of a Lagrangian body is realised by the
  /// computed force M a + C v + D v + g(p) at this instant (within max_force_n).
  void apply(const control::Actuation& actuation);
  /// Stops the robot where it is (zero actuation and velocity, for every model: a halted point mass
  /// does not coast and a halted Lagrangian body does not fall) until the next apply().
  void halt();
  void advance(double dt_s);

  const Pose2D& pose() const { return pose_; }
  void setPosition(Vec2 p);
  void setPose(const Pose2D& pose);
  Twist2D twist() const;
  const ModelConfig& config() const { return config_; }
  bool halted() const { return halted_; }
  /// Wheel speed commands actually sent (e-puck; zero for the other models).
  control::WheelSpeeds wheelCommands() const;
  /// The force or acceleration input the body holds now (Lagrangian: N; double integrator: m/s²).
  Vec2 input() const { return config_.kind == ModelKind::lagrangian ? force_ : accel_cmd_; }
  const EpuckBody* epuck() const { return config_.kind == ModelKind::epuck ? &epuck_ : nullptr; }

 private:
  void applyDoubleIntegrator(const control::Actuation& a);
  void applyLagrangian(const control::Actuation& a);
  void advanceDoubleIntegrator(double dt_s);
  void advanceLagrangian(double dt_s);
  void headingFromMotion(double dt_s);

  ModelConfig config_;
  Pose2D pose_;
  Vec2 velocity_;           // continuous models: current velocity
  Vec2 accel_cmd_;          // double integrator: commanded acceleration
  Vec2 force_;              // Lagrangian: commanded force
  double omega_cmd_ = 0.0;  // continuous models given unicycle commands
  bool halted_ = false;
  EpuckBody epuck_;
};

}  // namespace morepucks::sim
