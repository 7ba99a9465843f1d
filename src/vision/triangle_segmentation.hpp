// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the marker footprint and its triangle in one ROI, on bit rows (bit_rows.hpp): everything
// not reachable from the ROI border without crossing the (dilated) marker colour is the footprint;
// the largest enclosed non-colour component is the triangle; its 1-px dilation within the footprint
// is the support, its 1-px erosion the core.
#pragma once

#include "bit_rows.hpp"

namespace morepucks::vision::detail {

/// Bit planes of one ROI (h rows of nw words each) used by findTriangle.
struct Planes {
  Word* mask;     ///< in: the robot's colour
  Word* filled;   ///< out: the marker footprint
  Word* support;  ///< out: the triangle dilated by one pixel, within the footprint
  Word* core;     ///< out: the triangle eroded by one pixel (the triangle itself if that is empty)
  Word* scratch[4];
};

/// Pixels and row ranges of the triangle found by findTriangle.
struct TriangleRows {
  int pixels = 0;                       ///< 0: no enclosed region
  int support_lo = 0, support_hi = -1;  ///< rows of `support` written
  int core_lo = 0, core_hi = -1;        ///< rows of `core` written
};

/// Words per bit row for an ROI `w` pixels wide (1, 2, 4 or 8; w <= 512).
inline int wordsPerRow(int w) {
  return w <= 64 ? 1 : w <= 128 ? 2 : w <= 256 ? 4 : 8;
}

/// The footprint is everything not reachable from the ROI border (4-connected) without crossing the
/// 3x3-dilated colour, eroded by 3x3 with the outside of the ROI neutral; the triangle is its largest
/// 8-connected non-colour component (the first in raster order of its first pixel among equals). The
/// same sets as OpenCV's dilate, floodFill, erode and connectedComponents on the ROI. The planes
/// hold h rows of wordsPerRow(w) words; scratch planes and `best` are overwritten.
TriangleRows findTriangle(const Planes& planes, int w, int h);

}  // namespace morepucks::vision::detail
