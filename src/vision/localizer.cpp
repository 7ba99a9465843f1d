// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/localizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace morepucks::vision {

namespace {
/// Triangle pixels as separate coordinate and weight arrays (padded to a multiple of 4 with pixels far
/// away and of weight 0, which add nothing to the cost).
struct PixelArrays {
  const float* x;
  const float* y;
  const float* w;
  std::size_t n;  ///< multiple of 4
};

/// Sum of squared differences between the weights and the coverage of an ideal triangle with its
/// barycentre at (cx, cy), pointing along theta, edges ramped over ~1 px (pixel size plus blur).
/// Single precision (coordinates are relative to the ROI, so well within float's resolution).
double templateCost(const PixelArrays& pix, double cx, double cy, double theta, double h, double b) {
  const double ux = std::cos(theta), uy = std::sin(theta);
  // Marker coordinates (s along u, t along v) of pixel (x, y): s = x ux + y uy + s0, t = y ux - x uy + t0.
  const double s0 = -(cx * ux + cy * uy), t0 = -(cy * ux - cx * uy);
  // Edges: apex (2h/3, 0), base corners (-h/3, +-b/2). The two long edges have inward normals
  // (ns, -+nt) and offset c (n . p + c = 0 on the edge); the distance to the nearer of them is
  // ns s + c - nt |t|. The base edge has inward normal +u: distance s + h/3.
  const double ls = std::hypot(h, 0.5 * b);
  const double ns = -0.5 * b / ls, nt = h / ls;
  const double c = -(ns * (2.0 * h / 3.0));
  // Coverage f = clamp(0.5 + d / 1.2, 0, 1) of the signed distance d = min(edge distances), with the
  // ramp folded into the coefficients.
  const float k = static_cast<float>(1.0 / 1.2);
  const float aux = static_cast<float>(ux), auy = static_cast<float>(uy);
  const float as0 = static_cast<float>(s0), at0 = static_cast<float>(t0);
  const float ans = static_cast<float>(ns) * k, ant = static_cast<float>(nt) * k;
  const float ac = static_cast<float>(0.5 + c / 1.2), ab = static_cast<float>(0.5 + h / 3.0 / 1.2);
  double cost = 0;
#if CV_SIMD128
  const cv::v_float32x4 vux = cv::v_setall_f32(aux), vuy = cv::v_setall_f32(auy);
  const cv::v_float32x4 vs0 = cv::v_setall_f32(as0), vt0 = cv::v_setall_f32(at0);
  const cv::v_float32x4 vns = cv::v_setall_f32(ans), vnt = cv::v_setall_f32(ant);
  const cv::v_float32x4 vc = cv::v_setall_f32(ac), vb = cv::v_setall_f32(ab), vk = cv::v_setall_f32(k);
  const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f);
  cv::v_float32x4 acc = cv::v_setzero_f32();
  for (std::size_t i = 0; i < pix.n; i += 4) {
    const cv::v_float32x4 x = cv::v_load(pix.x + i), y = cv::v_load(pix.y + i);
    const cv::v_float32x4 sv = cv::v_muladd(x, vux, cv::v_muladd(y, vuy, vs0));
    const cv::v_float32x4 tv = cv::v_muladd(y, vux, vt0 - x * vuy);
    const cv::v_float32x4 long_edges = cv::v_muladd(sv, vns, vc) - vnt * cv::v_abs(tv);
    const cv::v_float32x4 base = cv::v_muladd(sv, vk, vb);
    const cv::v_float32x4 f = cv::v_min(one, cv::v_max(zero, cv::v_min(long_edges, base)));
    const cv::v_float32x4 e = f - cv::v_load(pix.w + i);
    acc = cv::v_muladd(e, e, acc);
  }
  cost = cv::v_reduce_sum(acc);
#else
  for (std::size_t i = 0; i < pix.n; ++i) {
    const float sv = pix.x[i] * aux + pix.y[i] * auy + as0;
    const float tv = pix.y[i] * aux - pix.x[i] * auy + at0;
    const float d = std::min(sv * ans + ac - ant * std::abs(tv), sv * k + ab);
    const float e = std::clamp(d, 0.0f, 1.0f) - pix.w[i];
    cost += e * e;
  }
#endif
  return cost;
}

