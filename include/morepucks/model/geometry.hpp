// SPDX-License-Identifier: GPL-3.0-or-later
// Planar geometry helpers used by the simulator, the safety checks and the controllers.
#pragma once

#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks {

/// Rotates v counter-clockwise by angle_rad.
Vec2 rotate(Vec2 v, double angle_rad);
/// Unit vector at the given heading.
Vec2 headingVector(double theta_rad);
/// Expresses a world-frame point in the frame of `pose` (x forward, y left).
Vec2 toLocal(const Pose2D& pose, Vec2 world);
/// Maps a point given in the frame of `pose` to the world frame.
Vec2 toWorld(const Pose2D& pose, Vec2 local);

/// Closest point of segment [a, b] to p.
Vec2 closestPointOnSegment(Vec2 p, Vec2 a, Vec2 b);
double distanceToSegment(Vec2 p, Vec2 a, Vec2 b);

/// A simple polygon given by its vertices in order (either orientation; closed implicitly).
struct Polygon {
  std::vector<Vec2> vertices;
};

/// Signed area: positive for counter-clockwise vertex order.
double signedArea(const Polygon& polygon);
Vec2 centroid(const Polygon& polygon);
/// Even-odd rule; points on the boundary count as inside.
bool contains(const Polygon& polygon, Vec2 p);
/// Distance from p to the polygon boundary (0 on the boundary).
double distanceToBoundary(const Polygon& polygon, Vec2 p);
/// Closest point on the polygon boundary to p.
Vec2 closestPointOnBoundary(const Polygon& polygon, Vec2 p);
/// Vertices of a regular polygon with `sides` corners on a circle of radius_m around center.
Polygon regularPolygon(Vec2 center, double radius_m, int sides, double phase_rad = 0.0);

/// Centroid of a set of points (the origin for an empty set).
Vec2 centroid(const std::vector<Vec2>& points);
/// Largest distance of any point to the centroid of the set.
double spread(const std::vector<Vec2>& points);
/// Smallest pairwise distance (+inf for fewer than two points).
double minimumPairwiseDistance(const std::vector<Vec2>& points);
/// How far the disc at `b` moves away from the disc at `a` (and `a` the other way) so that their
/// centres end `need_m` apart, each taking half: zero when they are that far apart already; along x
/// when the centres coincide. The one collision rule of the simulator and the simulated arena.
Vec2 halfSeparation(Vec2 a, Vec2 b, double need_m);

}  // namespace morepucks
