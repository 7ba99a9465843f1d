// SPDX-License-Identifier: GPL-3.0-or-later
// Ground-truth comparison on the simulated arena: the simulator's true poses of recent frames, and
// the tracking error (position, heading) of every processed snapshot against the truth of its frame.
// Thread-safe.
#pragma once

#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "morepucks/app/latency.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

class TruthComparison {
 public:
  /// The true poses of the frame stamped `stamp` (the last 30 frames are kept).
  void addTruth(Timestamp stamp, const std::vector<RobotObservation>& truth);
  /// Compares the visible robots of `s` with the truth of the same frame, when it is still kept.
  void compare(const WorldSnapshot& s);
  /// Compares the estimator's poses of `s` (source fused or predicted) with the truth of the same frame.
  void compareEstimates(const WorldSnapshot& s);
  /// The estimator's position (mm) and heading (deg) errors: seen (fused) and unseen (predicted);
  /// nullopt without any.
  std::optional<std::pair<SampleSummary, SampleSummary>> fusedSummaries() const;
  std::optional<std::pair<SampleSummary, SampleSummary>> predictedSummaries() const;
  /// Tracked vs true position of each robot of the last compared frame (m).
  std::map<RobotId, double> lastErrors() const;
  /// Position error (mm) and heading error (deg) over the run.
  std::pair<SampleSummary, SampleSummary> summaries() const;
  /// The smallest distance between two robots' true centres over every frame's truth (infinity
  /// before two robots were in one frame).
  double minimumDistance_m() const;

 private:
  mutable std::mutex mutex_;
  std::deque<std::pair<Timestamp, std::vector<RobotObservation>>> frames_;
  std::map<RobotId, double> last_error_m_;
  double min_distance_m_ = std::numeric_limits<double>::infinity();
  LatencyStats position_error_mm_;
  LatencyStats heading_error_deg_;
  LatencyStats fused_position_mm_;
  LatencyStats fused_heading_deg_;
  LatencyStats predicted_position_mm_;
  LatencyStats predicted_heading_deg_;
  /// The truth of the frame stamped `stamp` (nullptr when no longer kept). Under mutex_.
  const std::vector<RobotObservation>* truthAt(Timestamp stamp);
};

}  // namespace morepucks::app
