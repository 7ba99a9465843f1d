// SPDX-License-Identifier: GPL-3.0-or-later
// Named shapes a scenario or experiment shares with its controllers (closed curves, polygons,
// point sets), looked up by the names controllers receive as parameters; and its JSON reader and writer.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "morepucks/model/curves.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {

/// A set of points (goals, formation slots ...), in metres, in the order given.
using PointSet = std::vector<Vec2>;
/// One named shape.
using Shape = std::variant<ClosedCurve, Polygon, PointSet>;

/// "closed curve", "polygon" or "point set": how errors and drawings name a shape's kind.
const char* shapeKindName(const Shape& shape);
/// Distance from p to a shape: to the curve, to the polygon's boundary, to the nearest point of the set.
double distanceToShape(const Shape& shape, Vec2 p);

/// Named shapes, iterated in name order. An empty set is valid (a scenario without geometry).
class GeometrySet {
 public:
  using Map = std::map<std::string, Shape, std::less<>>;

  /// Adds a shape. @throws InvalidArgument for an empty or duplicate name, a polygon with fewer
  /// than 3 vertices or non-finite points, or an empty point set.
  void add(std::string name, Shape shape);

  bool empty() const { return shapes_.empty(); }
  std::size_t size() const { return shapes_.size(); }
  bool contains(std::string_view name) const { return shapes_.find(name) != shapes_.end(); }
  /// nullptr when there is no shape of that name.
  const Shape* find(std::string_view name) const;
  /// The names, sorted.
  std::vector<std::string> names() const;
  Map::const_iterator begin() const { return shapes_.begin(); }
  Map::const_iterator end() const { return shapes_.end(); }

  // Lookups by a name a controller got as a parameter. `field` says where the name came from, as
  // the error should show it (e.g. `controller "curve_tracking": parameter "curve"`).
  // @throws ParameterError "<field>: no geometry named "x"; defined: "a" (closed curve), ..." or
  // "<field>: geometry "x" is a polygon, not a closed curve".
  const ClosedCurve& curve(std::string_view name, std::string_view field) const;
  const Polygon& polygon(std::string_view name, std::string_view field) const;
  const PointSet& points(std::string_view name, std::string_view field) const;

 private:
  const Shape& require(std::string_view name, std::string_view field) const;
  Map shapes_;
};

class JsonNode;
/// Reads a top-level "geometry" object: {"<name>": {"type": "circle" | "ellipse" | "bspline" |
/// "polyline" | "polygon" | "points", ...}, ...} (fields in docs/configuration.md, "Shared
/// geometry"). @throws ConfigError naming the JSON pointer of the offending field.
GeometrySet geometrySetFromJson(const JsonNode& node);
/// The set as geometrySetFromJson reads it back to the same shapes (curves by their definition()).
nlohmann::json geometrySetToJson(const GeometrySet& set);

}  // namespace morepucks
