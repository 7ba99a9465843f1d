// SPDX-License-Identifier: GPL-3.0-or-later
// Helpers shared by the vision tests: configs built in code and ground-truth comparison.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision::test {

/// A config for a W x H px camera over the 2.0 x 1.5 m arena (slightly perspective corners) with the
/// first `robots` of a fixed palette of 12 well-separated colours.
VisionConfig makeConfig(int width_px, int height_px, int robots, double marker_height_m = 0.0);
/// The same as JSON text (for loader and CLI tests).
std::string makeConfigJson(int width_px, int height_px, int robots);

/// One row of a pose CSV (frame,t,robot,x_m,y_m,theta_rad,visible).
struct PoseRow {
  long frame = 0;
  double t = 0;
  int robot = 0;
  double x_m = 0, y_m = 0, theta_rad = 0;
  bool visible = false;
};
/// Reads a pose CSV keyed by (frame, robot). Fails the test on a malformed file.
std::map<std::pair<long, int>, PoseRow> readPoseCsv(const std::string& path);

/// Accuracy of tracked rows against ground truth.
struct Accuracy {
  long visible = 0;          ///< ground-truth visible robot-frames
  long detected = 0;         ///< ... reported visible within 2 cm of the truth
  long false_positives = 0;  ///< reported visible while hidden, or more than 2 cm off (wrong identity)
  double position_rmse_m = 0;
  double heading_rmse_rad = 0;
  double detection_rate() const { return visible > 0 ? static_cast<double>(detected) / visible : 0.0; }
};
Accuracy compare(const std::map<std::pair<long, int>, PoseRow>& truth,
                 const std::map<std::pair<long, int>, PoseRow>& tracked);

}  // namespace morepucks::vision::test
