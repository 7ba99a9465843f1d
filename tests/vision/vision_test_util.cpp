// SPDX-License-Identifier: GPL-3.0-or-later
#include "vision_test_util.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::vision::test {

namespace {
#if defined(__SANITIZE_THREAD__)
// OpenCV's TBB worker pool is not instrumented, so ThreadSanitizer reports its internal hand-offs
// as races. Under TSan, OpenCV runs single-threaded; our own threads (runners) stay as they are.
const bool kOpenCvSingleThreaded = [] {
  cv::setNumThreads(0);
  return true;
}();
#endif

}  // namespace

std::map<std::pair<long, int>, PoseRow> readPoseCsv(const std::string& path) {
  std::map<std::pair<long, int>, PoseRow> rows;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,t,robot,x_m,y_m,theta_rad,visible");
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) f.push_back(item);
    if (f.size() == 6 && !line.empty() && line.back() == ',') f.emplace_back();
    if (f.size() != 7) {
      ADD_FAILURE() << "malformed row: " << line;
      continue;
    }
    PoseRow r;
    r.frame = std::stol(f[0]);
    r.t = std::stod(f[1]);
    r.robot = std::stoi(f[2]);
    r.visible = f[6] == "1";
    if (r.visible) {
      r.x_m = std::stod(f[3]);
      r.y_m = std::stod(f[4]);
      r.theta_rad = std::stod(f[5]);
    }
    rows[{r.frame, r.robot}] = r;
  }
  return rows;
}

Accuracy compare(const std::map<std::pair<long, int>, PoseRow>& truth,
                 const std::map<std::pair<long, int>, PoseRow>& tracked) {
  Accuracy a;
  double se = 0, sh = 0;
  for (const auto& [key, g] : truth) {
    const auto it = tracked.find(key);
    const bool seen = it != tracked.end() && it->second.visible;
    if (g.visible) ++a.visible;
    if (!seen) continue;
    if (!g.visible) {
      ++a.false_positives;
      continue;
    }
    const double d = std::hypot(it->second.x_m - g.x_m, it->second.y_m - g.y_m);
    if (d > 0.02) {
      ++a.false_positives;
      continue;
    }
    ++a.detected;
    const double dh = angleDifference(it->second.theta_rad, g.theta_rad);
    se += d * d;
    sh += dh * dh;
  }
  if (a.detected > 0) {
    a.position_rmse_m = std::sqrt(se / a.detected);
    a.heading_rmse_rad = std::sqrt(sh / a.detected);
  }
  return a;
}

}  // namespace morepucks::vision::test