double refineHeading(const PixelArrays& pix, double cx, double cy, double theta, double h, double b) {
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
      if (step_deg > 1.0) c0 = templateCost(pix, cx, cy, theta, h, b);  // the last round needs no cost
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
/// out[i] = a[i] | b[i] | c[i] for i < n, eight bytes at a time.
void or3(const std::uint8_t* a, const std::uint8_t* b, const std::uint8_t* c, std::uint8_t* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t x, y, z;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    std::memcpy(&z, c + i, 8);
    x |= y | z;
    std::memcpy(out + i, &x, 8);
  }
  for (; i < n; ++i) out[i] = a[i] | b[i] | c[i];
}

/// Sets the one-pixel border of a padded image (stride p, h + 2 rows) to v.
void setBorder(std::vector<std::uint8_t>& img, int p, int h, std::uint8_t v) {
  std::fill(img.begin(), img.begin() + p, v);
  std::fill(img.end() - p, img.end(), v);
  for (int y = 1; y <= h; ++y) img[static_cast<std::size_t>(y) * p] = img[static_cast<std::size_t>(y) * p + p - 1] = v;
}

/// 3x3 dilation (OR) of the interior of a padded 0/1 image of stride `p` and `h` + 2 rows into `out`
/// (border of `out` set to 0); `tmp` is scratch of the same size. Border pixels of `in` take part
/// as they are.
void dilate3(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& tmp, std::vector<std::uint8_t>& out, int p,
             int h) {
  const std::size_t n = static_cast<std::size_t>(p) * (h + 2);
  tmp.resize(n);
  out.resize(n);
  tmp[0] = tmp[n - 1] = 0;
  or3(in.data(), in.data() + 1, in.data() + 2, tmp.data() + 1, n - 2);
  std::fill(out.begin(), out.begin() + p, 0);
  std::fill(out.end() - p, out.end(), 0);
  or3(tmp.data(), tmp.data() + p, tmp.data() + 2 * p, out.data() + p, static_cast<std::size_t>(h) * p);
  for (int y = 1; y <= h; ++y) out[static_cast<std::size_t>(y) * p] = out[static_cast<std::size_t>(y) * p + p - 1] = 0;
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
      if (classifier_.label(px) != want) continue;  // dst is already 0
      dst[x] = 1;
      ++count;
      msum[0] += px[0];
      msum[1] += px[1];
      msum[2] += px[2];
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
  //    closed_ holds 1 for closed pixels and 2 for reached ones.
  dilate3(mask_, tmp_, closed_, p, h);
  setBorder(closed_, p, h, 2);
  stack_.clear();
  auto visit = [&](int i) {
    if (!closed_[i]) {
      closed_[i] = 2;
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
  reach_.resize(n);
  {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {  // 2 -> 1, 1 -> 0, eight bytes at a time
      std::uint64_t v;
      std::memcpy(&v, &closed_[i], 8);
      v = (v >> 1) & 0x0101010101010101ull;
      std::memcpy(&reach_[i], &v, 8);
    }
    for (; i < n; ++i) reach_[i] = static_cast<std::uint8_t>(closed_[i] >> 1);
  }
  setBorder(reach_, p, h, 0);
  dilate3(reach_, tmp_, closed_, p, h);  // closed_ now holds !filled in the interior
  const std::vector<std::uint8_t>& not_filled = closed_;
  // tri_: 1 = candidate pixel not yet labelled, 2 = labelled, 3 = the chosen triangle, | 4 = support.
  // The border is 3 | 8 so that the erosion below treats the outside of the ROI as neutral and the
  // support never includes it.
  tri_.assign(n, 0);
  setBorder(tri_, p, h, 3 | 8);
  hole_.clear();
  for (int y = 1; y <= h; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * p + 1;
    int x = 0;
    for (; x + 8 <= w; x += 8) {  // most of the ROI is colour or outside: skip eight pixels at a time
      std::uint64_t nf, mk;
      std::memcpy(&nf, &not_filled[row + x], 8);
      std::memcpy(&mk, &mask_[row + x], 8);
      if ((~(nf | mk) & 0x0101010101010101ull) == 0) continue;
      for (int k = 0; k < 8; ++k) {
        const std::size_t i = row + x + k;
        if (!not_filled[i] && !mask_[i]) {
          tri_[i] = 1;
          hole_.push_back(static_cast<int>(i));
        }
      }
    }
    for (; x < w; ++x) {
      const std::size_t i = row + x;
      if (!not_filled[i] && !mask_[i]) {
        tri_[i] = 1;
        hole_.push_back(static_cast<int>(i));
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
  //    support = dilate3x3(triangle) & filled (marked with 4 in tri_); core = erode3x3(triangle), or
  //    the triangle itself when that is empty.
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
  //    Both are separable 3x3 operations, evaluated over the triangle's bounding box (plus one pixel):
  //    tmp_ holds the horizontal OR of "is triangle", reach_ the horizontal AND of "is triangle or
  //    outside the ROI".
  int bx0 = p, bx1 = -1, by0 = h + 2, by1 = -1;
  for (const int i : best_) {
    const int y = i / p, x = i - y * p;
    bx0 = std::min(bx0, x);
    bx1 = std::max(bx1, x);
    by0 = std::min(by0, y);
    by1 = std::max(by1, y);
  }
  const int cx0 = std::max(1, bx0 - 1), cx1 = std::min(w, bx1 + 1);
  const int ry0 = std::max(0, by0 - 2), ry1 = std::min(h + 1, by1 + 2);
  for (int y = ry0; y <= ry1; ++y) {
    const std::uint8_t* tr = &tri_[static_cast<std::size_t>(y) * p];
    std::uint8_t* hor = &tmp_[static_cast<std::size_t>(y) * p];
    std::uint8_t* hand = &reach_[static_cast<std::size_t>(y) * p];
    for (int x = cx0; x <= cx1; ++x) {
      hor[x] = static_cast<std::uint8_t>((tr[x - 1] == 3) | (tr[x] == 3) | (tr[x + 1] == 3));
      hand[x] = static_cast<std::uint8_t>(((tr[x - 1] & 3) == 3) & ((tr[x] & 3) == 3) & ((tr[x + 1] & 3) == 3));
    }
  }
  for (int y = std::max(1, by0 - 1); y <= std::min(h, by1 + 1); ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * p;
    for (int x = cx0; x <= cx1; ++x) {
      const std::size_t i = row + x;
      if (!not_filled[i] && (tmp_[i - p] | tmp_[i] | tmp_[i + p])) {
        tri_[i] |= 4;
        support_.push_back(static_cast<int>(i));
      }
      if (tri_[i] == (3 | 4) && (reach_[i - p] & reach_[i] & reach_[i + p])) addCore(static_cast<int>(i));
    }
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
      const std::size_t padded = (pix.size() + 3) / 4 * 4;
      fx_.assign(padded, 1e4f);
      fy_.assign(padded, 1e4f);
      fw_.assign(padded, 0.0f);
      for (std::size_t k = 0; k < pix.size(); ++k) {
        fx_[k] = pix[k].x;
        fy_[k] = pix[k].y;
        fw_[k] = pix[k].w;
      }
      theta = refineHeading(PixelArrays{fx_.data(), fy_.data(), fw_.data(), padded}, cx, cy, theta, tri_h_px, tri_b_px);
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
