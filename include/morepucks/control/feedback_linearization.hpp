// SPDX-License-Identifier: GPL-3.0-or-later
// Dynamics adapters from planar-point laws to e-puck wheel speeds.
//
// A unicycle at pose (x, y, theta) controls exactly the point p = (x, y) + l (cos theta, sin theta)
// at distance l ahead of the axle: with a desired velocity u of p,
//     v     =  cos(theta) u_x + sin(theta) u_y
//     omega = (-sin(theta) u_x + cos(theta) u_y) / l
// makes p move with velocity u (feedback linearisation). Wheel speeds follow from
// v_{r,l} = v +- omega * axle / 2. Saturation scales both wheels by one factor, so the direction in
// which p moves is kept and only its speed is reduced.
#pragma once

#include "morepucks/model/epuck.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::control {

struct UnicycleVelocity {
  double v_m_s = 0.0;
  double omega_rad_s = 0.0;
};

struct WheelSpeeds {
  double left_steps_s = 0.0;
  double right_steps_s = 0.0;
};

/// The point l ahead of the axle. @throws InvalidArgument if l <= 0
Vec2 lookaheadPoint(const Pose2D& pose, double lookahead_m);
/// (v, omega) that moves the look-ahead point with velocity `u`. @throws InvalidArgument if l <= 0
UnicycleVelocity feedbackLinearize(Vec2 u_m_s, double theta_rad, double lookahead_m);
/// Wheel speeds (steps/s, unsaturated) for a unicycle velocity.
WheelSpeeds unicycleToWheels(const UnicycleVelocity& u, const EpuckGeometry& geometry);
/// Unicycle velocity produced by wheel speeds.
UnicycleVelocity wheelsToUnicycle(const WheelSpeeds& w, const EpuckGeometry& geometry);
/// Scales both wheels by the same factor so that neither exceeds max_steps_s (direction kept).
/// Non-finite input gives zero speeds.
WheelSpeeds saturateWheels(const WheelSpeeds& w, double max_steps_s);
/// Composition: planar velocity of the look-ahead point -> saturated wheel speeds.
WheelSpeeds pointVelocityToWheels(Vec2 u_m_s, double theta_rad, double lookahead_m, const EpuckGeometry& geometry);

}  // namespace morepucks::control
