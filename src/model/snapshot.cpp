// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/snapshot.hpp"

#include "morepucks/model/geometry.hpp"

namespace morepucks {

const char* toString(PoseSource source) {
  switch (source) {
    case PoseSource::camera: return "camera";
    case PoseSource::fused: return "fused";
    case PoseSource::predicted: return "predicted";
  }
  return "?";
}

const RobotObservation* WorldSnapshot::find(RobotId id) const {
  for (const auto& r : robots) {
    if (r.id == id) {
      return &r;
    }
  }
  return nullptr;
}

std::optional<double> visibleSpread(const WorldSnapshot& snapshot) {
  std::vector<Vec2> points;
  for (const auto& o : snapshot.robots) {
    if (o.hasPose()) {
      points.push_back(o.pose.position());
    }
  }
  if (points.empty()) {
    return std::nullopt;
  }
  return spread(points);
}

std::vector<SnapshotEdge> diskGraphEdges(const WorldSnapshot& snapshot, double range_m) {
  std::vector<SnapshotEdge> edges;
  const auto& r = snapshot.robots;
  for (std::size_t i = 0; i < r.size(); ++i) {
    for (std::size_t j = i + 1; j < r.size(); ++j) {
      if (r[i].hasPose() && r[j].hasPose() && distance(r[i].pose.position(), r[j].pose.position()) <= range_m) {
        edges.emplace_back(i, j);
      }
    }
  }
  return edges;
}

}  // namespace morepucks
