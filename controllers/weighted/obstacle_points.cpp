// SPDX-License-Identifier: GPL-3.0-or-later
// Closest obstacle surface points within the sensing distance (virtual agents, thesis §3.4.2).
#include "weighted/obstacle_points.hpp"

#include <cmath>
#include <type_traits>
#include <variant>

#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers {
namespace {

Vec2 closestSurfacePoint(const Obstacle& obstacle, Vec2 p) {
  return std::visit(
      [&](const auto& o) -> Vec2 {
        using T = std::decay_t<decltype(o)>;
        if constexpr (std::is_same_v<T, CircleObstacle>) {
          const Vec2 d = p - o.center_m;
          const double n = norm(d);
          const Vec2 dir = n > 0.0 ? d * (1.0 / n) : Vec2{1.0, 0.0};
          return o.center_m + dir * o.radius_m;
        } else {
          return closestPointOnBoundary(o.polygon, p);
        }
      },
      obstacle);
}

}  // namespace

std::vector<VirtualAgent> perceiveObstacles(const Arena& arena, Vec2 p, double sensing_m, bool walls) {
  std::vector<VirtualAgent> out;
  for (const auto& o : arena.obstacles) {
    const double d = signedDistance(o, p);
    if (d <= sensing_m) {
      out.push_back({closestSurfacePoint(o, p), d});
    }
  }
  if (walls) {
    const VirtualAgent feet[] = {{{0.0, p.y}, p.x},
                                 {{arena.width_m, p.y}, arena.width_m - p.x},
                                 {{p.x, 0.0}, p.y},
                                 {{p.x, arena.height_m}, arena.height_m - p.y}};
    for (const auto& f : feet) {
      if (f.distance_m <= sensing_m) out.push_back(f);
    }
  }
  return out;
}

}  // namespace morepucks::controllers
