// SPDX-License-Identifier: GPL-3.0-or-later
// The arena's geometry queries and its JSON reader and writer.
#include "morepucks/model/arena.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace morepucks {

bool Arena::inside(Vec2 p, double margin_m) const {
  return p.x >= margin_m && p.y >= margin_m && p.x <= width_m - margin_m && p.y <= height_m - margin_m;
}

double Arena::distanceToWalls(Vec2 p) const {
  return std::min({p.x, p.y, width_m - p.x, height_m - p.y});
}

double signedDistance(const Obstacle& obstacle, Vec2 p) {
  if (const auto* c = std::get_if<CircleObstacle>(&obstacle)) {
    return distance(p, c->center_m) - c->radius_m;
  }
  const auto& poly = std::get<PolygonObstacle>(obstacle).polygon;
  const double d = distanceToBoundary(poly, p);
  return contains(poly, p) ? -d : d;
}

double Arena::distanceToObstacles(Vec2 p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& o : obstacles) {
    best = std::min(best, signedDistance(o, p));
  }
  return best;
}

Vec2 Arena::pushOut(Vec2 p, double radius_m) const {
  Vec2 q = p;
  for (const auto& o : obstacles) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      const Vec2 d = q - c->center_m;
      const double n = norm(d);
      const double need = c->radius_m + radius_m;
      if (n < need) {
        const Vec2 dir = n > 1e-12 ? d / n : Vec2{1.0, 0.0};
        q = c->center_m + dir * need;
      }
    } else {
      const auto& poly = std::get<PolygonObstacle>(o).polygon;
      const Vec2 b = closestPointOnBoundary(poly, q);
      const double d = distance(q, b);
      const bool in = contains(poly, q);
      if (in || d < radius_m) {
        Vec2 dir = in ? b - q : q - b;
        const double n = norm(dir);
        dir = n > 1e-12 ? dir / n : Vec2{1.0, 0.0};
        q = b + dir * radius_m;
      }
    }
  }
  q.x = std::clamp(q.x, radius_m, std::max(radius_m, width_m - radius_m));
  q.y = std::clamp(q.y, radius_m, std::max(radius_m, height_m - radius_m));
  return q;
}

}  // namespace morepucks

#include "morepucks/model/json_reader.hpp"

namespace morepucks {
Arena arenaFromJson(const JsonNode& node) {
  node.expectObject({"width_m", "height_m", "obstacles", "image_corners_px"});
  Arena arena;
  arena.width_m = node.number("width_m", 2.0, 0.1, 100.0);
  arena.height_m = node.number("height_m", 1.5, 0.1, 100.0);
  if (auto obstacles = node.find("obstacles")) {
    for (const auto& o : obstacles->elements()) {
      o.expectObject({"circle", "polygon"});
      if (o.keys().size() != 1) {
        o.fail("an object with exactly one of \"circle\" or \"polygon\"");
      }
      if (auto c = o.find("circle")) {
        c->expectObject({"center_m", "radius_m"});
        CircleObstacle circle{c->at("center_m").asVec2(), c->number("radius_m", 1e-4, 100.0)};
        arena.obstacles.emplace_back(circle);
      } else {
        auto p = o.at("polygon");
        p.expectObject({"vertices_m"});
        PolygonObstacle poly;
        for (const auto& v : p.at("vertices_m").elements(3)) {
          poly.polygon.vertices.push_back(v.asVec2());
        }
        if (std::abs(signedArea(poly.polygon)) < 1e-9) {
          p.at("vertices_m").failWith("polygon has zero area");
        }
        arena.obstacles.emplace_back(poly);
      }
    }
  }
  return arena;
}

nlohmann::json arenaToJson(const Arena& arena) {
  nlohmann::json obstacles = nlohmann::json::array();
  for (const auto& o : arena.obstacles) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      obstacles.push_back({{"circle", {{"center_m", {c->center_m.x, c->center_m.y}}, {"radius_m", c->radius_m}}}});
    } else {
      nlohmann::json vertices = nlohmann::json::array();
      for (const Vec2& v : std::get<PolygonObstacle>(o).polygon.vertices) {
        vertices.push_back({v.x, v.y});
      }
      obstacles.push_back({{"polygon", {{"vertices_m", vertices}}}});
    }
  }
  nlohmann::json out = {{"width_m", arena.width_m}, {"height_m", arena.height_m}};
  if (!obstacles.empty()) {
    out["obstacles"] = obstacles;
  }
  return out;
}
}  // namespace morepucks
