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
  centres.reserve(truth.size());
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

const std::vector<RobotObservation>* TruthComparison::truthAt(Timestamp stamp) {
  while (!frames_.empty() && frames_.front().first < stamp) {
    frames_.pop_front();
  }
  if (frames_.empty() || frames_.front().first != stamp) {
    return nullptr;
  }
  return &frames_.front().second;
}

void TruthComparison::compareEstimates(const WorldSnapshot& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::vector<RobotObservation>* truth = truthAt(s.stamp);
  if (truth == nullptr) {
    return;
  }
  for (const auto& t : *truth) {
    const RobotObservation* o = s.find(t.id);
    if (o == nullptr || o->source == PoseSource::camera) {
      continue;
    }
    const double mm = distance(o->pose.position(), t.pose.position()) * 1000.0;
    const double deg = std::abs(radToDeg(angleDifference(o->pose.theta_rad, t.pose.theta_rad)));
    (o->source == PoseSource::fused ? fused_position_mm_ : predicted_position_mm_).add(mm);
    (o->source == PoseSource::fused ? fused_heading_deg_ : predicted_heading_deg_).add(deg);
  }
}

std::optional<std::pair<SampleSummary, SampleSummary>> TruthComparison::fusedSummaries() const {
  const SampleSummary p = fused_position_mm_.summarize();
  return p.count == 0 ? std::nullopt : std::make_optional(std::make_pair(p, fused_heading_deg_.summarize()));
}

std::optional<std::pair<SampleSummary, SampleSummary>> TruthComparison::predictedSummaries() const {
  const SampleSummary p = predicted_position_mm_.summarize();
  return p.count == 0 ? std::nullopt : std::make_optional(std::make_pair(p, predicted_heading_deg_.summarize()));
}

void TruthComparison::compare(const WorldSnapshot& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::vector<RobotObservation>* truth = truthAt(s.stamp);
  if (truth == nullptr) {
    return;
  }
  last_error_m_.clear();
  for (const auto& t : *truth) {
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
