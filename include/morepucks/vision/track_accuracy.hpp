// SPDX-License-Identifier: GPL-3.0-or-later
// Accuracy of a tracked pose CSV against a ground-truth CSV (both frame,t,robot,x_m,y_m,theta_rad,
// visible): what `morepucks-cli track --truth` reports.
#pragma once

#include <cstdint>
#include <istream>
#include <map>
#include <string>
#include <utility>

namespace morepucks::vision {

/// Detection counts of one robot.
struct RobotDetection {
  std::uint64_t truth_visible = 0;
  std::uint64_t detected = 0;
  std::uint64_t false_positives = 0;
};

/// Detection and pose errors of tracked robot-frames against the truth.
struct TrackAccuracy {
  std::uint64_t truth_visible = 0;    ///< robot-frames visible in the truth
  std::uint64_t detected = 0;         ///< of those, reported visible within `match_radius_m`
  std::uint64_t false_positives = 0;  ///< reported while hidden, or farther than `match_radius_m` (wrong identity)
  double position_rmse_m = 0;         ///< over the detected robot-frames
  double heading_rmse_rad = 0;
  double heading_p95_rad = 0;  ///< 95th percentile of |heading error|
  double heading_max_rad = 0;
  std::map<int, RobotDetection> per_robot;  ///< by robot id
  double detectionRate() const {
    return truth_visible > 0 ? static_cast<double>(detected) / static_cast<double>(truth_visible) : 0.0;
  }
};

/// One robot-frame of a pose CSV.
struct TrackRow {
  double x_m = 0, y_m = 0, theta_rad = 0;
  bool visible = false;
  bool has_pose = false;
};
/// A pose CSV's rows by (frame, robot id).
using TrackRows = std::map<std::pair<long, int>, TrackRow>;

/// Reads a pose CSV (its header line, then frame,t,robot,x_m,y_m,theta_rad,visible rows; empty pose
/// fields: no pose). @throws IoError naming `source` and the line of a row that is not 7 fields or
/// whose frame, robot or pose is not a whole, finite number
TrackRows readTrackCsv(std::istream& in, const std::string& source);

/// Compares tracked rows with the truth's (see compareTrackCsv).
TrackAccuracy compareTrackRows(const TrackRows& truth, const TrackRows& tracked, double match_radius_m = 0.02);

/// Compares the tracked CSV with the truth CSV, robot-frame by robot-frame (a tracked row missing
/// for a truth row counts as not detected). A truth row with visible = 0 but a pose is a partly hidden
/// marker: reporting it within `match_radius_m` or not are both right. @throws IoError when a file cannot be read or a
/// row is malformed.
TrackAccuracy compareTrackCsv(const std::string& truth_csv, const std::string& tracked_csv,
                              double match_radius_m = 0.02);

}  // namespace morepucks::vision
