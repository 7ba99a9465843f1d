// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/localizer.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace morepucks::vision {

namespace {
struct WeightedPixel {
  float x, y, w;
};
/// Sum of squared differences between the weights and the coverage of an ideal triangle with its
/// barycentre at (cx, cy), pointing along theta, edges ramped over ~1 px (pixel size plus blur).
double templateCost(const std::vector<WeightedPixel>& pix, double cx, double cy, double theta, double h, double b) {
  const double ux = std::cos(theta), uy = std::sin(theta);
  // Inward normals and offsets of the three edges in marker coordinates (s along u, t along v):
  // apex (2h/3, 0), base corners (-h/3, +-b/2).
  const double ls = std::hypot(h, 0.5 * b);
  const double n1s = -0.5 * b / ls, n1t = -h / ls;  // edge apex -> (-h/3, +b/2)
  const double n2s = -0.5 * b / ls, n2t = h / ls;   // edge apex -> (-h/3, -b/2)
  const double c1 = -(n1s * (2.0 * h / 3.0));       // n . p + c = 0 on the edge
  const double c2 = -(n2s * (2.0 * h / 3.0));
  double cost = 0;
  for (const auto& p : pix) {
    const double dx = p.x - cx, dy = p.y - cy;
    const double s = dx * ux + dy * uy, t = -dx * uy + dy * ux;
    const double d1 = n1s * s + n1t * t + c1;
    const double d2 = n2s * s + n2t * t + c2;
    const double d3 = s + h / 3.0;  // base edge, inward normal +u
    const double d = std::min(d1, std::min(d2, d3));
    const double f = std::clamp(0.5 + d / 1.2, 0.0, 1.0);
    const double e = f - p.w;
    cost += e * e;
  }
  return cost;
}

double refineHeading(const std::vector<WeightedPixel>& pix, double cx, double cy, double theta, double h, double b) {
  const double pi = 3.14159265358979323846;
  double c0 = templateCost(pix, cx, cy, theta, h, b);
  const double flipped = templateCost(pix, cx, cy, theta + pi, h, b);
  if (flipped < c0) {
    theta += pi;
    c0 = flipped;
  }
  // Two rounds of parabolic interpolation on a bracket (3 deg, then 0.75 deg), walking the bracket
  // (at most a few steps) when the minimum lies outside it.
  for (const double step_deg : {3.0, 0.75}) {
    const double d = step_deg * pi / 180.0;
    double cm = templateCost(pix, cx, cy, theta - d, h, b), cp = templateCost(pix, cx, cy, theta + d, h, b);
    for (int walk = 0; walk < 4 && (cm < c0 || cp < c0); ++walk) {
      if (cm < cp) {
        theta -= d;
        cp = c0;
        c0 = cm;
        cm = templateCost(pix, cx, cy, theta - d, h, b);
      } else {
        theta += d;
        cm = c0;
        c0 = cp;
        cp = templateCost(pix, cx, cy, theta + d, h, b);
      }
    }
    const double denom = cm - 2.0 * c0 + cp;
    if (denom > 1e-12) {
      const double offset = 0.5 * d * (cm - cp) / denom;
      theta += std::clamp(offset, -d, d);
      c0 = templateCost(pix, cx, cy, theta, h, b);
    }
  }
  return theta;
}

}  // namespace

Localizer::Localizer(const VisionConfig& config, const ColorClassifier& classifier, double pixels_per_m)
    : config_(config), classifier_(classifier), pixels_per_m_(pixels_per_m) {
  const double side_px = config.marker.side_m * pixels_per_m;
  roi_half_px_ = static_cast<int>(std::ceil(side_px * (0.5 * std::sqrt(2.0) + 0.15) + 2.0));
  const double b = config.marker.triangle_base_m * pixels_per_m, h = config.marker.triangle_height_m * pixels_per_m;
  expected_triangle_px_ = 0.5 * b * h;
  expected_color_px_ = side_px * side_px - expected_triangle_px_;
}

