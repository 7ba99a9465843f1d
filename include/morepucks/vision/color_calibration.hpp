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

/// A pair of robots the classifier cannot reliably tell apart (a != b), or a robot whose colour is
/// mostly taken for the neutral background (a == b).
struct ColorConflict {
  RobotId a, b;
  double confusion = 0;  ///< the larger share of one robot's pixels given to the other (or to the background)
  std::string message;   ///< what is wrong and what to do
};

/// Simulates each robot's marker pixels (its Gaussian, over illumination gains of 0.8-1.25) and
/// classifies them as the tracker does: reports the pairs where more than `max_confusion` of one
/// robot's pixels go to the other (the tracker tolerates a few stray pixels), and the robots more
/// than half of whose pixels go to the background. Deterministic (fixed seeds).
std::vector<ColorConflict> findColorConflicts(const VisionConfig& config, double max_confusion = 0.1);

}  // namespace morepucks::vision
