// SPDX-License-Identifier: GPL-3.0-or-later
// What the odometry widget shows of one robot: the image around its marker, which pixels the
// colour filter assigns to it (the match mask) and the triangle of the measured pose.
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include <opencv2/core.hpp>

#include "morepucks/model/types.hpp"
#include "morepucks/vision/calibration.hpp"
#include "morepucks/vision/color_filter.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

struct MarkerPreview {
  cv::Rect window;     ///< the part of the frame shown, in frame pixels (clipped to the frame)
  cv::Mat image;       ///< BGR crop of the frame (a copy)
  cv::Mat mask;        ///< 8-bit, same size: 255 where the pixel matches this robot's colour
  int matched_px = 0;  ///< pixels set in `mask`
  /// The triangle of the measured pose (apex first), in window pixels; unset without a pose.
  std::optional<std::array<Vec2, 3>> triangle_px;
  std::optional<Vec2> barycentre_px;  ///< in window pixels
};

/// Builds the preview of robot `robot_index` (its index in config.robots) around image point
/// `center_px`, `half_px` pixels each way, classifying every pixel (not only the sampled lattice).
/// `pose` is the robot's measured pose in the arena, if any. @throws InvalidArgument on a bad index,
/// an empty or non-BGR frame, or half_px < 4. `lighting`: the tracker's lighting map of the robot
/// (Tracker::lighting), so that the mask shows what the tracker accepts under the current light.
MarkerPreview previewMarker(const cv::Mat& bgr, const ColorClassifier& classifier, const Calibration& calibration,
                            const VisionConfig& config, std::size_t robot_index, Vec2 center_px, int half_px,
                            const std::optional<Pose2D>& pose, const LightingMap& lighting = LightingMap::identity());

}  // namespace morepucks::vision
