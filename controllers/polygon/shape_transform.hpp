// SPDX-License-Identifier: GPL-3.0-or-later
// The bijective piecewise-affine transformation of thesis §3.2.3 (Eqs. 3.22-3.36) between the plane
// (u, v) of a regular polygon and the plane (w, z) of an arbitrary shape. Both planes are cut into
// zones by rays from their centres (x_c, x'_c) through the vertices (the desired positions); the
// k-th zone of one is mapped affinely onto the k-th zone of the other (M_k of Eqs. 3.24-3.26). A zone
// wider than pi in either plane is split by auxiliary rays at equal fractions of its angle (Eqs.
// 3.35-3.36; with n >= 3 that is one ray at the middle, and only in (w, z)).
#pragma once

#include <cstddef>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::controllers::polygon {

/// A 2 x 2 matrix [[a, b], [c, d]].
struct Mat2 {
  double a = 1.0, b = 0.0, c = 0.0, d = 1.0;
  Vec2 operator*(Vec2 v) const { return {a * v.x + b * v.y, c * v.x + d * v.y}; }
  double det() const { return a * d - b * c; }
  Mat2 inverse() const;
};

class ShapeTransform {
 public:
  /// The internal point x'_c chosen so that no two places are collinear with it (Prop. 3.2): the
  /// centroid of the places when every pair subtends at least ~6 degrees there, else the point of a
  /// grid over (and around) their bounding box closest to the centroid that does, else the grid point
  /// with the widest smallest angle. @throws ParameterError for fewer than 2 or coincident places.
  static Vec2 chooseCenter(const std::vector<Vec2>& places_m);

  /// The map between the polygon of circumradius `radius_m` centred at x_c = `center_m` in (u, v) and
  /// `places_m` around x'_c = `center_m` in (w, z): vertex k (at angle alpha'_0 + 2 pi k / n) goes to the
  /// k-th place counter-clockwise from the first place's angle alpha'_0.
  /// @throws ParameterError when a place lies at x'_c or two places are collinear with it.
  ShapeTransform(const std::vector<Vec2>& places_m, Vec2 center_m, double radius_m);

  /// T: (u, v) -> (w, z).
  Vec2 toShape(Vec2 uv) const;
  /// T^-1: (w, z) -> (u, v).
  Vec2 toPolygon(Vec2 wz) const;
  /// The linear part of M_k for the zone of `uv` (maps a velocity or a force from (u, v) to (w, z)).
  Mat2 jacobianAt(Vec2 uv) const;
  /// Index of the zone a point of (u, v) / (w, z) lies in.
  std::size_t zoneOfPolygonPoint(Vec2 uv) const;
  std::size_t zoneOfShapePoint(Vec2 wz) const;

  std::size_t zoneCount() const { return zones_.size(); }
  /// Whether an auxiliary ray splits a zone.
  bool split() const { return zones_.size() > vertices_.size(); }
  /// The polygon's vertices in (u, v) and, in the same order, the places in (w, z).
  const std::vector<Vec2>& vertices() const { return vertices_; }
  const std::vector<Vec2>& places() const { return places_; }
  Vec2 center() const { return center_; }
  double radius_m() const { return radius_; }
  /// The polygon's side L = 2 R sin(pi / n) and the direction of its vertex 0 (the law's x*).
  double side_m() const;
  double firstVertexAngle_rad() const { return start_angle_; }

 private:
  struct Zone {
    double uv_from = 0.0, uv_width = 0.0;  // angles relative to start_angle_
    double wz_from = 0.0, wz_width = 0.0;
    Mat2 forward;  // (u, v) - x_c  ->  (w, z) - x'_c
    Mat2 backward;
  };
  static std::size_t zoneOf(const std::vector<Zone>& zones, double relative_angle, bool uv);
  double relativeAngle(Vec2 p) const;

  Vec2 center_;
  double radius_ = 0.0;
  double start_angle_ = 0.0;
  std::vector<Vec2> vertices_;
  std::vector<Vec2> places_;
  std::vector<Zone> zones_;
};

}  // namespace morepucks::controllers::polygon
