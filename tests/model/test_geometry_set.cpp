// SPDX-License-Identifier: GPL-3.0-or-later
// GeometrySet: the "geometry" JSON reader (every shape type, strictness, errors at the field's JSON
// pointer) and the lookups controllers use (errors naming the field and listing what exists).
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry_set.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

GeometrySet read(const std::string& geometry_json) {
  const JsonDocument doc = JsonDocument::parse("{\"geometry\": " + geometry_json + "}", "scenario.json");
  return geometrySetFromJson(doc.root().at("geometry"));
}

/// The one-line message of the ConfigError that reading `geometry_json` throws ("" if none).
std::string errorOf(const std::string& geometry_json) {
  try {
    read(geometry_json);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kExample = R"({
  "track": {"type": "ellipse", "center_m": [1.0, 0.75], "semi_axes_m": [0.6, 0.4], "rotation_rad": 0},
  "ring": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0.5},
  "loop": {"type": "bspline", "control_points_m": [[0.5, 0.5], [1.5, 0.5], [1.5, 1.0], [0.5, 1.0]]},
  "box": {"type": "bspline", "control_points_m": [[0.5, 0.5], [1.5, 0.5], [1.5, 1.0], [0.5, 1.0]],
          "interpolating": false},
  "lane": {"type": "polyline", "points_m": [[0.2, 0.2], [1.8, 0.2], [1.8, 1.3], [0.2, 1.3]]},
  "hexagon": {"type": "polygon", "vertices_m": [[1.2, 0.75], [1.1, 0.92], [0.9, 0.92], [0.8, 0.75], [0.9, 0.58], [1.1, 0.58]]},
  "goals": {"type": "points", "points_m": [[0.3, 0.3], [1.7, 1.2]]}
})";

TEST(GeometrySetJson, ReadsEveryShapeType) {
  const GeometrySet g = read(kExample);
  EXPECT_EQ(g.size(), 7u);
  EXPECT_EQ(g.names(), (std::vector<std::string>{"box", "goals", "hexagon", "lane", "loop", "ring", "track"}));
  const std::string field = "parameter \"curve\"";
  EXPECT_NEAR(g.curve("ring", field).length_m(), kTwoPi * 0.5, 1e-12);
  EXPECT_EQ(g.curve("track", field).kind(), CurveKind::ellipse);
  EXPECT_NEAR(g.curve("track", field).curvature_1_m(0.0), 0.6 / (0.4 * 0.4), 1e-9);
  EXPECT_NEAR(g.curve("lane", field).length_m(), 2 * 1.6 + 2 * 1.1, 1e-12);
  // interpolating (the default) passes through the points; a control polygon does not
  EXPECT_NEAR(g.curve("loop", field).closest({1.5, 0.5}).distance_m, 0.0, 1e-12);
  EXPECT_GT(g.curve("box", field).closest({1.5, 0.5}).distance_m, 0.05);
  EXPECT_EQ(g.polygon("hexagon", "parameter \"shape\"").vertices.size(), 6u);
  ASSERT_EQ(g.points("goals", "parameter \"goals\"").size(), 2u);
  EXPECT_EQ(g.points("goals", "parameter \"goals\"")[1], (Vec2{1.7, 1.2}));
  int visited = 0;
  for (const auto& [name, shape] : g) {
    EXPECT_TRUE(g.contains(name));
    EXPECT_EQ(g.find(name), &shape);
    ++visited;
  }
  EXPECT_EQ(visited, 7);
  EXPECT_EQ(g.find("nothing"), nullptr);
  EXPECT_STREQ(shapeKindName(*g.find("goals")), "point set");
}

TEST(GeometrySetJson, EmptyObjectIsAnEmptySet) {
  EXPECT_TRUE(read("{}").empty());
}

