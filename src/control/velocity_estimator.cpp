// SPDX-License-Identifier: GPL-3.0-or-later
// Finite-difference velocity estimates at the control ticks (see velocity_estimator.hpp).
#include "morepucks/control/velocity_estimator.hpp"

#include <cmath>

#include "morepucks/model/angles.hpp"

namespace morepucks::control {
namespace {

Vec2 pointAhead(const Pose2D& p, double offset_m) {
  return {p.x_m + offset_m * std::cos(p.theta_rad), p.y_m + offset_m * std::sin(p.theta_rad)};
}

}  // namespace

Twist2D VelocityEstimator::update(Timestamp stamp, const Pose2D& measured) {
  if (last_stamp_ && stamp > *last_stamp_) {
    dt_s_ = toSeconds(stamp - *last_stamp_);
    previous_pose_ = last_pose_;
    twist_ = {(measured.x_m - previous_pose_.x_m) / dt_s_, (measured.y_m - previous_pose_.y_m) / dt_s_,
              angleDifference(measured.theta_rad, previous_pose_.theta_rad) / dt_s_};
  } else {
    dt_s_ = 0.0;
    twist_ = {};
  }
  last_stamp_ = stamp;
  last_pose_ = measured;
  return twist_;
}

void VelocityEstimator::reset() {
  last_stamp_.reset();
  dt_s_ = 0.0;
  twist_ = {};
}

Vec2 VelocityEstimator::pointVelocity(double offset_m) const {
  if (dt_s_ <= 0.0) {
    return {};
  }
  return (pointAhead(last_pose_, offset_m) - pointAhead(previous_pose_, offset_m)) / dt_s_;
}

}  // namespace morepucks::control
