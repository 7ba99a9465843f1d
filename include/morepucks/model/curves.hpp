// SPDX-License-Identifier: GPL-3.0-or-later
// Closed planar curves for the curve-tracking and polygon control laws (thesis §3.3): circles and
// ellipses (also as implicit functions), periodic cubic B-splines and closed polylines, all
// parametrised by true arc length, with closest point, tangent and signed curvature.
#pragma once

#include <memory>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks {

enum class CurveKind { circle, ellipse, b_spline, polyline };

/// How bspline() uses its points.
enum class BSplineFit {
  through_points,  ///< the curve passes through every point (the de Boor points are solved for)
  control_points,  ///< the points are the de Boor control polygon; the curve runs inside it
};

/// The arguments a curve was built with (so that it can be written back as it was declared).
struct CurveDefinition {
  CurveKind kind = CurveKind::circle;
  Vec2 center_m;                                ///< circle and ellipse
  double semi_axis_x_m = 0.0;                   ///< circle: the radius
  double semi_axis_y_m = 0.0;                   ///< circle: the radius
  double rotation_rad = 0.0;                    ///< ellipse: as given to ClosedCurve::ellipse
  std::vector<Vec2> points_m;                   ///< B-spline and polyline: the points given
  BSplineFit fit = BSplineFit::through_points;  ///< B-spline only
};

/// The point of a curve nearest to a query point.
struct CurveProjection {
  Vec2 point_m;                    ///< the nearest point of the curve
  double s_m = 0.0;                ///< its arc-length abscissa, in [0, length_m())
  double distance_m = 0.0;         ///< distance from the query point, >= 0
  double signed_distance_m = 0.0;  ///< +distance_m outside the curve, -distance_m inside (simple curves)
  Vec2 tangent;                    ///< unit tangent at point_m, in the direction of increasing s
  double curvature_1_m = 0.0;      ///< signed curvature at point_m (> 0 turning counter-clockwise)
};

/// An immutable closed curve in the arena frame. Copies are cheap (shared tables) and every query
/// is const and thread-safe. Abscissae s_m are true arc length from the curve's start point and
/// are taken modulo length_m(), so any finite value is accepted.
///
/// Start point and direction: circle and ellipse start at the end of the (rotated) x semi-axis and
/// run counter-clockwise; a B-spline starts at (or, for control_points, next to) its first point and
/// a polyline at its first point, both running in the order the points are given.
///
/// Accuracy: circles are closed forms. Ellipse and B-spline arc length is integrated with 8-point
/// Gauss-Legendre on 512 sub-intervals of the ellipse's angle parameter, or 16 per B-spline
/// segment, and inverted by Newton's method: relative error near 1e-13 for smooth curves. Polylines
/// are exact; their curvature is the curvature of the circle through each vertex and its two
/// neighbours, interpolated linearly in s along each edge (so a polyline sampled from a smooth curve
/// reports that curve's curvature; the polygon itself has zero curvature on its edges).
///
/// closest() is exact to rounding for circles and polylines, and to about 1e-12 m for ellipses and
/// splines (a bounded search over the tabulated pieces, then a safeguarded Newton refinement);
/// a few microseconds for a 100-point polyline or spline. When several points of the curve are
/// equally close (the centre of a circular arc) it returns one of them.
class ClosedCurve {
 public:
  /// @throws InvalidArgument unless radius_m > 0 and everything is finite.
  static ClosedCurve circle(Vec2 center_m, double radius_m);
  /// Semi-axes along the ellipse's own x and y axes, rotated by rotation_rad (counter-clockwise).
  /// @throws InvalidArgument unless both semi-axes are > 0 and everything is finite.
  static ClosedCurve ellipse(Vec2 center_m, double semi_axis_x_m, double semi_axis_y_m, double rotation_rad = 0.0);
  /// Periodic uniform cubic B-spline with one segment per point.
  /// @throws InvalidArgument for fewer than 3 points, non-finite coordinates, consecutive points
  /// that coincide (the last and the first count as consecutive: do not repeat the first point),
  /// or a curve that has a cusp.
  static ClosedCurve bspline(const std::vector<Vec2>& points_m, BSplineFit fit = BSplineFit::through_points);
  /// Closed polyline through the points (edges of any lengths; the last point joins the first).
  /// @throws InvalidArgument for fewer than 3 points, non-finite coordinates, consecutive points
  /// that coincide, or a vertex where the polyline turns straight back on itself.
  static ClosedCurve polyline(const std::vector<Vec2>& points_m);

  CurveKind kind() const;
  /// The points the curve was built from (B-spline and polyline; empty for circle and ellipse).
  const std::vector<Vec2>& definingPoints() const;
  /// The factory arguments this curve was built from.
  CurveDefinition definition() const;

  double length_m() const;
  /// s_m reduced to [0, length_m()). @throws InvalidArgument for a non-finite s_m.
  double wrap(double s_m) const;
  /// Arc length from from_s_m to to_s_m along the direction of travel, reduced to
  /// [-length/2, length/2): how far ahead (> 0) or behind (< 0) `to` is.
  double signedArcDistance_m(double from_s_m, double to_s_m) const;

  Vec2 point(double s_m) const;
  /// Unit tangent in the direction of increasing s (a polyline's vertex gets its outgoing edge).
  Vec2 tangent(double s_m) const;
  /// Signed curvature, > 0 where the curve turns counter-clockwise.
  double curvature_1_m(double s_m) const;
  /// Nearest point of the curve to p_m. @throws InvalidArgument for a non-finite p_m.
  CurveProjection closest(Vec2 p_m) const;
  /// n >= 1 points equally spaced in arc length, from s = 0; for drawing.
  std::vector<Vec2> sample(int n) const;
  /// True when the curve runs counter-clockwise around the region it encloses.
  bool counterClockwise() const;

  /// Circle and ellipse only: f(p) = (x'/a)^2 + (y'/b)^2 - 1 in the ellipse's own frame, so f < 0
  /// inside, 0 on the curve, > 0 outside (thesis Eq. 3.45 works on such an f).
  bool isImplicit() const;
  /// @throws InvalidArgument when !isImplicit().
  double implicitValue(Vec2 p_m) const;
  /// Gradient of implicitValue, in 1/m. @throws InvalidArgument when !isImplicit().
  Vec2 implicitGradient_1_m(Vec2 p_m) const;

  struct Impl;

 private:
  explicit ClosedCurve(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

}  // namespace morepucks
