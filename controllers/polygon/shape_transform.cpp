// SPDX-License-Identifier: GPL-3.0-or-later
// The piecewise-affine polygon-to-shape transformation of thesis §3.2.3 (see shape_transform.hpp).
#include "polygon/shape_transform.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers::polygon {

namespace {

constexpr double kGoodSine = 0.1;  // pairs subtending at least ~5.7 degrees at x'_c

double positiveAngle(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

Vec2 polar(double r, double a) {
  return {r * std::cos(a), r * std::sin(a)};
}

// Smallest |sin| of the angle two places subtend at c; 0 when c is on a place.
double smallestSine(const std::vector<Vec2>& places, Vec2 c, double eps_m) {
  double best = 1.0;
  for (std::size_t i = 0; i < places.size(); ++i) {
    const Vec2 a = places[i] - c;
    if (norm(a) <= eps_m) {
      return 0.0;
    }
    for (std::size_t j = i + 1; j < places.size(); ++j) {
      const Vec2 b = places[j] - c;
      best = std::min(best, std::abs(cross(a, b)) / (norm(a) * norm(b)));
    }
  }
  return best;
}

// The affine part mapping the triangle (0, p, q) onto (0, p2, q2).
Mat2 triangleMap(Vec2 p, Vec2 q, Vec2 p2, Vec2 q2) {
  const Mat2 from{p.x, q.x, p.y, q.y};
  const Mat2 to{p2.x, q2.x, p2.y, q2.y};
  const Mat2 inv = from.inverse();
  return {to.a * inv.a + to.b * inv.c, to.a * inv.b + to.b * inv.d, to.c * inv.a + to.d * inv.c,
          to.c * inv.b + to.d * inv.d};
}

}  // namespace

Mat2 Mat2::inverse() const {
  const double k = 1.0 / det();
  return {d * k, -b * k, -c * k, a * k};
}

Vec2 ShapeTransform::chooseCenter(const std::vector<Vec2>& places) {
  if (places.size() < 2) {
    throw ParameterError("a shape needs at least 2 places");
  }
  Vec2 lo = places.front();
  Vec2 hi = places.front();
  for (const Vec2& p : places) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  const double extent = std::max(hi.x - lo.x, hi.y - lo.y);
  if (extent <= 0.0) {
    throw ParameterError("the places of a shape must differ");
  }
  const double eps = 1e-6 * extent;
  const Vec2 mean = centroid(places);
  if (smallestSine(places, mean, eps) >= kGoodSine) {
    return mean;
  }
  // A grid over the bounding box, widened to a square around a thin shape (a line).
  const Vec2 mid = (lo + hi) * 0.5;
  const double half = 0.6 * extent;
  constexpr int kSteps = 60;
  Vec2 best_good;
  double best_good_dist = std::numeric_limits<double>::infinity();
  Vec2 best_any = mean;
  double best_any_sine = smallestSine(places, mean, eps);
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const Vec2 c{mid.x - half + 2.0 * half * i / kSteps, mid.y - half + 2.0 * half * j / kSteps};
      const double s = smallestSine(places, c, eps);
      if (s >= kGoodSine && distance(c, mean) < best_good_dist) {
        best_good = c;
        best_good_dist = distance(c, mean);
      }
      if (s > best_any_sine) {
        best_any = c;
        best_any_sine = s;
      }
    }
  }
  return std::isfinite(best_good_dist) ? best_good : best_any;
}