TEST(GeometrySetJson, ErrorsNameTheFieldsPointer) {
  EXPECT_EQ(errorOf(R"({"loop": {"type": "bspline", "control_points_m": [[0, 0], [1, 0]]}})"),
            "scenario.json: /geometry/loop/control_points_m: a closed curve needs at least 3 points, got 2");
  EXPECT_EQ(errorOf(R"({"lane": {"type": "polyline", "points_m": [[0, 0], [1, 0]]}})"),
            "scenario.json: /geometry/lane/points_m: a closed curve needs at least 3 points, got 2");
  EXPECT_EQ(errorOf(R"({"lane": {"type": "polyline", "points_m": [[0, 0], [1, 0], [1, 0], [0, 1]]}})"),
            "scenario.json: /geometry/lane/points_m: points 1 and 2 coincide at (1, 0); consecutive points must "
            "differ");
  EXPECT_EQ(errorOf(R"({"lane": {"type": "polyline", "points_m": [[0, 0], [1, 0], [1, 1], [0, 0]]}})"),
            "scenario.json: /geometry/lane/points_m: the last point 3 repeats the first one (0, 0); a closed curve "
            "closes by itself, do not repeat the first point");
  EXPECT_EQ(errorOf(R"({"lane": {"type": "polyline", "points_m": [[0, 0], [1, 0], [0.5, 0], [0, 1]]}})"),
            "scenario.json: /geometry/lane/points_m: the polyline turns straight back on itself at point 1");
  const std::string cusp = errorOf(
      R"({"loop": {"type": "bspline", "interpolating": false, "control_points_m": [[0, 0], [1, 0], [0, 0], [0, 1]]}})");
  EXPECT_NE(cusp.find("/geometry/loop/control_points_m: the B-spline has a cusp"), std::string::npos) << cusp;
  EXPECT_EQ(errorOf(R"({"ring": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0}})"),
            "scenario.json: /geometry/ring/radius_m: expected a number in [1e-06, 1000000], got number 0");
  EXPECT_EQ(errorOf(R"({"ring": {"type": "circle", "center_m": [1, 0.75]}})"),
            "scenario.json: /geometry/ring/radius_m: required field is missing");
  EXPECT_EQ(errorOf(R"({"ring": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0.5, "radius": 1}})")
                .find("scenario.json: /geometry/ring/radius: "),
            0u);
  EXPECT_EQ(errorOf(R"({"track": {"type": "ellipse", "center_m": [1, 0.75], "semi_axes_m": [0.6, -0.4]}})"),
            "scenario.json: /geometry/track/semi_axes_m: expected two numbers > 0, got array [0.6,-0.4]");
  EXPECT_EQ(errorOf(R"({"track": {"type": "ellipse", "center_m": [1], "semi_axes_m": [0.6, 0.4]}})")
                .find("scenario.json: /geometry/track/center_m: expected an array of 2 numbers"),
            0u);
  EXPECT_EQ(errorOf(R"({"s": {"type": "spline"}})").find("scenario.json: /geometry/s/type: expected one of "), 0u);
  EXPECT_EQ(errorOf(R"({"s": {"center_m": [0, 0]}})"), "scenario.json: /geometry/s/type: required field is missing");
  EXPECT_EQ(errorOf(R"({"s": [1, 2]})").find("scenario.json: /geometry/s: expected an object"), 0u);
  EXPECT_EQ(errorOf(R"({"h": {"type": "polygon", "vertices_m": [[0, 0], [1, 0]]}})"),
            "scenario.json: /geometry/h/vertices_m: a polygon needs at least 3 points, got 2");
  EXPECT_EQ(errorOf(R"({"h": {"type": "polygon", "vertices_m": [[0, 0], [1, 0], [2, 0]]}})"),
            "scenario.json: /geometry/h/vertices_m: polygon has zero area");
  EXPECT_EQ(errorOf(R"({"g": {"type": "points", "points_m": []}})"),
            "scenario.json: /geometry/g/points_m: a point set needs at least 1 point, got 0");
  EXPECT_EQ(errorOf(R"({"g": {"type": "points", "points_m": [[0, 0], [1]]}})")
                .find("scenario.json: /geometry/g/points_m/1: expected an array of 2 numbers"),
            0u);
  EXPECT_EQ(errorOf(R"({"g": {"type": "points", "points_m": [[0, 0]], "radius_m": 1}})")
                .find("scenario.json: /geometry/g/radius_m: "),
            0u);
  EXPECT_EQ(errorOf(R"({"l": {"type": "bspline", "control_points_m": [[0, 0], [1, 0], [1, 1]], "interpolating": 1}})")
                .find("scenario.json: /geometry/l/interpolating: expected true or false"),
            0u);
  EXPECT_EQ(errorOf(R"({"": {"type": "points", "points_m": [[0, 0]]}})"),
            "scenario.json: /geometry/: a shape needs a non-empty name");
  EXPECT_EQ(errorOf("[]").find("scenario.json: /geometry: expected an object"), 0u);
}

