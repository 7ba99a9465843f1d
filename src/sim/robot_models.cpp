// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/robot_models.hpp"

#include <cmath>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::sim {
namespace {

Vec2 clampNorm(Vec2 v, double max) {
  const double n = norm(v);
  return (n > max && n > 0.0) ? v * (max / n) : v;
}

}  // namespace

const char* toString(ModelKind kind) {
  switch (kind) {
    case ModelKind::SingleIntegrator: return "single_integrator";
    case ModelKind::DoubleIntegrator: return "double_integrator";
    case ModelKind::Epuck: return "epuck";
  }
  return "?";
}

RobotBody::RobotBody(const ModelConfig& config, const Pose2D& pose)
    : config_(config), pose_(pose), epuck_(config.epuck, pose) {}

void RobotBody::halt() {
  velocity_cmd_ = {};
  accel_cmd_ = {};
  omega_cmd_ = 0.0;
  virtual_velocity_ = {};
  if (config_.kind == ModelKind::Epuck) {
    epuck_.setSpeedCommand(0.0, 0.0);
  } else if (config_.kind == ModelKind::SingleIntegrator) {
    velocity_ = {};
  } else {
    // A point mass cannot stop instantly: brake as hard as allowed.
    accel_cmd_ = {};
  }
}

void RobotBody::applyCommand(const control::Command& command, double dt_s) {
  using control::CommandKind;
  if (!command.isFinite()) {
    halt();
    return;
  }
  const double heading = pose_.theta_rad;
  switch (config_.kind) {
    case ModelKind::SingleIntegrator: {
      omega_cmd_ = 0.0;
      switch (command.kind) {
        case CommandKind::Velocity: velocity_cmd_ = command.planar; break;
        case CommandKind::Acceleration: velocity_cmd_ = velocity_cmd_ + command.planar * dt_s; break;
        case CommandKind::Unicycle:
          velocity_cmd_ = headingVector(heading) * command.v_m_s;
          omega_cmd_ = command.omega_rad_s;
          break;
        case CommandKind::WheelSpeeds: {
          const auto u = control::wheelsToUnicycle({command.left_steps_s, command.right_steps_s}, config_.epuck);
          velocity_cmd_ = headingVector(heading) * u.v_m_s;
          omega_cmd_ = u.omega_rad_s;
          break;
        }
      }
      velocity_cmd_ = clampNorm(velocity_cmd_, config_.max_speed_m_s);
      velocity_ = velocity_cmd_;
      break;
    }
    case ModelKind::DoubleIntegrator: {
      omega_cmd_ = 0.0;
      Vec2 a;
      switch (command.kind) {
        case CommandKind::Acceleration: a = command.planar; break;
        case CommandKind::Velocity:
          a = (clampNorm(command.planar, config_.max_speed_m_s) - velocity_) * config_.velocity_gain_1_s +
              velocity_ * config_.damping_1_s;
          break;
        case CommandKind::Unicycle:
          a = (headingVector(heading) * command.v_m_s - velocity_) * config_.velocity_gain_1_s +
              velocity_ * config_.damping_1_s;
          omega_cmd_ = command.omega_rad_s;
          break;
        case CommandKind::WheelSpeeds: {
          const auto u = control::wheelsToUnicycle({command.left_steps_s, command.right_steps_s}, config_.epuck);
          a = (headingVector(heading) * u.v_m_s - velocity_) * config_.velocity_gain_1_s +
              velocity_ * config_.damping_1_s;
          omega_cmd_ = u.omega_rad_s;
          break;
        }
      }
      accel_cmd_ = clampNorm(a, config_.max_accel_m_s2);
      break;
    }
    case ModelKind::Epuck: {
      control::WheelSpeeds w;
      switch (command.kind) {
        case CommandKind::Velocity:
          w = control::pointVelocityToWheels(command.planar, heading, config_.lookahead_m, config_.epuck);
          break;
        case CommandKind::Acceleration: {
          virtual_velocity_ += (command.planar - virtual_velocity_ * config_.damping_1_s) * dt_s;
          virtual_velocity_ = clampNorm(virtual_velocity_, config_.epuck.maxWheelSpeed_m_s());
          w = control::pointVelocityToWheels(virtual_velocity_, heading, config_.lookahead_m, config_.epuck);
          break;
        }
        case CommandKind::Unicycle:
          w = control::saturateWheels(control::unicycleToWheels({command.v_m_s, command.omega_rad_s}, config_.epuck),
                                      config_.epuck.max_speed_steps_s);
          break;
        case CommandKind::WheelSpeeds: w = {command.left_steps_s, command.right_steps_s}; break;
      }
      epuck_.setSpeedCommand(w.left_steps_s, w.right_steps_s);
      break;
    }
  }
}

