// SPDX-License-Identifier: GPL-3.0-or-later
// The vision config's strict JSON reader, its writer, and the frame-size check.
#include "morepucks/vision/vision_config.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::vision {

namespace {

Rgb readRgb(const JsonNode& node, double min, double max) {
  const auto values = node.asNumbers(3);
  Rgb out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(values[i] >= min && values[i] <= max)) {
      node.failWith(fmt::format("channel {} = {} is outside [{}, {}]", i, values[i], min, max));
    }
    out[i] = values[i];
  }
  return out;
}

void readCamera(const JsonNode& node, CameraVisionConfig& camera) {
  node.expectObject({"width_px", "height_px", "fps", "height_m", "nadir_m", "camera_matrix", "distortion"});
  camera.width_px = static_cast<int>(node.at("width_px").asInteger(16, 16384));
  camera.height_px = static_cast<int>(node.at("height_px").asInteger(16, 16384));
  camera.fps = node.number("fps", 30.0, 0.1, 1000.0);
  camera.height_m = node.number("height_m", 1.7, 0.05, 100.0);
  if (auto n = node.find("nadir_m")) camera.nadir_m = n->asVec2();
  if (auto k = node.find("camera_matrix")) {
    const auto rows = k->elements(3, 3);
    std::array<double, 9> m{};
    for (std::size_t r = 0; r < 3; ++r) {
      const auto row = rows[r].asNumbers(3);
      for (std::size_t c = 0; c < 3; ++c) m[r * 3 + c] = row[c];
    }
    if (!(m[0] > 0 && m[4] > 0) || m[8] != 1.0) k->failWith("expected [[fx,0,cx],[0,fy,cy],[0,0,1]] with fx, fy > 0");
    camera.camera_matrix = m;
  }
  if (auto d = node.find("distortion")) {
    for (const auto& e : d->elements(4, 14)) camera.distortion.push_back(e.asNumber(-100.0, 100.0));
    if (!camera.camera_matrix) d->failWith("\"distortion\" needs \"camera_matrix\"");
  }
}

void readMarker(const JsonNode& node, MarkerVisionConfig& marker) {
  node.expectObject({"side_m", "triangle_base_m", "triangle_height_m", "height_m"});
  marker.side_m = node.number("side_m", 0.005, 1.0);
  marker.triangle_base_m = node.number("triangle_base_m", 0.002, 1.0);
  marker.triangle_height_m = node.number("triangle_height_m", 0.002, 1.0);
  marker.height_m = node.number("height_m", 0.0, 0.0, 10.0);
  if (marker.triangle_height_m * 2.0 / 3.0 >= 0.5 * marker.side_m || marker.triangle_base_m >= marker.side_m) {
    node.failWith("the triangle does not fit inside the marker square");
  }
}

void readTracking(const JsonNode& node, TrackingVisionConfig& t) {
  node.expectObject({"color_tolerance", "gain_range", "max_speed_m_s", "jump_margin_m", "localizer", "lost_event_s",
                     "adapt_rate", "drift_limit"});
  t.color_tolerance = node.number("color_tolerance", t.color_tolerance, 0.5, 50.0);
  if (auto g = node.find("gain_range")) {
    const auto v = g->asNumbers(2);
    if (!(v[0] > 0.05 && v[0] <= 1.0 && v[1] >= 1.0 && v[1] < 20.0)) {
      g->failWith("expected [min <= 1, max >= 1] with min > 0.05");
    }
    t.gain_min = v[0];
    t.gain_max = v[1];
  }
  t.max_speed_m_s = node.number("max_speed_m_s", t.max_speed_m_s, 0.001, 100.0);
  t.jump_margin_m = node.number("jump_margin_m", t.jump_margin_m, 0.0, 10.0);
  t.lost_event_s = node.number("lost_event_s", t.lost_event_s, 0.0, 3600.0);
  t.adapt_rate = node.number("adapt_rate", t.adapt_rate, 0.0, 1.0);
  t.drift_limit = node.number("drift_limit", t.drift_limit, 0.01, 10.0);
  if (auto l = node.find("localizer")) {
    const std::string m = l->asChoice({"model_fit", "moments", "corners"});
    t.localizer = m == "corners"   ? LocalizerMethod::corners
                  : m == "moments" ? LocalizerMethod::moments
                                   : LocalizerMethod::model_fit;
  }
}

}  // namespace

