// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the pixel passes of the localizer over one ROI of a BGR frame: the robot's colour mask as
// bit rows (with the colour sum of its pixels), the gather of the triangle's support into float
// arrays, and the colour sum of the triangle's core.
#pragma once

#include <cstddef>
#include <cstdint>

#include "morepucks/vision/color_classifier.hpp"

#include "bit_rows.hpp"

namespace morepucks::vision::detail {

/// Sets bit x of row y of `bits` (h rows of nw words, zeroed here) for every pixel of the w x h ROI
/// (row y at roi0 + y stride) that `classifier` accepts as robot `index` under `map`, and returns
/// their number and their B, G, R sums.
int classifyRoi(const ColorClassifier& classifier, const LightingMap& map, std::size_t index, const std::uint8_t* roi0,
                std::size_t stride, int w, int h, Word* bits, int nw, std::int64_t sum[3]);

/// One row y of the triangle's support, pixel by pixel: appends each support pixel's coordinates and
/// luma (0.114 B + 0.587 G + 0.299 R in single precision) to ax, ay, aw at `na`, and adds the B, G, R
/// of those in the colour mask to `sum` (branch-free: colour and triangle pixels alternate
/// unpredictably) and their number to `colour_pixels`.
inline void gatherSupportRow(const std::uint8_t* src, const Word* support, const Word* colour, int nw, float y,
                             float* ax, float* ay, float* aw, std::size_t& na, int& colour_pixels,
                             std::int64_t sum[3]) {
  for (int k = 0; k < nw; ++k) {
    const Word mk = colour[k];
    for (Word b = support[k]; b != 0; b &= b - 1) {
      const int bx = __builtin_ctzll(b), x = 64 * k + bx;
      const std::uint8_t* px = src + 3 * x;
      ax[na] = static_cast<float>(x);
      ay[na] = y;
      aw[na] = 0.114f * px[0] + 0.587f * px[1] + 0.299f * px[2];
      ++na;
      const int c = -static_cast<int>((mk >> bx) & 1);  // all ones for a marker-colour pixel
      sum[0] += px[0] & c;
      sum[1] += px[1] & c;
      sum[2] += px[2] & c;
      colour_pixels -= c;
    }
  }
}

/// One row of the triangle's core, pixel by pixel: adds its pixels' B, G, R to `sum` and their number
/// to `pixels`.
inline void sumCoreRow(const std::uint8_t* src, const Word* core, int nw, int& pixels, std::int64_t sum[3]) {
  for (int k = 0; k < nw; ++k) {
    for (Word b = core[k]; b != 0; b &= b - 1) {
      const std::uint8_t* px = src + 3 * (64 * k + __builtin_ctzll(b));
      sum[0] += px[0];
      sum[1] += px[1];
      sum[2] += px[2];
      ++pixels;
    }
  }
}

}  // namespace morepucks::vision::detail
