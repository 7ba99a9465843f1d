// SPDX-License-Identifier: GPL-3.0-or-later
// An arena renderer independent of the tracker's geometry: its own pinhole camera (pose, intrinsics,
// lens distortion) projected with OpenCV's projectPoints, 4x4 supersampled robots, a light field
// (vignetting, gradient, moving shadow, global drop), blur and noise. It shares no code with
// vision::Calibration or vision::MockCamera, so a calibration error of the tracker shows against it.
// It also writes the vision config a user would make (clicked corners, lens model, colours measured
// from the rendered frames) and the ground truth. Used by tests and by the render_arena tool.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace morepucks::vision::test {

struct RenderedRobot {
  int id = 0;
  std::string name;
  std::array<double, 3> rgb{};  ///< marker colour under the reference light
  bool white_triangle = true;
};

/// The lighting and image effects of one sequence.
struct SceneConditions {
  int width_px = 640, height_px = 480;
  int robots = 12;
  int frames = 90;
  double fps = 30;
  unsigned seed = 1;
  double marker_height_m = 0.0;  ///< parallax when > 0
  double vignetting = 0.25;      ///< relative darkening at the image corners
  double gradient = 0.15;        ///< relative light difference across the arena (left to right)
  double drop = 0.0;             ///< relative light drop from the middle frame on (0.3 = 30 %)
  double shadow = 0.0;           ///< depth of a soft shadow crossing the arena during the sequence
  bool hand = false;             ///< a hand passes over the arena (frames 1/4 .. 3/4)
  double blur_sigma_px = 0.7;
  double noise_sigma = 4.0;
  bool wide_palette = true;  ///< the 12-colour palette with close pairs (else 8 well-separated ones)
};

/// One robot's true marker pose in one frame; `visible` is false when the hand touches its marker;
/// then `partly` is true unless it covers a third of the triangle (reporting a partly covered marker
/// at its place, or not, are both right).
struct TruePose {
  int frame = 0, id = 0;
  double x_m = 0, y_m = 0, theta_rad = 0;
  bool visible = true;
  bool partly = false;
};

class ArenaRenderer {
 public:
  explicit ArenaRenderer(const SceneConditions& conditions);

  /// BGR frame `k` and the true poses in it.
  cv::Mat render(int k, std::vector<TruePose>& truth) const;
  /// BGR frame `k` (its light and effects) with the robots at `poses` (id and pose; the rest of
  /// each entry is ignored) instead of on their paths: the camera of a closed loop.
  /// @throws std::invalid_argument for an id the renderer has no robot for.
  cv::Mat renderAt(int k, const std::vector<TruePose>& poses) const;
  /// The vision config a user would write for this camera (JSON text): corners where the arena's
  /// corners image, the lens model, each robot's colour measured (mean and spread of its marker
  /// pixels) over frames 0, 1/3 and 2/3 of the sequence, as calibrate would measure them.
  std::string configJson() const;
  const std::vector<RenderedRobot>& robots() const { return robots_; }
  const SceneConditions& conditions() const { return c_; }

 private:
  SceneConditions c_;
  std::vector<RenderedRobot> robots_;
  cv::Matx33d k_;
  std::vector<double> dist_;
  cv::Vec3d rvec_, tvec_;
  cv::Vec3d camera_m_;                        ///< camera centre in the arena frame
  cv::Mat background_;                        ///< floor and arena, CV_32FC3, reference light
  cv::Mat static_field_;                      ///< the light field at frame 0, CV_32FC3 (no shadow)
  std::vector<std::array<double, 5>> paths_;  ///< per robot: centre x, y, radius, angular speed, phase

  std::vector<cv::Point2d> project(const std::vector<cv::Point3d>& arena_points) const;
  cv::Mat renderPoses(int k, const std::vector<TruePose>& poses, std::vector<TruePose>& truth) const;
  TruePose pose(int robot, int k) const;
  double light(double x_px, double y_px, int k) const;
  std::vector<cv::Point2d> handPolygon(int k) const;
};

}  // namespace morepucks::vision::test
