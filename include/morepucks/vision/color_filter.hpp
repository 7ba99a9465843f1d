// SPDX-License-Identifier: GPL-3.0-or-later
// Identification (thesis §2.3.1): which robot's marker colour, if any, a pixel shows.
//
// The thesis filter scans even rows and columns once and tests the colour last matched first. That
// trick alone is not flat in the number of robots N, because background pixels still test every
// colour. Here every colour decision is precomputed into a lookup table indexed by the 6-bit
// quantised B, G, R of a pixel (256 KiB), rebuilt only when the colour models change; a scan then
// costs one table look-up per sampled pixel whatever N is, and background rejection is free.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Label of "no robot" in the lookup table and in label images.
inline constexpr std::uint8_t kNoRobot = 0;

/// Illumination-tolerant colour classifier. The colour model of a robot is its mean RGB m and
/// standard deviation s; a pixel c matches when, after the best illumination gain g in
/// [gain_min, gain_max] (c ~ g*m, clipped at 255), the residual is within `color_tolerance`
/// standard deviations (s floored at 3 levels and widened by 2 levels for quantisation). The robot
/// with the smallest distance wins. Immutable after construction: thread-safe.
class ColorClassifier {
 public:
  /// @throws InvalidArgument when there are no robots or more than 254.
  ColorClassifier(const std::vector<RobotVisionConfig>& robots, const TrackingVisionConfig& tuning);

  /// Exact (unquantised) classification of one RGB colour: robot index + 1, or kNoRobot.
  std::uint8_t classifyRgb(double r, double g, double b) const;
  /// Normalised distance of colour (r,g,b) to robot `index`'s model (see class comment).
  double distance(std::size_t index, double r, double g, double b) const;

  /// Index of a B, G, R triple (0-255 each) in table().
  static unsigned tableIndex(unsigned b, unsigned g, unsigned r) {
    return ((b >> 2) << 12) | ((g >> 2) << 6) | (r >> 2);
  }
  /// Bytes of kNoRobot after the table's 2^18 entries, so that it can be read as 32-bit words at any
  /// index (the localizer's AVX2 gathers).
  static constexpr std::size_t kTablePadding = 3;
  /// The lookup table: robot index + 1, or kNoRobot, for each tableIndex (then kTablePadding bytes).
  const std::uint8_t* table() const { return lut_.data(); }
  /// Table look-up for one BGR pixel: robot index + 1, or kNoRobot.
  std::uint8_t label(const std::uint8_t* bgr) const { return lut_[tableIndex(bgr[0], bgr[1], bgr[2])]; }
  std::size_t robotCount() const { return models_.size(); }

 private:
  std::vector<ColorModel> models_;
  TrackingVisionConfig tuning_;
  std::vector<std::uint8_t> lut_;
};

/// Matched sample positions (pixel coordinates) of each robot's colour from one scan.
/// Reused between frames to avoid allocation. Not thread-safe.
class ColorScan {
 public:
  explicit ColorScan(std::size_t robots) : samples_(robots) {}

  /// Single pass over `rect` of a BGR frame sampling every `step`-th row and column of the absolute
  /// pixel lattice (step 2 = the thesis's even rows and columns). Clears previous samples.
  void scanAll(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, int step = 2);
  /// Same pass but keeps only the samples of robot `index` (its previous samples are replaced).
  void scanOne(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, std::size_t index, int step = 2);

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
