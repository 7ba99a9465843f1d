// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/vision/vision_config.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

VisionConfig parse(const std::string& text) {
  return visionConfigFromJson(JsonDocument::parse(text, "cfg.json").root());
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(VisionConfig, LoadsTheReplayConfigs) {
  const auto c = loadVisionConfig(morepucks::test::dataPath("arena640-12-lightdrop.json"));
  EXPECT_EQ(c.camera.width_px, 640);
  EXPECT_EQ(c.camera.height_px, 480);
  ASSERT_EQ(c.robots.size(), 12u);
  EXPECT_EQ(c.robots[11].name, "epuck-navy");
  EXPECT_EQ(c.robots[3].triangle, TriangleShade::black);
  EXPECT_DOUBLE_EQ(c.robots[0].color.mean[0], 207.1);
  EXPECT_DOUBLE_EQ(c.image_corners_px[2].x, 624.29);
  EXPECT_DOUBLE_EQ(c.marker.triangle_height_m, 0.036);
  EXPECT_EQ(c.indexOf(RobotId{12}), 11);
  EXPECT_EQ(c.indexOf(RobotId{99}), -1);
  const auto p = loadVisionConfig(morepucks::test::dataPath("arena1280-8-parallax.json"));
  EXPECT_DOUBLE_EQ(p.marker.height_m, 0.05);
  EXPECT_DOUBLE_EQ(p.camera.height_m, 1.7);
}

TEST(VisionConfig, OptionalSectionsHaveDefaults) {
  std::string text = test::makeConfigJson(640, 480, 2);
  text = replaced(text, R"(, "height_m": 1.7, "nadir_m": [1.0, 0.75])", "");
  text = replaced(
      text, R"("marker": {"side_m": 0.06, "triangle_base_m": 0.028, "triangle_height_m": 0.036, "height_m": 0.0},)",
      "");
  const auto c = parse(text);
  EXPECT_DOUBLE_EQ(c.camera.height_m, 1.7);
  EXPECT_DOUBLE_EQ(c.marker.side_m, 0.06);
  EXPECT_DOUBLE_EQ(c.marker.height_m, 0.0);
  EXPECT_EQ(c.tracking.localizer, LocalizerMethod::model_fit);
}

TEST(VisionConfig, UnknownFieldsAreErrorsWithTheirPointer) {
  const std::string base = test::makeConfigJson(640, 480, 2);
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("fps": 30)", R"("fps": 30, "exposure": 3)")), ConfigError,
                              "/camera/exposure");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("name": "epuck-green")", R"("name": "g", "colour": 1)")),
                              ConfigError, "/robots/1/colour");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"({"arena")", R"({"arean": 1, "arena")")), ConfigError, "/arean");
}

TEST(VisionConfig, BadValuesAreRejected) {
  const std::string base = test::makeConfigJson(640, 480, 2);
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("triangle": "white")", R"("triangle": "grey")")), ConfigError,
                              "/robots/0/triangle");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("mean": [200, 38, 36])", R"("mean": [200, 38])")), ConfigError,
                              "/robots/0/color/mean");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("id": 2)", R"("id": 1)")), ConfigError, "duplicate robot id");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("width_px": 640)", R"("width_px": "640")")), ConfigError,
                              "/camera/width_px");
  // Corners out of order (not a convex quadrilateral in the listed order).
  MOREPUCKS_EXPECT_THROW_WITH(
      parse(replaced(base, "[[26.00, 458.00], [616.00, 462.00]", "[[616.00, 462.00], [26.00, 458.00]")), ConfigError,
      "convex");
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(base, R"("triangle_height_m": 0.036)", R"("triangle_height_m": 0.05)")),
                              ConfigError, "does not fit");
}

TEST(VisionConfig, EmptyRobotListIsAnError) {
  std::string text = test::makeConfigJson(640, 480, 1);
  const auto start = text.find("\"robots\": [");
  text = text.substr(0, start) + "\"robots\": []}";
  MOREPUCKS_EXPECT_THROW_WITH(parse(text), ConfigError, "/robots: the robot list is empty");
}

TEST(VisionConfig, MalformedJsonNamesTheFile) {
  morepucks::test::TempDir dir;
  morepucks::test::writeFile(dir.file("bad.json"), "{\"arena\": {");
  MOREPUCKS_EXPECT_THROW_WITH(loadVisionConfig(dir.file("bad.json")), ConfigError, "bad.json");
  MOREPUCKS_EXPECT_THROW_WITH(loadVisionConfig(dir.file("missing.json")), ConfigError, "missing.json");
}

TEST(VisionConfig, FrameSizeMismatchIsReported) {
  const auto c = test::makeConfig(640, 480, 1);
  EXPECT_NO_THROW(checkFrameSize(c, 640, 480));
  MOREPUCKS_EXPECT_THROW_WITH(checkFrameSize(c, 1280, 960), ConfigError,
                              "640x480 px frames but the video delivers 1280x960");
}

TEST(VisionConfig, TrackingSectionIsParsed) {
  const std::string text =
      replaced(test::makeConfigJson(640, 480, 1), R"("robots")",
               R"("tracking": {"color_tolerance": 3, "gain_range": [0.5, 2], "localizer": "corners"}, "robots")");
  const auto c = parse(text);
  EXPECT_DOUBLE_EQ(c.tracking.color_tolerance, 3.0);
  EXPECT_DOUBLE_EQ(c.tracking.gain_min, 0.5);
  EXPECT_DOUBLE_EQ(c.tracking.gain_max, 2.0);
  EXPECT_EQ(c.tracking.localizer, LocalizerMethod::corners);
  MOREPUCKS_EXPECT_THROW_WITH(parse(replaced(text, R"("corners")", R"("harris")")), ConfigError, "/tracking/localizer");
}

}  // namespace
}  // namespace morepucks::vision
