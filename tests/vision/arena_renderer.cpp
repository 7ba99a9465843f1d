// SPDX-License-Identifier: GPL-3.0-or-later
#include "arena_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace morepucks::vision::test {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kSuper = 8;  // supersampling of the robots (per axis)
constexpr double kSide = 0.06, kBase = 0.028, kHeight = 0.036, kBody = 0.035;

struct PaletteEntry {
  const char* name;
  double r, g, b;
  bool white;
};
// Twelve colours a lab can buy, with three close pairs (orange/brown, blue/navy, magenta/purple).
const PaletteEntry kWide[12] = {
    {"red", 205, 40, 40, true},      {"green", 45, 155, 60, true},    {"blue", 45, 72, 198, true},
    {"yellow", 228, 204, 40, false}, {"magenta", 200, 50, 172, true}, {"cyan", 50, 180, 192, false},
    {"orange", 226, 128, 30, false}, {"purple", 112, 44, 140, true},  {"lime", 150, 210, 55, false},
    {"brown", 128, 80, 44, true},    {"pink", 235, 140, 170, false},  {"navy", 24, 34, 104, true}};
const PaletteEntry kSeparated[8] = {{"red", 210, 45, 40, true},      {"green", 40, 165, 70, true},
                                    {"blue", 40, 80, 205, true},     {"yellow", 230, 210, 45, false},
                                    {"magenta", 205, 55, 180, true}, {"cyan", 45, 185, 200, false},
                                    {"orange", 232, 130, 35, false}, {"lime", 160, 225, 60, false}};

cv::Matx33d rotation(double ax, double ay, double az) {
  const cv::Matx33d rx(1, 0, 0, 0, std::cos(ax), -std::sin(ax), 0, std::sin(ax), std::cos(ax));
  const cv::Matx33d ry(std::cos(ay), 0, std::sin(ay), 0, 1, 0, -std::sin(ay), 0, std::cos(ay));
  const cv::Matx33d rz(std::cos(az), -std::sin(az), 0, std::sin(az), std::cos(az), 0, 0, 0, 1);
  return rx * ry * rz;
}

/// The edges of a polygon in the arena plane at height z, each split into `per_edge` pieces (the
/// lens bends straight edges slightly).
std::vector<cv::Point3d> densePolygon(const std::vector<cv::Point2d>& corners, double z, int per_edge) {
  std::vector<cv::Point3d> out;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const cv::Point2d a = corners[i], b = corners[(i + 1) % corners.size()];
    for (int s = 0; s < per_edge; ++s) {
      const double t = static_cast<double>(s) / per_edge;
      out.emplace_back(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), z);
    }
  }
  return out;
}

/// Fills an image polygon (OpenCV pixel convention) into an image supersampled `scale` times whose
/// origin is at image point `origin`.
void fillScaled(cv::Mat& img, const std::vector<cv::Point2d>& poly, cv::Point2d origin, int scale,
                const cv::Scalar& colour) {
  constexpr int kShift = 8;
  std::vector<cv::Point> pts;
  for (const auto& p : poly) {
    // Continuous image coordinate p + 0.5; supersampled pixel centres at integers.
    const double x = (p.x + 0.5 - origin.x) * scale - 0.5, y = (p.y + 0.5 - origin.y) * scale - 0.5;
    pts.emplace_back(static_cast<int>(std::lround(x * (1 << kShift))),
                     static_cast<int>(std::lround(y * (1 << kShift))));
  }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, colour, cv::LINE_8, kShift);
}
}  // namespace

