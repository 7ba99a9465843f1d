// SPDX-License-Identifier: GPL-3.0-or-later
// Colour-calibration helper for the GUI and CLI: measure a marker colour around a clicked point and
// warn when two robots' colours are too close to tell apart.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Mean and standard deviation (R, G, B) of the pixels within `radius_px` of `center_px` in a BGR
/// image; pixels far from the median colour (e.g. the triangle inside the marker) are excluded when
/// `reject_outliers`. @throws InvalidArgument when the disc holds no pixel of the image.
ColorModel sampleColor(const cv::Mat& bgr, cv::Point2d center_px, double radius_px, bool reject_outliers = true);

struct ColorConflict {
  RobotId a, b;
  double distance = 0;  ///< symmetric normalised distance (standard deviations); small = confusable
  std::string message;
};

/// Pairs of robots whose colour models are closer than `min_distance` (default: the config's
/// color_tolerance, i.e. one robot's mean colour would be accepted as the other's) under the
/// classifier's illumination-tolerant metric (the smaller of the two directed distances).
std::vector<ColorConflict> findColorConflicts(const VisionConfig& config, double min_distance = 0.0);

}  // namespace morepucks::vision
