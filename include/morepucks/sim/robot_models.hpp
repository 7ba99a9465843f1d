// SPDX-License-Identifier: GPL-3.0-or-later
// Simulated robot bodies and the dynamics adapters that turn a control command into actuation.
#pragma once

#include <string>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/sim/epuck_model.hpp"

namespace morepucks::sim {

enum class ModelKind {
  SingleIntegrator,  ///< p' = u
  DoubleIntegrator,  ///< p'' = u - damping * p'  (point mass)
  Epuck,             ///< differential drive, firmware-quantised wheel speeds
};

const char* toString(ModelKind kind);

struct ModelConfig {
  ModelKind kind = ModelKind::Epuck;
  double max_speed_m_s = 0.13;     ///< speed limit of the integrator models
  double max_accel_m_s2 = 1.0;     ///< acceleration limit of the double integrator
  double damping_1_s = 1.0;        ///< viscous damping of the double integrator (and the virtual one)
  double velocity_gain_1_s = 8.0;  ///< tracking gain when a double integrator gets a velocity command
  double lookahead_m = 0.03;       ///< e-puck: feedback-linearised point ahead of the axle
  double body_radius_m = 0.035;    ///< for collisions
  EpuckGeometry epuck;
};

/// One simulated robot. Commands are applied at the control rate and held (zero-order hold);
/// advance() integrates the body at the physics step: RK4 for the continuous models, the exact arc
/// for the e-puck.
class RobotBody {
 public:
  RobotBody(const ModelConfig& config, const Pose2D& pose);

  /// Converts a control command into actuation held until the next command. `dt_s` is the control
  /// period (used by the virtual integrator when an e-puck follows an acceleration law).
  void applyCommand(const control::Command& command, double dt_s);
  /// Stops the robot (zero actuation, virtual velocity cleared).
  void halt();
  void advance(double dt_s);

  const Pose2D& pose() const { return pose_; }
  void setPosition(Vec2 p);
  void setPose(const Pose2D& pose);
  Twist2D twist() const;
  const ModelConfig& config() const { return config_; }
  /// Wheel speed commands actually sent (e-puck; zero for the other models).
  control::WheelSpeeds wheelCommands() const;
  const EpuckBody* epuck() const { return config_.kind == ModelKind::Epuck ? &epuck_ : nullptr; }

 private:
  ModelConfig config_;
  Pose2D pose_;
  Vec2 velocity_;           // integrator models: current velocity
  Vec2 velocity_cmd_;       // single integrator: commanded velocity
  Vec2 accel_cmd_;          // double integrator: commanded input
  double omega_cmd_ = 0.0;  // integrator models given unicycle commands
  Vec2 virtual_velocity_;   // e-puck following an acceleration law
  EpuckBody epuck_;
};

}  // namespace morepucks::sim
