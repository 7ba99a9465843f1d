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

struct Palette {
  const char* name;
  double r, g, b;
  const char* triangle;
};
const Palette kPalette[12] = {
    {"red", 200, 38, 36, "white"},     {"green", 40, 160, 56, "white"},    {"blue", 40, 68, 194, "white"},
    {"yellow", 230, 205, 37, "black"}, {"magenta", 204, 48, 176, "white"}, {"cyan", 47, 186, 198, "black"},
    {"orange", 228, 126, 27, "black"}, {"purple", 104, 38, 134, "white"},  {"lime", 158, 223, 57, "black"},
    {"brown", 117, 71, 38, "white"},   {"pink", 227, 134, 165, "black"},   {"navy", 20, 30, 98, "white"}};
}  // namespace

std::string makeConfigJson(int width_px, int height_px, int robots) {
  const double sx = width_px / 640.0, sy = height_px / 480.0;
  std::string out = fmt::format(
      R"({{"arena": {{"width_m": 2.0, "height_m": 1.5, "image_corners_px": [[{:.2f}, {:.2f}], [{:.2f}, {:.2f}], [{:.2f}, {:.2f}], [{:.2f}, {:.2f}]]}},
  "camera": {{"width_px": {}, "height_px": {}, "fps": 30, "height_m": 1.7, "nadir_m": [1.0, 0.75]}},
  "marker": {{"side_m": 0.06, "triangle_base_m": 0.028, "triangle_height_m": 0.036, "height_m": 0.0}},
  "robots": [)",
      26.0 * sx, 458.0 * sy, 616.0 * sx, 462.0 * sy, 620.0 * sx, 20.0 * sy, 22.0 * sx, 16.0 * sy, width_px, height_px);
  for (int i = 0; i < robots; ++i) {
    const auto& p = kPalette[i % 12];
    out += fmt::format(
        R"({}{{"id": {}, "name": "epuck-{}", "triangle": "{}", "color": {{"mean": [{}, {}, {}], "std": [4, 4, 4]}}}})",
        i == 0 ? "" : ", ", i + 1, p.name, p.triangle, p.r, p.g, p.b);
  }
  out += "]}\n";
  return out;
}

VisionConfig makeConfig(int width_px, int height_px, int robots, double marker_height_m) {
  auto doc = JsonDocument::parse(makeConfigJson(width_px, height_px, robots), "<test config>");
  VisionConfig c = visionConfigFromJson(doc.root());
  c.marker.height_m = marker_height_m;
  return c;
}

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
