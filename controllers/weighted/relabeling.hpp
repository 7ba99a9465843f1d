// SPDX-License-Identifier: GPL-3.0-or-later
// Virtual relabeling (thesis §3.4.3, Table 3.1): the robots, ordered clockwise around their
// centroid, take the places of the shape ordered clockwise around its centre. Table 3.1 leaves open
// which robot takes the first place; here it is the cyclic shift (clockwise, or counter-clockwise for
// the mirror image, which the distance-based law accepts as well) whose places fit the robots best up
// to a translation, rotation and reflection; ties keep as many current places as possible. Every robot
// that sees the same relative positions computes the same places.
// Limitation: only the 2N cyclic shifts of the clockwise order (and their mirrors) are tried, not all
// N! assignments. That is Table 3.1 and suits places on a convex ring (a polygon, a circle); for a
// shape with places inside its hull (a grid, an arrow) the clockwise orders can interleave interior
// and outer places, and a better-fitting assignment outside the shifts is never found.
#pragma once

#include <cstddef>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

/// Sum of squared distances between the robots and their places after the best translation,
/// rotation and reflection of the shape. assignment[k] = place of robot k.
double placementResidual(const std::vector<Vec2>& robots, const std::vector<Vec2>& places,
                         const std::vector<std::size_t>& assignment);

/// Indices sorted clockwise around the centroid of points, starting from the direction of +x.
std::vector<std::size_t> clockwiseOrder(const std::vector<Vec2>& points);

/// Table 3.1: the assignment (robot k -> place) among the clockwise cyclic shifts and their mirror
/// images with the smallest residual; ties (within 1e-9 of the scale) keep the most current places,
/// then the smallest shift. Returns `current` unless the best residual is smaller than the current's
/// by more than hysteresis_m2.
std::vector<std::size_t> relabel(const std::vector<Vec2>& robots, const std::vector<Vec2>& places,
                                 const std::vector<std::size_t>& current, double hysteresis_m2);

}  // namespace morepucks::controllers
