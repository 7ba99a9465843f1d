// SPDX-License-Identifier: GPL-3.0-or-later
// The coordinated closed-curve tracking law of thesis §3.3 on one robot: attraction to the curve,
// motion along it, the collision term f_r and the curvilinear spacing term f_q, for implicit curves
// (Eq. 3.45), parametric curves (Eq. 3.69) and the discretised approximation with the ω look-ahead
// (Eqs. 3.73-3.78), on a curve that may rotate as M(t) of Eq. 3.44.
#pragma once

#include <limits>
#include <vector>

#include "morepucks/model/curves.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers::curve {

enum class CurveVariant { implicit, parametric, discretised };
/// thesis: Eq. 3.53, Ku (u_i - u_j) inside u_d, 0 outside (jumps by Ku u_d at u_d).
/// continuous: Ku sign(u_i - u_j) (u_d - |u_i - u_j|), the same support, zero at u_d.
enum class SpacingLaw { thesis, continuous };

struct CurveGains {
  double k_1_s2 = 100.0;     ///< K: attraction
  double kr_1_s2 = 500.0;    ///< K_r: collision term
  double ku_1_s2 = 500.0;    ///< K_u: spacing term
  double omega_m_s2 = 5.0;   ///< ω of Eq. 3.46 (implicit, parametric): tangential force
  int omega_points = 5;      ///< ω of Eq. 3.78 (discretised): look-ahead in points
  double ds_m = 0.15;        ///< d_s
  double ud_m = 0.4;         ///< u_d
  double on_curve_m = 0.05;  ///< f_q acts between robots both this close to the curve
  SpacingLaw spacing = SpacingLaw::continuous;
  bool yield_to_curve = false;
  /// Cap on the attraction and motion terms (m/s², infinity: none), so that near a neighbour f_r
  /// outweighs them however far the curve is (the thesis assumes f_r, f_q >> the rest).
  double attraction_cap_m_s2 =
      std::numeric_limits<double>::infinity();  ///< f_r only on the robot that is not on the curve (pairs on/off)
};

/// A neighbour as the law sees it: its controlled point, its id (ties of f_q) and whether f_q applies.
struct CurveNeighbour {
  int id = 0;
  Vec2 p_m;
};

/// One curve as a robot tracks it: the named curve, its variant, its rotation.
class TrackedCurve {
 public:
  /// `points` is the discretisation (discretised): a polyline keeps its own vertices (any
  /// spacing), any other curve is sampled at `points` points equally spaced in arc length.
  /// @throws InvalidArgument for implicit on a curve that is not a circle or an ellipse.
  TrackedCurve(ClosedCurve curve, CurveVariant variant, int points, Vec2 rotation_center_m, double rotation_rad_s);

  double length_m() const { return curve_.length_m(); }
  /// floor(L / u_d): how many robots fit (thesis §3.3.5, assumption 3).
  int capacity(double ud_m) const;
  /// Where p (arena frame, at time t) projects on the curve: the abscissa, counter-clockwise.
  double abscissaCcw_m(Vec2 p_m, double t_s) const;
  /// Distance of p to the (rotated) curve: the tracking error.
  double distance_m(Vec2 p_m, double t_s) const;
  /// Counter-clockwise curvilinear distance from a to b, in [-L/2, L/2).
  double arcCcw_m(double from_m, double to_m) const;
  /// The sum of the law's terms at p (arena frame), in m/s² (the thesis's v_i without -b x').
  Vec2 force(int self_id, Vec2 p_m, double t_s, const std::vector<CurveNeighbour>& neighbours,
             const CurveGains& g) const;
  /// The velocity of the rotating frame at p (zero for a fixed curve).
  Vec2 frameVelocity(Vec2 p_m) const;
  const std::vector<Vec2>& discretisation() const { return points_; }

 private:
  Vec2 toCurveFrame(Vec2 p_m, double t_s) const;
  Vec2 fromCurveFrame(Vec2 v, double t_s) const;
  Vec2 attractionAndMotion(Vec2 q, const CurveGains& g, Vec2& tangent_ccw) const;

  ClosedCurve curve_;
  CurveVariant variant_;
  std::vector<Vec2> points_;  ///< discretisation (discretised)
  ClosedCurve polyline_;      ///< through points_ (discretised), else the curve itself
  double orientation_ = 1.0;  ///< +1 when the curve's abscissa runs counter-clockwise
  Vec2 center_m_;
  double rotation_rad_s_ = 0.0;
};

}  // namespace morepucks::controllers::curve
