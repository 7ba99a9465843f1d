// SPDX-License-Identifier: GPL-3.0-or-later
// The colour classifier: per-robot Gaussians with an illumination gain, a neutral class, the
// likelihood-ratio decision and its lookup table; the per-channel lighting map.
#include "morepucks/vision/color_classifier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
// Model constants (levels of 0-255). Every marker spread is floored at kMinStd (a spread measured
// on a few pixels is smaller than the marker's across the arena); kNoiseVar is added to every
// channel's variance (sensor noise plus the 4-level quantisation of the table).
constexpr double kMinStd = 3.0;
constexpr double kNoiseVar = 3.5 * 3.5;
// Prior on the illumination gain of a marker: log-normal of width kGainLogSigma (vignetting and
// light gradients across the arena; the global level is followed by the LightingMap).
constexpr double kGainLogSigma = 0.3;
// Neutral class: grey c = v (1, 1, 1) with a per-channel spread of kNeutralRelStd v (white balance,
// tinted floors) plus kNeutralNoiseVar, and a prior favouring it (most of a frame is neutral).
constexpr double kNeutralRelStd = 0.07;
constexpr double kNeutralNoiseVar = 3.0 * 3.0;
constexpr double kNeutralLogPrior = 1.0;
constexpr std::size_t kTableSize = std::size_t{1} << 18;
}  // namespace

LightingMap::LightingMap(const Rgb& gain_rgb) : gain_(gain_rgb) {
  for (double g : gain_rgb) MOREPUCKS_THROW_UNLESS(g > 0.0 && g <= 16.0, "lighting gains must be in (0, 16]");
  for (int v = 0; v < 256; ++v) {
    const auto q = [v](double g) {
      return static_cast<std::uint32_t>(std::clamp(static_cast<int>(std::lround(v / g)), 0, 255)) >> 2;
    };
    b_[static_cast<std::size_t>(v)] = q(gain_rgb[2]) << 12;
    g_[static_cast<std::size_t>(v)] = q(gain_rgb[1]) << 6;
    r_[static_cast<std::size_t>(v)] = q(gain_rgb[0]);
  }
}

const LightingMap& LightingMap::identity() {
  static const LightingMap map;
  return map;
}

ColorClassifier::ColorClassifier(const std::vector<RobotVisionConfig>& robots, const TrackingVisionConfig& tuning)
    : tuning_(tuning), lut_(kTableSize) {
  MOREPUCKS_THROW_UNLESS(!robots.empty() && robots.size() <= 254, "between 1 and 254 robot colours are needed");
  for (const auto& r : robots) {
    models_.push_back(r.color);
    Gaussian g;
    for (std::size_t k = 0; k < 3; ++k) {
      g.mean[k] = r.color.mean[k];
      const double s = std::max(r.color.std[k], kMinStd);
      g.var[k] = s * s;
      g.weight[k] = 1.0 / g.var[k];
      g.mwm += g.mean[k] * g.mean[k] * g.weight[k];
    }
    gaussians_.push_back(g);
  }
  buildTable();
}

double ColorClassifier::fitGain(const Gaussian& g, const Rgb& c) const {
  double cwm = 0.0;
  for (std::size_t k = 0; k < 3; ++k) cwm += c[k] * g.mean[k] * g.weight[k];
  const double gain = g.mwm > 0.0 ? cwm / g.mwm : 1.0;
  return std::clamp(gain, tuning_.gain_min, tuning_.gain_max);
}

void ColorClassifier::residual(const Gaussian& g, const Rgb& c, double gain, double& d2, double& log_var) const {
  d2 = 0.0;
  double prod = 1.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double var = gain * gain * g.var[k] + kNoiseVar;
    const double e = c[k] - std::min(gain * g.mean[k], 255.0);
    d2 += e * e / var;
    prod *= var;
  }
  log_var = std::log(prod);
}

double ColorClassifier::distance(std::size_t index, double r, double g, double b) const {
  const Rgb c{r, g, b};
  const Gaussian& m = gaussians_[index];
  double d2 = 0, log_var = 0;
  residual(m, c, fitGain(m, c), d2, log_var);
  return std::sqrt(d2);
}

double ColorClassifier::neutralLogLikelihood(double r, double g, double b) const {
  const double v = (r + g + b) / 3.0;
  const double var = kNeutralRelStd * kNeutralRelStd * v * v + kNeutralNoiseVar;
  const double d2 = ((r - v) * (r - v) + (g - v) * (g - v) + (b - v) * (b - v)) / var;
  return -0.5 * (d2 + 3.0 * std::log(var)) + kNeutralLogPrior;
}

ColorEntry ColorClassifier::classify(double r, double g, double b) const {
  const double neutral = neutralLogLikelihood(r, g, b);
  const double gate2 = tuning_.color_tolerance * tuning_.color_tolerance;
  const Rgb c{r, g, b};
  double best = -std::numeric_limits<double>::infinity(), second = best;
  std::size_t best_i = 0, second_i = 0;
  for (std::size_t i = 0; i < gaussians_.size(); ++i) {
    const Gaussian& m = gaussians_[i];
    const double gain = fitGain(m, c);
    double d2 = 0, log_var = 0;
    residual(m, c, gain, d2, log_var);
    if (d2 > gate2) continue;
    const double lg = std::log(gain) / kGainLogSigma;
    const double ll = -0.5 * (d2 + log_var + lg * lg);
    if (ll > best) {
      second = best;
      second_i = best_i;
      best = ll;
      best_i = i;
    } else if (ll > second) {
      second = ll;
      second_i = i;
    }
  }
  ColorEntry e;
  if (!(best > neutral)) return e;
  e.best = static_cast<std::uint8_t>(best_i + 1);
  if (second > neutral && second >= best - kRunnerUpNats) e.runner_up = static_cast<std::uint8_t>(second_i + 1);
  return e;
}

void ColorClassifier::buildTable() {
  for (unsigned b = 0; b < 64; ++b) {
    for (unsigned g = 0; g < 64; ++g) {
      for (unsigned r = 0; r < 64; ++r) {
        // Centre of the quantisation bin.
        lut_[(b << 12) | (g << 6) | r] = classify(r * 4.0 + 1.5, g * 4.0 + 1.5, b * 4.0 + 1.5);
      }
    }
  }
}

}  // namespace morepucks::vision
