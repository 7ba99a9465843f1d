// SPDX-License-Identifier: GPL-3.0-or-later
// Internal: the localizer's per-robot hot loops, with AVX2 versions chosen at run time (SimdPath): the
// colour mask of an ROI row (identical results), the gather of the triangle's support (identical), and
// the float sums of the weights, moments and model-fit cost (equal up to single-precision rounding).
#pragma once

#include <cstddef>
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
/// the row.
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

/// One row y of the triangle's support, pixel by pixel: appends each support pixel's coordinates and
/// luma (0.114 B + 0.587 G + 0.299 R in single precision, in that order) to ax, ay, aw at `na`, and
/// adds the B, G, R of those in the colour mask to `sum` (branch-free: colour and triangle pixels
/// alternate unpredictably) and their number to `colour_pixels`.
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

/// The ROI rows [lo, hi] of the support (row y at roi0 + y stride, its bit rows at support + y nw and
/// colour + y nw) gathered as gatherSupportRow does, with the same values; a row that is one run
/// without holes (the usual case) eight pixels at a time. `readable_px`: pixels of each frame row from
/// the ROI's first column on. The arrays need 7 entries of room past the support.
void gatherSupportAvx2(const std::uint8_t* roi0, std::size_t stride, int readable_px, int nw, const Word* support,
                       const Word* colour, int lo, int hi, float* ax, float* ay, float* aw, std::size_t& na,
                       int& colour_pixels, std::int64_t sum[3]);
/// The core rows [lo, hi] summed as sumCoreRow does, runs eight pixels at a time.
void sumCoreAvx2(const std::uint8_t* roi0, std::size_t stride, int readable_px, int nw, const Word* core, int lo,
                 int hi, int& pixels, std::int64_t sum[3]);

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

/// The ROI classifier of `path`; the caller has checked that this CPU supports it (simdPathSupported).
ClassifyRoiFn classifyRoiFor(SimdPath path);

}  // namespace morepucks::vision::detail
