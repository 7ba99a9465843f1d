// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/color_calibration.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_filter.hpp"

namespace morepucks::vision {

ColorModel sampleColor(const cv::Mat& bgr, cv::Point2d c, double radius_px, bool reject_outliers) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3, "colour sampling needs an 8-bit BGR image");
  MOREPUCKS_THROW_UNLESS(radius_px >= 0.5, "sampling radius must be at least 0.5 px");
  std::vector<cv::Vec3d> px;
  const int x0 = std::max(0, static_cast<int>(std::floor(c.x - radius_px)));
  const int x1 = std::min(bgr.cols - 1, static_cast<int>(std::ceil(c.x + radius_px)));
  const int y0 = std::max(0, static_cast<int>(std::floor(c.y - radius_px)));
  const int y1 = std::min(bgr.rows - 1, static_cast<int>(std::ceil(c.y + radius_px)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) > radius_px * radius_px) continue;
      const auto& p = bgr.at<cv::Vec3b>(y, x);
      px.emplace_back(p[2], p[1], p[0]);  // RGB
    }
  }
  MOREPUCKS_THROW_UNLESS(!px.empty(), "the sampling disc lies outside the image");
  if (reject_outliers && px.size() >= 5) {
    cv::Vec3d med;
    for (int k = 0; k < 3; ++k) {
      std::vector<double> ch;
      for (const auto& p : px) ch.push_back(p[k]);
      std::nth_element(ch.begin(), ch.begin() + static_cast<long>(ch.size() / 2), ch.end());
      med[k] = ch[ch.size() / 2];
    }
    std::vector<double> dist;
    for (const auto& p : px) dist.push_back(cv::norm(p - med));
    std::vector<double> sorted = dist;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = std::max(12.0, 3.0 * 1.4826 * sorted[sorted.size() / 2]);
    std::vector<cv::Vec3d> kept;
    for (std::size_t i = 0; i < px.size(); ++i) {
      if (dist[i] <= limit) kept.push_back(px[i]);
    }
    px.swap(kept);
  }
  ColorModel m;
  for (int k = 0; k < 3; ++k) {
    double s = 0, s2 = 0;
    for (const auto& p : px) {
      s += p[k];
      s2 += p[k] * p[k];
    }
    const double n = static_cast<double>(px.size());
    m.mean[static_cast<std::size_t>(k)] = s / n;
    m.std[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
  }
  return m;
}

std::vector<ColorConflict> findColorConflicts(const VisionConfig& config, double min_distance) {
  if (min_distance <= 0.0) min_distance = config.tracking.color_tolerance;
  std::vector<ColorConflict> out;
  if (config.robots.empty()) return out;
  const ColorClassifier classifier(config.robots, config.tracking);
  for (std::size_t i = 0; i < config.robots.size(); ++i) {
    for (std::size_t j = i + 1; j < config.robots.size(); ++j) {
      const auto& a = config.robots[i].color.mean;
      const auto& b = config.robots[j].color.mean;
      const double d = std::min(classifier.distance(i, b[0], b[1], b[2]), classifier.distance(j, a[0], a[1], a[2]));
      if (d < min_distance) {
        out.push_back({config.robots[i].id, config.robots[j].id, d,
                       fmt::format("robots {} ({}) and {} ({}) have colours only {:.1f} standard deviations apart "
                                   "(need {:.1f}); they may be confused",
                                   config.robots[i].id.value, config.robots[i].name, config.robots[j].id.value,
                                   config.robots[j].name, d, min_distance)});
      }
    }
  }
  return out;
}

}  // namespace morepucks::vision
