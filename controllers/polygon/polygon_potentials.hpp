// SPDX-License-Identifier: GPL-3.0-or-later
// The artificial potentials of the regular-polygon law, thesis §3.2.1-3.2.2 (Eqs. 3.2-3.21), as
// pure functions of positions: circumradius R (Eq. 3.2), orientation radius L* (Eq. 3.17), the
// region S* (Eq. 3.18), the centre, repulsion and orientation forces (Eqs. 3.4-3.7, 3.20-3.21), the
// total energy V (Eq. 3.8) and the "formed" test the studies use.
#pragma once

#include <cstddef>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::controllers::polygon {

/// The desired regular polygon: n vertices on the circle of centre x_c and radius R(n, L), one of
/// them at x* = x_c + R (cos phi*, sin phi*).
struct PolygonGoal {
  Vec2 center_m;                ///< x_c
  double side_m = 0.3;          ///< L
  double vertex_angle_rad = 0;  ///< phi*, the direction of x* from x_c
  std::size_t n = 1;

  /// Eq. 3.2, R = L / (2 sin(pi/n)); 0 for n <= 1 (a single agent goes to x_c).
  double circumradius_m() const;
  /// Eq. 3.17, L* = L / (2 cos(arcsin(L/2R)/2)) = 2 R sin(pi/2n); 0 for n <= 1.
  double orientationRadius_m() const;
  /// x*.
  Vec2 vertexTarget() const;
  /// x_1 of Eq. 3.18: the border point of S* at +pi/n from x* on the circumcircle.
  Vec2 borderPoint() const;
  /// Eq. 3.18: |x - x*| < L*, or x = x_1 (to within 1e-9 m). For n = 2 the closed disk
  /// |x - x*| <= L*: its border meets the circle at x_1 and x_2 = the two ends of the diameter
  /// perpendicular to x*, and a pair resting there (neither end in the open disk) would never turn.
  bool inOrientationRegion(Vec2 x) const;
};

struct PolygonGains {
  double kc = 80.0;   ///< K_c, 1/s^2 (unit mass)
  double ka = 100.0;  ///< K_a
  double ko = 30.0;   ///< K_o
  double b = 10.0;    ///< damping b, 1/s
};

/// f_ci = -grad V_ci (Eqs. 3.4-3.5); zero at x = x_c where the gradient is undefined.
Vec2 centreForce(Vec2 x, const PolygonGoal& goal, double kc);
/// f_aij = -grad_xi V_aij (Eqs. 3.6-3.7): repulsion only while |x_i - x_j| < L; zero at coincidence.
Vec2 repulsionForce(Vec2 xi, Vec2 xj, double side_m, double ka);
/// The pair force the law uses: Eq. 3.7 for n >= 3. For n = 2, Eq. 3.7 plus -K_a (x_i + x_j - 2 x_c),
/// the gradient of K_a/2 |x_i + x_j - 2 x_c|^2 (the pair's midpoint at x_c): near the diameter no
/// distance term turns the pair (the diameter is the longest chord, so d - L is second order in the
/// angle off it, and even a spring acting both ways leaves a restoring force of third order); this
/// term is linear in it. It vanishes on the goal (the two ends of a diameter).
Vec2 pairForce(Vec2 xi, Vec2 xj, const PolygonGoal& goal, double ka);
/// f_oi = -grad V_oi (Eqs. 3.20-3.21): -K_o (x - x*) inside S*, zero outside.
Vec2 orientationForce(Vec2 x, const PolygonGoal& goal, double ko);

/// V of Eq. 3.8 (pair terms as pairForce: for n = 2 with K_a/2 |x_i + x_j - 2 x_c|^2) with each pair counted once (the
/// law's forces are the gradient of that sum; Eq. 3.8 as printed counts each pair twice, which Eq. 3.9 does not), plus
/// sum_i V_oi when `ko` > 0 with K* = K_o L*^2 / 2 (V_oi continuous). Unit masses.
double totalEnergy(const std::vector<Vec2>& x, const std::vector<Vec2>& v, const PolygonGoal& goal,
                   const PolygonGains& gains);

/// The agents' indices sorted by the angle of x - x_c (counter-clockwise from +x).
std::vector<std::size_t> angularOrder(const std::vector<Vec2>& x, Vec2 center_m);

/// Whether `x` is the regular polygon of `goal` up to its orientation: every agent within `tol_m` of
/// the circumcircle, every side between angular neighbours within `tol_m` of L (n = x.size()).
bool polygonShaped(const std::vector<Vec2>& x, const PolygonGoal& goal, double tol_m);
/// The "formed": polygonShaped and one agent within `tol_m` of x*.
bool polygonFormed(const std::vector<Vec2>& x, const PolygonGoal& goal, double tol_m);

}  // namespace morepucks::controllers::polygon
