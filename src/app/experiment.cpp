// SPDX-License-Identifier: GPL-3.0-or-later
// Reading experiment files: the strict parser of docs/experiments.md into the typed app::Experiment.
#include "morepucks/app/experiment.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "morepucks/control/controller_block.hpp"
#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::app {

namespace fs = std::filesystem;

namespace {

std::string resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute() || base_dir.empty()) {
    return path;
  }
  return (fs::path(base_dir) / path).lexically_normal().string();
}

/// Resets every robot's controller once in the whole group, so that what only reset() checks (a
/// parameter naming geometry the experiment does not declare, a shape for another group size) fails
/// when the file is read, naming the robot's controller entry.
void checkControllers(const Experiment& e, const std::vector<JsonNode>& nodes) {
  const std::vector<RobotId> group = robotIds(e);
  for (std::size_t i = 0; i < e.robots.size(); ++i) {
    const ExperimentRobot& robot = e.robots[i];
    control::ResetContext ctx{robot.id, group, robot.initial_pose.value_or(Pose2D{1.0, 0.75, 0.0}), &e.vision.arena, 0};
    ctx.geometry = &e.geometry;
    const JsonNode block = nodes[i].at("controller");  // read by robotFromJson already: only its place here
    control::checkControllerBlock({robot.controller, robot.params, block, block.find("params")}, ctx);
  }
}

}  // namespace

const char* toString(WidgetKind kind) {
  switch (kind) {
    case WidgetKind::communication: return "communication";
    case WidgetKind::odometry: return "odometry";
    case WidgetKind::control: return "control";
  }
  return "?";
}

std::optional<WidgetKind> widgetKindFromString(const std::string& name) {
  for (const WidgetKind kind : kWidgetKinds) {
    if (name == toString(kind)) {
      return kind;
    }
  }
  return std::nullopt;
}

std::vector<std::string> widgetKindNames() {
  std::vector<std::string> names;
  names.reserve(kWidgetKinds.size());
  for (const WidgetKind kind : kWidgetKinds) {
    names.emplace_back(toString(kind));
  }
  return names;
}

const char* toString(PoseSourceMode mode) {
  return mode == PoseSourceMode::camera ? "camera" : "fused";
}

