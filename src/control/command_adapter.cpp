// SPDX-License-Identifier: GPL-3.0-or-later
// Command -> actuation for each robot model (see command_adapter.hpp).
#include "morepucks/control/command_adapter.hpp"

#include <fmt/format.h>

#include "morepucks/model/geometry.hpp"

namespace morepucks::control {
namespace {

Vec2 clampNorm(Vec2 v, double max) {
  const double n = norm(v);
  return (n > max && n > 0.0) ? v * (max / n) : v;
}

}  // namespace

const char* toString(Actuation::Kind kind) {
  switch (kind) {
    case Actuation::Kind::wheels: return "wheels";
    case Actuation::Kind::velocity_setpoint: return "velocity_setpoint";
    case Actuation::Kind::acceleration: return "acceleration";
    case Actuation::Kind::force: return "force";
  }
  return "?";
}

Actuation CommandAdapter::wheels(WheelSpeeds w) const {
  Actuation a;
  a.kind = Actuation::Kind::wheels;
  a.wheels = w;
  return a;
}

Actuation CommandAdapter::velocitySetpoint(Vec2 v, double omega, bool turn) const {
  Actuation a;
  a.kind = Actuation::Kind::velocity_setpoint;
  a.planar = v;
  a.omega_rad_s = omega;
  a.turn = turn;
  return a;
}

Adapted CommandAdapter::adapt(const Command& command, const Pose2D& pose, double dt_s) {
  if (!command.isFinite()) {
    return {Actuation::stop(), true, "the command is not finite"};
  }
  if (!accepts(model_.kind, command.kind)) {
    return {Actuation::stop(), true,
            fmt::format("a {} command, which model {} does not accept (it takes {})", toString(command.kind),
                        toString(model_.kind), acceptedCommands(model_.kind))};
  }
  return model_.kind == ModelKind::epuck ? adaptEpuck(command, pose, dt_s) : adaptPoint(command, pose, dt_s);
}

Adapted CommandAdapter::adaptEpuck(const Command& command, const Pose2D& pose, double dt_s) {
  const double heading = pose.theta_rad;
  const EpuckGeometry& g = model_.epuck;
  Adapted out;
  switch (command.kind) {
    case CommandKind::velocity:
      out.actuation = wheels(pointVelocityToWheels(command.planar, heading, model_.lookahead_m, g));
      break;
    case CommandKind::acceleration:
      virtual_velocity_ += (command.planar - virtual_velocity_ * model_.damping_1_s) * dt_s;
      virtual_velocity_ = clampNorm(virtual_velocity_, g.maxWheelSpeed_m_s());
      out.actuation = wheels(pointVelocityToWheels(virtual_velocity_, heading, model_.lookahead_m, g));
      break;
    case CommandKind::unicycle:
      out.actuation =
          wheels(saturateWheels(unicycleToWheels({command.v_m_s, command.omega_rad_s}, g), g.max_speed_steps_s));
      break;
    case CommandKind::wheel_speeds:
      out.actuation = wheels(saturateWheels({command.left_steps_s, command.right_steps_s}, g.max_speed_steps_s));
      break;
    case CommandKind::force: break;  // refused by accepts()
  }
  return out;
}

Adapted CommandAdapter::adaptPoint(const Command& command, const Pose2D& pose, double dt_s) {
  const Vec2 heading = headingVector(pose.theta_rad);
  const bool single = model_.kind == ModelKind::single_integrator;
  const bool lagrangian = model_.kind == ModelKind::lagrangian;
  Adapted out;
  switch (command.kind) {
    case CommandKind::velocity:
      // (the single integrator's set-point is clamped once, below)
      out.actuation =
          velocitySetpoint(single ? command.planar : clampNorm(command.planar, model_.max_speed_m_s), 0.0, false);
      break;
    case CommandKind::acceleration:
      if (single) {
        // No inertia to push: the acceleration is integrated into the velocity set-point.
        out.actuation = velocitySetpoint(virtual_velocity_ + command.planar * dt_s, 0.0, false);
      } else {
        out.actuation.kind = Actuation::Kind::acceleration;
        out.actuation.planar = lagrangian ? command.planar : clampNorm(command.planar, model_.max_accel_m_s2);
      }
      break;
    case CommandKind::force:
      out.actuation.kind = lagrangian ? Actuation::Kind::force : Actuation::Kind::acceleration;
      out.actuation.planar = lagrangian ? clampNorm(command.planar, model_.max_force_n)
                                        : clampNorm(command.planar / model_.mass_kg, model_.max_accel_m_s2);
      break;
    case CommandKind::unicycle:
      out.actuation = velocitySetpoint(heading * command.v_m_s, command.omega_rad_s, true);
      break;
    case CommandKind::wheel_speeds: {
      const auto u = wheelsToUnicycle({command.left_steps_s, command.right_steps_s}, model_.epuck);
      out.actuation = velocitySetpoint(heading * u.v_m_s, u.omega_rad_s, true);
      break;
    }
  }
  if (single && out.actuation.kind == Actuation::Kind::velocity_setpoint) {
    out.actuation.planar = clampNorm(out.actuation.planar, model_.max_speed_m_s);
    virtual_velocity_ = out.actuation.planar;
  }
  return out;
}

}  // namespace morepucks::control