ArenaRenderer::ArenaRenderer(const SceneConditions& c) : c_(c) {
  const int n = std::min(c.robots, c.wide_palette ? 12 : 8);
  for (int i = 0; i < n; ++i) {
    const PaletteEntry& p = c.wide_palette ? kWide[i] : kSeparated[i];
    robots_.push_back({i + 1, std::string("epuck-") + p.name, {p.r, p.g, p.b}, p.white});
  }
  const double s = c.width_px / 640.0;
  k_ = cv::Matx33d(492.0 * s, 0, c.width_px / 2.0 - 0.5 + 3.0 * s, 0, 492.0 * s, c.height_px / 2.0 - 0.5 - 2.0 * s, 0,
                   0, 1);
  dist_ = {-0.08, 0.02, 0.0005, -0.0003, 0.0};
  camera_m_ = cv::Vec3d(1.012, 0.737, 1.7);
  // World (arena: x right, y up, z up) to camera (x right, y down, z forward = down), slightly tilted.
  const cv::Matx33d r = rotation(0.02, -0.015, 0.01) * cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);
  cv::Rodrigues(r, rvec_);
  tvec_ = -(r * camera_m_);
  // Background: dark floor, light arena (supersampled once).
  cv::Mat big(c.height_px * 4, c.width_px * 4, CV_8UC3, cv::Scalar(52, 55, 55));
  const auto arena = project(densePolygon({{0, 0}, {2.0, 0}, {2.0, 1.5}, {0, 1.5}}, 0.0, 64));
  fillScaled(big, arena, {0, 0}, 4, cv::Scalar(196, 200, 202));
  cv::resize(big, background_, cv::Size(c.width_px, c.height_px), 0, 0, cv::INTER_AREA);
  background_.convertTo(background_, CV_32FC3);
  cv::Mat field(background_.size(), CV_32F);
  for (int y = 0; y < field.rows; ++y) {
    for (int x = 0; x < field.cols; ++x) field.at<float>(y, x) = static_cast<float>(light(x + 0.5, y + 0.5, 0));
  }
  cv::merge(std::vector<cv::Mat>{field, field, field}, static_field_);
  cv::RNG rng(c.seed);
  for (int i = 0; i < n; ++i) {
    const int col = i % 4, row = i / 4;
    const double speed = rng.uniform(0.35, 0.8) * (rng.uniform(0, 2) == 0 ? -1.0 : 1.0);
    paths_.push_back({0.25 + 0.5 * col, 0.25 + 0.5 * row, rng.uniform(0.07, 0.13), speed, rng.uniform(0.0, 2 * kPi)});
  }
}

std::vector<cv::Point2d> ArenaRenderer::project(const std::vector<cv::Point3d>& pts) const {
  std::vector<cv::Point2d> out;
  cv::projectPoints(pts, rvec_, tvec_, cv::Mat(k_), dist_, out);
  return out;
}

TruePose ArenaRenderer::pose(int robot, int k) const {
  const auto& p = paths_[static_cast<std::size_t>(robot)];
  const double t = k / c_.fps, a = p[4] + p[3] * t;
  TruePose out;
  out.frame = k;
  out.id = robots_[static_cast<std::size_t>(robot)].id;
  out.x_m = p[0] + p[2] * std::cos(a);
  out.y_m = p[1] + p[2] * std::sin(a);
  // Driving along the circle, with a slow wobble of the heading (robots also turn on the spot).
  out.theta_rad = a + (p[3] > 0 ? kPi / 2 : -kPi / 2) + 0.6 * std::sin(1.3 * t + p[4]);
  out.theta_rad = std::atan2(std::sin(out.theta_rad), std::cos(out.theta_rad));
  return out;
}

double ArenaRenderer::light(double x, double y, int k) const {
  const double w = c_.width_px, h = c_.height_px;
  const double dx = (x - 0.5 * w) / (0.5 * w), dy = (y - 0.5 * h) / (0.5 * h);
  double l = (1.0 - c_.vignetting * 0.5 * (dx * dx + dy * dy)) * (1.0 + c_.gradient * (x / w - 0.5));
  if (k >= c_.frames / 2) l *= 1.0 - c_.drop;
  if (c_.shadow > 0) {
    const double sx = (-0.2 + 1.4 * k / std::max(1, c_.frames - 1)) * w, sy = 0.45 * h, sigma = 0.3 * w;
    l *= 1.0 - c_.shadow * std::exp(-((x - sx) * (x - sx) + (y - sy) * (y - sy)) / (2 * sigma * sigma));
  }
  return l;
}

