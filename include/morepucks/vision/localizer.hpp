// SPDX-License-Identifier: GPL-3.0-or-later
// Localisation (thesis §2.3.1): barycentre and heading of a marker's isosceles triangle inside the
// region of interest around a colour blob, at sub-pixel precision.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/model/types.hpp"
#include "morepucks/vision/color_classifier.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Result of localising one marker, in image pixels.
struct MarkerMeasurement {
  bool ok = false;
  std::string reject_reason;    ///< why ok is false ("" when ok)
  Vec2 barycentre_px;           ///< triangle barycentre (pixel centres at integer coordinates)
  Vec2 heading_px{1.0, 0.0};    ///< unit image vector barycentre -> apex
  double triangle_area_px = 0;  ///< measured triangle area (weight sum)
  double expected_area_px = 0;  ///< triangle area expected from the marker geometry
  int color_pixels = 0;         ///< pixels of the robot's colour in the ROI
  Rgb marker_rgb{};             ///< mean colour of the marker's colour pixels away from the triangle (R, G, B)
  double elongation = 0;        ///< ratio of the principal second moments (isosceles: ~h^2/18 : b^2/24)
  cv::Rect roi;                 ///< region that was analysed
};

/// Measures the triangle of one robot's marker near a colour blob. Holds scratch buffers: one
/// Localizer per thread.
class Localizer {
 public:
  /// `pixels_per_m` is the image scale at the marker height. @throws InvalidArgument when the marker
  /// is so large in the image (over ~290 px) that its ROI exceeds the 512 px the bit rows hold.
  Localizer(const VisionConfig& config, const ColorClassifier& classifier, double pixels_per_m);

  /// Localises robot `index`'s triangle in the ROI around `center_px` of a BGR frame, the marker
  /// colour being what the classifier accepts for that robot under `lighting`. A non-empty `bounds`
  /// (e.g. the box of the colour filter's samples of this marker, with a margin) shrinks the ROI to
  /// its intersection with the default square, so less of the frame is analysed.
  /// Never throws for image content: a failed measurement has ok == false and a reason.
  MarkerMeasurement measure(const cv::Mat& bgr, std::size_t index, cv::Point2d center_px, LocalizerMethod method,
                            cv::Rect bounds = cv::Rect(), const LightingMap& lighting = LightingMap::identity()) const;

  /// Half side of the square ROI, pixels.
  int roiHalfPx() const { return roi_half_px_; }

 private:
  struct Work;  // one measurement's intermediate results (localizer.cpp)
  bool segment(const cv::Mat& bgr, std::size_t index, const LightingMap& lighting, Work& work,
               MarkerMeasurement& out) const;
  bool weigh(const cv::Mat& bgr, std::size_t index, Work& work, MarkerMeasurement& out) const;
  bool centre(Work& work, MarkerMeasurement& out) const;
  void orient(const Work& work, LocalizerMethod method, MarkerMeasurement& out) const;

  const VisionConfig& config_;
  const ColorClassifier& classifier_;
  double pixels_per_m_;
  int roi_half_px_;
  double expected_triangle_px_;
  double expected_color_px_;
  // Scratch buffers reused between calls: bit planes of the ROI, and coordinates and weights of the
  // triangle's support.
  mutable std::vector<std::uint64_t> bits_;
  mutable std::vector<float> fx_, fy_, fw_;
};

}  // namespace morepucks::vision
