// SPDX-License-Identifier: GPL-3.0-or-later
// The one command adapter of each robot model: turns what a control function returned into what the
// robot's actuators get. The simulator and the experiment control loop both use it, so a law gets the
// same actuation in simulation and in the lab. An e-puck following an acceleration law integrates it
// through a damped virtual velocity (state kept here, cleared by reset()).
#pragma once

#include <string>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/control/robot_model.hpp"

namespace morepucks::control {

/// What a body is driven with until the next control step.
struct Actuation {
  enum class Kind {
    wheels,             ///< e-puck wheel speeds, steps/s (saturated, not yet rounded)
    velocity_setpoint,  ///< planar velocity (and turn rate) the body's own low-level loop tracks
    acceleration,       ///< planar acceleration, m/s² (already within the model's limit)
    force,              ///< planar force on a Lagrangian body, N (already within the model's limit)
  };
  Kind kind = Kind::wheels;
  WheelSpeeds wheels;
  Vec2 planar;               ///< velocity_setpoint m/s, Acceleration m/s², Force N
  double omega_rad_s = 0.0;  ///< velocity_setpoint of a model with a heading; 0: heading follows the velocity
  bool turn = false;         ///< velocity_setpoint: omega_rad_s is commanded (unicycle / wheel commands)

  static Actuation stop() { return {}; }
  bool operator==(const Actuation& o) const {
    return kind == o.kind && wheels.left_steps_s == o.wheels.left_steps_s &&
           wheels.right_steps_s == o.wheels.right_steps_s && planar == o.planar && omega_rad_s == o.omega_rad_s &&
           turn == o.turn;
  }
};

const char* toString(Actuation::Kind kind);

/// Result of adapting one command: the actuation, or a refusal naming the model and the kinds it takes.
struct Adapted {
  Actuation actuation;
  bool refused = false;
  std::string reason;  ///< one line when refused
};

class CommandAdapter {
 public:
  explicit CommandAdapter(const ModelConfig& model) : model_(model) {}

  /// Turns `command` into actuation for a robot whose measured pose is `pose` (its heading steers the
  /// e-puck and the unicycle commands), over one control period `dt_s`. Refuses a kind the model does
  /// not accept (control::accepts) and a non-finite command.
  Adapted adapt(const Command& command, const Pose2D& pose, double dt_s);
  /// Forgets the virtual velocity (the robot was stopped).
  void reset() { virtual_velocity_ = {}; }
  const ModelConfig& model() const { return model_; }
  /// The virtual velocity an e-puck or single integrator integrates acceleration commands into.
  Vec2 virtualVelocity() const { return virtual_velocity_; }

 private:
  Actuation wheels(WheelSpeeds w) const;
  Actuation velocitySetpoint(Vec2 v, double omega, bool turn) const;
  Adapted adaptEpuck(const Command& command, const Pose2D& pose, double dt_s);
  Adapted adaptPoint(const Command& command, const Pose2D& pose, double dt_s);

  ModelConfig model_;
  Vec2 virtual_velocity_;
};

}  // namespace morepucks::control
