// SPDX-License-Identifier: GPL-3.0-or-later
// The typed experiment (config/experiments/*.json): what runs, where poses come from, which robots
// on which ports with which control functions, and what is recorded; its reader and its one writer.
// See docs/experiments.md; edits go through app::ExperimentEditor (app/experiment_editor.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/control/parameters.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/geometry_set.hpp"
#include "morepucks/model/types.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::app {

enum class SourceKind { simulated, camera, video };

/// The widgets a virtual robot can show in the GUI.
enum class WidgetKind { communication, odometry, control };
/// Every kind, in the order the GUI shows them.
inline constexpr std::array<WidgetKind, 3> kWidgetKinds{WidgetKind::communication, WidgetKind::odometry,
                                                        WidgetKind::control};
/// "communication", "odometry", "control": the kinds' one string table (the experiment file's names).
const char* toString(WidgetKind kind);
/// nullopt for a name no kind has.
std::optional<WidgetKind> widgetKindFromString(const std::string& name);
/// toString of every kind, in kWidgetKinds' order.
std::vector<std::string> widgetKindNames();

/// Where the controllers' poses come from: the camera alone, or the camera fused with each robot's
/// wheel step counters (app::PoseFusion; a robot whose link reports no counters keeps the camera's).
enum class PoseSourceMode { camera, fused };
const char* toString(PoseSourceMode mode);

struct SafetyLimits {
  double max_pose_age_s = 0.2;       ///< a robot whose pose is older is stopped (a prediction: whose counters are)
  double max_position_std_m = 0.02;  ///< a robot whose estimated position is less certain is stopped
  double arena_margin_m = 0.02;      ///< a robot whose barycentre comes closer to a wall is stopped (latched)
  bool stop_on_degraded_link = true;
};

struct RecordOptions {
  bool video = false;          ///< write video.avi (MJPG)
  bool video_overlay = false;  ///< draw poses and ids on the recorded frames
};

/// A hand (an ellipse drawn over the markers) held over the arena for a while.
struct Occlusion {
  double t_s = 0.0;  ///< from this time of the run ...
  double duration_s = 0.0;
  Vec2 center_m;
  Vec2 radii_m;
};

/// The simulated camera delivering no frame for a while (a USB camera that hangs).
struct CameraStall {
  double t_s = 0.0;  ///< from this time of the run ...
  double duration_s = 0.0;
};

struct SimulationSetup {
  std::uint64_t seed = 1;
  double latency_ms = 5.0;  ///< emulated Bluetooth one-way latency
  double jitter_ms = 1.0;
  double noise_sigma = 0.0;  ///< grey-level noise of the rendered frames
  /// Each robot's wheels are this much larger or smaller than nominal, both alike (drawn uniformly
  /// in +-this from the seed), and each wheel by up to wheel_error besides: what odometry meets.
  double wheel_diameter_error = 0.02;
  double wheel_error = 0.005;
  bool collisions = true;  ///< bodies push each other and are stopped by walls (the wheels slip)
  std::vector<Occlusion> occlusions;
  std::vector<CameraStall> camera_stalls;
  /// Each reply burst of an emulated Bluetooth robot is lost on its way to the host with this
  /// probability (a lossy radio; the links time out and resynchronise).
  double reply_loss_probability = 0.0;
};

struct ExperimentRobot {
  RobotId id;
  std::string name;
  std::string port;  ///< serial device; "emulated" (simulated source); "none": no link, commands only logged
  /// What an "emulated" robot runs: "extended" (GCtronic 1.2.2 with the MORE-pucks extension and its
  /// motor watchdog), "gctronic" (the stock e-puck 1 firmware) or "epuck2" (the e-puck 2's).
  std::string firmware = "extended";
  /// How an "emulated" robot is reached: "bluetooth" (a pseudo-terminal) or "wifi" (an e-puck 2's
  /// TCP server on the loopback interface; its firmware is "epuck2").
  std::string radio = "bluetooth";
  /// The Bluetooth adapter a serial robot is bound through ("hci0"; "" = not said). One adapter
  /// serves at most 7 active connections, and the links open their connections one at a time per
  /// adapter, as BlueZ wants.
  std::string adapter;
  std::string controller;
  control::ParamSet params;
  std::optional<Pose2D> initial_pose;  ///< simulated source: where the robot starts
  /// An e-puck (the lab has no other robot); its look-ahead is the experiment file's lookahead_m,
  /// its wheel diameter and axle (model.epuck) the file's wheel_diameter_m and axle_length_m.
  control::ModelConfig model;
  /// The GUI widgets this virtual robot shows; the CLI ignores them.
  std::vector<WidgetKind> widgets{kWidgetKinds.begin(), kWidgetKinds.end()};
};

/// The safety filter an experiment has when its file says nothing: enabled, the documented defaults.
inline control::SafetyFilterConfig experimentFilterDefaults() {
  control::SafetyFilterConfig c;
  c.enabled = true;
  return c;
}

/// The one model of an experiment: experimentToJson() writes every field, and the document it
/// writes reads back (parseExperiment) to an equal experiment.
/// Bluetooth's limit of active connections per adapter.
inline constexpr int kMaxRobotsPerAdapter = 7;

struct Experiment {
  std::string name;
  std::string description;
  std::string source_file;  ///< the file it was read from (not written)
  /// Controller plugins (files or folders), absolute: loaded when the experiment was read.
  std::vector<std::string> plugins;
  SourceKind source = SourceKind::simulated;
  vision::CameraSettings camera;  ///< SourceKind::camera
  std::string video_path;         ///< SourceKind::video
  vision::Pacing video_pacing = vision::Pacing::real_time;
  vision::VisionConfig vision;
  double control_rate_hz = 20.0;
  sim::ChannelConfig channel;
  GeometrySet geometry;  ///< named curves, polygons and point sets the controllers may refer to
  SafetyLimits safety;
  double duration_s = 60.0;  ///< 0 = until stopped
  RecordOptions record;
  SimulationSetup simulation;
  /// What success means for a run (as a scenario's "success"); metrics.json then says "success".
  std::optional<sim::SuccessCriterion> success;
  /// The safety filter of every robot's control step: on unless the file's "safety_filter" says
  /// otherwise (the thesis experiments keep their laws faithful and turn it off).
  control::SafetyFilterConfig safety_filter = experimentFilterDefaults();
  PoseSourceMode pose_source = PoseSourceMode::fused;
  std::vector<ExperimentRobot> robots;
};

/// The ids of the experiment's robots, sorted (the group a controller is reset in).
std::vector<RobotId> robotIds(const Experiment& experiment);
/// @throws ConfigError naming file, JSON pointer and expectation.
Experiment loadExperiment(const std::string& path);
/// `base_dir` resolves relative paths (vision config, video).
Experiment parseExperiment(const std::string& text, const std::string& source, const std::string& base_dir);
/// The experiment as a document `parseExperiment` reads back to an equal experiment: every field
/// from the typed experiment, the vision config inline, paths (video, plugins) as resolved when
/// read. @throws InvalidArgument for what JSON cannot say (sim::channelConfigToJson).
nlohmann::json experimentToJson(const Experiment& experiment);
/// One robot entry of experimentToJson().
nlohmann::json robotToJson(const ExperimentRobot& robot);
/// Writes experimentToJson() atomically. @throws IoError
void saveExperiment(const Experiment& experiment, const std::string& path);
/// Reads one robot entry (also used when a robot is added while running). @throws ConfigError
ExperimentRobot robotFromJson(const JsonNode& node, const Experiment& experiment);

}  // namespace morepucks::app