std::vector<RobotId> robotIds(const Experiment& e) {
  std::vector<RobotId> ids;
  for (const auto& r : e.robots) {
    ids.push_back(r.id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

ExperimentRobot robotFromJson(const JsonNode& r, const Experiment& e) {
  r.expectObject({"id", "name", "port", "firmware", "radio", "adapter", "controller", "initial_pose", "lookahead_m",
                  "widgets", "wheel_diameter_m", "axle_length_m"});
  ExperimentRobot robot;
  const JsonNode id = r.at("id");
  robot.id = RobotId{static_cast<int>(id.asInteger(0, 1000000))};
  const int index = e.vision.indexOf(robot.id);
  if (index < 0) {
    id.failWith(
        fmt::format("robot {} has no marker colour in the vision configuration ({})", robot.id.value, e.vision.source));
  }
  robot.name = r.string("name", e.vision.robots[static_cast<std::size_t>(index)].name);
  robot.port = r.string("port", e.source == SourceKind::simulated ? "emulated" : "");
  if (robot.port.empty()) {
    r.failWith("a serial port is required (\"port\": \"/dev/rfcomm0\", say)");
  }
  if (robot.port == "none" && e.source == SourceKind::simulated) {
    r.at("port").failWith(
        "simulated robots are \"emulated\"; \"none\" (no robot link) is for camera and video sources");
  }
  if (robot.port == "emulated" && e.source != SourceKind::simulated) {
    r.at("port").failWith("\"emulated\" robots need the simulated source");
  }
  if (auto f = r.find("firmware")) {
    if (robot.port != "emulated") {
      f->failWith("\"firmware\" chooses what an \"emulated\" robot runs; a real robot's link reads it from the robot");
    }
    robot.firmware = f->asChoice({"extended", "gctronic", "epuck2"});
  }
  if (auto a = r.find("adapter")) {
    if (robot.port == "none" || robot.port.rfind("tcp://", 0) == 0) {
      a->failWith("\"adapter\" is the Bluetooth adapter of a serial robot; this robot's port is " + robot.port);
    }
    robot.adapter = a->asString();
    if (robot.adapter.empty()) a->failWith("an adapter name (\"hci0\", say)");
  }
  if (auto radio = r.find("radio")) {
    if (robot.port != "emulated") {
      radio->failWith("\"radio\" chooses how an \"emulated\" robot is reached; a real robot's port says it");
    }
    robot.radio = radio->asChoice({"bluetooth", "wifi"});
    if (robot.radio == "wifi") {
      if (r.find("firmware") && robot.firmware != "epuck2") {
        radio->failWith("the e-puck 1 has no Wi-Fi: \"radio\": \"wifi\" needs \"firmware\": \"epuck2\"");
      }
      robot.firmware = "epuck2";
    }
  }
  if (auto w = r.find("widgets")) {
    robot.widgets.clear();
    for (const JsonNode& item : w->elements(0, kWidgetKinds.size())) {
      const std::optional<WidgetKind> found = item.isString() ? widgetKindFromString(item.asString()) : std::nullopt;
      if (!found) {
        item.fail(fmt::format("one of \"{}\"", fmt::join(widgetKindNames(), "\", \"")));
      }
      const WidgetKind kind = *found;
      if (std::find(robot.widgets.begin(), robot.widgets.end(), kind) != robot.widgets.end()) {
        item.failWith(fmt::format("widget \"{}\" is listed twice", toString(kind)));
      }
      robot.widgets.push_back(kind);
    }
  }
  const control::ControllerBlock block = control::readControllerBlock(r.at("controller"));
  robot.controller = block.name;
  robot.params = block.params;
  if (auto pose = r.find("initial_pose")) {
    const auto v = pose->asNumbers(3);
    robot.initial_pose = Pose2D{v[0], v[1], wrapToPi(v[2])};
    if (!e.vision.arena.inside(robot.initial_pose->position(), 0.04)) {
      pose->failWith("initial pose lies outside the arena (or closer than 4 cm to a wall)");
    }
  }
  robot.model.lookahead_m = r.number("lookahead_m", 0.03, 0.001, 0.5);
  // The robot's own wheels (morepucks-cli calibrate-odometry measures them): odometry and commands.
  robot.model.epuck.wheel_diameter_m = r.number("wheel_diameter_m", robot.model.epuck.wheel_diameter_m, 0.02, 0.08);
  robot.model.epuck.axle_m = r.number("axle_length_m", robot.model.epuck.axle_m, 0.03, 0.1);
  return robot;
}

namespace {

void readSource(const JsonNode& src, const std::string& base_dir, Experiment& e) {
  src.expectObject({"type", "device", "width_px", "height_px", "fps", "fourcc", "auto_exposure", "exposure", "gain",
                    "auto_white_balance", "white_balance_k", "path", "pacing"});
  const std::string type = src.at("type").asChoice({"simulated", "camera", "video"});
  if (type == "simulated") {
    e.source = SourceKind::simulated;
  } else if (type == "camera") {
    e.source = SourceKind::camera;
    e.camera.device = src.string("device", "0");
    e.camera.width_px = static_cast<int>(src.integer("width_px", 640, 16, 8192));
    e.camera.height_px = static_cast<int>(src.integer("height_px", 480, 16, 8192));
    e.camera.fps = src.number("fps", 30.0, 1.0, 1000.0);
    e.camera.fourcc = src.string("fourcc", "MJPG");
    if (src.has("auto_exposure")) e.camera.auto_exposure = src.at("auto_exposure").asBool();
    if (src.has("exposure")) e.camera.exposure = src.number("exposure");
    if (src.has("gain")) e.camera.gain = src.number("gain");
    if (src.has("auto_white_balance")) e.camera.auto_white_balance = src.at("auto_white_balance").asBool();
    if (src.has("white_balance_k")) e.camera.white_balance_k = src.number("white_balance_k", 1000.0, 20000.0);
  } else {
    e.source = SourceKind::video;
    e.video_path = resolve(base_dir, src.string("path"));
    const std::string pacing = src.find("pacing") ? src.at("pacing").asChoice({"realtime", "fast"}) : "realtime";
    e.video_pacing = pacing == "fast" ? vision::Pacing::as_fast_as_possible : vision::Pacing::real_time;
  }
}

void readVision(const JsonNode& v, const std::string& base_dir, Experiment& e) {
  if (!v.isString()) {
    e.vision = vision::visionConfigFromJson(v);
    return;
  }
  const std::string path = resolve(base_dir, v.asString());
  try {
    e.vision = vision::loadVisionConfig(path);
  } catch (const ConfigError& err) {
    v.failWith(fmt::format("vision configuration: {}", err.what()));
  }
}

Occlusion occlusionFromJson(const JsonNode& o) {
  o.expectObject({"t_s", "duration_s", "region_m"});
  Occlusion out;
  out.t_s = o.number("t_s", 0.0, 0.0, 1.0e6);
  out.duration_s = o.number("duration_s", 0.0, 0.0, 1.0e6);
  const JsonNode region = o.at("region_m");
  const auto v = region.asNumbers(4);
  if (!(v[2] > 0.0 && v[3] > 0.0)) {
    region.failWith("[cx, cy, rx, ry] with positive radii (metres)");
  }
  out.center_m = {v[0], v[1]};
  out.radii_m = {v[2], v[3]};
  return out;
}

/// control, channel, safety, duration, record and simulation.
void readRunOptions(const JsonNode& root, Experiment& e) {
  if (auto c = root.find("control")) {
    c->expectObject({"rate_hz"});
    e.control_rate_hz = c->number("rate_hz", 20.0, 0.1, 1000.0);
  }
  if (auto c = root.find("channel")) {
    e.channel = sim::channelConfigFromJson(*c);
  }
  if (auto s = root.find("safety")) {
    s->expectObject({"max_pose_age_s", "arena_margin_m", "stop_on_degraded_link", "max_position_std_m"});
    e.safety.max_pose_age_s = s->number("max_pose_age_s", e.safety.max_pose_age_s, 0.001, 10.0);
    e.safety.max_position_std_m = s->number("max_position_std_m", e.safety.max_position_std_m, 0.001, 1.0);
    e.safety.arena_margin_m = s->number("arena_margin_m", e.safety.arena_margin_m, 0.0, 1.0);
    e.safety.stop_on_degraded_link = s->boolean("stop_on_degraded_link", true);
  }
  e.duration_s = root.number("duration_s", 60.0, 0.0, 86400.0);
  if (auto r = root.find("record")) {
    r->expectObject({"video", "video_overlay"});
    e.record.video = r->boolean("video", false);
    e.record.video_overlay = r->boolean("video_overlay", false);
  }
  if (auto s = root.find("simulation")) {
    s->expectObject({"seed", "latency_ms", "jitter_ms", "noise_sigma", "wheel_diameter_error", "wheel_error",
                     "collisions", "occlusions", "camera_stalls", "reply_loss_probability"});
    e.simulation.seed = static_cast<std::uint64_t>(s->integer("seed", 1, 0, INT64_MAX));
    e.simulation.latency_ms = s->number("latency_ms", 5.0, 0.0, 1000.0);
    e.simulation.jitter_ms = s->number("jitter_ms", 1.0, 0.0, 1000.0);
    e.simulation.noise_sigma = s->number("noise_sigma", 0.0, 0.0, 50.0);
    e.simulation.wheel_diameter_error = s->number("wheel_diameter_error", 0.02, 0.0, 0.2);
    e.simulation.wheel_error = s->number("wheel_error", 0.005, 0.0, 0.2);
    e.simulation.collisions = s->boolean("collisions", true);
    if (auto list = s->find("occlusions")) {
      for (const JsonNode& o : list->elements()) {
        e.simulation.occlusions.push_back(occlusionFromJson(o));
      }
    }
    if (auto list = s->find("camera_stalls")) {
      for (const JsonNode& o : list->elements()) {
        o.expectObject({"t_s", "duration_s"});
        e.simulation.camera_stalls.push_back(
            {o.number("t_s", 0.0, 0.0, 1.0e6), o.number("duration_s", 0.0, 0.0, 3600.0)});
      }
    }
    e.simulation.reply_loss_probability = s->number("reply_loss_probability", 0.0, 0.0, 1.0);
  }
}

void readRobots(const JsonNode& root, Experiment& e) {
  std::set<int> ids;
  for (const auto& r : root.at("robots").elements(1)) {
    ExperimentRobot robot = robotFromJson(r, e);
    if (!ids.insert(robot.id.value).second) {
      r.at("id").failWith(fmt::format("robot id {} is used twice", robot.id.value));
    }
    if (!robot.adapter.empty()) {
      const auto on_it = std::count_if(e.robots.begin(), e.robots.end(),
                                       [&](const ExperimentRobot& o) { return o.adapter == robot.adapter; });
      if (on_it >= kMaxRobotsPerAdapter) {
        r.at("adapter").failWith(fmt::format(
            "adapter {} already serves {} robots: a Bluetooth adapter has at most {} active connections; bind this "
            "robot through another adapter",
            robot.adapter, on_it, kMaxRobotsPerAdapter));
      }
    }
    e.robots.push_back(std::move(robot));
  }
  checkControllers(e, root.at("robots").elements());
  if (e.source == SourceKind::simulated) {
    for (std::size_t i = 0; i < e.robots.size(); ++i) {
      if (!e.robots[i].initial_pose) {
        root.at("robots").elements()[i].failWith("simulated robots need an \"initial_pose\" [x_m, y_m, theta_rad]");
      }
    }
  }
}

}  // namespace

Experiment parseExperiment(const std::string& text, const std::string& source, const std::string& base_dir) {
  const JsonDocument doc = JsonDocument::parse(text, source);
  const JsonNode root = doc.root();
  root.expectObject({"name", "description", "source", "vision", "control", "channel", "safety", "duration_s", "record",
                     "simulation", "robots", "geometry", "plugins", "success", "safety_filter", "pose_source"});
  Experiment e;
  e.source_file = source;
  e.name = root.pathComponent("name", "experiment");
  e.description = root.string("description", "");
  // Before any controller name is looked up; kept absolute so the written experiment reads back anywhere.
  e.plugins = control::loadPluginsField(root, base_dir);
  if (auto g = root.find("geometry")) {
    e.geometry = geometrySetFromJson(*g);
  }
  readSource(root.at("source"), base_dir, e);
  readVision(root.at("vision"), base_dir, e);
  readRunOptions(root, e);
  if (auto ps = root.find("pose_source")) {
    e.pose_source = ps->asChoice({"camera", "fused"}) == "camera" ? PoseSourceMode::camera : PoseSourceMode::fused;
  }
  if (auto su = root.find("success")) {
    e.success = sim::successCriterionFromJson(*su);
  }
  readRobots(root, e);
  if (auto f = root.find("safety_filter")) {
    e.safety_filter = sim::readSafetyFilter(*f, {}, experimentFilterDefaults());  // e-pucks only: no model to refuse
  }
  for (std::size_t i = 0; e.safety_filter.enabled && i < e.robots.size(); ++i) {
    if (e.robots[i].model.lookahead_m != e.robots.front().model.lookahead_m) {
      root.at("robots").elements()[i].failWith(fmt::format(
          "the safety filter needs one lookahead_m for every robot (each places its neighbours' controlled points "
          "with its own): robot {} has {} m, robot {} has {} m; or turn \"safety_filter\" off",
          e.robots.front().id.value, e.robots.front().model.lookahead_m, e.robots[i].id.value,
          e.robots[i].model.lookahead_m));
    }
  }
  return e;
}

Experiment loadExperiment(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path, "", "cannot open experiment file for reading");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parseExperiment(text.str(), path, fs::path(path).parent_path().string());
}

}  // namespace morepucks::app
