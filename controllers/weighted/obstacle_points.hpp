// SPDX-License-Identifier: GPL-3.0-or-later
// What a robot perceives of the obstacles (thesis §3.4.2): for every obstacle surface within the
// sensing distance of a point, the closest surface point, where the robot projects a virtual agent.
// Perception reads the arena geometry the controller is given (ControlInput::arena), limited to the
// sensing distance: an ideal range sensor all around the robot.
#pragma once

#include <vector>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

struct VirtualAgent {
  Vec2 position_m;    ///< the closest point of the obstacle surface
  double distance_m;  ///< signed: negative when the point is inside the obstacle
};

/// One virtual agent per obstacle whose surface is within sensing_m of p, and with walls = true one
/// per wall within sensing_m (the wall's foot point).
std::vector<VirtualAgent> perceiveObstacles(const Arena& arena, Vec2 p, double sensing_m, bool walls = false);

}  // namespace morepucks::controllers
