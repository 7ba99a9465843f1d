// SPDX-License-Identifier: GPL-3.0-or-later
// Sums and moments of the weighted triangle pixels (see triangle_moments.hpp).
#include "triangle_moments.hpp"

#include <algorithm>

#include <opencv2/core/hal/intrin.hpp>

namespace morepucks::vision::detail {

WeightSums weightSums(const PixelArrays& pix, double cx, double cy, double radius) {
  const cv::v_float32x4 vcx = cv::v_setall_f32(static_cast<float>(cx)), vcy = cv::v_setall_f32(static_cast<float>(cy));
  const cv::v_float32x4 r2 = cv::v_setall_f32(radius < 0 ? 3e38f : static_cast<float>(radius * radius));
  const cv::v_float32x4 zero = cv::v_setzero_f32();
  cv::v_float32x4 s0 = cv::v_setzero_f32(), sx = s0, sy = s0, out = s0;
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 x = cv::v_load(pix.x + i), y = cv::v_load(pix.y + i), w = cv::v_load(pix.w + i);
    const cv::v_float32x4 dx = x - vcx, dy = y - vcy;
    const cv::v_float32x4 inside = cv::v_muladd(dx, dx, dy * dy) <= r2;
    const cv::v_float32x4 wi = w & inside;
    s0 += wi;
    sx = cv::v_muladd(wi, x, sx);
    sy = cv::v_muladd(wi, y, sy);
    out = out | ((w != zero) & ~inside);
  }
  return {cv::v_reduce_sum(s0), cv::v_reduce_sum(sx), cv::v_reduce_sum(sy), cv::v_signmask(out) != 0};
}

void dropOutside(const PixelArrays& pix, double cx, double cy, double radius) {
  for (std::size_t i = 0; i < pix.n; ++i) {
    const float dx = pix.x[i] - static_cast<float>(cx), dy = pix.y[i] - static_cast<float>(cy);
    if (dx * dx + dy * dy <= static_cast<float>(radius * radius)) continue;
    pix.x[i] = pix.y[i] = kFarAway;
    pix.w[i] = 0.0f;
  }
}

CentralMoments centralMoments(const PixelArrays& pix, double cx, double cy) {
  const cv::v_float32x4 vcx = cv::v_setall_f32(static_cast<float>(cx)), vcy = cv::v_setall_f32(static_cast<float>(cy));
  cv::v_float32x4 m20 = cv::v_setzero_f32(), m02 = m20, m11 = m20, m30 = m20, m21 = m20, m12 = m20, m03 = m20;
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 w = cv::v_load(pix.w + i);
    const cv::v_float32x4 dx = cv::v_load(pix.x + i) - vcx, dy = cv::v_load(pix.y + i) - vcy;
    const cv::v_float32x4 wx = w * dx, wy = w * dy;
    const cv::v_float32x4 wxx = wx * dx, wyy = wy * dy, wxy = wx * dy;
    m20 += wxx;
    m02 += wyy;
    m11 += wxy;
    m30 = cv::v_muladd(wxx, dx, m30);
    m21 = cv::v_muladd(wxx, dy, m21);
    m12 = cv::v_muladd(wyy, dx, m12);
    m03 = cv::v_muladd(wyy, dy, m03);
  }
  return {cv::v_reduce_sum(m20), cv::v_reduce_sum(m02), cv::v_reduce_sum(m11), cv::v_reduce_sum(m30),
          cv::v_reduce_sum(m21), cv::v_reduce_sum(m12), cv::v_reduce_sum(m03)};
}

void toWeights(const PixelArrays& pix, std::size_t used, float marker_luma, float inv_contrast) {
  const cv::v_float32x4 vym = cv::v_setall_f32(marker_luma), vinv = cv::v_setall_f32(inv_contrast);
  const cv::v_float32x4 lo = cv::v_setall_f32(-0.25f), hi = cv::v_setall_f32(1.25f);
  for (std::size_t k = 0; k < pix.n; k += 4) {  // the padding is overwritten below
    cv::v_store(pix.w + k, cv::v_min(hi, cv::v_max(lo, (cv::v_load(pix.w + k) - vym) * vinv)));
  }
  std::fill(pix.x + used, pix.x + pix.n, kFarAway);
  std::fill(pix.y + used, pix.y + pix.n, kFarAway);
  std::fill(pix.w + used, pix.w + pix.n, 0.0f);
}

}  // namespace morepucks::vision::detail
