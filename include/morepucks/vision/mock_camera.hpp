// SPDX-License-Identifier: GPL-3.0-or-later
// The mock camera: renders what the overhead camera would see of the arena with robots at given
// poses, through the same calibration model the tracker inverts (homography, parallax, optional
// lens distortion). Used by tests, benchmarks and the simulator.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/model/types.hpp"
#include "morepucks/vision/calibration.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// A robot to draw: config id and arena pose (barycentre of the triangle, heading to the apex).
struct MarkerPose {
  RobotId id;
  Pose2D pose;
};

/// An occluder (e.g. a hand) drawn above the markers: an ellipse in arena metres.
struct Occluder {
  Vec2 center_m;
  Vec2 radii_m{0.08, 0.06};
  double angle_rad = 0.0;
  double height_m = 0.3;  ///< above the floor (the image shifts what is higher away from the nadir)
  cv::Scalar bgr{110, 140, 200};
};

/// Image degradations, all off by default.
struct RenderEffects {
  double gain = 1.0;             ///< global illumination factor (lighting change)
  double vignetting = 0.0;       ///< relative darkening at the frame corners (0.3 = 30 %)
  double blur_sigma_px = 0.0;    ///< Gaussian blur
  double noise_sigma = 0.0;      ///< Gaussian noise, grey levels
  std::uint64_t noise_seed = 1;  ///< noise is deterministic for a given seed
  std::vector<Occluder> occluders;
};

/// Renders frames. Immutable after construction: render() is thread-safe.
class MockCamera {
 public:
  /// @throws InvalidArgument for an unusable config.
  explicit MockCamera(VisionConfig config);

  /// One BGR frame of the configured size with every listed robot drawn (unknown ids are ignored;
  /// robots not listed are absent). Markers are anti-aliased by 4x4 supersampling.
  cv::Mat render(const std::vector<MarkerPose>& robots, const RenderEffects& effects = {}) const;

  const VisionConfig& config() const { return config_; }
  const Calibration& calibration() const { return calibration_; }

 private:
  VisionConfig config_;
  Calibration calibration_;
  cv::Mat background_;
};

}  // namespace morepucks::vision