MarkerMeasurement Localizer::measure(const cv::Mat& bgr, std::size_t index, cv::Point2d center_px,
                                     LocalizerMethod method) const {
  MarkerMeasurement out;
  out.expected_area_px = expected_triangle_px_;
  const int half = roi_half_px_;
  cv::Rect roi(static_cast<int>(std::lround(center_px.x)) - half, static_cast<int>(std::lround(center_px.y)) - half,
               2 * half + 1, 2 * half + 1);
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  out.roi = roi;
  if (roi.width < half || roi.height < half) {
    out.reject_reason = "region of interest leaves the frame";
    return out;
  }
  const int w = roi.width, h = roi.height;
  const auto want = static_cast<std::uint8_t>(index + 1);

  // 1. Robot colour mask at full resolution.
  cv::Mat mask(h, w, CV_8U);
  int count = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * roi.x;
    std::uint8_t* dst = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const bool hit = classifier_.label(src + 3 * x) == want;
      dst[x] = hit ? 255 : 0;
      count += hit ? 1 : 0;
    }
  }
  out.color_pixels = count;
  if (count < 0.4 * expected_color_px_) {
    out.reject_reason = "too few marker-colour pixels";
    return out;
  }

  // 2. Marker footprint: everything not reachable from the ROI border without crossing the (slightly
  //    dilated) colour; the triangle is the largest enclosed non-colour region.
  cv::Mat closed;
  cv::dilate(mask, closed, cv::Mat());
  cv::Mat flood(h + 2, w + 2, CV_8U, cv::Scalar(255));
  cv::bitwise_not(closed, flood(cv::Rect(1, 1, w, h)));
  cv::floodFill(flood, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(), cv::Scalar(), 4);
  cv::Mat filled = flood(cv::Rect(1, 1, w, h)) != 128;
  cv::erode(filled, filled, cv::Mat());
  cv::Mat hole = filled & ~mask;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(hole, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < n; ++i) {
    const int a = stats.at<int>(i, cv::CC_STAT_AREA);
    if (a > best_area) {
      best_area = a;
      best = i;
    }
  }
  if (best == 0 || best_area < 0.3 * expected_triangle_px_) {
    out.reject_reason = "no triangle inside the marker";
    return out;
  }
  const cv::Mat tri = labels == best;
  cv::Mat support;
  cv::dilate(tri, support, cv::Mat());
  support &= filled;
  cv::Mat core;
  cv::erode(tri, core, cv::Mat());
  if (cv::countNonZero(core) == 0) core = tri;

  // 3. Local marker and triangle colours (illumination differs across the arena and in time).
  cv::Vec3d m(0, 0, 0), t(0, 0, 0);
  int nm = 0, nt = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * roi.x;
    const std::uint8_t* mk = mask.ptr<std::uint8_t>(y);
    const std::uint8_t* sp = support.ptr<std::uint8_t>(y);
    const std::uint8_t* co = core.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const cv::Vec3d p(src[3 * x], src[3 * x + 1], src[3 * x + 2]);
      if (mk[x] && !sp[x]) {
        m += p;
        ++nm;
      }
      if (co[x]) {
        t += p;
        ++nt;
      }
    }
  }
  if (nm == 0 || nt == 0) {
    out.reject_reason = "marker too small to separate colour and triangle";
    return out;
  }
  m *= 1.0 / nm;
  t *= 1.0 / nt;
  // Weights use luma only: video codecs keep luma at full resolution but subsample and blur chroma,
  // which would smear the triangle's outline.
  const cv::Vec3d luma(0.114, 0.587, 0.299);  // B, G, R (BT.601)
  const double ym = m.dot(luma), yt = t.dot(luma);
  const double contrast = yt - ym;
  const bool white = config_.robots[index].triangle == TriangleShade::kWhite;
  if (white ? contrast < 20.0 : contrast > -20.0) {
    out.reject_reason = "triangle contrast too low or of the wrong shade";
    return out;
  }

  // 4. Soft triangle weights: position of each pixel colour on the segment marker -> triangle, which is
  //    the fraction of the pixel covered by the triangle (anti-aliasing gives sub-pixel precision).
  std::vector<WeightedPixel> pix;
  pix.reserve(static_cast<std::size_t>(cv::countNonZero(support)));
  double s0 = 0, sx = 0, sy = 0;
  cv::Mat weight_image;
  if (method == LocalizerMethod::kCorners) weight_image = cv::Mat::zeros(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * roi.x;
    const std::uint8_t* sp = support.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (!sp[x]) continue;
      const double y_px = 0.114 * src[3 * x] + 0.587 * src[3 * x + 1] + 0.299 * src[3 * x + 2];
      const double wt = std::clamp((y_px - ym) / contrast, -0.25, 1.25);
      pix.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(wt)});
      s0 += wt;
      sx += wt * x;
      sy += wt * y;
      if (!weight_image.empty()) weight_image.at<float>(y, x) = static_cast<float>(std::clamp(wt, 0.0, 1.0));
    }
  }
  if (!(s0 > 0.3 * expected_triangle_px_)) {
    out.reject_reason = "triangle area does not match the marker geometry";
    return out;
  }
  // Pixels farther from the barycentre than the apex (plus blur) cannot belong to the triangle:
  // restrict the support to that disc (twice, as the barycentre moves).
  const double tri_h_px = config_.marker.triangle_height_m * pixels_per_m_;
  const double tri_b_px = config_.marker.triangle_base_m * pixels_per_m_;
  const double reach = 2.0 / 3.0 * tri_h_px + 2.0;
  double cx = sx / s0, cy = sy / s0;
  std::vector<WeightedPixel> all = std::move(pix);
  for (int pass = 0; pass < 2; ++pass) {
    pix.clear();
    s0 = sx = sy = 0;
    for (const auto& p : all) {
      if ((p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy) > reach * reach) continue;
      pix.push_back(p);
      s0 += p.w;
      sx += p.w * p.x;
      sy += p.w * p.y;
    }
    if (!(s0 > 0.3 * expected_triangle_px_)) {
      out.reject_reason = "triangle area does not match the marker geometry";
      return out;
    }
    cx = sx / s0;
    cy = sy / s0;
  }
  out.triangle_area_px = s0;
  if (!(s0 > 0.5 * expected_triangle_px_ && s0 < 1.8 * expected_triangle_px_)) {
    out.reject_reason = "triangle area does not match the marker geometry";
    return out;
  }
  double mu20 = 0, mu02 = 0, mu11 = 0;
  for (const auto& p : pix) {
    const double dx = p.x - cx, dy = p.y - cy;
    mu20 += p.w * dx * dx;
    mu02 += p.w * dy * dy;
    mu11 += p.w * dx * dy;
  }
  const double tr = mu20 + mu02, det = mu20 * mu02 - mu11 * mu11;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  out.elongation = l2 > 0 ? l1 / l2 : 1e9;
  // Expected ratio (h^2/18) / (b^2/24) for the configured triangle.
  const double hb = config_.marker.triangle_height_m / config_.marker.triangle_base_m;
  const double expected_elongation = std::max(hb * hb * 24.0 / 18.0, 18.0 / (24.0 * hb * hb));
  if (out.elongation < 1.0 + 0.35 * (expected_elongation - 1.0) || out.elongation > 2.5 * expected_elongation) {
    out.reject_reason = "triangle shape does not match the marker geometry";
    return out;
  }

  if (method != LocalizerMethod::kCorners) {
    const double phi = 0.5 * std::atan2(2.0 * mu11, mu20 - mu02);
    double ux = std::cos(phi), uy = std::sin(phi);
    if (hb * hb * 24.0 / 18.0 < 1.0) {  // a squat triangle: height is the minor axis
      std::swap(ux, uy);
      ux = -ux;
    }
    double m3 = 0;
    for (const auto& p : pix) {
      const double s = (p.x - cx) * ux + (p.y - cy) * uy;
      m3 += p.w * s * s * s;
    }
    if (m3 < 0) {  // the thin apex is the long tail of the distribution
      ux = -ux;
      uy = -uy;
    }
    double theta = std::atan2(uy, ux);
    if (method == LocalizerMethod::kModelFit) {
      // Model check and refinement: the axis sign and angle that best explain the weights with an
      // ideal triangle of the configured size (the third moment alone is fragile on small markers).
      theta = refineHeading(pix, cx, cy, theta, tri_h_px, tri_b_px);
    }
    out.barycentre_px = {roi.x + cx, roi.y + cy};
    out.heading_px = {std::cos(theta), std::sin(theta)};
    out.ok = true;
    return out;
  }

  // Corner detector (the thesis's method): three strongest Shi-Tomasi corners of the weight image,
  // refined to sub-pixel; barycentre = mean of the corners; apex = the vertex opposite the shortest side.
  std::vector<cv::Point2f> corners;
  const double base_px = config_.marker.triangle_base_m * pixels_per_m_;
  cv::goodFeaturesToTrack(weight_image, corners, 3, 0.05, std::max(2.0, 0.5 * base_px), cv::noArray(), 3, false);
  if (corners.size() != 3) {
    out.reject_reason = "corner detector did not find three corners";
    return out;
  }
  const int win = std::max(2, static_cast<int>(std::lround(0.15 * base_px)));
  cv::cornerSubPix(weight_image, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  double side[3];
  for (int i = 0; i < 3; ++i) {
    const cv::Point2f e = corners[(i + 1) % 3] - corners[(i + 2) % 3];  // side opposite vertex i
    side[i] = std::hypot(e.x, e.y);
  }
  const int apex = static_cast<int>(std::min_element(side, side + 3) - side);
  const cv::Point2f bc = (corners[0] + corners[1] + corners[2]) * (1.0f / 3.0f);
  const cv::Point2f dir = corners[apex] - bc;
  const double len = std::hypot(dir.x, dir.y);
  if (!(len > 0.3 * config_.marker.triangle_height_m * pixels_per_m_)) {
    out.reject_reason = "corner triangle is degenerate";
    return out;
  }
  out.barycentre_px = {roi.x + bc.x, roi.y + bc.y};
  out.heading_px = {dir.x / len, dir.y / len};
  out.ok = true;
  return out;
}

}  // namespace morepucks::vision
