// SPDX-License-Identifier: GPL-3.0-or-later
// The localizer's steps for one marker: ROI, colour mask and triangle segmentation, soft weights,
// barycentre with the geometry checks, heading.
#include "morepucks/vision/localizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "morepucks/model/error.hpp"

#include "heading_fit.hpp"
#include "roi_pixels.hpp"
#include "triangle_moments.hpp"
#include "triangle_segmentation.hpp"

namespace morepucks::vision {

namespace {
/// Largest ROI side (pixels) the bit rows support.
constexpr int kMaxRoiSide = 64 * 8;
}  // namespace

/// One measurement's intermediate results.
struct Localizer::Work {
  cv::Rect roi;
  int nw = 1;
  detail::Planes planes{};
  detail::TriangleRows triangle;
  int colour_pixels = 0;
  std::int64_t colour_sum[3] = {0, 0, 0};  ///< B, G, R of the colour mask
  detail::PixelArrays pix{};
  std::size_t used = 0;  ///< support pixels in pix (the rest is padding)
  double cx = 0, cy = 0;
  detail::CentralMoments moments{};
};

Localizer::Localizer(const VisionConfig& config, const ColorClassifier& classifier, double pixels_per_m)
    : config_(config), classifier_(classifier), pixels_per_m_(pixels_per_m) {
  const double side_px = config.marker.side_m * pixels_per_m;
  roi_half_px_ = static_cast<int>(std::ceil(side_px * (0.5 * std::sqrt(2.0) + 0.15) + 2.0));
  MOREPUCKS_THROW_UNLESS(2 * roi_half_px_ + 1 <= kMaxRoiSide,
                         "the marker is too large in the image for the localizer (at most ~290 px)");
  const double b = config.marker.triangle_base_m * pixels_per_m, h = config.marker.triangle_height_m * pixels_per_m;
  expected_triangle_px_ = 0.5 * b * h;
  expected_color_px_ = side_px * side_px - expected_triangle_px_;
}

MarkerMeasurement Localizer::measure(const cv::Mat& bgr, std::size_t index, cv::Point2d center_px,
                                     LocalizerMethod method, cv::Rect bounds, const LightingMap& lighting) const {
  MarkerMeasurement out;
  out.expected_area_px = expected_triangle_px_;
  const int half = roi_half_px_;
  cv::Rect roi(static_cast<int>(std::lround(center_px.x)) - half, static_cast<int>(std::lround(center_px.y)) - half,
               2 * half + 1, 2 * half + 1);
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.width < half || roi.height < half) {
    out.roi = roi;
    out.reject_reason = "region of interest leaves the frame";
    return out;
  }
  if (!bounds.empty()) roi &= bounds;
  out.roi = roi;
  if (roi.empty()) {
    out.reject_reason = "too few marker-colour pixels";
    return out;
  }
  Work work;
  work.roi = roi;
  if (!segment(bgr, index, lighting, work, out) || !weigh(bgr, index, work, out) || !centre(work, out)) return out;
  orient(work, method, out);
  return out;
}

// Steps 1 and 2: the robot's colour mask at full resolution (with the colour sum of its pixels), then
// the marker footprint and its triangle (findTriangle).
bool Localizer::segment(const cv::Mat& bgr, std::size_t index, const LightingMap& lighting, Work& work,
                        MarkerMeasurement& out) const {
  const int w = work.roi.width, h = work.roi.height;
  work.nw = detail::wordsPerRow(w);
  const std::size_t plane = static_cast<std::size_t>(h) * work.nw;
  constexpr int kPlanes = 8;
  if (bits_.size() < kPlanes * plane) bits_.resize(kPlanes * plane);
  std::uint64_t* const b = bits_.data();
  work.planes = {
      b, b + plane, b + 2 * plane, b + 3 * plane, {b + 4 * plane, b + 5 * plane, b + 6 * plane, b + 7 * plane}};
  const std::uint8_t* const roi0 = bgr.ptr<std::uint8_t>(work.roi.y) + 3 * work.roi.x;
  work.colour_pixels = detail::classifyRoi(classifier_, lighting, index, roi0, bgr.step[0], w, h, work.planes.mask,
                                           work.nw, work.colour_sum);
  out.color_pixels = work.colour_pixels;
  if (work.colour_pixels < 0.4 * expected_color_px_) {
    out.reject_reason = "too few marker-colour pixels";
    return false;
  }
  work.triangle = detail::findTriangle(work.planes, w, h);
  if (work.triangle.pixels == 0 || work.triangle.pixels < 0.3 * expected_triangle_px_) {
    out.reject_reason = "no triangle inside the marker";
    return false;
  }
  return true;
}

