// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the weighted triangle pixels of one marker (coordinates and soft weights in float arrays)
// and their sums: weight, centroid, disc restriction and central moments of orders 2 and 3, in
// single precision, four pixels at a time (OpenCV universal intrinsics).
#pragma once

#include <cstddef>

namespace morepucks::vision::detail {

/// Triangle pixels as separate coordinate and weight arrays (padded to a multiple of 4 with pixels far
/// away and of weight 0, which add nothing to any sum, moment or cost).
struct PixelArrays {
  float* x;
  float* y;
  float* w;
  std::size_t n;  ///< multiple of 4
};

/// Coordinate of the padding pixels of PixelArrays: far from any marker.
inline constexpr float kFarAway = 1e4f;

/// Sums of w, w x and w y of the pixels within `radius` of (cx, cy) (all pixels when radius < 0),
/// and whether a pixel of non-zero weight lay outside.
struct WeightSums {
  double s0, sx, sy;
  bool dropped;
};
WeightSums weightSums(const PixelArrays& pix, double cx, double cy, double radius);

/// Drops (weight 0, moved far away) the pixels farther than `radius` from (cx, cy).
void dropOutside(const PixelArrays& pix, double cx, double cy, double radius);

/// Weighted central moments of order 2 and 3 about (cx, cy).
struct CentralMoments {
  double mu20, mu02, mu11, mu30, mu21, mu12, mu03;
};
CentralMoments centralMoments(const PixelArrays& pix, double cx, double cy);

/// Turns the luma values in w[0, n) into the soft triangle weight (luma - marker_luma) * inv_contrast,
/// clamped to [-0.25, 1.25], and pads the arrays from `used` to n (multiple of 4) with far pixels.
void toWeights(const PixelArrays& pix, std::size_t used, float marker_luma, float inv_contrast);

}  // namespace morepucks::vision::detail