TEST(GeometrySetLookup, UnknownNameNamesTheFieldAndListsWhatExists) {
  const GeometrySet g = read(kExample);
  const std::string field = "controller \"curve_tracking\": parameter \"curve\"";
  MOREPUCKS_EXPECT_THROW_WITH(
      g.curve("trak", field), ParameterError,
      "controller \"curve_tracking\": parameter \"curve\": no geometry named \"trak\"; defined: \"box\" (closed "
      "curve), \"goals\" (point set), \"hexagon\" (polygon), \"lane\" (closed curve), \"loop\" (closed curve), "
      "\"ring\" (closed curve), \"track\" (closed curve)");
  MOREPUCKS_EXPECT_THROW_WITH(g.polygon("hex", "parameter \"shape\""), ParameterError,
                              "parameter \"shape\": no geometry named \"hex\"; defined: ");
  MOREPUCKS_EXPECT_THROW_WITH(g.points("goal", "parameter \"goals\""), ParameterError,
                              "parameter \"goals\": no geometry named \"goal\"");
  MOREPUCKS_EXPECT_THROW_WITH(GeometrySet{}.curve("track", "parameter \"curve\""), ParameterError,
                              "parameter \"curve\": no geometry named \"track\"; no geometry is defined");
}

TEST(GeometrySetLookup, WrongKindNamesTheFieldAndBothKinds) {
  const GeometrySet g = read(kExample);
  MOREPUCKS_EXPECT_THROW_WITH(g.curve("hexagon", "parameter \"curve\""), ParameterError,
                              "parameter \"curve\": geometry \"hexagon\" is a polygon, not a closed curve");
  MOREPUCKS_EXPECT_THROW_WITH(g.polygon("ring", "parameter \"shape\""), ParameterError,
                              "parameter \"shape\": geometry \"ring\" is a closed curve, not a polygon");
  MOREPUCKS_EXPECT_THROW_WITH(g.points("hexagon", "parameter \"goals\""), ParameterError,
                              "parameter \"goals\": geometry \"hexagon\" is a polygon, not a point set");
}

TEST(GeometrySetAdd, RejectsBadShapesAndNames) {
  GeometrySet g;
  g.add("ring", ClosedCurve::circle({1, 1}, 0.5));
  MOREPUCKS_EXPECT_THROW_WITH(g.add("ring", PointSet{{0, 0}}), InvalidArgument,
                              "a shape named \"ring\" already exists");
  MOREPUCKS_EXPECT_THROW_WITH(g.add("", PointSet{{0, 0}}), InvalidArgument, "non-empty name");
  MOREPUCKS_EXPECT_THROW_WITH(g.add("tri", Polygon{{{0, 0}, {1, 0}}}), InvalidArgument,
                              "polygon \"tri\" needs at least 3 finite vertices, got 2");
  MOREPUCKS_EXPECT_THROW_WITH(g.add("goals", PointSet{}), InvalidArgument,
                              "point set \"goals\" needs at least 1 finite point");
  MOREPUCKS_EXPECT_THROW_WITH(g.add("goals", PointSet{{std::nan(""), 0}}), InvalidArgument, "point set \"goals\"");
  EXPECT_EQ(g.size(), 1u);
}

}  // namespace
}  // namespace morepucks
