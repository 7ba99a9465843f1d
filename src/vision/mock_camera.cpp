// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/mock_camera.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace morepucks::vision {

namespace {
constexpr int kSuper = 4;                   // supersampling factor for markers
constexpr double kBodyRadiusM = 0.035;      // e-puck body under the marker
const cv::Scalar kFloorBgr(225, 232, 236);  // white arena
const cv::Scalar kOutsideBgr(60, 64, 70);   // floor outside the arena
const cv::Scalar kBodyBgr(40, 40, 42);

cv::Scalar rgbToBgr(const Rgb& c) {
  return cv::Scalar(c[2], c[1], c[0]);
}

/// Converts an OpenCV pixel point to fixed-point coordinates of the supersampled patch at `origin`.
cv::Point toPatch(Vec2 px, cv::Point origin, int shift) {
  const double s = kSuper * (1 << shift);
  // Pixel centre k of the frame covers [k-0.5, k+0.5); in the patch that is [kSuper*(k-ox), ...).
  return {static_cast<int>(std::lround((px.x - origin.x + 0.5) * s - 0.5 * (1 << shift))),
          static_cast<int>(std::lround((px.y - origin.y + 0.5) * s - 0.5 * (1 << shift)))};
}
}  // namespace

MockCamera::MockCamera(VisionConfig config) : config_(std::move(config)), calibration_(config_) {
  const int w = config_.camera.width_px, h = config_.camera.height_px;
  background_ = cv::Mat(h, w, CV_8UC3, kOutsideBgr);
  // Arena floor: supersampled quad for clean edges.
  cv::Mat big(h * 2, w * 2, CV_8UC3, kOutsideBgr);
  std::vector<cv::Point> quad;
  const double W = config_.arena.width_m, H = config_.arena.height_m;
  for (const Vec2 p : {Vec2{0, 0}, Vec2{W, 0}, Vec2{W, H}, Vec2{0, H}}) {
    const Vec2 q = calibration_.toImage(p, 0.0);
    quad.emplace_back(static_cast<int>(std::lround((q.x + 0.5) * 2 * 16 - 8)),
                      static_cast<int>(std::lround((q.y + 0.5) * 2 * 16 - 8)));
  }
  cv::fillConvexPoly(big, quad, kFloorBgr, cv::LINE_8, 4);
  cv::resize(big, background_, background_.size(), 0, 0, cv::INTER_AREA);
}

cv::Mat MockCamera::render(const std::vector<MarkerPose>& robots, const RenderEffects& fx) const {
  cv::Mat frame = background_.clone();
  const double hm = config_.marker.height_m;
  const double side = config_.marker.side_m, tb = config_.marker.triangle_base_m, th = config_.marker.triangle_height_m;
  constexpr int kShift = 4;
  for (const auto& r : robots) {
    const int idx = config_.indexOf(r.id);
    if (idx < 0) continue;
    const auto& rc = config_.robots[static_cast<std::size_t>(idx)];
    const double c = std::cos(r.pose.theta_rad), s = std::sin(r.pose.theta_rad);
    auto world = [&](double u, double v) {  // marker frame (u along heading) -> arena
      return Vec2{r.pose.x_m + c * u - s * v, r.pose.y_m + s * u + c * v};
    };
    // Body disc (at floor + half the marker height) and marker polygons, in pixels.
    std::vector<Vec2> body, square, tri;
    for (int k = 0; k < 48; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / 48.0;
      body.push_back(calibration_.toImage(world(kBodyRadiusM * std::cos(a), kBodyRadiusM * std::sin(a)), 0.9 * hm));
    }
    const double hs = 0.5 * side;
    for (const auto& [u, v] : {std::pair{hs, hs}, {-hs, hs}, {-hs, -hs}, {hs, -hs}}) {
      square.push_back(calibration_.toImage(world(u, v), hm));
    }
    tri.push_back(calibration_.toImage(world(2.0 * th / 3.0, 0.0), hm));
    tri.push_back(calibration_.toImage(world(-th / 3.0, 0.5 * tb), hm));
    tri.push_back(calibration_.toImage(world(-th / 3.0, -0.5 * tb), hm));

    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto& p : body) {
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    for (const auto& p : square) {
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    cv::Rect box(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2,
                 static_cast<int>(std::ceil(x1 - x0)) + 5, static_cast<int>(std::ceil(y1 - y0)) + 5);
    box &= cv::Rect(0, 0, frame.cols, frame.rows);
    if (box.empty()) continue;
    cv::Mat patch;
    cv::resize(frame(box), patch, cv::Size(box.width * kSuper, box.height * kSuper), 0, 0, cv::INTER_NEAREST);
    auto poly = [&](const std::vector<Vec2>& pts, const cv::Scalar& color) {
      std::vector<cv::Point> q;
      q.reserve(pts.size());
      for (const auto& p : pts) q.push_back(toPatch(p, box.tl(), kShift));
      cv::fillPoly(patch, std::vector<std::vector<cv::Point>>{q}, color, cv::LINE_8, kShift);
    };
    poly(body, kBodyBgr);
    poly(square, rgbToBgr(rc.color.mean));
    poly(tri, rc.triangle == TriangleShade::white ? cv::Scalar(238, 240, 242) : cv::Scalar(22, 20, 20));
    cv::resize(patch, frame(box), box.size(), 0, 0, cv::INTER_AREA);
  }
  for (const auto& o : fx.occluders) {
    const Vec2 c = calibration_.toImage(o.center_m, o.height_m);
    const double sx = o.radii_m.x * calibration_.pixelsPerMetre(), sy = o.radii_m.y * calibration_.pixelsPerMetre();
    cv::ellipse(frame, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)),
                cv::Size(static_cast<int>(sx), static_cast<int>(sy)), -o.angle_rad * 180.0 / 3.14159265358979323846, 0,
                360, o.bgr, cv::FILLED, cv::LINE_AA);
  }
  if (fx.gain != 1.0 || fx.vignetting > 0.0) {
    cv::Mat f;
    frame.convertTo(f, CV_32FC3);
    const double cx = 0.5 * (frame.cols - 1), cy = 0.5 * (frame.rows - 1), r2max = cx * cx + cy * cy;
    for (int y = 0; y < f.rows; ++y) {
      auto* row = f.ptr<cv::Vec3f>(y);
      for (int x = 0; x < f.cols; ++x) {
        const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2max;
        row[x] *= static_cast<float>(fx.gain * (1.0 - fx.vignetting * r2));
      }
    }
    f.convertTo(frame, CV_8UC3);
  }
  if (fx.blur_sigma_px > 0.0) cv::GaussianBlur(frame, frame, cv::Size(), fx.blur_sigma_px);
  if (fx.noise_sigma > 0.0) {
    cv::Mat noise(frame.size(), CV_16SC3);
    cv::RNG rng(fx.noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, fx.noise_sigma);
    cv::Mat f16;
    frame.convertTo(f16, CV_16SC3);
    f16 += noise;
    f16.convertTo(frame, CV_8UC3);
  }
  return frame;
}

}  // namespace morepucks::vision
