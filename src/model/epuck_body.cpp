// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck body (see epuck_body.hpp).
#include "morepucks/model/epuck_body.hpp"

#include <cmath>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks {

EpuckBody::EpuckBody(const EpuckGeometry& geometry, const Pose2D& pose) : geometry_(geometry), pose_(pose) {}

void EpuckBody::setSpeedCommand(double left_steps_s, double right_steps_s) {
  left_cmd_ = clampSpeedCommand(left_steps_s, geometry_.max_speed_steps_s);
  right_cmd_ = clampSpeedCommand(right_steps_s, geometry_.max_speed_steps_s);
  left_real_ = firmwareRealSpeed(left_cmd_);
  right_real_ = firmwareRealSpeed(right_cmd_);
}

void EpuckBody::setWheelScales(double left, double right) {
  MOREPUCKS_THROW_UNLESS(left > 0.5 && left < 1.5 && right > 0.5 && right < 1.5, "wheel scales must lie in (0.5, 1.5)");
  left_scale_ = left;
  right_scale_ = right;
}

void EpuckBody::advance(double dt_s) {
  const double mps = geometry_.metresPerStep();
  const double vl = left_real_ * mps * left_scale_;
  const double vr = right_real_ * mps * right_scale_;
  const double v = 0.5 * (vl + vr);
  const double omega = (vr - vl) / geometry_.axle_m;
  const double th = pose_.theta_rad;
  const double dth = omega * dt_s;
  const double next = wrapToPi(th + dth);
  if (std::abs(dth) < 1e-9) {
    // Straight line (second-order term keeps it exact to rounding for tiny turns).
    const double mid = th + 0.5 * dth;
    pose_.x_m += v * dt_s * std::cos(mid);
    pose_.y_m += v * dt_s * std::sin(mid);
  } else {
    const double r = v / omega;
    const bool known = th == arc_theta_;  // (the values std::sin and std::cos gave for it)
    const double s0 = known ? arc_sin_ : std::sin(th);
    const double c0 = known ? arc_cos_ : std::cos(th);
    const double s1 = std::sin(th + dth);
    const double c1 = std::cos(th + dth);
    pose_.x_m += r * (s1 - s0);
    pose_.y_m -= r * (c1 - c0);
    if (next == th + dth) {  // (unwrapped: the next step starts from this very heading)
      arc_theta_ = next;
      arc_sin_ = s1;
      arc_cos_ = c1;
    }
  }
  pose_.theta_rad = next;
  left_steps_ += left_real_ * dt_s;
  right_steps_ += right_real_ * dt_s;
}

Twist2D EpuckBody::twist() const {
  const double mps = geometry_.metresPerStep();
  const double v = 0.5 * (left_real_ * left_scale_ + right_real_ * right_scale_) * mps;
  const double omega = (right_real_ * right_scale_ - left_real_ * left_scale_) * mps / geometry_.axle_m;
  return {v * std::cos(pose_.theta_rad), v * std::sin(pose_.theta_rad), omega};
}

std::int16_t EpuckBody::leftSteps() const {
  return wrapStepCounter(static_cast<std::int64_t>(std::floor(left_steps_)));
}

std::int16_t EpuckBody::rightSteps() const {
  return wrapStepCounter(static_cast<std::int64_t>(std::floor(right_steps_)));
}

std::int64_t EpuckBody::leftStepsTotal() const {
  return static_cast<std::int64_t>(std::floor(left_steps_));
}

std::int64_t EpuckBody::rightStepsTotal() const {
  return static_cast<std::int64_t>(std::floor(right_steps_));
}

void EpuckBody::setStepTotals(std::int64_t left, std::int64_t right) {
  left_steps_ = static_cast<double>(left);
  right_steps_ = static_cast<double>(right);
}

void EpuckBody::setStepCounters(std::int16_t left, std::int16_t right) {
  left_steps_ = left;
  right_steps_ = right;
}

}  // namespace morepucks
