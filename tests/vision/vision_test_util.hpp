// SPDX-License-Identifier: GPL-3.0-or-later
// Helpers shared by the vision tests: configs built in code and ground-truth comparison.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/vision/vision_config.hpp"

#include "vision_config_builder.hpp"

namespace morepucks::vision::test {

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
