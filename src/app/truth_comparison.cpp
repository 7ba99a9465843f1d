// SPDX-License-Identifier: GPL-3.0-or-later
// Tracking error against the simulator's ground truth of the same frame.
#include "truth_comparison.hpp"

#include <algorithm>
#include <cmath>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::app {

void TruthComparison::addTruth(Timestamp stamp, const std::vector<RobotObservation>& truth) {
  std::vector<Vec2> centres;
  for (const auto& t : truth) {
    centres.push_back(t.pose.position());
  }
  const double closest = minimumPairwiseDistance(centres);  // a frame's few robots: every pair
  std::lock_guard<std::mutex> lock(mutex_);
  min_distance_m_ = std::min(min_distance_m_, closest);
  frames_.emplace_back(stamp, truth);
  while (frames_.size() > 30) {
    frames_.pop_front();
  }
}

void TruthComparison::compare(const WorldSnapshot& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!frames_.empty() && frames_.front().first < s.stamp) {
    frames_.pop_front();
  }
  if (frames_.empty() || frames_.front().first != s.stamp) {
    return;
  }
  last_error_m_.clear();
  for (const auto& t : frames_.front().second) {
    const RobotObservation* o = s.find(t.id);
    if (o != nullptr && o->visible) {
      const double error_m = distance(o->pose.position(), t.pose.position());
      last_error_m_[t.id] = error_m;
      position_error_mm_.add(error_m * 1000.0);
      heading_error_deg_.add(std::abs(radToDeg(angleDifference(o->pose.theta_rad, t.pose.theta_rad))));
    }
  }
}

std::map<RobotId, double> TruthComparison::lastErrors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_m_;
}

double TruthComparison::minimumDistance_m() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return min_distance_m_;
}

std::pair<SampleSummary, SampleSummary> TruthComparison::summaries() const {
  return {position_error_mm_.summarize(), heading_error_deg_.summarize()};
}

}  // namespace morepucks::app
