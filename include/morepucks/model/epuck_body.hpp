// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck's body as its firmware drives it: wheel speeds clamped and quantised like the motor
// library, 16-bit wrapping step counters, exact differential-drive motion. In the model layer so
// that the simulator and the comm layer's emulators share it without comm depending on sim.
#pragma once

#include <cstdint>
#include <limits>

#include "morepucks/model/epuck.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {

/// Kinematic e-puck: differential drive with the firmware's speed clamping and quantisation and
/// its 16-bit wrapping step counters. Motion over a step with constant wheel speeds is integrated
/// exactly (a circular arc). Used by the simulator and by the e-puck emulator.
class EpuckBody {
 public:
  explicit EpuckBody(const EpuckGeometry& geometry = {}, const Pose2D& pose = {});

  /// Sets the motor speeds as the PC would command them (steps/s): rounded, clamped to
  /// +-max_speed_steps_s and quantised like the firmware.
  void setSpeedCommand(double left_steps_s, double right_steps_s);
  int leftCommand() const { return left_cmd_; }
  int rightCommand() const { return right_cmd_; }
  /// Speeds the motors really run at (steps/s).
  double leftSpeed() const { return left_real_; }
  double rightSpeed() const { return right_real_; }

  /// Moves the robot for dt_s with the current speeds.
  void advance(double dt_s);

  const Pose2D& pose() const { return pose_; }
  void setPose(const Pose2D& pose) { pose_ = pose; }
  /// Body velocity in the arena frame.
  Twist2D twist() const;

  /// The firmware's step counters (16-bit, wrapping).
  std::int16_t leftSteps() const;
  std::int16_t rightSteps() const;
  /// Sets the counters (the firmware's "P" command).
  void setStepCounters(std::int16_t left, std::int16_t right);
  /// The whole step positions, as the e-puck 2 firmware's 32-bit counters give them.
  std::int64_t leftStepsTotal() const;
  std::int64_t rightStepsTotal() const;
  /// Sets the 32-bit counters (e-puck 2 "P").
  void setStepTotals(std::int64_t left, std::int64_t right);
  const EpuckGeometry& geometry() const { return geometry_; }
  /// The wheels' true size relative to the geometry's diameter (1.01: a wheel 1 % larger): the
  /// body moves by scale * metresPerStep() per step while the counters count steps, as a real
  /// e-puck's stepper motors do whatever its tyres are worth. 1, 1 by default. @throws InvalidArgument
  void setWheelScales(double left, double right);
  double leftWheelScale() const { return left_scale_; }
  double rightWheelScale() const { return right_scale_; }

 private:
  EpuckGeometry geometry_;
  Pose2D pose_;
  int left_cmd_ = 0;
  int right_cmd_ = 0;
  double left_real_ = 0.0;
  double right_real_ = 0.0;
  double left_scale_ = 1.0;
  double right_scale_ = 1.0;
  double left_steps_ = 0.0;  // continuous step position, for the counters
  double right_steps_ = 0.0;
  // The sine and cosine of the heading the last arc ended on, for the next arc's start (one
  // sincos per step instead of two; NaN: none yet, and never equal to a heading).
  double arc_theta_ = std::numeric_limits<double>::quiet_NaN();
  double arc_sin_ = 0.0;
  double arc_cos_ = 1.0;
};

}  // namespace morepucks
