// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/trajectory_plot.hpp"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/error.hpp"

namespace morepucks::log {
namespace {

cv::Scalar paletteColor(std::size_t i) {
  // A qualitative palette (BGR) that stays distinguishable for a dozen robots.
  static const cv::Scalar kColors[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                                       {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127},
                                       {34, 189, 188},  {207, 190, 23}, {0, 0, 0},       {120, 200, 90}};
  return kColors[i % (sizeof kColors / sizeof kColors[0])];
}

}  // namespace

void writeTrajectoryPlot(const std::string& path, const Arena& arena, const std::vector<TrajectorySeries>& series,
                         const std::string& title, int width_px) {
  const int margin_l = 70;
  const int margin_r = 170;
  const int margin_t = 50;
  const int margin_b = 60;
  const double scale = (width_px - margin_l - margin_r) / arena.width_m;  // px per metre
  const int plot_h = static_cast<int>(std::lround(arena.height_m * scale));
  const int height_px = plot_h + margin_t + margin_b;
  cv::Mat img(height_px, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x_m, double y_m) {
    return cv::Point(static_cast<int>(std::lround(margin_l + x_m * scale)),
                     static_cast<int>(std::lround(margin_t + (arena.height_m - y_m) * scale)));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  // grid and axes
  for (double x = 0.0; x <= arena.width_m + 1e-9; x += 0.25) {
    cv::line(img, px(x, 0), px(x, arena.height_m), cv::Scalar(230, 230, 230), 1);
    cv::putText(img, fmt::format("{:.2f}", x), px(x, 0) + cv::Point(-16, 20), font, 0.4, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  }
  for (double y = 0.0; y <= arena.height_m + 1e-9; y += 0.25) {
    cv::line(img, px(0, y), px(arena.width_m, y), cv::Scalar(230, 230, 230), 1);
    cv::putText(img, fmt::format("{:.2f}", y), px(0, y) + cv::Point(-50, 5), font, 0.4, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, px(0, arena.height_m), px(arena.width_m, 0), cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "x [m]", px(arena.width_m * 0.5, 0) + cv::Point(-20, 45), font, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "y [m]", cv::Point(8, margin_t - 12), font, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, title, cv::Point(margin_l, 30), font, 0.65, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // obstacles
  for (const auto& o : arena.obstacles) {
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      cv::circle(img, px(c->center_m.x, c->center_m.y), static_cast<int>(std::lround(c->radius_m * scale)),
                 cv::Scalar(150, 150, 150), cv::FILLED, cv::LINE_AA);
    } else {
      std::vector<cv::Point> pts;
      for (const Vec2& v : std::get<PolygonObstacle>(o).polygon.vertices) {
        pts.push_back(px(v.x, v.y));
      }
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(150, 150, 150), cv::LINE_AA);
    }
  }
  // trajectories
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    const cv::Scalar color = paletteColor(i);
    std::vector<cv::Point> pts;
    pts.reserve(s.poses.size());
    for (const auto& p : s.poses) {
      if (isFinite(p)) {
        pts.push_back(px(p.x_m, p.y_m));
      }
    }
    if (pts.empty()) {
      continue;
    }
    cv::polylines(img, pts, false, color, 2, cv::LINE_AA);
    cv::circle(img, pts.front(), 6, color, 2, cv::LINE_AA);
    const Pose2D& last = s.poses.back();
    const cv::Point tip = px(last.x_m + 0.04 * std::cos(last.theta_rad), last.y_m + 0.04 * std::sin(last.theta_rad));
    cv::arrowedLine(img, pts.back(), tip, color, 2, cv::LINE_AA, 0, 0.4);
    cv::circle(img, pts.back(), 4, color, cv::FILLED, cv::LINE_AA);
    const cv::Point legend(width_px - margin_r + 20, margin_t + 10 + static_cast<int>(i) * 22);
    cv::line(img, legend, legend + cv::Point(25, 0), color, 3, cv::LINE_AA);
    cv::putText(img, s.name.empty() ? fmt::format("robot {}", s.id.value) : s.name, legend + cv::Point(32, 5), font,
                0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw IoError(fmt::format("{}: cannot write plot: {}", path, e.what()));
  }
  if (!ok) {
    throw IoError(fmt::format("{}: cannot write plot", path));
  }
}

}  // namespace morepucks::log
