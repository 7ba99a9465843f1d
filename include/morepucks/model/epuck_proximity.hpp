// SPDX-License-Identifier: GPL-3.0-or-later
// Where the e-puck's eight IR proximity sensors sit and point: the layout the simulator's emulation
// (sim/proximity.hpp) and controllers reading IR values share.
//
// Facts from the Webots e-puck model (cyberbotics/webots, projects/robots/gctronic/e-puck/protos/
// E-puck.proto, sensors ps0..ps7, and the Webots e-puck guide's sensor table): seen from above, the
// axes point at about -17.2, -45.9, -90, -151.5, +151.2, +90, +45.8 and +17.1 degrees from the
// robot's heading (counter-clockwise positive), IR0 front right, numbered clockwise, IR7 front left,
// which agrees with GCtronic's e-puck 1 documentation (IR0/IR7 in front, IR2 right, IR5 left, IR3/IR4
// behind). The model's values are not quite mirror-symmetric (151.5 vs 151.2 degrees); this layout
// uses the symmetric rounded angles 0.30, 0.80, pi/2 and 2.64 rad. The sensors sit on the PCB's edge,
// 31-34 mm from the centre, a few degrees off their axis's azimuth; here each one sits on the body
// circle at its axis's azimuth and points radially outwards, so the distance a sensor measures is the
// gap between the robot's body and the surface it faces.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "morepucks/model/types.hpp"

namespace morepucks {

inline constexpr std::size_t kEpuckProximitySensors = 8;

/// Axis of IR i relative to the robot's heading (rad, counter-clockwise positive), i = 0..7.
inline constexpr std::array<double, kEpuckProximitySensors> kEpuckProximityAxes_rad{
    -0.30, -0.80, -1.5707963267948966, -2.64, 2.64, 1.5707963267948966, 0.80, 0.30};

/// Where IR i sits in the robot's frame (x forward, y left): on the body circle at its axis.
inline Vec2 epuckProximitySensorPosition(std::size_t i, double body_radius_m) {
  const double a = kEpuckProximityAxes_rad.at(i);
  return {body_radius_m * std::cos(a), body_radius_m * std::sin(a)};
}

}  // namespace morepucks
