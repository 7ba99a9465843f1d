// SPDX-License-Identifier: GPL-3.0-or-later
// Accuracy of a tracked pose CSV against ground truth (detection rate, false identities, RMSEs).
#include "morepucks/vision/track_accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {

double finite(const std::string& field) {
  std::size_t used = 0;
  const double v = std::stod(field, &used);
  if (used != field.size() || !std::isfinite(v)) throw std::invalid_argument(field);
  return v;
}

TrackRows readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("cannot read \"{}\"", path));
  return readTrackCsv(in, path);
}

}  // namespace

TrackRows readTrackCsv(std::istream& in, const std::string& source) {
  TrackRows rows;
  std::string line;
  std::getline(in, line);  // header
  long number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) f.push_back(item);
    if (line.back() == ',') f.emplace_back();
    if (f.size() != 7) throw IoError(fmt::format("{}:{}: expected 7 fields, got {}", source, number, f.size()));
    try {
      TrackRow r;
      r.visible = f[6] == "1";
      r.has_pose = !f[3].empty();
      if (r.has_pose) {
        r.x_m = finite(f[3]);
        r.y_m = finite(f[4]);
        r.theta_rad = finite(f[5]);
      }
      std::size_t used_frame = 0, used_robot = 0;
      const long frame = std::stol(f[0], &used_frame);
      const int robot = std::stoi(f[2], &used_robot);
      if (used_frame != f[0].size() || used_robot != f[2].size()) throw std::invalid_argument(line);
      rows[{frame, robot}] = r;
    } catch (const std::exception&) {
      throw IoError(fmt::format("{}:{}: malformed number", source, number));
    }
  }
  return rows;
}

TrackAccuracy compareTrackCsv(const std::string& truth_csv, const std::string& tracked_csv, double match_radius_m) {
  return compareTrackRows(readFile(truth_csv), readFile(tracked_csv), match_radius_m);
}

TrackAccuracy compareTrackRows(const TrackRows& truth, const TrackRows& tracked, double match_radius_m) {
  TrackAccuracy a;
  double se = 0, sh = 0;
  std::vector<double> heading_errors;
  for (const auto& [key, g] : truth) {
    const auto it = tracked.find(key);
    const bool seen = it != tracked.end() && it->second.visible;
    RobotDetection& robot = a.per_robot[key.second];
    if (g.visible) {
      ++a.truth_visible;
      ++robot.truth_visible;
    }
    if (!seen) continue;
    const double d = g.has_pose ? std::hypot(it->second.x_m - g.x_m, it->second.y_m - g.y_m) : 0.0;
    if (!g.visible && g.has_pose && d <= match_radius_m) continue;  // partly hidden: either answer is right
    if (!g.visible || d > match_radius_m) {
      ++a.false_positives;
      ++robot.false_positives;
      continue;
    }
    ++a.detected;
    ++robot.detected;
    const double dh = std::abs(angleDifference(it->second.theta_rad, g.theta_rad));
    se += d * d;
    sh += dh * dh;
    heading_errors.push_back(dh);
  }
  if (a.detected == 0) return a;
  const auto n = static_cast<double>(a.detected);
  a.position_rmse_m = std::sqrt(se / n);
  a.heading_rmse_rad = std::sqrt(sh / n);
  std::sort(heading_errors.begin(), heading_errors.end());
  const auto p95 = static_cast<std::size_t>(std::ceil(0.95 * n)) - 1;
  a.heading_p95_rad = heading_errors[std::min(p95, heading_errors.size() - 1)];
  a.heading_max_rad = heading_errors.back();
  return a;
}

}  // namespace morepucks::vision
