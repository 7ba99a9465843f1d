// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/color_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_classifier.hpp"

namespace morepucks::vision {

ColorModel sampleColor(const cv::Mat& bgr, cv::Point2d c, double radius_px, bool reject_outliers) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3, "colour sampling needs an 8-bit BGR image");
  MOREPUCKS_THROW_UNLESS(radius_px >= 0.5, "sampling radius must be at least 0.5 px");
  std::vector<cv::Vec3d> px;
  const int x0 = std::max(0, static_cast<int>(std::floor(c.x - radius_px)));
  const int x1 = std::min(bgr.cols - 1, static_cast<int>(std::ceil(c.x + radius_px)));
  const int y0 = std::max(0, static_cast<int>(std::floor(c.y - radius_px)));
  const int y1 = std::min(bgr.rows - 1, static_cast<int>(std::ceil(c.y + radius_px)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) > radius_px * radius_px) continue;
      const auto& p = bgr.at<cv::Vec3b>(y, x);
      px.emplace_back(p[2], p[1], p[0]);  // RGB
    }
  }
  MOREPUCKS_THROW_UNLESS(!px.empty(), "the sampling disc lies outside the image");
  if (reject_outliers && px.size() >= 5) {
    cv::Vec3d med;
    for (int k = 0; k < 3; ++k) {
      std::vector<double> ch;
      ch.reserve(px.size());
      for (const auto& p : px) ch.push_back(p[k]);
      std::nth_element(ch.begin(), ch.begin() + static_cast<long>(ch.size() / 2), ch.end());
      med[k] = ch[ch.size() / 2];
    }
    std::vector<double> dist;
    dist.reserve(px.size());
    for (const auto& p : px) dist.push_back(cv::norm(p - med));
    std::vector<double> sorted = dist;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = std::max(12.0, 3.0 * 1.4826 * sorted[sorted.size() / 2]);
    std::vector<cv::Vec3d> kept;
    for (std::size_t i = 0; i < px.size(); ++i) {
      if (dist[i] <= limit) kept.push_back(px[i]);
    }
    px.swap(kept);
  }
  ColorModel m;
  for (int k = 0; k < 3; ++k) {
    double s = 0, s2 = 0;
    for (const auto& p : px) {
      s += p[k];
      s2 += p[k] * p[k];
    }
    const double n = static_cast<double>(px.size());
    m.mean[static_cast<std::size_t>(k)] = s / n;
    m.std[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
  }
  return m;
}

namespace {
/// Fraction of robot i's simulated pixels (its Gaussian, at illumination gains across the configured
/// range) that the classifier gives to each robot (index + 1) or to the neutral class (index 0).
std::vector<double> confusion(const ColorClassifier& classifier, const ColorModel& model, double gain_min,
                              double gain_max, std::uint32_t seed) {
  constexpr int kSamples = 4000;
  std::vector<double> share(classifier.robotCount() + 1, 0.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto normal = [&] {  // Box-Muller (std::normal_distribution differs between libraries)
    const double u1 = std::max(uniform(rng), 1e-12), u2 = uniform(rng);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  };
  // Gains spread over the central part of the range (vignetting and light gradients).
  const double lo = std::log(std::max(gain_min, 0.8)), hi = std::log(std::min(gain_max, 1.25));
  for (int s = 0; s < kSamples; ++s) {
    const double g = std::exp(lo + (hi - lo) * uniform(rng));
    double c[3];
    for (std::size_t k = 0; k < 3; ++k) {
      c[k] = std::clamp(g * model.mean[k] + g * std::max(model.std[k], 1.0) * normal(), 0.0, 255.0);
    }
    share[classifier.classifyRgb(c[0], c[1], c[2])] += 1.0 / kSamples;
  }
  return share;
}
}  // namespace

std::vector<ColorConflict> findColorConflicts(const VisionConfig& config, double max_confusion) {
  std::vector<ColorConflict> out;
  if (config.robots.empty()) return out;
  const ColorClassifier classifier(config.robots, config.tracking);
  const std::size_t n = config.robots.size();
  std::vector<std::vector<double>> share(n);
  for (std::size_t i = 0; i < n; ++i) {
    share[i] = confusion(classifier, config.robots[i].color, config.tracking.gain_min, config.tracking.gain_max,
                         static_cast<std::uint32_t>(1234 + i));
  }
  const auto name = [&](std::size_t i) {
    return fmt::format("{} ({})", config.robots[i].id.value, config.robots[i].name);
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double ij = share[i][j + 1], ji = share[j][i + 1];
      if (std::max(ij, ji) <= max_confusion) continue;
      out.push_back(
          {config.robots[i].id, config.robots[j].id, std::max(ij, ji),
           fmt::format("robots {} and {} can be confused: {:.1f} % of {}'s marker pixels look like {}, "
                       "{:.1f} % the other way; resample both colours under the working light, or give one "
                       "of them a marker of a clearly different hue",
                       name(i), name(j), 100.0 * ij, config.robots[i].name, config.robots[j].name, 100.0 * ji)});
    }
    const double neutral = share[i][0];
    if (neutral > 0.5) {
      out.push_back({config.robots[i].id, config.robots[i].id, neutral,
                     fmt::format("robot {}: {:.0f} % of its marker pixels look like the floor, the arena or the "
                                 "robots' black and white parts; resample its colour (on the marker, away from the "
                                 "triangle) or use a more saturated marker",
                                 name(i), 100.0 * neutral)});
    }
  }
  return out;
}

}  // namespace morepucks::vision