void RobotBody::advance(double dt_s) {
  switch (config_.kind) {
    case ModelKind::SingleIntegrator: {
      // Constant velocity over the step: RK4 reduces to the exact update.
      pose_.x_m += velocity_.x * dt_s;
      pose_.y_m += velocity_.y * dt_s;
      if (omega_cmd_ != 0.0) {
        pose_.theta_rad = wrapToPi(pose_.theta_rad + omega_cmd_ * dt_s);
      } else if (norm(velocity_) > 1e-6) {
        pose_.theta_rad = std::atan2(velocity_.y, velocity_.x);
      }
      break;
    }
    case ModelKind::DoubleIntegrator: {
      // RK4 on (p, v)' = (v, u - c v) with u held.
      const double c = config_.damping_1_s;
      const Vec2 u = accel_cmd_;
      auto acc = [&](Vec2 v) { return u - v * c; };
      const Vec2 p0 = pose_.position();
      const Vec2 v0 = velocity_;
      const Vec2 k1p = v0, k1v = acc(v0);
      const Vec2 k2p = v0 + k1v * (0.5 * dt_s), k2v = acc(v0 + k1v * (0.5 * dt_s));
      const Vec2 k3p = v0 + k2v * (0.5 * dt_s), k3v = acc(v0 + k2v * (0.5 * dt_s));
      const Vec2 k4p = v0 + k3v * dt_s, k4v = acc(v0 + k3v * dt_s);
      const Vec2 p1 = p0 + (k1p + k2p * 2.0 + k3p * 2.0 + k4p) * (dt_s / 6.0);
      velocity_ = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt_s / 6.0);
      pose_.x_m = p1.x;
      pose_.y_m = p1.y;
      if (omega_cmd_ != 0.0) {
        pose_.theta_rad = wrapToPi(pose_.theta_rad + omega_cmd_ * dt_s);
      } else if (norm(velocity_) > 1e-6) {
        pose_.theta_rad = std::atan2(velocity_.y, velocity_.x);
      }
      break;
    }
    case ModelKind::Epuck:
      epuck_.advance(dt_s);
      pose_ = epuck_.pose();
      break;
  }
}

void RobotBody::setPosition(Vec2 p) {
  pose_.x_m = p.x;
  pose_.y_m = p.y;
  if (config_.kind == ModelKind::Epuck) {
    epuck_.setPose(pose_);
  }
}

void RobotBody::setPose(const Pose2D& pose) {
  pose_ = pose;
  if (config_.kind == ModelKind::Epuck) {
    epuck_.setPose(pose_);
  }
}

Twist2D RobotBody::twist() const {
  if (config_.kind == ModelKind::Epuck) {
    return epuck_.twist();
  }
  return {velocity_.x, velocity_.y, omega_cmd_};
}

control::WheelSpeeds RobotBody::wheelCommands() const {
  if (config_.kind != ModelKind::Epuck) {
    return {};
  }
  return {static_cast<double>(epuck_.leftCommand()), static_cast<double>(epuck_.rightCommand())};
}

}  // namespace morepucks::sim
