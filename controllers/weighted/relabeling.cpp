// SPDX-License-Identifier: GPL-3.0-or-later
// Virtual relabeling (thesis Table 3.1) with a best-fit choice of the first label.
#include "weighted/relabeling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers {
namespace {

// Best rotation fit of centred point sets a (robots) and b (places), b possibly mirrored:
// residual = sum|a|^2 + sum|b|^2 - 2 sqrt(C^2 + S^2) with C = sum a.b, S = sum a x b.
double rotationResidual(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  double c = 0.0, s = 0.0, norms = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    c += a[k].x * b[k].x + a[k].y * b[k].y;
    s += b[k].x * a[k].y - b[k].y * a[k].x;
    norms += a[k].x * a[k].x + a[k].y * a[k].y + b[k].x * b[k].x + b[k].y * b[k].y;
  }
  return std::max(0.0, norms - 2.0 * std::hypot(c, s));
}

std::vector<Vec2> centred(const std::vector<Vec2>& points) {
  const Vec2 c = centroid(points);
  std::vector<Vec2> out;
  out.reserve(points.size());
  for (const Vec2& p : points) {
    out.push_back(p - c);
  }
  return out;
}

}  // namespace

double placementResidual(const std::vector<Vec2>& robots, const std::vector<Vec2>& places,
                         const std::vector<std::size_t>& assignment) {
  if (robots.size() != assignment.size() || places.size() != robots.size()) {
    throw InvalidArgument("placementResidual: one place per robot");
  }
  const std::vector<Vec2> a = centred(robots);
  std::vector<Vec2> chosen;
  chosen.reserve(assignment.size());
  for (std::size_t k : assignment) {
    chosen.push_back(places.at(k));
  }
  std::vector<Vec2> b = centred(chosen);
  const double direct = rotationResidual(a, b);
  for (Vec2& p : b) {
    p.x = -p.x;
  }
  return std::min(direct, rotationResidual(a, b));
}

std::vector<std::size_t> clockwiseOrder(const std::vector<Vec2>& points) {
  const Vec2 c = points.empty() ? Vec2{} : centroid(points);
  std::vector<double> key(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double a = std::atan2(points[k].y - c.y, points[k].x - c.x);  // (-pi, pi]
    key[k] = a > 0.0 ? kTwoPi - a : -a;                                 // clockwise angle from +x
  }
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return key[i] < key[j]; });
  return order;
}

std::vector<std::size_t> relabel(const std::vector<Vec2>& robots, const std::vector<Vec2>& places,
                                 const std::vector<std::size_t>& current, double hysteresis_m2) {
  const std::size_t n = robots.size();
  if (places.size() != n || current.size() != n) {
    throw InvalidArgument("relabel: one place per robot");
  }
  if (n < 2) {
    return current;
  }
  const std::vector<std::size_t> r = clockwiseOrder(robots);
  const std::vector<std::size_t> p = clockwiseOrder(places);
  double scale = 0.0;
  for (const Vec2& q : centred(places)) {
    scale += q.x * q.x + q.y * q.y;
  }
  const double tie = 1e-9 * std::max(scale, 1e-12);
  std::vector<std::size_t> best = current;
  double best_residual = std::numeric_limits<double>::infinity();
  std::size_t best_kept = 0;
  std::vector<std::size_t> candidate(n);
  for (int mirror = 0; mirror < 2; ++mirror) {
    for (std::size_t shift = 0; shift < n; ++shift) {
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t slot = mirror == 0 ? (k + shift) % n : (shift + n - k) % n;
        candidate[r[k]] = p[slot];
      }
      const double residual = placementResidual(robots, places, candidate);
      std::size_t kept = 0;
      for (std::size_t k = 0; k < n; ++k) {
        kept += candidate[k] == current[k] ? 1 : 0;
      }
      if (residual < best_residual - tie || (residual <= best_residual + tie && kept > best_kept)) {
        best = candidate;
        best_residual = residual;
        best_kept = kept;
      }
    }
  }
  const double now = placementResidual(robots, places, current);
  return best_residual < now - hysteresis_m2 ? best : current;
}

}  // namespace morepucks::controllers
