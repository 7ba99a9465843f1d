// SPDX-License-Identifier: GPL-3.0-or-later
// Plain x-y charts as PNG files (OpenCV drawing): lines, shaded bands (mean ± std), scattered
// points, and categorical x axes; used by the study plots.
#pragma once

#include <string>
#include <vector>

namespace morepucks::log {

struct ChartSeries {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> band_low;  ///< optional, same length as x: a shaded band
  std::vector<double> band_high;
  bool points = false;  ///< dots instead of a line
};

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<std::string> categories;  ///< when not empty, x = 0, 1, ... are these categories
  std::vector<ChartSeries> series;
};

/// Renders the chart (axes with ticks, a legend when more than one series). Non-finite values are
/// skipped; an empty chart draws its axes. @throws IoError
void writeChart(const std::string& path, const Chart& chart, int width_px = 900, int height_px = 560);

/// Pixel position of data point (x, y) in a chart drawn at the given size over the given ranges
/// (exposed so that tests can check where a point lands).
struct ChartFrame {
  int left = 80, right = 30, top = 50, bottom = 70;
  int width_px = 900, height_px = 560;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  double px(double x) const;
  double py(double y) const;
};
ChartFrame chartFrame(const Chart& chart, int width_px = 900, int height_px = 560);

}  // namespace morepucks::log
