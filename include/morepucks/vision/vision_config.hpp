// SPDX-License-Identifier: GPL-3.0-or-later
// The vision configuration contract (JSON): arena corners in the image, camera, marker geometry and
// the per-robot colour model. Unknown fields are errors; optional fields have documented defaults.
// Its reader and writer.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {
class JsonNode;
}

namespace morepucks::vision {

/// Which high-contrast triangle a marker carries.
enum class TriangleShade { white, black };

/// An RGB colour (channel order R, G, B; 0..255 scale, may be fractional).
using Rgb = std::array<double, 3>;

/// Colour model of one robot's marker: per-channel mean and standard deviation (thesis §2.3.1).
struct ColorModel {
  Rgb mean{};
  Rgb std{};
};

struct RobotVisionConfig {
  RobotId id;
  std::string name;
  TriangleShade triangle = TriangleShade::white;
  ColorModel color;
};

/// Camera geometry. Lens intrinsics are optional; when given, detected points (not frames) are
/// undistorted before the homography.
struct CameraVisionConfig {
  int width_px = 640;
  int height_px = 480;
  double fps = 30.0;
  double height_m = 1.7;                               ///< camera height above the floor (parallax correction)
  Vec2 nadir_m{1.0, 0.75};                             ///< floor point straight below the camera, arena frame
  std::optional<std::array<double, 9>> camera_matrix;  ///< row-major 3x3 K, pixels
  std::vector<double> distortion;                      ///< OpenCV order k1 k2 p1 p2 [k3 ...]; empty = none
};

struct MarkerVisionConfig {
  double side_m = 0.06;              ///< coloured square side
  double triangle_base_m = 0.028;    ///< base of the isosceles triangle
  double triangle_height_m = 0.036;  ///< height of the triangle (barycentre -> apex is 2/3 of it)
  double height_m = 0.0;             ///< marker height above the floor
};

/// How the triangle's heading is measured (the barycentre is always the weighted centroid):
/// model_fit (default) = principal axis from moments, then sign and angle fitted with an ideal
/// triangle of the configured size; moments = principal axis + third-moment sign only;
/// corners = the thesis's corner detector (Shi-Tomasi + sub-pixel refinement, apex opposite the
/// shortest side; barycentre = mean of the three corners).
enum class LocalizerMethod { model_fit, moments, corners };

/// Tuning of the pipeline (optional "tracking" object of the config).
struct TrackingVisionConfig {
  double color_tolerance = 4.5;  ///< accepted normalised colour distance (in standard deviations)
  double gain_min = 0.6;         ///< illumination gain range accepted by the colour model
  double gain_max = 1.5;
  double max_speed_m_s = 0.6;   ///< faster apparent motion is rejected as implausible
  double jump_margin_m = 0.03;  ///< slack added to max_speed_m_s * elapsed time
  LocalizerMethod localizer = LocalizerMethod::model_fit;
  double lost_event_s = 2.0;  ///< a robot unseen this long raises the event robot_lost
  double adapt_rate = 0.2;    ///< per-frame weight of a robot's measured colour in its lighting gain; 0 = fixed
  double drift_limit = 0.5;   ///< a lighting gain outside [1/(1+limit), 1+limit] raises colour_drift
};

struct VisionConfig {
  Arena arena;
  std::array<Vec2, 4> image_corners_px{};  ///< image points of arena (0,0), (W,0), (W,H), (0,H)
  CameraVisionConfig camera;
  MarkerVisionConfig marker;
  TrackingVisionConfig tracking;
  std::vector<RobotVisionConfig> robots;
  std::string source;  ///< file the config came from (for messages)

  /// Index of robot `id` in `robots`, or -1.
  int indexOf(RobotId id) const;
};

/// Parses a vision config object. @throws ConfigError (unknown field, missing field, bad value,
/// empty or duplicate robot list) naming the JSON pointer.
VisionConfig visionConfigFromJson(const JsonNode& root);
/// The config as visionConfigFromJson reads it back to the same config (every field written).
nlohmann::json visionConfigToJson(const VisionConfig& config);
/// Loads and parses a vision config file. @throws ConfigError
VisionConfig loadVisionConfig(const std::string& path);
/// Checks that frames of width x height px are what the config describes. @throws ConfigError
void checkFrameSize(const VisionConfig& config, int width_px, int height_px);

}  // namespace morepucks::vision
