// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/calibration.hpp"

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
// Detections use OpenCV's convention (centre of pixel (0,0) at (0,0)); config corners use continuous
// image coordinates in which pixel (0,0) covers [0,1) x [0,1), i.e. its centre is at (0.5, 0.5).
constexpr double kPixelOffset = 0.5;
Vec2 apply(const cv::Matx33d& h, Vec2 p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}
}  // namespace

Calibration::Calibration(const VisionConfig& config)
    : camera_height_m_(config.camera.height_m),
      nadir_m_(config.camera.nadir_m),
      marker_height_m_(config.marker.height_m) {
  if (config.camera.camera_matrix) {
    has_lens_ = true;
    const auto& k = *config.camera.camera_matrix;
    camera_matrix_ = cv::Matx33d(k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8]);
    distortion_ = config.camera.distortion;
  }
  const double w = config.arena.width_m, h = config.arena.height_m;
  const std::vector<cv::Point2d> floor_d = {{0.0, 0.0}, {w, 0.0}, {w, h}, {0.0, h}};
  std::vector<cv::Point2d> img_d;
  std::vector<cv::Point2f> image;
  for (const auto& c : config.image_corners_px) {
    const Vec2 u = undistort(c - Vec2{kPixelOffset, kPixelOffset}) + Vec2{kPixelOffset, kPixelOffset};
    img_d.emplace_back(u.x, u.y);
    image.emplace_back(static_cast<float>(u.x), static_cast<float>(u.y));
  }
  // Exact homography through the four correspondences (8x8 linear system, double precision).
  cv::Matx<double, 8, 8> a = cv::Matx<double, 8, 8>::zeros();
  cv::Matx<double, 8, 1> rhs;
  for (int i = 0; i < 4; ++i) {
    const double u = img_d[i].x, v = img_d[i].y, x = floor_d[i].x, y = floor_d[i].y;
    const double r0[8] = {u, v, 1, 0, 0, 0, -u * x, -v * x};
    const double r1[8] = {0, 0, 0, u, v, 1, -u * y, -v * y};
    for (int k = 0; k < 8; ++k) {
      a(2 * i, k) = r0[k];
      a(2 * i + 1, k) = r1[k];
    }
    rhs(2 * i) = x;
    rhs(2 * i + 1) = y;
  }
  cv::Matx<double, 8, 1> sol;
  const bool solved = cv::solve(a, rhs, sol, cv::DECOMP_LU);
  const cv::Matx33d hm(sol(0), sol(1), sol(2), sol(3), sol(4), sol(5), sol(6), sol(7), 1.0);
  MOREPUCKS_THROW_UNLESS(solved && std::abs(cv::determinant(hm)) > 1e-18, "degenerate arena corners: no homography");
  image_to_floor_ = hm;
  floor_to_image_ = image_to_floor_.inv();
  const double area_px = std::abs(cv::contourArea(image));
  pixels_per_m_ = std::sqrt(area_px / (w * h));
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 back = toImage({floor_d[i].x, floor_d[i].y}, 0.0) + Vec2{kPixelOffset, kPixelOffset};
    residual_px_ = std::max(residual_px_, distance(back, config.image_corners_px[i]));
  }
}

Vec2 Calibration::undistort(Vec2 pixel) const {
  if (!has_lens_) return pixel;
  std::vector<cv::Point2d> in{{pixel.x, pixel.y}}, out;
  cv::undistortPoints(in, out, cv::Mat(camera_matrix_), distortion_, cv::noArray(), cv::Mat(camera_matrix_),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  return {out[0].x, out[0].y};
}

Vec2 Calibration::distort(Vec2 pixel) const {
  if (!has_lens_) return pixel;
  const cv::Matx33d& k = camera_matrix_;
  const std::vector<cv::Point3d> obj{{(pixel.x - k(0, 2)) / k(0, 0), (pixel.y - k(1, 2)) / k(1, 1), 1.0}};
  std::vector<cv::Point2d> out;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(k), distortion_, out);
  return {out[0].x, out[0].y};
}

Vec2 Calibration::floorProjection(Vec2 arena_m, double height_m) const {
  const double s = camera_height_m_ / (camera_height_m_ - height_m);
  return nadir_m_ + (arena_m - nadir_m_) * s;
}

Vec2 Calibration::toArena(Vec2 pixel) const {
  const Vec2 floor = apply(image_to_floor_, undistort(pixel) + Vec2{kPixelOffset, kPixelOffset});
  const double s = (camera_height_m_ - marker_height_m_) / camera_height_m_;
  return nadir_m_ + (floor - nadir_m_) * s;
}

Vec2 Calibration::toImage(Vec2 arena_m, double height_m) const {
  return distort(apply(floor_to_image_, floorProjection(arena_m, height_m)) - Vec2{kPixelOffset, kPixelOffset});
}

double Calibration::headingToArena(Vec2 pixel, Vec2 dir_px) const {
  const double n = norm(dir_px);
  if (!(n > 0.0)) return std::nan("");
  if (!has_lens_) {
    // The direction through the derivative of the floor homography at the pixel (the parallax
    // correction scales about the nadir and keeps directions): exact, and one projection instead of
    // the two a finite difference needs.
    const cv::Matx33d& h = image_to_floor_;
    const double x = pixel.x + kPixelOffset, y = pixel.y + kPixelOffset;
    const double w = h(2, 0) * x + h(2, 1) * y + h(2, 2);
    const double fx = (h(0, 0) * x + h(0, 1) * y + h(0, 2)) / w, fy = (h(1, 0) * x + h(1, 1) * y + h(1, 2)) / w;
    const double dx = (h(0, 0) - fx * h(2, 0)) * dir_px.x + (h(0, 1) - fx * h(2, 1)) * dir_px.y;
    const double dy = (h(1, 0) - fy * h(2, 0)) * dir_px.x + (h(1, 1) - fy * h(2, 1)) * dir_px.y;
    return std::atan2(dy / w, dx / w);
  }
  const Vec2 step = dir_px * (2.0 / n);
  const Vec2 a = toArena(pixel - step), b = toArena(pixel + step);
  return std::atan2(b.y - a.y, b.x - a.x);
}

}  // namespace morepucks::vision