std::vector<cv::Point2d> ArenaRenderer::handPolygon(int k) const {
  const int k0 = c_.frames / 4, k1 = 3 * c_.frames / 4;
  if (!c_.hand || k < k0 || k > k1) return {};
  const double t = static_cast<double>(k - k0) / std::max(1, k1 - k0);
  const double w = c_.width_px, h = c_.height_px;
  const cv::Point2d centre((-0.1 + 1.2 * t) * w, (0.55 - 0.15 * t) * h);
  std::vector<cv::Point2d> poly;
  for (int a = 0; a < 24; ++a) {  // palm
    const double phi = 2 * kPi * a / 24;
    poly.emplace_back(centre.x + 0.08 * w * std::cos(phi), centre.y + 0.06 * w * std::sin(phi));
  }
  return poly;
}

cv::Mat ArenaRenderer::render(int k, std::vector<TruePose>& truth) const {
  std::vector<TruePose> poses;
  for (std::size_t i = 0; i < robots_.size(); ++i) poses.push_back(pose(static_cast<int>(i), k));
  return renderPoses(k, poses, truth);
}

cv::Mat ArenaRenderer::renderAt(int k, const std::vector<TruePose>& poses) const {
  std::vector<TruePose> truth;
  return renderPoses(k, poses, truth);
}

