// SPDX-License-Identifier: GPL-3.0-or-later
// GeometrySet: checked name lookups with errors that list what exists, and the strict reader and
// the writer of a "geometry" object.
#include "morepucks/model/geometry_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "curve_checks.hpp"

namespace morepucks {

double distanceToShape(const Shape& shape, Vec2 p) {
  if (const auto* c = std::get_if<ClosedCurve>(&shape)) {
    return c->closest(p).distance_m;
  }
  if (const auto* poly = std::get_if<Polygon>(&shape)) {
    return distanceToBoundary(*poly, p);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const Vec2& q : std::get<PointSet>(shape)) {
    best = std::min(best, distance(p, q));
  }
  return best;
}

namespace {

template <class T>
constexpr const char* kindName();
template <>
constexpr const char* kindName<ClosedCurve>() {
  return "closed curve";
}
template <>
constexpr const char* kindName<Polygon>() {
  return "polygon";
}
template <>
constexpr const char* kindName<PointSet>() {
  return "point set";
}

bool allFinite(const std::vector<Vec2>& points) {
  for (const Vec2& p : points) {
    if (!isFinite(p)) {
      return false;
    }
  }
  return true;
}

void checkShape(const std::string& name, const Shape& shape) {
  if (const auto* poly = std::get_if<Polygon>(&shape)) {
    if (poly->vertices.size() < 3 || !allFinite(poly->vertices)) {
      throw InvalidArgument(fmt::format("GeometrySet::add: polygon \"{}\" needs at least 3 finite vertices, got {}",
                                        name, poly->vertices.size()));
    }
  } else if (const auto* pts = std::get_if<PointSet>(&shape)) {
    if (pts->empty() || !allFinite(*pts)) {
      throw InvalidArgument(fmt::format("GeometrySet::add: point set \"{}\" needs at least 1 finite point", name));
    }
  }
}

}  // namespace

const char* shapeKindName(const Shape& shape) {
  return std::visit([](const auto& s) { return kindName<std::decay_t<decltype(s)>>(); }, shape);
}

void GeometrySet::add(std::string name, Shape shape) {
  if (name.empty()) {
    throw InvalidArgument("GeometrySet::add: a shape needs a non-empty name");
  }
  if (contains(name)) {
    throw InvalidArgument(fmt::format("GeometrySet::add: a shape named \"{}\" already exists", name));
  }
  checkShape(name, shape);
  shapes_.emplace(std::move(name), std::move(shape));
}

const Shape* GeometrySet::find(std::string_view name) const {
  const auto it = shapes_.find(name);
  return it == shapes_.end() ? nullptr : &it->second;
}

std::vector<std::string> GeometrySet::names() const {
  std::vector<std::string> out;
  for (const auto& [name, shape] : shapes_) {
    out.push_back(name);
  }
  return out;
}

const Shape& GeometrySet::require(std::string_view name, std::string_view field) const {
  if (const Shape* s = find(name)) {
    return *s;
  }
  if (shapes_.empty()) {
    throw ParameterError(fmt::format("{}: no geometry named \"{}\"; no geometry is defined", field, name));
  }
  std::string list;
  for (const auto& [n, shape] : shapes_) {
    list += fmt::format("{}\"{}\" ({})", list.empty() ? "" : ", ", n, shapeKindName(shape));
  }
  throw ParameterError(fmt::format("{}: no geometry named \"{}\"; defined: {}", field, name, list));
}

namespace {
template <class T>
const T& requireKind(const Shape& shape, std::string_view name, std::string_view field) {
  if (const auto* s = std::get_if<T>(&shape)) {
    return *s;
  }
  throw ParameterError(
      fmt::format("{}: geometry \"{}\" is a {}, not a {}", field, name, shapeKindName(shape), kindName<T>()));
}
}  // namespace

const ClosedCurve& GeometrySet::curve(std::string_view name, std::string_view field) const {
  return requireKind<ClosedCurve>(require(name, field), name, field);
}

const Polygon& GeometrySet::polygon(std::string_view name, std::string_view field) const {
  return requireKind<Polygon>(require(name, field), name, field);
}

const PointSet& GeometrySet::points(std::string_view name, std::string_view field) const {
  return requireKind<PointSet>(require(name, field), name, field);
}

// ---- JSON ----

namespace {

std::vector<Vec2> pointList(const JsonNode& node, std::size_t min_points, const char* what) {
  if (!node.isArray()) {
    node.fail("an array of [x, y] points in metres");
  }
  const std::vector<JsonNode> items = node.elements();
  if (items.size() < min_points) {
    node.failWith(fmt::format("{} needs at least {} point{}, got {}", what, min_points, min_points == 1 ? "" : "s",
                              items.size()));
  }
  std::vector<Vec2> out;
  out.reserve(items.size());
  for (const JsonNode& item : items) {
    out.push_back(item.asVec2());
  }
  return out;
}

Vec2 positivePair(const JsonNode& node) {
  const Vec2 v = node.asVec2();
  if (!(v.x > 0.0 && v.y > 0.0)) {
    node.fail("two numbers > 0");
  }
  return v;
}

ClosedCurve curveFromJson(const JsonNode& node, const std::string& type) {
  if (type == "circle") {
    node.expectObject({"type", "center_m", "radius_m"});
    return ClosedCurve::circle(node.at("center_m").asVec2(), node.number("radius_m", 1e-6, 1e6));
  }
  if (type == "ellipse") {
    node.expectObject({"type", "center_m", "semi_axes_m", "rotation_rad"});
    const Vec2 axes = positivePair(node.at("semi_axes_m"));
    return ClosedCurve::ellipse(node.at("center_m").asVec2(), axes.x, axes.y,
                                node.number("rotation_rad", 0.0, -1e308, 1e308));
  }
  if (type == "bspline") {
    node.expectObject({"type", "control_points_m", "interpolating"});
    const JsonNode pts = node.at("control_points_m");
    const std::vector<Vec2> points = pointList(pts, 3, "a closed curve");
    const BSplineFit fit =
        node.boolean("interpolating", true) ? BSplineFit::through_points : BSplineFit::control_points;
    if (std::string problem = detail::bsplineProblem(points, fit); !problem.empty()) {
      pts.failWith(problem);
    }
    return ClosedCurve::bspline(points, fit);
  }
  node.expectObject({"type", "points_m"});
  const JsonNode pts = node.at("points_m");
  const std::vector<Vec2> points = pointList(pts, 3, "a closed curve");
  if (std::string problem = detail::polylineProblem(points); !problem.empty()) {
    pts.failWith(problem);
  }
  return ClosedCurve::polyline(points);
}

Polygon polygonFromJson(const JsonNode& node) {
  node.expectObject({"type", "vertices_m"});
  const JsonNode vertices = node.at("vertices_m");
  Polygon polygon{pointList(vertices, 3, "a polygon")};
  if (std::abs(signedArea(polygon)) < 1e-9) {
    vertices.failWith("polygon has zero area");
  }
  return polygon;
}

Shape shapeFromJson(const JsonNode& node) {
  node.expectObject();
  const std::string type = node.at("type").asChoice({"circle", "ellipse", "bspline", "polyline", "polygon", "points"});
  if (type == "polygon") {
    return polygonFromJson(node);
  }
  if (type == "points") {
    node.expectObject({"type", "points_m"});
    return pointList(node.at("points_m"), 1, "a point set");
  }
  return curveFromJson(node, type);
}

}  // namespace

GeometrySet geometrySetFromJson(const JsonNode& node) {
  node.expectObject();
  GeometrySet set;
  for (const std::string& name : node.keys()) {
    const JsonNode shape = node.at(name);
    if (name.empty()) {
      shape.failWith("a shape needs a non-empty name");
    }
    set.add(name, shapeFromJson(shape));
  }
  return set;
}

namespace {

nlohmann::json pointsToJson(const std::vector<Vec2>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const Vec2& p : points) {
    out.push_back({p.x, p.y});
  }
  return out;
}

nlohmann::json curveToJson(const ClosedCurve& curve) {
  const CurveDefinition d = curve.definition();
  switch (d.kind) {
    case CurveKind::circle:
      return {{"type", "circle"}, {"center_m", {d.center_m.x, d.center_m.y}}, {"radius_m", d.semi_axis_x_m}};
    case CurveKind::ellipse:
      return {{"type", "ellipse"},
              {"center_m", {d.center_m.x, d.center_m.y}},
              {"semi_axes_m", {d.semi_axis_x_m, d.semi_axis_y_m}},
              {"rotation_rad", d.rotation_rad}};
    case CurveKind::b_spline:
      return {{"type", "bspline"},
              {"control_points_m", pointsToJson(d.points_m)},
              {"interpolating", d.fit == BSplineFit::through_points}};
    case CurveKind::polyline: break;
  }
  return {{"type", "polyline"}, {"points_m", pointsToJson(d.points_m)}};
}

struct ShapeToJson {
  nlohmann::json operator()(const ClosedCurve& c) const { return curveToJson(c); }
  nlohmann::json operator()(const Polygon& p) const {
    return {{"type", "polygon"}, {"vertices_m", pointsToJson(p.vertices)}};
  }
  nlohmann::json operator()(const PointSet& p) const { return {{"type", "points"}, {"points_m", pointsToJson(p)}}; }
};

}  // namespace

nlohmann::json geometrySetToJson(const GeometrySet& set) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, shape] : set) {
    out[name] = std::visit(ShapeToJson{}, shape);
  }
  return out;
}

}  // namespace morepucks
