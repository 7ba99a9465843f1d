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

/// What is known about one robot at one instant.
struct RobotObservation {
  RobotId id;
  Pose2D pose;           ///< last measured pose (meaningful only if ever seen)
  Twist2D velocity;      ///< velocity estimate
  bool visible = false;  ///< measured in the frame this snapshot was built from
  double age_s = 0.0;    ///< time since the pose was last measured
};

/// Every robot's state at one time stamp (capture time of the frame, or simulated time).
struct WorldSnapshot {
  Timestamp stamp{0};
  std::uint64_t sequence = 0;
  std::vector<RobotObservation> robots;

  /// The observation of robot `id`, or nullptr when it is not part of the snapshot.
  const RobotObservation* find(RobotId id) const;
};

/// The group spread (largest distance to the centroid) of the robots visible in `snapshot`;
/// nullopt when none is.
std::optional<double> visibleSpread(const WorldSnapshot& snapshot);

/// One edge of a disk graph: indices into WorldSnapshot::robots, first < second.
using SnapshotEdge = std::pair<std::size_t, std::size_t>;
/// The edges between visible robots at most `range_m` apart, in index order (an infinite range
/// joins every pair).
std::vector<SnapshotEdge> diskGraphEdges(const WorldSnapshot& snapshot, double range_m);

}  // namespace morepucks