cv::Mat ArenaRenderer::renderPoses(int k, const std::vector<TruePose>& poses, std::vector<TruePose>& truth) const {
  cv::Mat frame = background_.clone();
  const double z = c_.marker_height_m;
  const auto hand = handPolygon(k);
  cv::Mat hand_mask = cv::Mat::zeros(c_.height_px, c_.width_px, CV_8U);
  if (!hand.empty()) {
    fillScaled(hand_mask, hand, {0, 0}, 1, cv::Scalar(255));
    cv::dilate(hand_mask, hand_mask, cv::Mat(), cv::Point(-1, -1), 2);
  }
  truth.clear();
  for (TruePose p : poses) {
    const auto robot =
        std::find_if(robots_.begin(), robots_.end(), [&](const RenderedRobot& r) { return r.id == p.id; });
    if (robot == robots_.end()) throw std::invalid_argument("ArenaRenderer: no robot " + std::to_string(p.id));
    const std::size_t i = static_cast<std::size_t>(robot - robots_.begin());
    p.frame = k;
    const cv::Point2d u(std::cos(p.theta_rad), std::sin(p.theta_rad)), v(-u.y, u.x), c(p.x_m, p.y_m);
    std::vector<cv::Point2d> body;
    for (int a = 0; a < 32; ++a) {
      body.emplace_back(c + kBody * cv::Point2d(std::cos(a * kPi / 16), std::sin(a * kPi / 16)));
    }
    const double hs = 0.5 * kSide;
    const std::vector<cv::Point2d> square = {c + hs * (u + v), c + hs * (-u + v), c + hs * (-u - v), c + hs * (u - v)};
    const std::vector<cv::Point2d> tri = {c + (2.0 * kHeight / 3.0) * u, c - (kHeight / 3.0) * u + (0.5 * kBase) * v,
                                          c - (kHeight / 3.0) * u - (0.5 * kBase) * v};
    const auto body_px = project(densePolygon(body, z, 1));
    const auto square_px = project(densePolygon(square, z, 6));
    const auto tri_px = project(densePolygon(tri, z, 6));
    cv::Rect box = cv::boundingRect(std::vector<cv::Point2f>(body_px.begin(), body_px.end()));
    box = cv::Rect(box.x - 2, box.y - 2, box.width + 4, box.height + 4) & cv::Rect(0, 0, c_.width_px, c_.height_px);
    const cv::Point2d origin(box.x, box.y);
    cv::Mat col = cv::Mat::zeros(box.height * kSuper, box.width * kSuper, CV_8UC3);
    cv::Mat alpha = cv::Mat::zeros(col.size(), CV_8U);
    const auto& rgb = robots_[i].rgb;
    const double tri_level = robots_[i].white_triangle ? 238 : 22;
    fillScaled(col, body_px, origin, kSuper, cv::Scalar(42, 42, 45));
    fillScaled(alpha, body_px, origin, kSuper, cv::Scalar(255));
    fillScaled(col, square_px, origin, kSuper, cv::Scalar(rgb[2], rgb[1], rgb[0]));
    fillScaled(col, tri_px, origin, kSuper, cv::Scalar(tri_level, tri_level, tri_level));
    cv::Mat col_small, alpha_small;
    cv::resize(col, col_small, box.size(), 0, 0, cv::INTER_AREA);
    cv::resize(alpha, alpha_small, box.size(), 0, 0, cv::INTER_AREA);
    for (int y = 0; y < box.height; ++y) {
      for (int x = 0; x < box.width; ++x) {
        const float a = alpha_small.at<std::uint8_t>(y, x) / 255.0f;
        cv::Vec3f& dst = frame.at<cv::Vec3f>(box.y + y, box.x + x);
        const cv::Vec3b& s = col_small.at<cv::Vec3b>(y, x);
        for (int ch = 0; ch < 3; ++ch) dst[ch] = dst[ch] * (1.0f - a) + static_cast<float>(s[ch]);
      }
    }
    if (!hand.empty()) {  // within the robot's box only
      cv::Mat sq = cv::Mat::zeros(box.size(), CV_8U), tr = sq.clone();
      fillScaled(sq, square_px, origin, 1, cv::Scalar(255));
      fillScaled(tr, tri_px, origin, 1, cv::Scalar(255));
      const cv::Mat hand_box = hand_mask(box);
      p.partly = cv::countNonZero(sq & hand_box) > 0;
      p.visible = !p.partly;
      // A third of the triangle covered: hidden (a marker measured from less would be a guess).
      if (3 * cv::countNonZero(tr & hand_box) > cv::countNonZero(tr)) p.partly = false;
    }
    truth.push_back(p);
  }
  if (!hand.empty()) {
    cv::Mat hand_fill = cv::Mat::zeros(hand_mask.size(), CV_8U);
    fillScaled(hand_fill, hand, {0, 0}, 1, cv::Scalar(255));
    frame.setTo(cv::Scalar(128, 155, 205), hand_fill);
  }
  if (c_.shadow > 0) {
    cv::Mat field(frame.size(), CV_32F);
    for (int y = 0; y < field.rows; ++y) {
      for (int x = 0; x < field.cols; ++x) field.at<float>(y, x) = static_cast<float>(light(x + 0.5, y + 0.5, k));
    }
    cv::Mat field3;
    cv::merge(std::vector<cv::Mat>{field, field, field}, field3);
    frame = frame.mul(field3);
  } else {  // the static field times the global level
    frame = frame.mul(static_field_, light(0.5 * c_.width_px, 0.5 * c_.height_px, k) /
                                         light(0.5 * c_.width_px, 0.5 * c_.height_px, 0));
  }
  if (c_.blur_sigma_px > 0) cv::GaussianBlur(frame, frame, cv::Size(0, 0), c_.blur_sigma_px);
  if (c_.noise_sigma > 0) {
    cv::Mat noise(frame.size(), CV_32FC3);
    cv::RNG rng(c_.seed * 7919u + static_cast<unsigned>(k));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, c_.noise_sigma);
    frame += noise;
  }
  cv::Mat out;
  frame.convertTo(out, CV_8UC3);
  return out;
}

