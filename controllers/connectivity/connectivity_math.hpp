// SPDX-License-Identifier: GPL-3.0-or-later
// The pieces of chapter 4's connectivity laws that are plain geometry or scalar maths: the robust
// csch^2 factor (Eq. 4.30), critical agents (Definitions 4.2-4.3, Algorithm 3), the disconnecting
// external law (Eq. 4.130), a bounded repulsion from the arena's obstacles and a bounded short-range
// repulsion between robots (not in the thesis: it keeps the bodies and markers apart).
#pragma once

#include <cstddef>
#include <vector>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers::connectivity {

/// csch^2(x) made safe for a discrete loop: min(csch^2(x), max_value) for x > 0, and max_value for
/// x <= 0 (an estimate at or below the threshold gets the largest push; csch^2 taken literally is
/// even and would push less the further the estimate fell).
double robustCsch2(double x, double max_value);

/// Indices of the neighbours that agent `self` sees as isolated (Definition 4.2): far neighbours
/// (distance > delta * range_m) that no close neighbour of `self` has as a close neighbour.
/// `neighbours` are the positions of the agents within range_m of `self`.
std::vector<std::size_t> isolatedNeighbours(Vec2 self, const std::vector<Vec2>& neighbours, double range_m,
                                            double delta);
/// Algorithm 3: `self` is critical when at least one neighbour is isolated (Definition 4.3).
bool isCritical(Vec2 self, const std::vector<Vec2>& neighbours, double range_m, double delta);

/// Eq. 4.130: u_i = k [cos(2 pi i / (N + 1)), sin(2 pi i / (N + 1))] for the rank i = 1..N.
Vec2 disconnectingVelocity(std::size_t rank, std::size_t count, double speed_m_s);

/// Bounded repulsion from the obstacles of `arena`: each obstacle closer than influence_m pushes
/// along the outward normal with gain * (influence_m - d) / influence_m; the sum is capped at gain.
/// d is the distance from p to the obstacle less margin_m: the obstacles count as margin_m larger
/// (the reach of a body around p; 0: a point agent).
Vec2 obstacleRepulsion(const Arena& arena, Vec2 p, double influence_m, double gain, double margin_m = 0.0);

/// `u` without the part that moves p into an obstacle closer than influence_m, removed in proportion
/// to the closeness (influence_m - d) / influence_m: all of it at the surface, none at influence_m.
/// The obstacles then take priority over a larger pull, which the bounded repulsion alone does not
/// outweigh (added to a 0.2 m/s pull and rescaled, it let the bodies 0.08 m into an obstacle).
/// margin_m as in obstacleRepulsion.
Vec2 withoutApproach(const Arena& arena, Vec2 p, double influence_m, Vec2 u, double margin_m = 0.0);

/// Bounded short-range repulsion between robots: every other robot closer than range_m pushes `self`
/// away along the line of centres with gain * (range_m - d) / range_m; the sum is capped at gain.
/// Coincident robots (no direction) do not push. Zero when range_m <= 0.
Vec2 separationRepulsion(Vec2 self, const std::vector<Vec2>& others, double range_m, double gain);

}  // namespace morepucks::controllers::connectivity
