// SPDX-License-Identifier: GPL-3.0-or-later
// Heading of the triangle: moments, model fit and corners (see heading_fit.hpp).
#include "heading_fit.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace morepucks::vision::detail {

namespace {
/// The ideal triangle of height h and base b in marker coordinates (s along the axis towards the
/// apex, t across), edges ramped over ~1 px (pixel size plus blur). Edges: apex (2h/3, 0), base corners
/// (-h/3, +-b/2). The two long edges have inward normals (ns, -+nt) and offset c (n . p + c = 0 on the
/// edge); the distance to the nearer of them is ns s + c - nt |t|. The base edge has inward normal +u:
/// distance s + h/3. The coverage is f = clamp(0.5 + d / 1.2, 0, 1) of the signed distance
/// d = min(edge distances); the ramp is folded into the single-precision coefficients.
struct TriangleShape {
  float ns, nt, c, k, base;

  TriangleShape(double h, double b) {
    const double ls = std::hypot(h, 0.5 * b);
    const double n_s = -0.5 * b / ls, n_t = h / ls;
    const double offset = -(n_s * (2.0 * h / 3.0));
    k = static_cast<float>(1.0 / 1.2);
    ns = static_cast<float>(n_s) * k;
    nt = static_cast<float>(n_t) * k;
    c = static_cast<float>(0.5 + offset / 1.2);
    base = static_cast<float>(0.5 + h / 3.0 / 1.2);
  }
};

/// A heading with its cosine and sine; turning it by a fixed angle needs no trigonometric call.
struct Heading {
  double theta, ux, uy;

  /// Turned by d, with cd = cos d and sd = sin d.
  Heading turned(double d, double cd, double sd) const { return {theta + d, ux * cd - uy * sd, uy * cd + ux * sd}; }
};

/// Sum of squared differences between the weights and the coverage of the ideal triangle with its
/// barycentre at (cx, cy), pointing along u. Single precision, four pixels at a time (coordinates
/// are relative to the ROI, so well within float's resolution).
double templateCost(const PixelArrays& pix, const TriangleShape& shape, double cx, double cy, const Heading& u) {
  // Marker coordinates of pixel (x, y): s = x ux + y uy + s0, t = y ux - x uy + t0.
  const double s0 = -(cx * u.ux + cy * u.uy), t0 = -(cy * u.ux - cx * u.uy);
  const cv::v_float32x4 vux = cv::v_setall_f32(static_cast<float>(u.ux)),
                        vuy = cv::v_setall_f32(static_cast<float>(u.uy));
  const cv::v_float32x4 vs0 = cv::v_setall_f32(static_cast<float>(s0)), vt0 = cv::v_setall_f32(static_cast<float>(t0));
  const cv::v_float32x4 vns = cv::v_setall_f32(shape.ns), vnt = cv::v_setall_f32(shape.nt);
  const cv::v_float32x4 vc = cv::v_setall_f32(shape.c), vb = cv::v_setall_f32(shape.base);
  const cv::v_float32x4 vk = cv::v_setall_f32(shape.k);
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
  return cv::v_reduce_sum(acc);
}

}  // namespace

// Angles are kept as turns of the axis vector (no trigonometric call but the final sub-bracket turn).
Vec2 refineHeading(const PixelArrays& pix, double cx, double cy, Vec2 axis, double h, double b) {
  const double pi = 3.14159265358979323846;
  const TriangleShape shape(h, b);
  Heading u{0.0, axis.x, axis.y};  // theta: the turn from the axis
  double c0 = templateCost(pix, shape, cx, cy, u);
  const Heading flipped{pi, -u.ux, -u.uy};
  const double cf = templateCost(pix, shape, cx, cy, flipped);
  if (cf < c0) {
    u = flipped;
    c0 = cf;
  }
  // One parabolic interpolation on a 3 deg bracket, walking the bracket (at most a few steps) when
  // the minimum lies outside it. (A second round on a 0.75 deg bracket cost three more evaluations and
  // made the replay heading RMSE worse, not better: so close to the minimum the cost is dominated by
  // the pixel quantisation of the weights, and the narrow parabola fits that noise.)
  const double d = 3.0 * pi / 180.0, cd = std::cos(d), sd = std::sin(d);
  double cm = templateCost(pix, shape, cx, cy, u.turned(-d, cd, -sd));
  double cp = templateCost(pix, shape, cx, cy, u.turned(d, cd, sd));
  for (int walk = 0; walk < 4 && (cm < c0 || cp < c0); ++walk) {
    if (cm < cp) {
      u = u.turned(-d, cd, -sd);
      cp = c0;
      c0 = cm;
      cm = templateCost(pix, shape, cx, cy, u.turned(-d, cd, -sd));
    } else {
      u = u.turned(d, cd, sd);
      cm = c0;
      c0 = cp;
      cp = templateCost(pix, shape, cx, cy, u.turned(d, cd, sd));
    }
  }
  const double denom = cm - 2.0 * c0 + cp;
  if (!(denom > 1e-12)) return {u.ux, u.uy};
  const double delta = std::clamp(0.5 * d * (cm - cp) / denom, -d, d);
  const Heading refined = u.turned(delta, std::cos(delta), std::sin(delta));
  return {refined.ux, refined.uy};
}

Vec2 momentsHeading(const CentralMoments& mo, double hb) {
  const double phi = 0.5 * std::atan2(2.0 * mo.mu11, mo.mu20 - mo.mu02);
  double ux = std::cos(phi), uy = std::sin(phi);
  if (hb * hb * 24.0 / 18.0 < 1.0) {  // a squat triangle: height is the minor axis
    std::swap(ux, uy);
    ux = -ux;
  }
  // Third moment along the axis: sum of w ((x - cx) ux + (y - cy) uy)^3.
  const double m3 =
      ux * ux * ux * mo.mu30 + 3.0 * ux * ux * uy * mo.mu21 + 3.0 * ux * uy * uy * mo.mu12 + uy * uy * uy * mo.mu03;
  if (m3 < 0) return {-ux, -uy};
  return {ux, uy};
}

CornerFit fitCorners(const PixelArrays& pix, std::size_t used, int w, int h, double base_px, double height_px) {
  CornerFit out;
  cv::Mat weight_image = cv::Mat::zeros(h, w, CV_32F);
  for (std::size_t k = 0; k < used; ++k) {
    if (pix.x[k] >= static_cast<float>(w) || pix.y[k] >= static_cast<float>(h)) continue;  // dropped (kFarAway)
    weight_image.at<float>(static_cast<int>(pix.y[k]), static_cast<int>(pix.x[k])) = std::clamp(pix.w[k], 0.0f, 1.0f);
  }
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(weight_image, corners, 3, 0.05, std::max(2.0, 0.5 * base_px), cv::noArray(), 3, false);
  if (corners.size() != 3) {
    out.reason = "corner detector did not find three corners";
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
  if (!(len > 0.3 * height_px)) {
    out.reason = "corner triangle is degenerate";
    return out;
  }
  out.barycentre_px = {bc.x, bc.y};
  out.heading_px = {dir.x / len, dir.y / len};
  return out;
}

}  // namespace morepucks::vision::detail
