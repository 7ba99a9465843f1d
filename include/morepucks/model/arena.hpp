// SPDX-License-Identifier: GPL-3.0-or-later
// The rectangular arena and its obstacles: distances, containment, push-out, and its JSON form.
#pragma once

#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "morepucks/model/geometry.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {

struct CircleObstacle {
  Vec2 center_m;
  double radius_m = 0.0;
};

struct PolygonObstacle {
  Polygon polygon;  ///< vertices in metres, arena frame
};

using Obstacle = std::variant<CircleObstacle, PolygonObstacle>;

/// The rectangular arena [0, width_m] x [0, height_m] with optional obstacles.
struct Arena {
  double width_m = 2.0;
  double height_m = 1.5;
  std::vector<Obstacle> obstacles;

  /// True when p lies inside the rectangle shrunk by margin_m on every side.
  bool inside(Vec2 p, double margin_m = 0.0) const;
  /// Distance from p to the nearest wall (negative outside the rectangle).
  double distanceToWalls(Vec2 p) const;
  /// Distance from p to the nearest obstacle surface (negative inside an obstacle; +inf if none).
  double distanceToObstacles(Vec2 p) const;
  /// Moves a disc of radius_m centred at p to the nearest position clear of walls and obstacles.
  Vec2 pushOut(Vec2 p, double radius_m) const;
  Vec2 center() const { return {0.5 * width_m, 0.5 * height_m}; }
};

/// Signed distance from p to an obstacle's surface (negative inside).
double signedDistance(const Obstacle& obstacle, Vec2 p);

}  // namespace morepucks

namespace morepucks {
class JsonNode;
/// Reads {"width_m", "height_m", "obstacles": [{"circle": {"center_m": [x, y], "radius_m": r}} |
/// {"polygon": {"vertices_m": [[x, y], ...]}}]}. `image_corners_px` is accepted and left to the
/// vision calibration. @throws ConfigError
Arena arenaFromJson(const JsonNode& node);
/// The arena as arenaFromJson reads it back (width, height, obstacles; no image corners).
nlohmann::json arenaToJson(const Arena& arena);
}  // namespace morepucks
