// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the heading of a marker's triangle from its weighted pixels: the principal axis of the
// moments with the third-moment sign, the model fit (an ideal triangle of the configured size fitted
// to the weights), and the thesis's corner detector.
#pragma once

#include <cstddef>

#include "morepucks/model/types.hpp"

#include "triangle_moments.hpp"

namespace morepucks::vision::detail {

/// Unit image vector barycentre -> apex from the moments: the principal axis (the minor one for a
/// triangle lower than wide: `height_over_base` < sqrt(3/4)), its sign from the third moment (the
/// thin apex is the long tail of the distribution).
Vec2 momentsHeading(const CentralMoments& moments, double height_over_base);

/// The heading of `axis` refined by fitting an ideal triangle of height h and base b (pixels) with
/// its barycentre at (cx, cy) to the weights: the sign of the axis and then the angle (one parabolic
/// interpolation on a 3 deg bracket, walked when the minimum lies outside it).
Vec2 refineHeading(const PixelArrays& pix, double cx, double cy, Vec2 axis, double h, double b);

/// The thesis's corner detector on the weight image of the w x h ROI: three Shi-Tomasi corners,
/// refined to sub-pixel; barycentre = their mean, heading = towards the vertex opposite the shortest
/// side. `reason` says why it failed (nullptr when it did not).
struct CornerFit {
  Vec2 barycentre_px;
  Vec2 heading_px{1.0, 0.0};
  const char* reason = nullptr;
};
CornerFit fitCorners(const PixelArrays& pix, std::size_t used, int w, int h, double base_px, double height_px);

}  // namespace morepucks::vision::detail
