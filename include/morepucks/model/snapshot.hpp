// SPDX-License-Identifier: GPL-3.0-or-later
// What is known of every robot at one instant (WorldSnapshot), and what the views show of it: the
// spread of the robots seen and the disk graph between them.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks {

/// Where a pose comes from: the camera alone, the estimator corrected by the camera in this frame,
/// or the estimator predicting from the wheel step counters while the camera does not see the robot.
enum class PoseSource { camera, fused, predicted };
/// "camera", "fused", "predicted" (the `source` column of poses.csv).
const char* toString(PoseSource source);

/// What is known about one robot at one instant.
struct RobotObservation {
  RobotId id;
  Pose2D pose;           ///< last measured pose (meaningful only if ever seen)
  Twist2D velocity;      ///< velocity estimate
  bool visible = false;  ///< measured by the camera in the frame this snapshot was built from
  double age_s = 0.0;    ///< time since the newest measurement behind the pose (camera or counters)
  PoseSource source = PoseSource::camera;
  /// The estimator's position standard deviation (m): the square root of the largest eigenvalue of
  /// its position covariance. 0 for camera poses (the estimator did not make them).
  double pos_std_m = 0.0;

  /// A pose of this instant exists: the camera saw the robot, or the estimator predicts it.
  bool hasPose() const { return visible || source == PoseSource::predicted; }
};

/// Every robot's state at one time stamp (capture time of the frame, or simulated time).
struct WorldSnapshot {
  Timestamp stamp{0};
  std::uint64_t sequence = 0;
  std::vector<RobotObservation> robots;

  /// The observation of robot `id`, or nullptr when it is not part of the snapshot.
  const RobotObservation* find(RobotId id) const;
};

/// The group spread (largest distance to the centroid) of the robots with a pose in `snapshot`
/// (seen, or predicted by the estimator); nullopt when none has one.
std::optional<double> visibleSpread(const WorldSnapshot& snapshot);

/// One edge of a disk graph: indices into WorldSnapshot::robots, first < second.
using SnapshotEdge = std::pair<std::size_t, std::size_t>;
/// The edges between robots with a pose (RobotObservation::hasPose) at most `range_m` apart, in index order (an
/// infinite range joins every pair).
std::vector<SnapshotEdge> diskGraphEdges(const WorldSnapshot& snapshot, double range_m);

}  // namespace morepucks
