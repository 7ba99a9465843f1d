// SPDX-License-Identifier: GPL-3.0-or-later
// Integration of the simulated bodies (see robot_models.hpp).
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

/// One RK4 step of (p, v)' = (v, acc(p, v)) with the input held.
template <class Acc>
void rk4(Vec2& p, Vec2& v, double dt, Acc acc) {
  const Vec2 p0 = p;
  const Vec2 v0 = v;
  const Vec2 k1p = v0, k1v = acc(p0, v0);
  const Vec2 k2p = v0 + k1v * (0.5 * dt), k2v = acc(p0 + k1p * (0.5 * dt), v0 + k1v * (0.5 * dt));
  const Vec2 k3p = v0 + k2v * (0.5 * dt), k3v = acc(p0 + k2p * (0.5 * dt), v0 + k2v * (0.5 * dt));
  const Vec2 k4p = v0 + k3v * dt, k4v = acc(p0 + k3p * dt, v0 + k3v * dt);
  p = p0 + (k1p + k2p * 2.0 + k3p * 2.0 + k4p) * (dt / 6.0);
  v = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
}

}  // namespace

RobotBody::RobotBody(const ModelConfig& config, const Pose2D& pose)
    : config_(config), pose_(pose), epuck_(config.epuck, pose) {}

void RobotBody::halt() {
  accel_cmd_ = {};
  force_ = {};
  omega_cmd_ = 0.0;
  velocity_ = {};
  halted_ = true;
  if (config_.kind == ModelKind::epuck) {
    epuck_.setSpeedCommand(0.0, 0.0);
  }
}

void RobotBody::apply(const control::Actuation& a) {
  using Kind = control::Actuation::Kind;
  halted_ = false;
  switch (config_.kind) {
    case ModelKind::epuck:
      epuck_.setSpeedCommand(a.kind == Kind::wheels ? a.wheels.left_steps_s : 0.0,
                             a.kind == Kind::wheels ? a.wheels.right_steps_s : 0.0);
      break;
    case ModelKind::single_integrator:
      velocity_ = a.kind == Kind::velocity_setpoint ? a.planar : Vec2{};
      omega_cmd_ = a.turn ? a.omega_rad_s : 0.0;
      break;
    case ModelKind::double_integrator: applyDoubleIntegrator(a); break;
    case ModelKind::lagrangian: applyLagrangian(a); break;
  }
}

void RobotBody::applyDoubleIntegrator(const control::Actuation& a) {
  using Kind = control::Actuation::Kind;
  omega_cmd_ = 0.0;
  if (a.kind == Kind::velocity_setpoint) {
    // The body's own velocity loop: track the set-point, compensating the damping.
    accel_cmd_ = clampNorm((a.planar - velocity_) * config_.velocity_gain_1_s + velocity_ * config_.damping_1_s,
                           config_.max_accel_m_s2);
    omega_cmd_ = a.turn ? a.omega_rad_s : 0.0;
  } else {
    accel_cmd_ = a.kind == Kind::acceleration ? a.planar : Vec2{};
  }
}

void RobotBody::applyLagrangian(const control::Actuation& a) {
  using Kind = control::Actuation::Kind;
  const auto& L = config_.lagrangian;
  const double m = config_.mass_kg;
  if (a.kind == Kind::force) {
    force_ = a.planar;
    return;
  }
  Vec2 acc;
  if (a.kind == Kind::velocity_setpoint) {
    acc = (a.planar - velocity_) * config_.velocity_gain_1_s;
  } else if (a.kind == Kind::acceleration) {
    acc = a.planar;
  }
  // Computed force: the body accelerates at `acc` as long as the force limit allows.
  force_ = clampNorm(acc * m + L.coriolis(velocity_, m) + L.dissipation(velocity_) + L.gravity(pose_.position()),
                     config_.max_force_n);
}

void RobotBody::headingFromMotion(double dt_s) {
  if (omega_cmd_ != 0.0) {
    pose_.theta_rad = wrapToPi(pose_.theta_rad + omega_cmd_ * dt_s);
  } else if (norm(velocity_) > 1e-6) {
    pose_.theta_rad = std::atan2(velocity_.y, velocity_.x);
  }
}

void RobotBody::advanceDoubleIntegrator(double dt_s) {
  const double c = config_.damping_1_s;
  const Vec2 u = accel_cmd_;
  Vec2 p = pose_.position();
  rk4(p, velocity_, dt_s, [&](Vec2, Vec2 v) { return u - v * c; });
  pose_.x_m = p.x;
  pose_.y_m = p.y;
  headingFromMotion(dt_s);
}

void RobotBody::advanceLagrangian(double dt_s) {
  const auto& L = config_.lagrangian;
  const double m = config_.mass_kg;
  const Vec2 u = force_;
  Vec2 p = pose_.position();
  rk4(p, velocity_, dt_s, [&](Vec2 q, Vec2 v) { return (u - L.coriolis(v, m) - L.dissipation(v) - L.gravity(q)) / m; });
  pose_.x_m = p.x;
  pose_.y_m = p.y;
  headingFromMotion(dt_s);
}

void RobotBody::advance(double dt_s) {
  if (halted_ && config_.kind != ModelKind::epuck) {
    return;  // held where it stopped
  }
  switch (config_.kind) {
    case ModelKind::single_integrator:
      // Constant velocity over the step: exact.
      pose_.x_m += velocity_.x * dt_s;
      pose_.y_m += velocity_.y * dt_s;
      headingFromMotion(dt_s);
      break;
    case ModelKind::double_integrator: advanceDoubleIntegrator(dt_s); break;
    case ModelKind::lagrangian: advanceLagrangian(dt_s); break;
    case ModelKind::epuck:
      epuck_.advance(dt_s);
      pose_ = epuck_.pose();
      break;
  }
}

void RobotBody::setPosition(Vec2 p) {
  pose_.x_m = p.x;
  pose_.y_m = p.y;
  if (config_.kind == ModelKind::epuck) {
    epuck_.setPose(pose_);
  }
}

void RobotBody::setPose(const Pose2D& pose) {
  pose_ = pose;
  if (config_.kind == ModelKind::epuck) {
    epuck_.setPose(pose_);
  }
}

Twist2D RobotBody::twist() const {
  if (config_.kind == ModelKind::epuck) {
    return epuck_.twist();
  }
  return {velocity_.x, velocity_.y, omega_cmd_};
}

control::WheelSpeeds RobotBody::wheelCommands() const {
  if (config_.kind != ModelKind::epuck) {
    return {};
  }
  return {static_cast<double>(epuck_.leftCommand()), static_cast<double>(epuck_.rightCommand())};
}

}  // namespace morepucks::sim