// Step 3: local marker and triangle colours (illumination differs across the arena and in time): the
// marker colour over mask & !support, the triangle colour over the core. The same pass over the
// support collects its coordinates and luma, which become the soft triangle weights: the position of
// each pixel's luma between the marker's and the triangle's, i.e. the fraction of the pixel covered by
// the triangle. Luma only: video codecs keep luma at full resolution but subsample and blur chroma,
// which would smear the triangle's outline.
bool Localizer::weigh(const cv::Mat& bgr, std::size_t index, Work& work, MarkerMeasurement& out) const {
  const detail::TriangleRows& tri = work.triangle;
  const int nw = work.nw;
  const detail::Planes& pl = work.planes;
  int support_pixels = 0;
  for (std::size_t i = static_cast<std::size_t>(tri.support_lo) * nw;
       i < static_cast<std::size_t>(tri.support_hi + 1) * nw; ++i) {
    support_pixels += detail::popcount(pl.support[i]);
  }
  const std::size_t n4 = (static_cast<std::size_t>(support_pixels) + 3) / 4 * 4;
  for (auto* v : {&fx_, &fy_, &fw_}) {
    if (v->size() < n4) v->resize(n4);
  }
  work.pix = {fx_.data(), fy_.data(), fw_.data(), n4};
  std::int64_t tsum[3] = {0, 0, 0}, ssum[3] = {0, 0, 0};
  int support_colour = 0, core = 0;
  const auto row = [&](int y) { return bgr.ptr<std::uint8_t>(work.roi.y + y) + 3 * work.roi.x; };
  for (int y = tri.support_lo; y <= tri.support_hi; ++y) {
    detail::gatherSupportRow(row(y), pl.support + static_cast<std::size_t>(y) * nw,
                             pl.mask + static_cast<std::size_t>(y) * nw, nw, static_cast<float>(y), work.pix.x,
                             work.pix.y, work.pix.w, work.used, support_colour, ssum);
  }
  for (int y = tri.core_lo; y <= tri.core_hi; ++y) {
    detail::sumCoreRow(row(y), pl.core + static_cast<std::size_t>(y) * nw, nw, core, tsum);
  }
  const int nm = work.colour_pixels - support_colour, nt = core;
  if (nm == 0 || nt == 0) {
    out.reject_reason = "marker too small to separate colour and triangle";
    return false;
  }
  double m[3], t[3];
  for (int k = 0; k < 3; ++k) {
    m[k] = static_cast<double>(work.colour_sum[k] - ssum[k]) / nm;
    t[k] = static_cast<double>(tsum[k]) / nt;
  }
  out.marker_rgb = {m[2], m[1], m[0]};
  const auto luma = [](const double* bgr_mean) {
    return 0.114 * bgr_mean[0] + 0.587 * bgr_mean[1] + 0.299 * bgr_mean[2];
  };
  const double ym = luma(m), contrast = luma(t) - ym;
  const bool white = config_.robots[index].triangle == TriangleShade::white;
  if (white ? contrast < 20.0 : contrast > -20.0) {
    out.reject_reason = "triangle contrast too low or of the wrong shade";
    return false;
  }
  detail::toWeights(work.pix, work.used, static_cast<float>(ym), static_cast<float>(1.0 / contrast));
  return true;
}

