// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/marker_preview.hpp"

#include <cmath>

#include "morepucks/model/error.hpp"

namespace morepucks::vision {

MarkerPreview previewMarker(const cv::Mat& bgr, const ColorClassifier& classifier, const Calibration& calibration,
                            const VisionConfig& config, std::size_t robot_index, Vec2 center_px, int half_px,
                            const std::optional<Pose2D>& pose, const LightingMap& lighting) {
  MOREPUCKS_THROW_UNLESS(robot_index < config.robots.size() && robot_index < classifier.robotCount(),
                         "previewMarker: robot index out of range");
  MOREPUCKS_THROW_UNLESS(!bgr.empty() && bgr.type() == CV_8UC3, "previewMarker needs a non-empty 8-bit BGR frame");
  MOREPUCKS_THROW_UNLESS(half_px >= 4, "previewMarker: half_px must be at least 4");
  MOREPUCKS_THROW_UNLESS(std::isfinite(center_px.x) && std::isfinite(center_px.y),
                         "previewMarker: the centre must be finite");
  const int cx = static_cast<int>(std::lround(center_px.x));
  const int cy = static_cast<int>(std::lround(center_px.y));
  MarkerPreview out;
  out.window =
      cv::Rect(cx - half_px, cy - half_px, 2 * half_px + 1, 2 * half_px + 1) & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (out.window.empty()) {
    return out;
  }
  out.image = bgr(out.window).clone();
  out.mask = cv::Mat::zeros(out.image.size(), CV_8UC1);
  for (int y = 0; y < out.image.rows; ++y) {
    const std::uint8_t* p = out.image.ptr<std::uint8_t>(y);
    std::uint8_t* m = out.mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < out.image.cols; ++x) {
      if (classifier.accepts(p + 3 * x, lighting, robot_index)) {
        m[x] = 255;
        ++out.matched_px;
      }
    }
  }
  if (pose && std::isfinite(pose->x_m) && std::isfinite(pose->y_m) && std::isfinite(pose->theta_rad)) {
    const double h = config.marker.triangle_height_m;
    const double b = config.marker.triangle_base_m;
    const Vec2 c = pose->position();
    const Vec2 dir{std::cos(pose->theta_rad), std::sin(pose->theta_rad)};
    const Vec2 left{-dir.y, dir.x};
    // Barycentre to apex is 2/3 of the height; the base lies 1/3 of it behind the barycentre.
    const std::array<Vec2, 3> arena{c + dir * (2.0 * h / 3.0), c - dir * (h / 3.0) + left * (b / 2.0),
                                    c - dir * (h / 3.0) - left * (b / 2.0)};
    const Vec2 origin{static_cast<double>(out.window.x), static_cast<double>(out.window.y)};
    std::array<Vec2, 3> px{};
    for (std::size_t k = 0; k < 3; ++k) {
      px[k] = calibration.toImage(arena[k], config.marker.height_m) - origin;
    }
    out.triangle_px = px;
    out.barycentre_px = calibration.toImage(c, config.marker.height_m) - origin;
  }
  return out;
}

}  // namespace morepucks::vision
