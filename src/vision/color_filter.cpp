// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/color_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <opencv2/core/hal/intrin.hpp>

#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
cv::Rect alignedRect(cv::Rect rect, const cv::Mat& bgr, int step) {
  rect &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  // Start on the absolute sampling lattice so windows and full scans see the same pixels.
  const int x0 = (rect.x + step - 1) / step * step, y0 = (rect.y + step - 1) / step * step;
  return {x0, y0, std::max(0, rect.x + rect.width - x0), std::max(0, rect.y + rect.height - y0)};
}
}  // namespace

void ColorScan::scanAll(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, int step,
                        const LightingMap& lighting) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3 && step >= 1, "scan needs an 8-bit BGR frame");
  for (auto& s : samples_) s.clear();
  const cv::Rect r = alignedRect(rect, bgr, step);
  const std::size_t per_row = static_cast<std::size_t>((r.width + step - 1) / step);
  const std::size_t most = per_row * static_cast<std::size_t>((r.height + step - 1) / step);
  if (staged_xy_.size() < most) {
    staged_xy_.resize(most);
    staged_label_.resize(most);
  }
  // Matched samples are first staged in scan order, branch-free: a branch per sample would be
  // mispredicted at every edge of every marker, which made the scan's cost grow with the number of
  // robots. Groups of eight samples that are all background (nearly all of them) are skipped at once.
  cv::Point* const xy = staged_xy_.data();
  std::uint8_t* const label = staged_label_.data();
  std::size_t n = 0;
  const auto stage = [&](int x, int y, std::uint8_t l) {
    xy[n] = cv::Point(x, y);
    label[n] = l;
    n += l != kNoRobot ? 1 : 0;
  };
  const int end = r.x + r.width;
  for (int y = r.y; y < r.y + r.height; y += step) {
    const std::uint8_t* row = bgr.ptr<std::uint8_t>(y);
    int x = r.x;
    for (; x + 7 * step < end; x += 8 * step) {
      std::uint8_t l[8];
      unsigned any = 0;
#pragma GCC unroll 8
      for (int j = 0; j < 8; ++j) {
        l[j] = classifier.label(row + 3 * (x + j * step), lighting);
        any |= l[j];
      }
      if (any == 0) continue;
#pragma GCC unroll 8
      for (int j = 0; j < 8; ++j) stage(x + j * step, y, l[j]);
    }
    for (; x < end; x += step) stage(x, y, classifier.label(row + 3 * x, lighting));
  }
  for (std::size_t i = 0; i < n; ++i) samples_[label[i] - 1].push_back(xy[i]);
}

void ColorScan::scanOne(const ColorClassifier& classifier, const cv::Mat& bgr, cv::Rect rect, std::size_t index,
                        int step, const LightingMap& lighting) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3 && step >= 1 && index < samples_.size(), "bad scan request");
  auto& out = samples_[index];
  out.clear();
  const cv::Rect r = alignedRect(rect, bgr, step);
  for (int y = r.y; y < r.y + r.height; y += step) {
    const std::uint8_t* row = bgr.ptr<std::uint8_t>(y);
    for (int x = r.x; x < r.x + r.width; x += step) {
      if (classifier.accepts(row + 3 * x, lighting, index)) out.emplace_back(x, y);
    }
  }
}

