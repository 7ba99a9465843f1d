// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the localizer's per-robot hot loops, with AVX2 versions chosen at run time (SimdPath): the
// colour mask of an ROI row (identical results), the gather of the triangle's support (identical), and
// the float sums of the weights, moments and model-fit cost (equal up to single-precision rounding).
#pragma once

#include <cstdint>

#include "morepucks/vision/simd.hpp"

namespace morepucks::vision::detail {

using Word = std::uint64_t;

/// Number of set bits (portable: the baseline x86-64 target has no popcount instruction, and the
/// builtin would call a library function).
inline int popcount(Word v) {
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((v * 0x0101010101010101ull) >> 56);
}

/// Sets bit x of `bits` (bit x % 64 of word x / 64, zeroed by the caller) for every pixel x < w of the
/// BGR row `src` whose label in `lut` (ColorClassifier::table(), indexed by tableIndex) is `want`,
/// and adds their number to `count` and their B, G, R values to `sum`. Reads exactly the 3 w bytes of
/// the row. The AVX2 version reads up to 3 bytes past the table's last entry: the table is padded.
void classifyRowBaseline(const std::uint8_t* lut, const std::uint8_t* src, int w, std::uint8_t want, Word* bits,
                         int& count, std::int64_t sum[3]);

/// The same for the h rows of an ROI (row y at src + y stride, its mask at bits + y nw), with one count
/// and one set of sums. The AVX2 version reads up to 3 bytes past the table's last entry (the table is
/// padded) and keeps the sums in vector registers over the whole ROI.
using ClassifyRoiFn = void (*)(const std::uint8_t* lut, const std::uint8_t* src, std::size_t stride, int w, int h,
                               std::uint8_t want, Word* bits, int nw, int& count, std::int64_t sum[3]);
void classifyRoiBaseline(const std::uint8_t* lut, const std::uint8_t* src, std::size_t stride, int w, int h,
                         std::uint8_t want, Word* bits, int nw, int& count, std::int64_t sum[3]);
void classifyRoiAvx2(const std::uint8_t* lut, const std::uint8_t* src, std::size_t stride, int w, int h,
                     std::uint8_t want, Word* bits, int nw, int& count, std::int64_t sum[3]);

/// B, G, R sums in eight 32-bit lanes each, kept between calls of the run kernels below (one reduction
/// at the end instead of one per row); at most 255 per lane and pixel step.
struct alignas(32) LaneSums {
  std::int32_t lanes[3][8] = {};
  /// Adds the lanes to sum (B, G, R).
  void addTo(std::int64_t sum[3]) const {
    for (int c = 0; c < 3; ++c) {
      for (int j = 0; j < 8; ++j) sum[c] += lanes[c][j];
    }
  }
};

/// One row of the triangle's support when its pixels form one run [first, first + len) without holes:
/// appends their coordinates (x, y) and luma (0.114 B + 0.587 G + 0.299 R in single precision, in that
/// order, as the per-pixel loop computes it) to ax, ay, aw, and adds the B, G, R of those whose bit is
/// set in `colour` (the row's colour mask, nw words) to the lanes of `sum`; returns how many had the bit. Writes up
/// to 7 entries past the run (the arrays must have room) and reads the pixels [first, first + len)
/// rounded up to whole steps of 8: the caller checks that those lie in the frame row.
int gatherRunAvx2(const std::uint8_t* src, const Word* colour, int nw, int first, int len, float y, float* ax,
                  float* ay, float* aw, LaneSums& sum);

/// Adds the B, G, R of the pixels [first, first + len) of a row to the lanes of `sum`; reads the
/// pixels rounded up to whole steps of 8 (the caller checks that those lie in the frame row).
void sumRunAvx2(const std::uint8_t* src, int first, int len, LaneSums& sum);

/// The localizer's model-fit cost (see templateCost in localizer.cpp) over n pixels (n a multiple of 4),
/// eight at a time with fused multiply-adds: the same sum up to single-precision rounding. `k` holds
/// ux, uy, s0, t0 (the heading and offsets of the marker coordinates) and the triangle's ns, nt, c,
/// base, k coefficients.
double templateCostAvx2(const float* x, const float* y, const float* w, std::size_t n, const float k[9]);

/// The localizer's weight sums (see weightSums in localizer.cpp) eight pixels at a time with fused
/// multiply-adds: out = {sum w, sum w x, sum w y} over the pixels within sqrt(r2) of (cx, cy); returns
/// whether a pixel of non-zero weight lay outside. n is a multiple of 4.
bool weightSumsAvx2(const float* x, const float* y, const float* w, std::size_t n, float cx, float cy, float r2,
                    double out[3]);
/// The localizer's central moments (see centralMoments in localizer.cpp): out = {mu20, mu02, mu11,
/// mu30, mu21, mu12, mu03} about (cx, cy). n is a multiple of 4.
void centralMomentsAvx2(const float* x, const float* y, const float* w, std::size_t n, float cx, float cy,
                        double out[7]);

/// The implementation of `path` (which must be supported).
ClassifyRoiFn classifyRoiFor(SimdPath path);

}  // namespace morepucks::vision::detail
