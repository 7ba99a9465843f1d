// SPDX-License-Identifier: GPL-3.0-or-later
// The regular-polygon potentials of thesis §3.2.1-3.2.2 (see polygon_potentials.hpp).
#include "polygon/polygon_potentials.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "morepucks/model/angles.hpp"

namespace morepucks::controllers::polygon {

namespace {
Vec2 onCircle(Vec2 c, double r, double a) {
  return {c.x + r * std::cos(a), c.y + r * std::sin(a)};
}
}  // namespace

double PolygonGoal::circumradius_m() const {
  return n <= 1 ? 0.0 : side_m / (2.0 * std::sin(kPi / static_cast<double>(n)));
}

double PolygonGoal::orientationRadius_m() const {
  if (n <= 1) {
    return 0.0;
  }
  const double beta = std::asin(std::min(1.0, side_m / (2.0 * circumradius_m())));  // Eq. 3.14
  return side_m / (2.0 * std::cos(beta / 2.0));                                     // Eq. 3.17
}

Vec2 PolygonGoal::vertexTarget() const {
  return onCircle(center_m, circumradius_m(), vertex_angle_rad);
}

Vec2 PolygonGoal::borderPoint() const {
  const double step = n <= 1 ? 0.0 : kPi / static_cast<double>(n);
  return onCircle(center_m, circumradius_m(), vertex_angle_rad + step);
}

bool PolygonGoal::inOrientationRegion(Vec2 x) const {
  const double d = distance(x, vertexTarget());
  if (n == 2) {
    return d <= orientationRadius_m() + 1e-9;
  }
  return d < orientationRadius_m() || distance(x, borderPoint()) <= 1e-9;
}

Vec2 centreForce(Vec2 x, const PolygonGoal& goal, double kc) {
  const Vec2 r = x - goal.center_m;
  const double d = norm(r);
  if (d <= 0.0) {
    return {};
  }
  return r * (-kc * (d - goal.circumradius_m()) / d);
}

Vec2 repulsionForce(Vec2 xi, Vec2 xj, double side_m, double ka) {
  const Vec2 r = xi - xj;
  const double d = norm(r);
  if (d >= side_m || d <= 0.0) {
    return {};
  }
  return r * (-ka * (d - side_m) / d);
}

Vec2 pairForce(Vec2 xi, Vec2 xj, const PolygonGoal& goal, double ka) {
  const Vec2 f = repulsionForce(xi, xj, goal.side_m, ka);
  return goal.n == 2 ? f - (xi + xj - goal.center_m * 2.0) * ka : f;
}

Vec2 orientationForce(Vec2 x, const PolygonGoal& goal, double ko) {
  return goal.inOrientationRegion(x) ? (x - goal.vertexTarget()) * -ko : Vec2{};
}

double totalEnergy(const std::vector<Vec2>& x, const std::vector<Vec2>& v, const PolygonGoal& goal,
                   const PolygonGains& gains) {
  const double R = goal.circumradius_m();
  const double ls = goal.orientationRadius_m();
  double e = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dc = distance(x[i], goal.center_m) - R;
    e += 0.5 * gains.kc * dc * dc + 0.5 * dot(v[i], v[i]);
    if (gains.ko > 0.0) {
      const double d = distance(x[i], goal.vertexTarget());
      e += 0.5 * gains.ko * (goal.inOrientationRegion(x[i]) ? d * d : ls * ls);
    }
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const double d = distance(x[i], x[j]);
      if (d < goal.side_m) {
        e += 0.5 * gains.ka * (d - goal.side_m) * (d - goal.side_m);
      }
      if (goal.n == 2) {
        const Vec2 s = x[i] + x[j] - goal.center_m * 2.0;
        e += 0.5 * gains.ka * dot(s, s);
      }
    }
  }
  return e;
}

std::vector<std::size_t> angularOrder(const std::vector<Vec2>& x, Vec2 center_m) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::vector<double> angle(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    angle[i] = std::atan2(x[i].y - center_m.y, x[i].x - center_m.x);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return angle[a] < angle[b]; });
  return order;
}

bool polygonShaped(const std::vector<Vec2>& x, const PolygonGoal& goal, double tol_m) {
  const double R = goal.circumradius_m();
  for (const Vec2& p : x) {
    if (std::abs(distance(p, goal.center_m) - R) > tol_m) {
      return false;
    }
  }
  if (x.size() < 2) {
    return true;
  }
  const auto order = angularOrder(x, goal.center_m);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double side = distance(x[order[k]], x[order[(k + 1) % order.size()]]);
    if (std::abs(side - goal.side_m) > tol_m) {
      return false;
    }
  }
  return true;
}

bool polygonFormed(const std::vector<Vec2>& x, const PolygonGoal& goal, double tol_m) {
  if (!polygonShaped(x, goal, tol_m)) {
    return false;
  }
  const Vec2 target = goal.vertexTarget();
  return std::any_of(x.begin(), x.end(), [&](Vec2 p) { return distance(p, target) <= tol_m; });
}

}  // namespace morepucks::controllers::polygon
