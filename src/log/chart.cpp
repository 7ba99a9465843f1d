// SPDX-License-Identifier: GPL-3.0-or-later
// Rendering of x-y charts (see chart.hpp).
#include "morepucks/log/chart.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/error.hpp"

namespace morepucks::log {
namespace {

cv::Scalar colour(std::size_t i) {
  static const cv::Scalar kColours[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                                        {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {34, 189, 188}};
  return kColours[i % (sizeof kColours / sizeof kColours[0])];
}

/// A "nice" tick step for a range: 1, 2 or 5 times a power of ten, about 6 ticks.
double tickStep(double range) {
  const double raw = range / 6.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * p) {
      return m * p;
    }
  }
  return 10.0 * p;
}

void widen(double& lo, double& hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = 0.0;
    hi = 1.0;
  } else if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double pad = std::max(1e-9, std::abs(hi) * 0.05);
    lo -= pad;
    hi += pad;
  } else {
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
}

}  // namespace

double ChartFrame::px(double x) const {
  return left + (x - x_min) / (x_max - x_min) * (width_px - left - right);
}
double ChartFrame::py(double y) const {
  return height_px - bottom - (y - y_min) / (y_max - y_min) * (height_px - top - bottom);
}

ChartFrame chartFrame(const Chart& chart, int width_px, int height_px) {
  ChartFrame f;
  f.width_px = width_px;
  f.height_px = height_px;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  const auto take = [](double v, double& lo, double& hi) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  };
  for (const auto& s : chart.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      take(s.x[i], xlo, xhi);
      take(s.y[i], ylo, yhi);
      if (i < s.band_low.size() && i < s.band_high.size()) {
        take(s.band_low[i], ylo, yhi);
        take(s.band_high[i], ylo, yhi);
      }
    }
  }
  if (!chart.categories.empty()) {
    xlo = -0.5;
    xhi = static_cast<double>(chart.categories.size()) - 0.5;
  } else {
    widen(xlo, xhi);
  }
  widen(ylo, yhi);
  f.x_min = xlo;
  f.x_max = xhi;
  f.y_min = ylo;
  f.y_max = yhi;
  return f;
}

void writeChart(const std::string& path, const Chart& chart, int width_px, int height_px) {
  const ChartFrame f = chartFrame(chart, width_px, height_px);
  cv::Mat img(height_px, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto pt = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(f.px(x))), static_cast<int>(std::lround(f.py(y))));
  };
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar ink(60, 60, 60);
  // grid and ticks
  const double ys = tickStep(f.y_max - f.y_min);
  for (double y = std::ceil(f.y_min / ys) * ys; y <= f.y_max; y += ys) {
    cv::line(img, pt(f.x_min, y), pt(f.x_max, y), cv::Scalar(232, 232, 232), 1);
    cv::putText(img, fmt::format("{:.4g}", std::abs(y) < ys * 1e-6 ? 0.0 : y), pt(f.x_min, y) + cv::Point(-74, 4), font,
                0.4, ink, 1, cv::LINE_AA);
  }
  if (chart.categories.empty()) {
    const double xs = tickStep(f.x_max - f.x_min);
    for (double x = std::ceil(f.x_min / xs) * xs; x <= f.x_max; x += xs) {
      cv::line(img, pt(x, f.y_min), pt(x, f.y_max), cv::Scalar(232, 232, 232), 1);
      cv::putText(img, fmt::format("{:.4g}", std::abs(x) < xs * 1e-6 ? 0.0 : x), pt(x, f.y_min) + cv::Point(-14, 18),
                  font, 0.4, ink, 1, cv::LINE_AA);
    }
  } else {
    for (std::size_t c = 0; c < chart.categories.size(); ++c) {
      cv::putText(img, chart.categories[c], pt(static_cast<double>(c), f.y_min) + cv::Point(-30, 18), font, 0.4, ink, 1,
                  cv::LINE_AA);
    }
  }
  cv::rectangle(img, pt(f.x_min, f.y_max), pt(f.x_max, f.y_min), cv::Scalar(0, 0, 0), 1);
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    const ChartSeries& s = chart.series[k];
    const cv::Scalar c = colour(k);
    const std::size_t n = std::min(s.x.size(), s.y.size());
    if (s.band_low.size() == n && s.band_high.size() == n && n > 1) {
      std::vector<cv::Point> poly;
      for (std::size_t i = 0; i < n; ++i) {
        poly.push_back(pt(s.x[i], s.band_high[i]));
      }
      for (std::size_t i = n; i-- > 0;) {
        poly.push_back(pt(s.x[i], s.band_low[i]));
      }
      cv::Mat layer = img.clone();
      cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{poly}, c);
      cv::addWeighted(layer, 0.25, img, 0.75, 0.0, img);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        continue;
      }
      if (s.points) {
        cv::circle(img, pt(s.x[i], s.y[i]), k == 0 ? 3 : 5, c, cv::FILLED, cv::LINE_AA);
      } else if (i > 0 && std::isfinite(s.x[i - 1]) && std::isfinite(s.y[i - 1])) {
        cv::line(img, pt(s.x[i - 1], s.y[i - 1]), pt(s.x[i], s.y[i]), c, 2, cv::LINE_AA);
      }
    }
    if (chart.series.size() > 1) {
      const cv::Point at(f.left + 10, f.top + 16 + 16 * static_cast<int>(k));
      cv::line(img, at, at + cv::Point(18, 0), c, 3);
      cv::putText(img, s.label, at + cv::Point(24, 4), font, 0.42, ink, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, chart.title, cv::Point(f.left, 22), font, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, chart.x_label, cv::Point(width_px / 2 - 60, height_px - 20), font, 0.45, ink, 1, cv::LINE_AA);
  cv::putText(img, chart.y_label, cv::Point(8, f.top - 6), font, 0.42, ink, 1, cv::LINE_AA);
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw IoError(fmt::format("{}: cannot write the chart: {}", path, e.what()));
  }
  if (!ok) {
    throw IoError(fmt::format("{}: cannot write the chart", path));
  }
}

}  // namespace morepucks::log
