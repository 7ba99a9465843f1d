// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/trajectory_plot.hpp"

#include <algorithm>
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

// Shared geometry: thin, dashed and dark teal, unlike the filled grey obstacles and the robots'
// solid palette paths.
const cv::Scalar kGeometryColor(110, 110, 0);

/// Draws a dashed polyline (6 px dashes, 4 px gaps), continuing the dash pattern across vertices.
void drawDashed(cv::Mat& img, const std::vector<cv::Point>& pts, bool closed) {
  const double dash = 6.0;
  const double period = 10.0;
  double phase = 0.0;
  const std::size_t n = closed ? pts.size() : pts.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d a = pts[i];
    const cv::Point2d b = pts[(i + 1) % pts.size()];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    double t = 0.0;
    while (t < len) {
      const bool on = phase < dash;
      const double step = std::min((on ? dash : period) - phase, len - t);
      if (on) {
        const cv::Point2d from = a + (b - a) * (t / len);
        const cv::Point2d to = a + (b - a) * ((t + step) / len);
        cv::line(img, cv::Point(cvRound(from.x), cvRound(from.y)), cv::Point(cvRound(to.x), cvRound(to.y)),
                 kGeometryColor, 1, cv::LINE_AA);
      }
      t += step;
      phase = std::fmod(phase + step, period);
    }
  }
}

/// The points that outline a closed curve: a polyline's own vertices, else about one sample per
/// 2 px of length.
std::vector<Vec2> outline(const ClosedCurve& curve, double px_per_m) {
  if (curve.kind() == CurveKind::polyline) {
    return curve.definingPoints();
  }
  const double n = std::clamp(curve.length_m() * px_per_m / 2.0, 64.0, 4000.0);
  return curve.sample(static_cast<int>(n));
}

template <class ToPixel>
void drawGeometry(cv::Mat& img, const GeometrySet& geometry, double px_per_m, const ToPixel& px) {
  for (const auto& [name, shape] : geometry) {
    std::vector<Vec2> pts;
    if (const auto* curve = std::get_if<ClosedCurve>(&shape)) {
      pts = outline(*curve, px_per_m);
    } else if (const auto* poly = std::get_if<Polygon>(&shape)) {
      pts = poly->vertices;
    } else {
      pts = std::get<PointSet>(shape);
    }
    std::vector<cv::Point> pixels;
    pixels.reserve(pts.size());
    for (const Vec2& p : pts) {
      pixels.push_back(px(p.x, p.y));
    }
    if (std::holds_alternative<PointSet>(shape)) {
      for (const cv::Point& q : pixels) {
        cv::drawMarker(img, q, kGeometryColor, cv::MARKER_TILTED_CROSS, 9, 1, cv::LINE_AA);
      }
    } else {
      drawDashed(img, pixels, true);
    }
    cv::putText(img, name, pixels.front() + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4, kGeometryColor, 1,
                cv::LINE_AA);
  }
}

}  // namespace

namespace {

/// Above this many robots the plot draws a swarm (drawSwarm) instead of a legend of names.
constexpr std::size_t kMaxLegendRobots = 32;

/// A swarm's tracks: thin, unsmoothed, no start marks or legend (which would hide everything at
/// thousands of robots), each robot's final position a dark dot, a note where the legend goes.
template <typename ToPixel>
void drawSwarm(cv::Mat& img, const std::vector<TrajectorySeries>& series, const ToPixel& px, cv::Point note) {
  std::vector<cv::Point> pts;
  for (std::size_t i = 0; i < series.size(); ++i) {
    pts.clear();
    for (const auto& p : series[i].poses) {
      if (isFinite(p)) {
        pts.push_back(px(p.x_m, p.y_m));
      }
    }
    if (pts.size() > 1) {
      cv::polylines(img, pts, false, paletteColor(i), 1, cv::LINE_8);
    }
  }
  for (const auto& s : series) {
    if (!s.poses.empty() && isFinite(s.poses.back())) {
      cv::circle(img, px(s.poses.back().x_m, s.poses.back().y_m), 1, cv::Scalar(40, 40, 40), cv::FILLED, cv::LINE_8);
    }
  }
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, fmt::format("{} robots", series.size()), note, font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "dots: final", note + cv::Point(0, 20), font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "positions", note + cv::Point(0, 38), font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

}  // namespace

void writeTrajectoryPlot(const std::string& path, const Arena& arena, const std::vector<TrajectorySeries>& series,
                         const std::string& title, int width_px) {
  writeTrajectoryPlot(path, arena, GeometrySet{}, series, title, width_px);
}

void writeTrajectoryPlot(const std::string& path, const Arena& arena, const GeometrySet& geometry,
                         const std::vector<TrajectorySeries>& series, const std::string& title, int width_px) {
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
  // grid and axes: a tick every 0.25 m in the lab's arena, coarser in a large one (at most ~16 across)
  double tick_m = 0.25;
  for (const double t : {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0}) {
    if (std::max(arena.width_m, arena.height_m) / tick_m <= 16.0) {
      break;
    }
    tick_m = t;
  }
  const char* tick_format = tick_m < 1.0 ? "{:.2f}" : "{:.0f}";
  for (double x = 0.0; x <= arena.width_m + 1e-9; x += tick_m) {
    cv::line(img, px(x, 0), px(x, arena.height_m), cv::Scalar(230, 230, 230), 1);
    cv::putText(img, fmt::format(fmt::runtime(tick_format), x), px(x, 0) + cv::Point(-16, 20), font, 0.4,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  for (double y = 0.0; y <= arena.height_m + 1e-9; y += tick_m) {
    cv::line(img, px(0, y), px(arena.width_m, y), cv::Scalar(230, 230, 230), 1);
    cv::putText(img, fmt::format(fmt::runtime(tick_format), y), px(0, y) + cv::Point(-50, 5), font, 0.4,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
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
  drawGeometry(img, geometry, scale, px);
  std::size_t series_to_draw = series.size();
  // trajectories
  if (series.size() > kMaxLegendRobots) {
    drawSwarm(img, series, px, cv::Point(width_px - margin_r + 10, margin_t + 10));
    series_to_draw = 0;
  }
  for (std::size_t i = 0; i < series_to_draw; ++i) {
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
