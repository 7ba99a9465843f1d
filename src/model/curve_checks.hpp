// SPDX-License-Identifier: GPL-3.0-or-later
// Validation of the points that define a closed curve, shared by the ClosedCurve factories (which
// throw InvalidArgument) and the geometry JSON reader (which throws ConfigError at the field).
#pragma once

#include <string>
#include <vector>

#include "morepucks/model/curves.hpp"

namespace morepucks::detail {

/// Empty when the points make a valid B-spline of that fit, else the problem in one phrase.
std::string bsplineProblem(const std::vector<Vec2>& points_m, BSplineFit fit);
/// Empty when the points make a valid closed polyline, else the problem in one phrase.
std::string polylineProblem(const std::vector<Vec2>& points_m);

}  // namespace morepucks::detail
