// SPDX-License-Identifier: GPL-3.0-or-later
// The exact solver of the safety filter's two-variable QP: the point closest to a nominal command
// among half-planes a'u >= b and a disc |u| <= r, found by enumerating where a 2-D optimum can lie;
// an infeasible set gives the least-violating command instead.
#pragma once

#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::control {

/// The half-plane a'u >= b of the plane of commands (a need not be a unit vector; a = 0 is ignored).
struct HalfPlane {
  Vec2 a;
  double b = 0.0;
};

struct HalfPlaneQpResult {
  Vec2 u;                  ///< the closest feasible point, or the least-violating one
  bool feasible = true;    ///< false: no point of the disc meets every half-plane
  double violation = 0.0;  ///< infeasible: the distance t every half-plane had to be moved back by
};

/// argmin |u - nominal|^2 over {a_k'u >= b_k for all k, |u| <= radius}. Exact: the optimum of this
/// convex problem is the nominal, its projection on one line, the corner of two lines, or a point
/// where a line meets the circle, and every such candidate is tried (O(m^2) candidates, O(m) each;
/// half-planes the whole disc meets are left out first). When no point is feasible, the smallest t
/// for which the half-planes moved back by t (a'u >= b - t|a|) admit one is found by bisection, and
/// the closest point of that relaxed set is returned with feasible = false. `radius` must be >= 0.
HalfPlaneQpResult closestFeasible(Vec2 nominal, const std::vector<HalfPlane>& constraints, double radius);

}  // namespace morepucks::control
