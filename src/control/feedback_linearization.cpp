// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/feedback_linearization.hpp"

#include <algorithm>
#include <cmath>

#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::control {

Vec2 lookaheadPoint(const Pose2D& pose, double lookahead_m) {
  MOREPUCKS_THROW_UNLESS(lookahead_m > 0.0, "look-ahead distance must be positive");
  return pose.position() + headingVector(pose.theta_rad) * lookahead_m;
}

UnicycleVelocity feedbackLinearize(Vec2 u_m_s, double theta_rad, double lookahead_m) {
  MOREPUCKS_THROW_UNLESS(lookahead_m > 0.0, "look-ahead distance must be positive");
  const double c = std::cos(theta_rad);
  const double s = std::sin(theta_rad);
  return {c * u_m_s.x + s * u_m_s.y, (-s * u_m_s.x + c * u_m_s.y) / lookahead_m};
}

WheelSpeeds unicycleToWheels(const UnicycleVelocity& u, const EpuckGeometry& geometry) {
  const double per_step = geometry.metresPerStep();
  const double half = 0.5 * geometry.axle_m * u.omega_rad_s;
  return {(u.v_m_s - half) / per_step, (u.v_m_s + half) / per_step};
}

UnicycleVelocity wheelsToUnicycle(const WheelSpeeds& w, const EpuckGeometry& geometry) {
  const double per_step = geometry.metresPerStep();
  const double vl = w.left_steps_s * per_step;
  const double vr = w.right_steps_s * per_step;
  return {0.5 * (vl + vr), (vr - vl) / geometry.axle_m};
}

WheelSpeeds saturateWheels(const WheelSpeeds& w, double max_steps_s) {
  if (!std::isfinite(w.left_steps_s) || !std::isfinite(w.right_steps_s)) {
    return {};
  }
  const double biggest = std::max(std::abs(w.left_steps_s), std::abs(w.right_steps_s));
  if (biggest <= max_steps_s || biggest == 0.0) {
    return w;
  }
  const double k = max_steps_s / biggest;
  return {w.left_steps_s * k, w.right_steps_s * k};
}

WheelSpeeds pointVelocityToWheels(Vec2 u_m_s, double theta_rad, double lookahead_m, const EpuckGeometry& geometry) {
  return saturateWheels(unicycleToWheels(feedbackLinearize(u_m_s, theta_rad, lookahead_m), geometry),
                        geometry.max_speed_steps_s);
}

}  // namespace morepucks::control
