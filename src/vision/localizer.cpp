// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/localizer.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace morepucks::vision {

namespace {
/// Sum of squared differences between the weights and the coverage of an ideal triangle with its
/// barycentre at (cx, cy), pointing along theta, edges ramped over ~1 px (pixel size plus blur).
template <class Pixels>
double templateCost(const Pixels& pix, double cx, double cy, double theta, double h, double b) {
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

template <class Pixels>
double refineHeading(const Pixels& pix, double cx, double cy, double theta, double h, double b) {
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

namespace {
/// 3x3 dilation (OR) of the interior of a padded 0/1 image of stride `p` and `h` + 2 rows into `out`
/// (border of `out` set to 0); `tmp` is scratch of the same size. Border pixels of `in` take part
/// as they are.
void dilate3(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& tmp, std::vector<std::uint8_t>& out, int p,
             int h) {
  const std::size_t n = static_cast<std::size_t>(p) * (h + 2);
  tmp.resize(n);
  out.assign(n, 0);
  const std::uint8_t* src = in.data();
  std::uint8_t* t = tmp.data();
  for (std::size_t i = 1; i + 1 < n; ++i) t[i] = src[i - 1] | src[i] | src[i + 1];
  std::uint8_t* o = out.data();
  for (int y = 1; y <= h; ++y) {
    const std::uint8_t* up = t + static_cast<std::size_t>(y - 1) * p;
    const std::uint8_t* mid = up + p;
    const std::uint8_t* down = mid + p;
    std::uint8_t* row = o + static_cast<std::size_t>(y) * p;
    for (int x = 1; x < p - 1; ++x) row[x] = up[x] | mid[x] | down[x];
  }
}
}  // namespace

MarkerMeasurement Localizer::measure(const cv::Mat& bgr, std::size_t index, cv::Point2d center_px,
                                     LocalizerMethod method, cv::Rect bounds) const {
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
  // All images below are the ROI with a one-pixel border: pixel (x, y) of the ROI is at index
  // (y + 1) * p + x + 1. Buffers are reused between calls; the footprint is found with plain loops
  // (no per-ROI allocation), equivalent to the morphology it replaces (noted at each step).
  const int w = roi.width, h = roi.height, p = w + 2;
  const std::size_t n = static_cast<std::size_t>(p) * (h + 2);
  const auto want = static_cast<std::uint8_t>(index + 1);

  // 1. Robot colour mask at full resolution, with the colour sum of its pixels.
  mask_.assign(n, 0);
  int count = 0;
  std::int64_t msum[3] = {0, 0, 0};
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * roi.x;
    std::uint8_t* dst = &mask_[static_cast<std::size_t>(y + 1) * p + 1];
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* px = src + 3 * x;
      const int hit = classifier_.label(px) == want ? 1 : 0;
      dst[x] = static_cast<std::uint8_t>(hit);
      count += hit;
      msum[0] += hit * px[0];
      msum[1] += hit * px[1];
      msum[2] += hit * px[2];
    }
  }
  out.color_pixels = count;
  if (count < 0.4 * expected_color_px_) {
    out.reject_reason = "too few marker-colour pixels";
    return out;
  }

  // 2. Marker footprint: everything not reachable from the ROI border without crossing the (slightly
  //    dilated) colour; the triangle is the largest enclosed non-colour region.
  //    closed = dilate3x3(mask); reach = 4-connected flood from the border over !closed.
  dilate3(mask_, tmp_, closed_, p, h);
  reach_.assign(n, 0);
  for (int x = 0; x < p; ++x) reach_[x] = reach_[static_cast<std::size_t>(h + 1) * p + x] = 1;
  for (int y = 1; y <= h; ++y)
    reach_[static_cast<std::size_t>(y) * p] = reach_[static_cast<std::size_t>(y) * p + w + 1] = 1;
  stack_.clear();
  auto visit = [&](int i) {
    if (!reach_[i] && !closed_[i]) {
      reach_[i] = 1;
      stack_.push_back(i);
    }
  };
  for (int x = 1; x <= w; ++x) {
    visit(p + x);
    visit(h * p + x);
  }
  for (int y = 1; y <= h; ++y) {
    visit(y * p + 1);
    visit(y * p + w);
  }
  while (!stack_.empty()) {
    const int i = stack_.back();
    stack_.pop_back();
    visit(i - 1);
    visit(i + 1);
    visit(i - p);
    visit(i + p);
  }
  //    filled = erode3x3(!reach) with the outside of the ROI neutral (OpenCV's default border), i.e.
  //    !dilate3x3(reach) with a border of 0. The triangle candidates are filled & !mask.
  for (int x = 0; x < p; ++x) reach_[x] = reach_[static_cast<std::size_t>(h + 1) * p + x] = 0;
  for (int y = 1; y <= h; ++y)
    reach_[static_cast<std::size_t>(y) * p] = reach_[static_cast<std::size_t>(y) * p + w + 1] = 0;
  dilate3(reach_, tmp_, closed_, p, h);  // closed_ now holds !filled in the interior
  std::vector<std::uint8_t>& not_filled = closed_;
  // tri_: 1 = candidate pixel not yet labelled, 2 = labelled, 3 = the chosen triangle; the border is 3
  // so that the erosion below treats the outside of the ROI as neutral.
  tri_.assign(n, 0);
  for (int x = 0; x < p; ++x) tri_[x] = tri_[static_cast<std::size_t>(h + 1) * p + x] = 3;
  for (int y = 1; y <= h; ++y)
    tri_[static_cast<std::size_t>(y) * p] = tri_[static_cast<std::size_t>(y) * p + w + 1] = 3;
  hole_.clear();
  for (int y = 1; y <= h; ++y) {
    for (int i = y * p + 1, e = y * p + w + 1; i < e; ++i) {
      if (!not_filled[i] && !mask_[i]) {
        tri_[i] = 1;
        hole_.push_back(i);
      }
    }
  }
  //    Largest 8-connected candidate component (components in raster order of their first pixel).
  best_.clear();
  for (const int seed : hole_) {
    if (tri_[seed] != 1) continue;
    component_.clear();
    tri_[seed] = 2;
    stack_.assign(1, seed);
    while (!stack_.empty()) {
      const int i = stack_.back();
      stack_.pop_back();
      component_.push_back(i);
      for (const int j : {i - p - 1, i - p, i - p + 1, i - 1, i + 1, i + p - 1, i + p, i + p + 1}) {
        if (tri_[j] == 1) {
          tri_[j] = 2;
          stack_.push_back(j);
        }
      }
    }
    if (component_.size() > best_.size()) best_.swap(component_);
  }
  if (best_.empty() || static_cast<double>(best_.size()) < 0.3 * expected_triangle_px_) {
    out.reject_reason = "no triangle inside the marker";
    return out;
  }
  for (const int i : best_) tri_[i] = 3;
  //    support = dilate3x3(triangle) & filled (listed in reach_ as a mark); core = erode3x3(triangle),
  //    or the triangle itself when that is empty.
  std::fill(reach_.begin(), reach_.end(), 0);
  for (int x = 0; x < p; ++x) reach_[x] = reach_[static_cast<std::size_t>(h + 1) * p + x] = 1;
  for (int y = 1; y <= h; ++y)
    reach_[static_cast<std::size_t>(y) * p] = reach_[static_cast<std::size_t>(y) * p + w + 1] = 1;
  support_.clear();
  int core = 0;
  std::int64_t tsum[3] = {0, 0, 0}, ssum[3] = {0, 0, 0};
  int support_colour = 0;
  auto addCore = [&](int i) {
    const int x = i % p - 1, y = i / p - 1;
    const std::uint8_t* px = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * (roi.x + x);
    tsum[0] += px[0];
    tsum[1] += px[1];
    tsum[2] += px[2];
    ++core;
  };
  for (const int i : best_) {
    bool inner = true;
    for (const int j : {i - p - 1, i - p, i - p + 1, i - 1, i, i + 1, i + p - 1, i + p, i + p + 1}) {
      if (tri_[j] != 3) inner = false;
      if (!reach_[j] && !not_filled[j]) {
        reach_[j] = 1;
        support_.push_back(j);
      }
    }
    if (inner) addCore(i);
  }
  if (core == 0) {
    for (const int i : best_) addCore(i);
  }

  // 3. Local marker and triangle colours (illumination differs across the arena and in time): the
  //    marker colour over mask & !support, the triangle colour over the core.
  for (const int i : support_) {
    if (!mask_[i]) continue;
    const int x = i % p - 1, y = i / p - 1;
    const std::uint8_t* px = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * (roi.x + x);
    ssum[0] += px[0];
    ssum[1] += px[1];
    ssum[2] += px[2];
    ++support_colour;
  }
  const int nm = count - support_colour, nt = core;
  if (nm == 0 || nt == 0) {
    out.reject_reason = "marker too small to separate colour and triangle";
    return out;
  }
  const cv::Vec3d m(static_cast<double>(msum[0] - ssum[0]) / nm, static_cast<double>(msum[1] - ssum[1]) / nm,
                    static_cast<double>(msum[2] - ssum[2]) / nm);
  const cv::Vec3d t(static_cast<double>(tsum[0]) / nt, static_cast<double>(tsum[1]) / nt,
                    static_cast<double>(tsum[2]) / nt);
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
  std::vector<WeightedPixel>& pix = pix_;
  pix.clear();
  double s0 = 0, sx = 0, sy = 0;
  cv::Mat weight_image;
  if (method == LocalizerMethod::kCorners) weight_image = cv::Mat::zeros(h, w, CV_32F);
  for (const int i : support_) {
    const int x = i % p - 1, y = i / p - 1;
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(roi.y + y) + 3 * (roi.x + x);
    const double y_px = 0.114 * src[0] + 0.587 * src[1] + 0.299 * src[2];
    const double wt = std::clamp((y_px - ym) / contrast, -0.25, 1.25);
    pix.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(wt)});
    s0 += wt;
    sx += wt * x;
    sy += wt * y;
    if (!weight_image.empty()) weight_image.at<float>(y, x) = static_cast<float>(std::clamp(wt, 0.0, 1.0));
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
  std::vector<WeightedPixel>& all = all_;
  all.swap(pix);
  for (int pass = 0; pass < 2; ++pass) {
    pix.clear();
    s0 = sx = sy = 0;
    for (const auto& q : all) {
      if ((q.x - cx) * (q.x - cx) + (q.y - cy) * (q.y - cy) > reach * reach) continue;
      pix.push_back(q);
      s0 += q.w;
      sx += q.w * q.x;
      sy += q.w * q.y;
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
  for (const auto& q : pix) {
    const double dx = q.x - cx, dy = q.y - cy;
    mu20 += q.w * dx * dx;
    mu02 += q.w * dy * dy;
    mu11 += q.w * dx * dy;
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
    for (const auto& q : pix) {
      const double s = (q.x - cx) * ux + (q.y - cy) * uy;
      m3 += q.w * s * s * s;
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
