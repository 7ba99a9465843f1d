// SPDX-License-Identifier: GPL-3.0-or-later
// Wheel calibration from a run: each robot's effective wheel diameter and axle length, by least
// squares of what its step counters said (odometry.csv) against what the camera saw (the camera
// rows of poses.csv) over short windows of the run. `morepucks-cli calibrate-odometry` and the GUI
// use it; experiment robots take the results as wheel_diameter_m and axle_length_m.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

/// One robot's calibration.
struct WheelCalibration {
  std::size_t windows = 0;                 ///< windows the fit used (after outliers: slips, misdetections)
  double distance_m = 0.0;                 ///< how far the robot went in them
  double rotation_rad = 0.0;               ///< how much it turned in them (absolute)
  std::optional<double> wheel_diameter_m;  ///< nullopt: it did not move enough (0.3 m)
  double wheel_diameter_std_m = 0.0;
  std::optional<double> axle_length_m;  ///< nullopt: it did not turn enough (2 rad)
  double axle_length_std_m = 0.0;
};

struct CalibrationOptions {
  EpuckGeometry nominal;  ///< steps per turn, and the diameter shown for comparison
  double window_s = 0.5;  ///< camera against counters over windows this long
  double min_distance_m = 0.3;
  double min_rotation_rad = 2.0;
};

/// The calibration of every robot with counters in `odometry` and camera poses in `camera`.
std::map<RobotId, WheelCalibration> calibrateOdometry(const std::vector<WorldSnapshot>& camera,
                                                      const std::map<RobotId, std::vector<OdometrySample>>& odometry,
                                                      const CalibrationOptions& options = {});
/// The same from a run folder (poses.csv, odometry.csv). @throws IoError, ConfigError
std::map<RobotId, WheelCalibration> calibrateRun(const std::string& run_dir, const CalibrationOptions& options = {});
/// odometry-calibration.json: {"nominal": {...}, "robots": {"<id>": {...}}}.
nlohmann::json calibrationToJson(const std::map<RobotId, WheelCalibration>& result, const CalibrationOptions& options);

}  // namespace morepucks::app
