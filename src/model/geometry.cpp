// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks {

Vec2 rotate(Vec2 v, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

Vec2 headingVector(double theta_rad) {
  return {std::cos(theta_rad), std::sin(theta_rad)};
}

Vec2 toLocal(const Pose2D& pose, Vec2 world) {
  return rotate(world - pose.position(), -pose.theta_rad);
}

Vec2 toWorld(const Pose2D& pose, Vec2 local) {
  return pose.position() + rotate(local, pose.theta_rad);
}

Vec2 closestPointOnSegment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = squaredNorm(ab);
  if (len2 <= 0.0) {
    return a;
  }
  const double t = std::clamp(dot(p - a, ab) / len2, 0.0, 1.0);
  return a + ab * t;
}

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b) {
  return distance(p, closestPointOnSegment(p, a, b));
}

double signedArea(const Polygon& polygon) {
  const auto& v = polygon.vertices;
  double twice = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    twice += cross(v[i], v[(i + 1) % v.size()]);
  }
  return 0.5 * twice;
}

Vec2 centroid(const Polygon& polygon) {
  const auto& v = polygon.vertices;
  MOREPUCKS_THROW_UNLESS(!v.empty(), "centroid of an empty polygon");
  const double area = signedArea(polygon);
  if (std::abs(area) < 1e-15) {
    return centroid(v);
  }
  Vec2 c;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vec2 a = v[i];
    const Vec2 b = v[(i + 1) % v.size()];
    const double w = cross(a, b);
    c += (a + b) * w;
  }
  return c / (6.0 * area);
}

bool contains(const Polygon& polygon, Vec2 p) {
  const auto& v = polygon.vertices;
  if (v.size() < 3) {
    return false;
  }
  if (distanceToBoundary(polygon, p) < 1e-12) {
    return true;
  }
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    const bool crosses = (v[i].y > p.y) != (v[j].y > p.y);
    if (crosses) {
      const double x_at = v[j].x + (p.y - v[j].y) * (v[i].x - v[j].x) / (v[i].y - v[j].y);
      if (p.x < x_at) {
        inside = !inside;
      }
    }
  }
  return inside;
}

Vec2 closestPointOnBoundary(const Polygon& polygon, Vec2 p) {
  const auto& v = polygon.vertices;
  MOREPUCKS_THROW_UNLESS(!v.empty(), "closest point on an empty polygon");
  Vec2 best = v.front();
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vec2 q = closestPointOnSegment(p, v[i], v[(i + 1) % v.size()]);
    const double d = distance(p, q);
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

double distanceToBoundary(const Polygon& polygon, Vec2 p) {
  return distance(p, closestPointOnBoundary(polygon, p));
}

Polygon regularPolygon(Vec2 center, double radius_m, int sides, double phase_rad) {
  MOREPUCKS_THROW_UNLESS(sides >= 3, "a regular polygon needs at least 3 sides");
  Polygon poly;
  poly.vertices.reserve(static_cast<std::size_t>(sides));
  for (int k = 0; k < sides; ++k) {
    const double a = phase_rad + kTwoPi * k / sides;
    poly.vertices.push_back(center + headingVector(a) * radius_m);
  }
  return poly;
}

Vec2 centroid(const std::vector<Vec2>& points) {
  Vec2 c;
  if (points.empty()) {
    return c;
  }
  for (const Vec2& p : points) {
    c += p;
  }
  return c / static_cast<double>(points.size());
}

double spread(const std::vector<Vec2>& points) {
  const Vec2 c = centroid(points);
  double s = 0.0;
  for (const Vec2& p : points) {
    s = std::max(s, distance(p, c));
  }
  return s;
}

Vec2 halfSeparation(Vec2 a, Vec2 b, double need_m) {
  const Vec2 d = b - a;
  const double n2 = squaredNorm(d);
  if (n2 >= need_m * need_m) {
    return {0.0, 0.0};
  }
  const double dist = std::sqrt(n2);
  const Vec2 dir = dist > 1e-12 ? d / dist : Vec2{1.0, 0.0};
  return dir * (0.5 * (need_m - dist));
}

double minimumPairwiseDistance(const std::vector<Vec2>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      best = std::min(best, distance(points[i], points[j]));
    }
  }
  return best;
}

}  // namespace morepucks