int VisionConfig::indexOf(RobotId id) const {
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (robots[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

VisionConfig visionConfigFromJson(const JsonNode& root) {
  root.expectObject({"arena", "camera", "marker", "robots", "tracking"});
  VisionConfig cfg;
  cfg.source = root.source();

  const JsonNode arena = root.at("arena");
  cfg.arena = arenaFromJson(arena);
  const auto corners = arena.at("image_corners_px").elements(4, 4);
  for (std::size_t i = 0; i < 4; ++i) cfg.image_corners_px[i] = corners[i].asVec2();
  {
    // The corners must form a convex quadrilateral in the listed order (either orientation).
    double sign = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2 a = cfg.image_corners_px[i], b = cfg.image_corners_px[(i + 1) % 4],
                 c = cfg.image_corners_px[(i + 2) % 4];
      const double z = cross(b - a, c - b);
      if (std::abs(z) < 1e-6 || (sign != 0.0 && (z > 0) != (sign > 0))) {
        arena.at("image_corners_px")
            .failWith("the four corners must form a convex quadrilateral listed for (0,0), (W,0), (W,H), (0,H)");
      }
      sign = z;
    }
  }

  readCamera(root.at("camera"), cfg.camera);
  if (auto m = root.find("marker")) readMarker(*m, cfg.marker);
  if (auto t = root.find("tracking")) readTracking(*t, cfg.tracking);
  if (cfg.marker.height_m >= cfg.camera.height_m) {
    root.at("marker").at("height_m").failWith("marker height must be below the camera height");
  }

  const JsonNode robots = root.at("robots");
  const auto list = robots.elements();
  if (list.empty()) robots.failWith("the robot list is empty: nothing to track");
  if (list.size() > 254) robots.failWith("at most 254 robots are supported");
  std::set<int> ids;
  for (const auto& r : list) {
    r.expectObject({"id", "name", "triangle", "color"});
    RobotVisionConfig robot;
    robot.id = RobotId{static_cast<int>(r.at("id").asInteger(0, 1000000))};
    if (!ids.insert(robot.id.value).second) r.at("id").failWith(fmt::format("duplicate robot id {}", robot.id.value));
    robot.name = r.string("name", fmt::format("robot-{}", robot.id.value));
    robot.triangle =
        r.at("triangle").asChoice({"white", "black"}) == "white" ? TriangleShade::white : TriangleShade::black;
    const JsonNode color = r.at("color");
    color.expectObject({"mean", "std"});
    robot.color.mean = readRgb(color.at("mean"), 0.0, 255.0);
    robot.color.std = readRgb(color.at("std"), 0.0, 128.0);
    cfg.robots.push_back(robot);
  }
  return cfg;
}

namespace {

nlohmann::json vec2Json(Vec2 v) {
  return {v.x, v.y};
}

nlohmann::json cameraToJson(const CameraVisionConfig& c) {
  nlohmann::json j = {{"width_px", c.width_px},
                      {"height_px", c.height_px},
                      {"fps", c.fps},
                      {"height_m", c.height_m},
                      {"nadir_m", vec2Json(c.nadir_m)}};
  if (c.camera_matrix) {
    const auto& m = *c.camera_matrix;
    j["camera_matrix"] = {{m[0], m[1], m[2]}, {m[3], m[4], m[5]}, {m[6], m[7], m[8]}};
  }
  if (!c.distortion.empty()) {
    j["distortion"] = c.distortion;
  }
  return j;
}

const char* localizerName(LocalizerMethod m) {
  switch (m) {
    case LocalizerMethod::corners: return "corners";
    case LocalizerMethod::moments: return "moments";
    case LocalizerMethod::model_fit: break;
  }
  return "model_fit";
}

nlohmann::json trackingToJson(const TrackingVisionConfig& t) {
  return {{"color_tolerance", t.color_tolerance},
          {"gain_range", {t.gain_min, t.gain_max}},
          {"max_speed_m_s", t.max_speed_m_s},
          {"jump_margin_m", t.jump_margin_m},
          {"localizer", localizerName(t.localizer)},
          {"lost_event_s", t.lost_event_s},
          {"adapt_rate", t.adapt_rate},
          {"drift_limit", t.drift_limit}};
}

}  // namespace

nlohmann::json visionConfigToJson(const VisionConfig& config) {
  nlohmann::json arena = arenaToJson(config.arena);
  arena["image_corners_px"] = nlohmann::json::array();
  for (const Vec2& c : config.image_corners_px) {
    arena["image_corners_px"].push_back(vec2Json(c));
  }
  const MarkerVisionConfig& m = config.marker;
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : config.robots) {
    robots.push_back({{"id", r.id.value},
                      {"name", r.name},
                      {"triangle", r.triangle == TriangleShade::white ? "white" : "black"},
                      {"color", {{"mean", r.color.mean}, {"std", r.color.std}}}});
  }
  return {{"arena", arena},
          {"camera", cameraToJson(config.camera)},
          {"marker",
           {{"side_m", m.side_m},
            {"triangle_base_m", m.triangle_base_m},
            {"triangle_height_m", m.triangle_height_m},
            {"height_m", m.height_m}}},
          {"tracking", trackingToJson(config.tracking)},
          {"robots", robots}};
}

VisionConfig loadVisionConfig(const std::string& path) {
  const auto doc = JsonDocument::loadFile(path);
  return visionConfigFromJson(doc.root());
}

void checkFrameSize(const VisionConfig& config, int width_px, int height_px) {
  if (width_px != config.camera.width_px || height_px != config.camera.height_px) {
    throw ConfigError(config.source, "/camera",
                      fmt::format("the config describes {}x{} px frames but the video delivers {}x{} px",
                                  config.camera.width_px, config.camera.height_px, width_px, height_px));
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 c = config.image_corners_px[i];
    if (c.x < -0.5 * width_px || c.x > 1.5 * width_px || c.y < -0.5 * height_px || c.y > 1.5 * height_px) {
      throw ConfigError(
          config.source, fmt::format("/arena/image_corners_px/{}", i),
          fmt::format("corner ({}, {}) px is far outside the {}x{} px frame", c.x, c.y, width_px, height_px));
    }
  }
}

}  // namespace morepucks::vision
