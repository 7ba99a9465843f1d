// SPDX-License-Identifier: GPL-3.0-or-later
// Image pixels <-> arena metres: optional lens undistortion of points, the homography of the four
// arena corners, and the parallax correction for markers above the floor.
#pragma once

#include <array>

#include <opencv2/core.hpp>

#include "morepucks/model/types.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Maps detected image points to the arena frame. Immutable after construction: thread-safe.
///
/// Pixel conventions: the points passed to toArena() and returned by toImage() use OpenCV's
/// convention (centre of pixel (0,0) at (0,0)); `image_corners_px` in the config use continuous
/// image coordinates (pixel (0,0) covers [0,1) x [0,1)), so a corner at (x, y) is the OpenCV point
/// (x - 0.5, y - 0.5).
///
/// Model: a floor point P (arena metres) images at pixel distort(H * P). A marker at height h above
/// the floor, seen from a camera at height Hc above the nadir N, images where the floor point
/// N + (P - N) * Hc / (Hc - h) would; toArena() undoes that scaling about N.
class Calibration {
 public:
  /// @throws InvalidArgument when the corners are degenerate.
  explicit Calibration(const VisionConfig& config);

  /// Pixel (OpenCV convention: centre of pixel (0,0) at (0,0)) -> arena metres at marker height.
  Vec2 toArena(Vec2 pixel) const;
  /// Arena metres of a point at `height_m` above the floor -> pixel.
  Vec2 toImage(Vec2 arena_m, double height_m) const;
  /// Arena heading of the image direction `dir_px` taken at `pixel`.
  double headingToArena(Vec2 pixel, Vec2 dir_px) const;
  /// Approximate pixels per metre at the floor (geometric mean over the arena).
  double pixelsPerMetre() const { return pixels_per_m_; }
  /// Largest residual of the corner fit (pixels) after the distortion model; ~0 with 4 corners.
  double cornerResidualPx() const { return residual_px_; }

  /// Floor point of the camera view of a point at height h: N + (P - N) * Hc / (Hc - h).
  Vec2 floorProjection(Vec2 arena_m, double height_m) const;

 private:
  Vec2 undistort(Vec2 pixel) const;
  Vec2 distort(Vec2 pixel) const;

  cv::Matx33d image_to_floor_;
  cv::Matx33d floor_to_image_;
  bool has_lens_ = false;
  cv::Matx33d camera_matrix_;
  std::vector<double> distortion_;
  double camera_height_m_ = 1.7;
  Vec2 nadir_m_{};
  double marker_height_m_ = 0.0;
  double pixels_per_m_ = 1.0;
  double residual_px_ = 0.0;
};

}  // namespace morepucks::vision
