// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

/// Desired positions relative to the formation centre, one per robot rank (robots sorted by id).
///   "ring":   count points on a circle of radius_m, the first at phase_rad
///   "line":   count points along x, spacing_m apart, centred
///   "grid":   rows of ceil(sqrt(count)) points, spacing_m apart, centred
///   "custom": the pairs (x0, y0, x1, y1, ...) of `custom_xy_m` (needs 2 * count values)
/// @throws ParameterError for an unknown shape or a custom list of the wrong length.
std::vector<Vec2> formationOffsets(const std::string& shape, std::size_t count, double radius_m, double spacing_m,
                                   double phase_rad, const std::vector<double>& custom_xy_m);

}  // namespace morepucks::controllers