// Step 4: barycentre = weighted centroid (the area centroid of a triangle equals the mean of its
// vertices), with the checks against the configured geometry (area, elongation). Pixels farther from
// the barycentre than the apex (plus blur) cannot belong to the triangle: the support is restricted
// to that disc (twice, as the barycentre moves; the pixels outside the second disc are then dropped).
bool Localizer::centre(Work& work, MarkerMeasurement& out) const {
  const auto area_fails = [&](double s0) {
    out.reject_reason = "triangle area does not match the marker geometry";
    return !(s0 > 0.3 * expected_triangle_px_);
  };
  detail::WeightSums sums = detail::weightSums(work.pix, 0, 0, -1);
  if (area_fails(sums.s0)) return false;
  const double reach = 2.0 / 3.0 * config_.marker.triangle_height_m * pixels_per_m_ + 2.0;
  double cx = sums.sx / sums.s0, cy = sums.sy / sums.s0;
  for (int pass = 0; pass < 2; ++pass) {
    sums = detail::weightSums(work.pix, cx, cy, reach);
    if (area_fails(sums.s0)) return false;
    if (pass == 1 && sums.dropped) detail::dropOutside(work.pix, cx, cy, reach);
    cx = sums.sx / sums.s0;
    cy = sums.sy / sums.s0;
  }
  out.triangle_area_px = sums.s0;
  if (!(sums.s0 > 0.5 * expected_triangle_px_ && sums.s0 < 1.8 * expected_triangle_px_)) return false;
  work.cx = cx;
  work.cy = cy;
  work.moments = detail::centralMoments(work.pix, cx, cy);
  const detail::CentralMoments& mo = work.moments;
  const double tr = mo.mu20 + mo.mu02, det = mo.mu20 * mo.mu02 - mo.mu11 * mo.mu11;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  out.elongation = l2 > 0 ? l1 / l2 : 1e9;
  // Expected ratio (h^2/18) / (b^2/24) for the configured triangle.
  const double hb = config_.marker.triangle_height_m / config_.marker.triangle_base_m;
  const double expected_elongation = std::max(hb * hb * 24.0 / 18.0, 18.0 / (24.0 * hb * hb));
  if (out.elongation < 1.0 + 0.35 * (expected_elongation - 1.0) || out.elongation > 2.5 * expected_elongation) {
    out.reject_reason = "triangle shape does not match the marker geometry";
    return false;
  }
  out.reject_reason.clear();
  return true;
}

// Step 5: the heading (tracking.localizer): moments, their model-fit refinement, or corners.
void Localizer::orient(const Work& work, LocalizerMethod method, MarkerMeasurement& out) const {
  const double tri_h_px = config_.marker.triangle_height_m * pixels_per_m_;
  const double tri_b_px = config_.marker.triangle_base_m * pixels_per_m_;
  if (method == LocalizerMethod::corners) {
    const detail::CornerFit c =
        detail::fitCorners(work.pix, work.used, work.roi.width, work.roi.height, tri_b_px, tri_h_px);
    if (c.reason != nullptr) {
      out.reject_reason = c.reason;
      return;
    }
    out.barycentre_px = {work.roi.x + c.barycentre_px.x, work.roi.y + c.barycentre_px.y};
    out.heading_px = c.heading_px;
    out.ok = true;
    return;
  }
  Vec2 heading = detail::momentsHeading(work.moments, tri_h_px / tri_b_px);
  if (method == LocalizerMethod::model_fit) {
    // Model check and refinement: the axis sign and angle that best explain the weights with an ideal
    // triangle of the configured size (the third moment alone is fragile on small markers).
    heading = detail::refineHeading(work.pix, work.cx, work.cy, heading, tri_h_px, tri_b_px);
  }
  out.barycentre_px = {work.roi.x + work.cx, work.roi.y + work.cy};
  out.heading_px = heading;
  out.ok = true;
}

}  // namespace morepucks::vision
