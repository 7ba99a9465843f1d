// SPDX-License-Identifier: GPL-3.0-or-later
// Identification (thesis §2.3.1): which robot's marker colour, if any, a pixel shows. Each robot's
// colour is a Gaussian (its measured mean and spread, scaled by an illumination gain), the floor,
// the arena and the robots' black and white parts are one near-neutral class, and a pixel goes to
// the most likely class (a likelihood-ratio decision, not per-channel boxes). Every decision is
// precomputed into a lookup table indexed by the 6-bit quantised B, G, R of a pixel after a
// per-channel lighting correction (LightingMap), so a scan costs one table look-up per pixel
// whatever the number of robots, and following the light needs no table rebuild.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// Label of "no robot" in the lookup table and in label images.
inline constexpr std::uint8_t kNoRobot = 0;

/// One entry of the lookup table: the most likely robot (index + 1, or kNoRobot when the neutral
/// class wins) and a robot almost as likely as it (within ColorClassifier::kRunnerUpNats; kNoRobot
/// when none). Tracking a known robot in its own window accepts both; identification uses `best`.
struct ColorEntry {
  std::uint8_t best = kNoRobot;
  std::uint8_t runner_up = kNoRobot;
  bool accepts(std::uint8_t label) const { return best == label || runner_up == label; }
};

/// Per-channel illumination correction applied before the table look-up: a pixel c is looked up
/// as c / gain (channel by channel), so that colours measured under the reference light keep their
/// labels when the light changes. Three 256-entry tables; rebuilt in microseconds.
class LightingMap {
 public:
  LightingMap() : LightingMap(Rgb{1.0, 1.0, 1.0}) {}
  /// `gain_rgb`: current light / reference light per channel (R, G, B), each in (0, 16].
  explicit LightingMap(const Rgb& gain_rgb);
  /// Table index of a BGR pixel.
  unsigned index(const std::uint8_t* bgr) const { return b_[bgr[0]] | g_[bgr[1]] | r_[bgr[2]]; }
  const Rgb& gain() const { return gain_; }
  /// The map of gain 1 (the reference light).
  static const LightingMap& identity();

 private:
  Rgb gain_;
  std::array<std::uint32_t, 256> b_{}, g_{}, r_{};
};

/// The colour classifier (see file comment). Immutable after construction: thread-safe.
class ColorClassifier {
 public:
  /// Log-likelihood margin (nats) within which a second robot is kept as runner-up.
  static constexpr double kRunnerUpNats = 3.0;

  /// @throws InvalidArgument when there are no robots or more than 254.
  ColorClassifier(const std::vector<RobotVisionConfig>& robots, const TrackingVisionConfig& tuning);

  /// Exact (unquantised) classification of one RGB colour under the reference light.
  ColorEntry classify(double r, double g, double b) const;
  /// classify(r, g, b).best
  std::uint8_t classifyRgb(double r, double g, double b) const { return classify(r, g, b).best; }
  /// Normalised distance (standard deviations, after the best gain in the configured range) of
  /// colour (r,g,b) to robot `index`'s model.
  double distance(std::size_t index, double r, double g, double b) const;
  /// Log-likelihood under the neutral class (floor, arena, robot body, triangles), prior included.
  double neutralLogLikelihood(double r, double g, double b) const;

  /// Index of a B, G, R triple (0-255 each) in table() under the reference light.
  static unsigned tableIndex(unsigned b, unsigned g, unsigned r) {
    return ((b >> 2) << 12) | ((g >> 2) << 6) | (r >> 2);
  }
  /// The lookup table (2^18 entries, by tableIndex or LightingMap::index).
  const ColorEntry* table() const { return lut_.data(); }
  /// Best label of one BGR pixel under the reference light.
  std::uint8_t label(const std::uint8_t* bgr) const { return lut_[tableIndex(bgr[0], bgr[1], bgr[2])].best; }
  /// Best label of one BGR pixel under the lighting `map`.
  std::uint8_t label(const std::uint8_t* bgr, const LightingMap& map) const { return lut_[map.index(bgr)].best; }
  /// Whether robot `index` accepts the pixel under `map` (best or runner-up).
  bool accepts(const std::uint8_t* bgr, const LightingMap& map, std::size_t index) const {
    return lut_[map.index(bgr)].accepts(static_cast<std::uint8_t>(index + 1));
  }
  std::size_t robotCount() const { return models_.size(); }
  const ColorModel& model(std::size_t index) const { return models_[index]; }

 private:
  /// Precomputed terms of one robot's model (see color_classifier.cpp).
  struct Gaussian {
    Rgb mean{}, var{}, weight{};  ///< mean, floored variance, 1 / variance
    double mwm = 0;               ///< sum of mean^2 weight (gain fit)
  };
  /// Best gain of colour c for model `g`, clamped to the configured range.
  double fitGain(const Gaussian& g, const Rgb& c) const;
  /// Squared normalised residual and log of the product of the variances at gain `gain`.
  void residual(const Gaussian& g, const Rgb& c, double gain, double& d2, double& log_var) const;

  std::vector<ColorModel> models_;
  std::vector<Gaussian> gaussians_;
  TrackingVisionConfig tuning_;
  std::vector<ColorEntry> lut_;
  void buildTable();
};

}  // namespace morepucks::vision
