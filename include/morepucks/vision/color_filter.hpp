// SPDX-License-Identifier: GPL-3.0-or-later
// Identification scan (thesis §2.3.1): the sampled pixels of each robot's colour in a frame or a
// window (one table look-up per sample, see color_classifier.hpp), and the colour blobs they form.
//
// The thesis filter scans even rows and columns once and tests the colour last matched first. That
// trick alone is not flat in the number of robots N, because background pixels still test every
// colour; with the classifier's lookup table a scan costs one look-up per sampled pixel whatever N is.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/vision/color_classifier.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Matched sample positions (pixel coordinates) of each robot's colour from one scan.
/// Reused between frames to avoid allocation. Not thread-safe.
class ColorScan {
 public:
  explicit ColorScan(std::size_t robots) : samples_(robots) {}

  /// Single pass over `rect` of a BGR frame sampling every `step`-th row and column of the absolute
  /// pixel lattice (step 2 = the thesis's even rows and columns); each sample goes to the most likely
  /// robot under `lighting`. Clears previous samples.
  void scanAll(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, int step = 2,
               const LightingMap& lighting = LightingMap::identity());
  /// Same pass for robot `index` only, keeping every sample it accepts (most likely or runner-up; its
  /// previous samples are replaced).
  void scanOne(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, std::size_t index, int step = 2,
               const LightingMap& lighting = LightingMap::identity());

  const std::vector<cv::Point>& samples(std::size_t index) const { return samples_[index]; }

 private:
  std::vector<std::vector<cv::Point>> samples_;
  // scanAll's staging area: matched samples and their labels in scan order.
  std::vector<cv::Point> staged_xy_;
  std::vector<std::uint8_t> staged_label_;
};

/// A compact group of samples of one colour: a candidate marker.
struct ColorBlob {
  cv::Point2d center_px;
  int count = 0;
  cv::Rect box_px;  ///< bounding box of its samples when findBlobs had it for free (a compact cluster), else empty
};

/// Radius of the mean-shift disc of a blob, as a fraction of the marker side: the marker's half
/// diagonal (0.71) plus the sampling step and blur, so that the disc around a marker's centre holds
/// all its samples.
inline constexpr double kBlobRadiusPerSide = 0.8;

/// Mean-shift of the samples from `start_px` with a disc of `radius_px`; returns the converged blob
/// (count = samples inside the final disc).
ColorBlob meanShiftBlob(const std::vector<cv::Point>& samples, cv::Point2d start_px, double radius_px);

/// Up to `max_blobs` separated candidate blobs in a full-frame sample set, densest first, each with
/// at least `min_count` samples. `cell_px` is the expected marker size (the mean-shift disc has a radius
/// of kBlobRadiusPerSide times that).
std::vector<ColorBlob> findBlobs(const std::vector<cv::Point>& samples, cv::Size frame, double cell_px, int min_count,
                                 int max_blobs = 4);
/// The same into `out` (cleared first; its storage is reused between calls).
void findBlobs(const std::vector<cv::Point>& samples, cv::Size frame, double cell_px, int min_count, int max_blobs,
               std::vector<ColorBlob>& out);

}  // namespace morepucks::vision