ShapeTransform::ShapeTransform(const std::vector<Vec2>& places_m, Vec2 center_m, double radius_m)
    : center_(center_m), radius_(radius_m) {
  const std::size_t n = places_m.size();
  if (n < 2) {
    throw ParameterError("a shape needs at least 2 places");
  }
  for (const Vec2& p : places_m) {
    if (distance(p, center_m) <= 1e-9) {
      throw ParameterError(fmt::format("place ({}, {}) lies on the shape's centre", p.x, p.y));
    }
  }
  start_angle_ = std::atan2(places_m.front().y - center_m.y, places_m.front().x - center_m.x);
  std::vector<std::pair<double, Vec2>> sorted;
  sorted.reserve(places_m.size());
  for (const Vec2& p : places_m) {
    sorted.emplace_back(positiveAngle(std::atan2(p.y - center_m.y, p.x - center_m.x) - start_angle_), p);
  }
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  sorted.front().first = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    places_.push_back(sorted[k].second);
    vertices_.push_back(center_ + polar(radius_, start_angle_ + kTwoPi * static_cast<double>(k) / n));
  }
  const double uv_width = kTwoPi / static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double wz_from = sorted[k].first;
    const double wz_width = (k + 1 < n ? sorted[k + 1].first : kTwoPi) - wz_from;
    if (wz_width <= 1e-9) {
      throw ParameterError("two places are collinear with the shape's centre (Prop. 3.2)");
    }
    const Vec2 p_to = sorted[(k + 1) % n].second - center_;
    const double r_from = norm(sorted[k].second - center_);
    const double r_to = norm(p_to);
    // Sub-zones narrower than pi in both planes (Eqs. 3.35-3.36).
    const auto m = static_cast<std::size_t>(std::floor(std::max(wz_width, uv_width) / kPi)) + 1;
    for (std::size_t j = 0; j < m; ++j) {
      Zone z;
      z.uv_from = uv_width * (static_cast<double>(k) + static_cast<double>(j) / m);
      z.uv_width = uv_width / m;
      z.wz_from = wz_from + wz_width * static_cast<double>(j) / m;
      z.wz_width = wz_width / m;
      const double f0 = static_cast<double>(j) / m;
      const double f1 = static_cast<double>(j + 1) / m;
      const Vec2 u0 = polar(radius_, start_angle_ + z.uv_from);
      const Vec2 u1 = polar(radius_, start_angle_ + z.uv_from + z.uv_width);
      const Vec2 w0 = polar(r_from + (r_to - r_from) * f0, start_angle_ + z.wz_from);
      const Vec2 w1 = j + 1 == m ? p_to : polar(r_from + (r_to - r_from) * f1, start_angle_ + z.wz_from + z.wz_width);
      z.forward = triangleMap(u0, u1, w0, w1);
      z.backward = z.forward.inverse();
      zones_.push_back(z);
    }
  }
}

double ShapeTransform::side_m() const {
  return 2.0 * radius_ * std::sin(kPi / static_cast<double>(vertices_.size()));
}

double ShapeTransform::relativeAngle(Vec2 p) const {
  return positiveAngle(std::atan2(p.y - center_.y, p.x - center_.x) - start_angle_);
}

std::size_t ShapeTransform::zoneOf(const std::vector<Zone>& zones, double a, bool uv) {
  for (std::size_t k = zones.size(); k-- > 0;) {
    if (a >= (uv ? zones[k].uv_from : zones[k].wz_from)) {
      return k;
    }
  }
  return 0;
}

std::size_t ShapeTransform::zoneOfPolygonPoint(Vec2 uv) const {
  return zoneOf(zones_, relativeAngle(uv), true);
}

std::size_t ShapeTransform::zoneOfShapePoint(Vec2 wz) const {
  return zoneOf(zones_, relativeAngle(wz), false);
}

Vec2 ShapeTransform::toShape(Vec2 uv) const {
  return center_ + zones_[zoneOfPolygonPoint(uv)].forward * (uv - center_);
}

Vec2 ShapeTransform::toPolygon(Vec2 wz) const {
  return center_ + zones_[zoneOfShapePoint(wz)].backward * (wz - center_);
}

Mat2 ShapeTransform::jacobianAt(Vec2 uv) const {
  return zones_[zoneOfPolygonPoint(uv)].forward;
}

}  // namespace morepucks::controllers::polygon
