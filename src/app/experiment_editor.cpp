// SPDX-License-Identifier: GPL-3.0-or-later
// ExperimentEditor: each change to the typed experiment checked as the experiment file's reader
// checks it, and freeSpot(), where one more simulated robot goes.
#include "morepucks/app/experiment_editor.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::app {

Vec2 freeSpot(const Arena& arena, const std::vector<Vec2>& taken_m) {
  Vec2 best{0.3, 0.3};
  double best_d = -1.0;
  for (double x = 0.2; x < arena.width_m - 0.15; x += 0.1) {
    for (double y = 0.2; y < arena.height_m - 0.15; y += 0.1) {
      double d = 1e9;
      for (const Vec2& t : taken_m) {
        d = std::min(d, distance(t, {x, y}));
      }
      if (d > best_d) {
        best_d = d;
        best = {x, y};
      }
    }
  }
  return best;
}

ExperimentEditor::ExperimentEditor(Experiment experiment) : experiment_(std::move(experiment)) {}

namespace {

template <class Robots>
auto* findIn(Robots& robots, RobotId id) {
  const auto it = std::find_if(robots.begin(), robots.end(), [id](const ExperimentRobot& r) { return r.id == id; });
  return it == robots.end() ? nullptr : &*it;
}

}  // namespace

ExperimentRobot* ExperimentEditor::find(RobotId id) {
  return findIn(experiment_.robots, id);
}

const ExperimentRobot* ExperimentEditor::robot(RobotId id) const {
  return findIn(experiment_.robots, id);
}

std::optional<ExperimentRobot> ExperimentEditor::nextRobot(const std::vector<Vec2>& taken_m) const {
  for (const auto& colour : experiment_.vision.robots) {
    if (robot(colour.id) != nullptr) {
      continue;
    }
    ExperimentRobot next = experiment_.robots.empty() ? ExperimentRobot{} : experiment_.robots.front();
    next.id = colour.id;
    next.name = colour.name;
    if (experiment_.source == SourceKind::simulated) {
      next.port = "emulated";
      const Vec2 spot = freeSpot(experiment_.vision.arena, taken_m);
      next.initial_pose = Pose2D{spot.x, spot.y, 0.0};
    } else {
      next.port = "none";
    }
    return next;
  }
  return std::nullopt;
}

void ExperimentEditor::addRobot(const ExperimentRobot& robot) {
  if (find(robot.id) != nullptr) {
    throw InvalidArgument(fmt::format("robot id {} is used already", robot.id.value));
  }
  // The file's checks, on the robot's own entry: colour, port for this source, pose, controller.
  const JsonDocument doc = JsonDocument::parse(robotToJson(robot).dump(), fmt::format("robot {}", robot.id.value));
  ExperimentRobot checked = robotFromJson(doc.root(), experiment_);
  checked.model = robot.model;
  experiment_.robots.push_back(std::move(checked));
}

bool ExperimentEditor::removeRobot(RobotId id) {
  auto& robots = experiment_.robots;
  const auto it = std::find_if(robots.begin(), robots.end(), [id](const ExperimentRobot& r) { return r.id == id; });
  if (it == robots.end()) {
    return false;
  }
  robots.erase(it);
  return true;
}

void ExperimentEditor::keepOnly(const std::vector<RobotId>& ids) {
  auto& robots = experiment_.robots;
  robots.erase(
      std::remove_if(robots.begin(), robots.end(),
                     [&](const ExperimentRobot& r) { return std::find(ids.begin(), ids.end(), r.id) == ids.end(); }),
      robots.end());
}

bool ExperimentEditor::setController(RobotId id, const std::string& name, const control::ParamSet& params) {
  ExperimentRobot* r = find(id);
  if (r == nullptr) {
    return false;
  }
  control::ResetContext ctx{id, robotIds(experiment_), r->initial_pose.value_or(Pose2D{1.0, 0.75, 0.0}),
                            &experiment_.vision.arena, 0};
  ctx.geometry = &experiment_.geometry;
  control::ControllerRegistry::instance().check(name, params, ctx);
  r->controller = name;
  r->params = params;
  return true;
}

bool ExperimentEditor::setWheels(RobotId id, double wheel_diameter_m, double axle_length_m) {
  if (!(wheel_diameter_m >= 0.02 && wheel_diameter_m <= 0.08 && axle_length_m >= 0.03 && axle_length_m <= 0.1)) {
    throw InvalidArgument(fmt::format("wheel diameter {} m or axle {} m outside 0.02-0.08 m and 0.03-0.1 m",
                                      wheel_diameter_m, axle_length_m));
  }
  ExperimentRobot* r = find(id);
  if (r == nullptr) {
    return false;
  }
  r->model.epuck.wheel_diameter_m = wheel_diameter_m;
  r->model.epuck.axle_m = axle_length_m;
  return true;
}

bool ExperimentEditor::setWidgets(RobotId id, const std::vector<WidgetKind>& widgets) {
  for (auto it = widgets.begin(); it != widgets.end(); ++it) {
    if (std::find(widgets.begin(), it, *it) != it) {
      throw InvalidArgument(fmt::format("widget \"{}\" is listed twice", toString(*it)));
    }
  }
  ExperimentRobot* r = find(id);
  if (r == nullptr) {
    return false;
  }
  r->widgets = widgets;
  return true;
}

bool ExperimentEditor::setColour(RobotId id, const vision::ColorModel& colour) {
  const int index = experiment_.vision.indexOf(id);
  if (index < 0) {
    return false;
  }
  experiment_.vision.robots[static_cast<std::size_t>(index)].color = colour;
  return true;
}

void ExperimentEditor::setImageCorners(const std::array<Vec2, 4>& corners_px) {
  vision::VisionConfig next = experiment_.vision;
  next.image_corners_px = corners_px;
  // The reader's checks (a convex quadrilateral in order), on the config as it would be written.
  const JsonDocument doc = JsonDocument::parse(vision::visionConfigToJson(next).dump(), "arena corners");
  (void)vision::visionConfigFromJson(doc.root());
  experiment_.vision.image_corners_px = corners_px;
}

bool ExperimentEditor::setCameraSettings(const vision::CameraSettings& settings) {
  if (experiment_.source != SourceKind::camera) {
    return false;
  }
  experiment_.camera = settings;
  return true;
}

void ExperimentEditor::setRecordVideo(bool video, bool overlay) {
  experiment_.record.video = video;
  experiment_.record.video_overlay = overlay;
}

}  // namespace morepucks::app