ColorBlob meanShiftBlob(const std::vector<cv::Point>& samples, cv::Point2d start_px, double radius_px) {
  // Single precision, four samples at a time: the sums of the integer coordinates inside the disc are
  // exact (far below 2^24 per lane), only the disc test is rounded to float.
  static_assert(sizeof(cv::Point) == 2 * sizeof(int), "cv::Point is two ints");
  const int* xy = reinterpret_cast<const int*>(samples.data());
  const std::size_t n = samples.size();
  const float r2 = static_cast<float>(radius_px * radius_px);
  ColorBlob blob{start_px, 0, cv::Rect()};
  for (int iter = 0; iter < 8; ++iter) {
    const float cx = static_cast<float>(blob.center_px.x), cy = static_cast<float>(blob.center_px.y);
    const cv::v_float32x4 vcx = cv::v_setall_f32(cx), vcy = cv::v_setall_f32(cy), vr2 = cv::v_setall_f32(r2);
    cv::v_float32x4 vsx = cv::v_setzero_f32(), vsy = cv::v_setzero_f32();
    cv::v_int32x4 vn = cv::v_setzero_s32();
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      cv::v_int32x4 xi, yi;
      cv::v_load_deinterleave(xy + 2 * i, xi, yi);
      const cv::v_float32x4 x = cv::v_cvt_f32(xi), y = cv::v_cvt_f32(yi);
      const cv::v_float32x4 dx = x - vcx, dy = y - vcy;
      const cv::v_float32x4 inside = cv::v_muladd(dx, dx, dy * dy) <= vr2;
      vsx += x & inside;
      vsy += y & inside;
      vn -= cv::v_reinterpret_as_s32(inside);  // inside lanes are all ones, i.e. -1
    }
    double sx = cv::v_reduce_sum(vsx), sy = cv::v_reduce_sum(vsy);
    int count = cv::v_reduce_sum(vn);
    for (; i < n; ++i) {
      const float x = static_cast<float>(xy[2 * i]), y = static_cast<float>(xy[2 * i + 1]);
      const float dx = x - cx, dy = y - cy;
      if (dx * dx + dy * dy <= r2) {
        sx += x;
        sy += y;
        ++count;
      }
    }
    blob.count = count;
    if (count == 0) return blob;
    const cv::Point2d next(sx / count, sy / count);
    const double moved = std::hypot(next.x - blob.center_px.x, next.y - blob.center_px.y);
    blob.center_px = next;
    if (moved < 0.05) break;
  }
  return blob;
}

namespace {
/// The centroid of all samples when every one lies within `radius_px` of it (the same float disc
/// test as meanShiftBlob); otherwise nothing. `box` becomes the bounding box of the samples.
std::optional<cv::Point2d> compactCentroid(const std::vector<cv::Point>& samples, double radius_px, cv::Rect& box) {
  const int* xy = reinterpret_cast<const int*>(samples.data());
  const std::size_t n = samples.size();
  constexpr int kBig = std::numeric_limits<int>::max();
  cv::v_int32x4 vsx = cv::v_setzero_s32(), vsy = cv::v_setzero_s32();
  cv::v_int32x4 x0 = cv::v_setall_s32(kBig), y0 = x0, x1 = cv::v_setall_s32(-kBig), y1 = x1;
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    cv::v_int32x4 x, y;
    cv::v_load_deinterleave(xy + 2 * i, x, y);
    vsx += x;
    vsy += y;
    x0 = cv::v_min(x0, x);
    y0 = cv::v_min(y0, y);
    x1 = cv::v_max(x1, x);
    y1 = cv::v_max(y1, y);
  }
  std::int64_t sx = cv::v_reduce_sum(vsx), sy = cv::v_reduce_sum(vsy);  // exact: far below 2^31 per lane
  int bx0 = cv::v_reduce_min(x0), by0 = cv::v_reduce_min(y0), bx1 = cv::v_reduce_max(x1), by1 = cv::v_reduce_max(y1);
  for (; i < n; ++i) {
    sx += xy[2 * i];
    sy += xy[2 * i + 1];
    bx0 = std::min(bx0, xy[2 * i]);
    by0 = std::min(by0, xy[2 * i + 1]);
    bx1 = std::max(bx1, xy[2 * i]);
    by1 = std::max(by1, xy[2 * i + 1]);
  }
  box = cv::Rect(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
  const cv::Point2d c(static_cast<double>(sx) / static_cast<double>(n),
                      static_cast<double>(sy) / static_cast<double>(n));
  const float cx = static_cast<float>(c.x), cy = static_cast<float>(c.y);
  const float r2 = static_cast<float>(radius_px * radius_px);
  const cv::v_float32x4 vcx = cv::v_setall_f32(cx), vcy = cv::v_setall_f32(cy), vr2 = cv::v_setall_f32(r2);
  cv::v_float32x4 outside = cv::v_setzero_f32();
  for (i = 0; i + 4 <= n; i += 4) {
    cv::v_int32x4 xi, yi;
    cv::v_load_deinterleave(xy + 2 * i, xi, yi);
    const cv::v_float32x4 dx = cv::v_cvt_f32(xi) - vcx, dy = cv::v_cvt_f32(yi) - vcy;
    outside = outside | (cv::v_muladd(dx, dx, dy * dy) > vr2);
  }
  if (cv::v_signmask(outside) != 0) return std::nullopt;
  for (; i < n; ++i) {
    const float dx = static_cast<float>(xy[2 * i]) - cx, dy = static_cast<float>(xy[2 * i + 1]) - cy;
    if (!(dx * dx + dy * dy <= r2)) return std::nullopt;
  }
  return c;
}
}  // namespace

