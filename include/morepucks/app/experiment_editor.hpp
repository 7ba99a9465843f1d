// SPDX-License-Identifier: GPL-3.0-or-later
// Editing an experiment: the checked changes a front end makes to the typed app::Experiment (robots
// added and removed, controllers and parameters, widgets, marker colours, arena corners, camera and
// recording settings), and where a robot added to a simulated arena is placed. Qt-free; the GUI
// keeps its experiment in one editor and writes the run's experiment.json from it at Start.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "morepucks/app/experiment.hpp"

namespace morepucks::app {

/// Where to put one more robot: the point of a 0.1 m grid over the arena (from 0.2 m off the walls
/// at x = 0 and y = 0 to 0.15 m short of the opposite walls) farthest from every point of `taken_m`,
/// the first such point in x-then-y order on ties; with nothing taken, the grid's first point;
/// (0.3, 0.3) on an arena too small for the grid.
Vec2 freeSpot(const Arena& arena, const std::vector<Vec2>& taken_m);

class ExperimentEditor {
 public:
  explicit ExperimentEditor(Experiment experiment);

  const Experiment& experiment() const { return experiment_; }
  /// nullptr when there is no such robot.
  const ExperimentRobot* robot(RobotId id) const;

  /// The robot one would add next: the first marker colour of the vision config that no robot
  /// wears, with the first robot's controller, parameters, look-ahead and widgets; on the simulated
  /// source emulated, at freeSpot(taken_m) heading along +x; otherwise with no link ("none").
  /// nullopt when every colour is in use.
  std::optional<ExperimentRobot> nextRobot(const std::vector<Vec2>& taken_m) const;
  /// Adds a robot, checked as a robot entry of an experiment file is (colour, port, pose, controller
  /// and parameters). @throws ConfigError naming what is wrong, InvalidArgument for a used id.
  void addRobot(const ExperimentRobot& robot);
  /// false when there is no such robot.
  bool removeRobot(RobotId id);
  /// Removes every robot whose id is not in `ids` (the robots a running runtime still has).
  void keepOnly(const std::vector<RobotId>& ids);
  /// false when there is no such robot. @throws ParameterError when the controller is not
  /// registered or refuses the parameters in this experiment (its group, arena and geometry).
  bool setController(RobotId id, const std::string& name, const control::ParamSet& params);
  /// The GUI widgets a robot shows. false when there is no such robot. @throws InvalidArgument for a
  /// widget listed twice.
  bool setWidgets(RobotId id, const std::vector<WidgetKind>& widgets);
  /// A robot's wheel geometry (what calibrate-odometry measured). false when there is no such robot.
  /// @throws InvalidArgument outside the ranges an experiment file takes (diameter 0.02-0.08 m,
  /// axle 0.03-0.1 m).
  bool setWheels(RobotId id, double wheel_diameter_m, double axle_length_m);
  /// A robot's marker colour model. false when the vision config has no entry for it.
  bool setColour(RobotId id, const vision::ColorModel& colour);
  /// The image points of arena (0,0), (W,0), (W,H), (0,H). @throws ConfigError unless they form a
  /// convex quadrilateral in that order.
  void setImageCorners(const std::array<Vec2, 4>& corners_px);
  /// Camera settings for the next start. false (nothing changed) when the source is not a camera.
  bool setCameraSettings(const vision::CameraSettings& settings);
  void setRecordVideo(bool video, bool overlay);

 private:
  ExperimentRobot* find(RobotId id);
  Experiment experiment_;
};

}  // namespace morepucks::app