std::string ArenaRenderer::configJson() const {
  // Colours as calibrate measures them: the marker pixels away from the edges and the triangle,
  // pooled over three frames (robots at other places in the light field).
  std::vector<std::array<double, 6>> sums(robots_.size(), {0, 0, 0, 0, 0, 0});
  std::vector<double> counts(robots_.size(), 0);
  std::vector<TruePose> truth;
  for (int k : {0, c_.frames / 3, 2 * c_.frames / 3}) {
    const cv::Mat frame = render(k, truth);
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      const TruePose& p = truth[i];
      if (!p.visible) continue;
      const cv::Point2d u(std::cos(p.theta_rad), std::sin(p.theta_rad)), v(-u.y, u.x), c(p.x_m, p.y_m);
      const double hs = 0.5 * kSide - 0.006;
      const std::vector<cv::Point2d> square = {c + hs * (u + v), c + hs * (-u + v), c + hs * (-u - v),
                                               c + hs * (u - v)};
      const std::vector<cv::Point2d> tri = {c + (2.0 * kHeight / 3.0 + 0.008) * u,
                                            c - (kHeight / 3.0 + 0.006) * u + (0.5 * kBase + 0.008) * v,
                                            c - (kHeight / 3.0 + 0.006) * u - (0.5 * kBase + 0.008) * v};
      const auto square_px = project(densePolygon(square, c_.marker_height_m, 4));
      cv::Rect box = cv::boundingRect(std::vector<cv::Point2f>(square_px.begin(), square_px.end()));
      box = cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & cv::Rect(0, 0, frame.cols, frame.rows);
      const cv::Point2d origin(box.x, box.y);
      cv::Mat sq = cv::Mat::zeros(box.size(), CV_8U), tr = sq.clone();
      fillScaled(sq, square_px, origin, 1, cv::Scalar(255));
      fillScaled(tr, project(densePolygon(tri, c_.marker_height_m, 4)), origin, 1, cv::Scalar(255));
      const cv::Mat ring = sq & ~tr;
      for (int y = 0; y < box.height; ++y) {
        for (int x = 0; x < box.width; ++x) {
          if (ring.at<std::uint8_t>(y, x) == 0) continue;
          const cv::Vec3b px = frame.at<cv::Vec3b>(box.y + y, box.x + x);
          for (int ch = 0; ch < 3; ++ch) {
            const double value = px[2 - ch];  // R, G, B
            sums[i][static_cast<std::size_t>(ch)] += value;
            sums[i][static_cast<std::size_t>(ch) + 3] += value * value;
          }
          counts[i] += 1;
        }
      }
    }
  }
  std::vector<cv::Point3d> corners3 = {{0, 0, 0}, {2.0, 0, 0}, {2.0, 1.5, 0}, {0, 1.5, 0}};
  const auto corners = project(corners3);
  std::string out = fmt::format(
      R"({{"arena": {{"width_m": 2.0, "height_m": 1.5, "image_corners_px": [[{:.3f}, {:.3f}], [{:.3f}, {:.3f}], [{:.3f}, {:.3f}], [{:.3f}, {:.3f}]]}},
  "camera": {{"width_px": {}, "height_px": {}, "fps": {}, "height_m": {:.4f}, "nadir_m": [{:.4f}, {:.4f}],
              "camera_matrix": [[{:.4f}, 0, {:.4f}], [0, {:.4f}, {:.4f}], [0, 0, 1]], "distortion": [{}, {}, {}, {}, {}]}},
  "marker": {{"side_m": {}, "triangle_base_m": {}, "triangle_height_m": {}, "height_m": {}}},
  "robots": [)",
      corners[0].x + 0.5, corners[0].y + 0.5, corners[1].x + 0.5, corners[1].y + 0.5, corners[2].x + 0.5,
      corners[2].y + 0.5, corners[3].x + 0.5, corners[3].y + 0.5, c_.width_px, c_.height_px, c_.fps, camera_m_[2],
      camera_m_[0], camera_m_[1], k_(0, 0), k_(0, 2), k_(1, 1), k_(1, 2), dist_[0], dist_[1], dist_[2], dist_[3],
      dist_[4], kSide, kBase, kHeight, c_.marker_height_m);
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const double n = std::max(1.0, counts[i]);
    double mean[3], sd[3];
    for (std::size_t ch = 0; ch < 3; ++ch) {
      mean[ch] = sums[i][ch] / n;
      sd[ch] = std::sqrt(std::max(0.0, sums[i][ch + 3] / n - mean[ch] * mean[ch]));
    }
    out += fmt::format(
        R"({}{{"id": {}, "name": "{}", "triangle": "{}", "color": {{"mean": [{:.1f}, {:.1f}, {:.1f}], "std": [{:.1f}, {:.1f}, {:.1f}]}}}})",
        i == 0 ? "" : ", ", robots_[i].id, robots_[i].name, robots_[i].white_triangle ? "white" : "black", mean[0],
        mean[1], mean[2], sd[0], sd[1], sd[2]);
  }
  out += "]}\n";
  return out;
}

}  // namespace morepucks::vision::test