std::vector<ColorBlob> findBlobs(const std::vector<cv::Point>& samples, cv::Size frame, double cell_px, int min_count,
                                 int max_blobs) {
  std::vector<ColorBlob> blobs;
  findBlobs(samples, frame, cell_px, min_count, max_blobs, blobs);
  return blobs;
}

void findBlobs(const std::vector<cv::Point>& samples, cv::Size frame, double cell_px, int min_count, int max_blobs,
               std::vector<ColorBlob>& blobs) {
  blobs.clear();
  if (samples.empty()) return;
  const double cell = std::max(2.0, cell_px);
  // The usual case, one marker of this colour in view: when every sample lies within the mean-shift
  // disc around their centroid, that centroid is where the search below ends (the mean shift's fixed
  // point once its disc holds every sample), with all the samples, and nothing is left for a second
  // blob. Checking that costs two passes over the samples instead of the cell counts and the search.
  if (max_blobs >= 1) {
    cv::Rect box;
    if (const auto c = compactCentroid(samples, kBlobRadiusPerSide * cell, box)) {
      if (static_cast<int>(samples.size()) >= min_count) blobs.push_back({*c, static_cast<int>(samples.size()), box});
      return;
    }
  }
  // Counts per cell of about a marker's size. Only the cells that hold samples are visited, so the
  // cost is proportional to the number of matched samples, not to the frame size (this keeps the
  // whole identification stage flat in the number of robots).
  const int gw = static_cast<int>(std::ceil(frame.width / cell)) + 2;
  const int gh = static_cast<int>(std::ceil(frame.height / cell)) + 2;
  thread_local std::vector<int> grid;
  if (grid.size() < static_cast<std::size_t>(gw) * gh) grid.assign(static_cast<std::size_t>(gw) * gh, 0);
  auto at = [&](int x, int y) -> int& { return grid[static_cast<std::size_t>(y) * gw + x]; };
  // Occupied cells in the order of their first sample (the order in which the sample loop of the
  // search would first meet them, so ties are broken as if every sample were visited).
  thread_local std::vector<cv::Point> cells;
  cells.clear();
  const double inv_cell = 1.0 / cell;
  for (const auto& p : samples) {
    const int cx = std::clamp(static_cast<int>(p.x * inv_cell), 0, gw - 2);
    const int cy = std::clamp(static_cast<int>(p.y * inv_cell), 0, gh - 2);
    if (at(cx, cy)++ == 0) cells.emplace_back(cx, cy);
  }
  for (int k = 0; k < max_blobs; ++k) {
    // Densest 2x2 block of cells (a marker can straddle cell borders) among blocks holding samples.
    int best = 0, bx = -1, by = -1;
    for (const auto& c : cells) {
      const int cx = c.x, cy = c.y;
      if (at(cx, cy) == 0) continue;
      for (int y = std::max(0, cy - 1); y <= cy; ++y) {
        for (int x = std::max(0, cx - 1); x <= cx; ++x) {
          const int s = at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1);
          if (s > best) {
            best = s;
            bx = x;
            by = y;
          }
        }
      }
    }
    if (bx < 0 || best < min_count) break;
    const ColorBlob blob =
        meanShiftBlob(samples, cv::Point2d((bx + 1) * cell, (by + 1) * cell), kBlobRadiusPerSide * cell);
    if (blob.count >= min_count) blobs.push_back(blob);
    // Suppress the cells around this candidate before looking for the next one.
    const int cx = blob.count > 0 ? static_cast<int>(blob.center_px.x / cell) : bx + 1;
    const int cy = blob.count > 0 ? static_cast<int>(blob.center_px.y / cell) : by + 1;
    for (int y = std::max(0, cy - 1); y <= std::min(gh - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(gw - 1, cx + 1); ++x) at(x, y) = 0;
    }
    for (int y = by; y <= by + 1; ++y) {
      for (int x = bx; x <= bx + 1; ++x) at(x, y) = 0;
    }
  }
  for (const auto& c : cells) at(c.x, c.y) = 0;  // leave the grid zeroed for the next call
  std::sort(blobs.begin(), blobs.end(), [](const ColorBlob& a, const ColorBlob& b) { return a.count > b.count; });
}

}  // namespace morepucks::vision
