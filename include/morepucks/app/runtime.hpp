// SPDX-License-Identifier: GPL-3.0-or-later
// The experiment runtime: owns the frame source and the capture/processing runners, the robot
// links on one I/O thread, the control loop and the recorder, and, with the simulated source, the
// emulated robots. The GUI and the CLI drive it through this small API. Thread-safe.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/app/simulated_world.hpp"
#include "morepucks/comm/link.hpp"
#include "morepucks/log/run_metrics.hpp"
#include "morepucks/model/event.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/marker_preview.hpp"
#include "morepucks/vision/tracker.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::app {

/// "stop NOT confirmed: last confirmed speed L R" (or "... the robot never reported its speed").
std::string unconfirmedText(const comm::StopReport& r);

enum class RuntimeState { ready, running, paused, stopped };
const char* toString(RuntimeState state);

/// What the runtime reports to onEvent() and events.csv (model/event.hpp).
using RuntimeEvent = Event;

/// One control step as it happened, for plots: every robot's command, gate and diagnostics, the
/// sensing graph's lambda_2 and, with the simulated source, each robot's tracking error.
struct ControlReport {
  TickResult tick;
  std::map<RobotId, double> position_error_m;  ///< tracked vs true position (simulated source only)
};

class Runtime {
 public:
  using SnapshotCallback = std::function<void(const WorldSnapshot&)>;
  using EventCallback = std::function<void(const RuntimeEvent&)>;
  /// Called on the capture thread with every frame (BGR, not to be modified) and its stamp.
  using FrameCallback = std::function<void(const cv::Mat&, Timestamp)>;
  /// Called on the processing thread after every control step.
  using ControlCallback = std::function<void(const ControlReport&)>;

  /// Prepares a run whose records go to `out_dir` (created; must not hold an earlier run).
  /// @throws Error, IoError
  Runtime(Experiment experiment, std::string out_dir);
  /// Stops every robot and every thread.
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  /// Writes the run's experiment.json from the experiment it was built with (and the robots,
  /// camera and recording settings set since), connects the robots (waits up to
  /// `connect_timeout_s` for their links), then starts the camera pipeline and the control loop.
  /// @throws Error when the source cannot be opened.
  void start(double connect_timeout_s = 10.0);
  /// As start(), with experiment.json written from `as_edited`: the setup as a front end edited it
  /// (app::ExperimentEditor), which has this runtime's robots. @throws InvalidArgument when its
  /// robots are not the runtime's.
  void start(const Experiment& as_edited, double connect_timeout_s = 10.0);
  /// Recording options, before start(): video.avi on or off, with or without overlays. false when
  /// already started (the CSV logs are always written).
  bool setRecordVideo(bool video, bool overlay);
  /// With the simulated source, before start(): the simulated camera's frames come from `renderer`
  /// instead of the mock camera (tests give it a renderer independent of the tracker's geometry, so
  /// that a calibration error shows). false when already started or the source is not simulated.
  bool setSimulatedRenderer(SimulatedCameraSource::Renderer renderer);
  /// Camera settings (device, resolution, fps, exposure, ...) for start(). false when already started.
  bool setCameraSettings(const vision::CameraSettings& settings);
  /// Paused: tracking and recording go on, every robot is held still.
  void pause();
  void resume();
  /// Emergency stop: every robot stops now and stays stopped until resume().
  void emergencyStop();
  /// Stops the robots, then the threads; writes metrics.json. Idempotent. Each robot's stop is
  /// repeated until the robot confirms it or 2 s pass (stopReports()).
  void stop();
  /// After stop(): each robot's stop as the robot confirmed it (stamps on the run's clock). Robots
  /// without a link (port "none") are not listed.
  std::map<RobotId, comm::StopReport> stopReports() const;

  /// Adds a robot, before start() or while running (simulated: a new emulated e-puck).
  /// @throws Error, ConfigError
  void addRobot(const ExperimentRobot& robot);
  bool removeRobot(RobotId id);
  bool setController(RobotId id, const std::string& name, const control::ParamSet& params);
  /// Closes a robot's link (its wheels are stopped first); the gate then holds it (link_down).
  bool disconnectRobot(RobotId id);
  /// (Re)opens a robot's link, on `port` if not empty (else the port it had). @throws Error
  bool connectRobot(RobotId id, const std::string& port = {});
  /// Manual jog (wheel speeds, steps/s) through the safety gate; nullopt gives the robot back to its
  /// controller. false when unknown.
  bool jog(RobotId id, std::optional<control::WheelSpeeds> wheels);
  /// Fault injection for tests and demos: kills a simulated robot's emulator.
  bool killSimulatedRobot(RobotId id);
  /// What every emulated robot drives at now (steps/s, left and right; empty without the simulated
  /// arena): the ground truth of whether a stop reached the robots.
  std::map<RobotId, std::pair<int, int>> simulatedWheelCommands() const;

  RuntimeState state() const;
  /// Seconds since start() (the clock of every stamp in the logs; it includes connecting).
  double elapsedSeconds() const;
  /// True once duration_s has passed (never for duration 0) or the frame source ended or failed.
  bool finished() const;
  /// Why the run cannot go on ("capture failed: ...", "processing failed: ..."), "" while it can.
  /// The robots were stopped when it happened (the "capture_failed" event).
  std::string failure() const;
  std::optional<WorldSnapshot> latestSnapshot() const;
  /// The tracker's result for the latest processed frame (image positions, localisation ROIs).
  std::optional<vision::TrackResult> latestTrack() const;
  void onSnapshot(SnapshotCallback cb);
  void onEvent(EventCallback cb);
  /// Register before start(). Keep the callback short: it runs on the capture thread.
  void onFrame(FrameCallback cb);
  /// Every control step (commands, lambda_2, tracking error); keep the callback short.
  void onControl(ControlCallback cb);
  /// Replaces the tracker's configuration (marker colours, arena corners, calibration) while
  /// running: frames in between wait in the drop-oldest buffer. An event "vision_reconfigured" is
  /// logged. @throws ConfigError (config invalid or not matching the frame size), InvalidArgument (stopped)
  void setVisionConfig(const vision::VisionConfig& config);
  /// The configuration the tracker uses now.
  vision::VisionConfig visionConfig() const;
  /// The odometry preview of robot `id` on `frame` (a frame of this run): the image around its
  /// marker, the pixels matching its colour and the triangle of its measured pose. nullopt when
  /// the robot has no colour entry or was never seen.
  std::optional<vision::MarkerPreview> markerPreview(const cv::Mat& frame, RobotId id, int half_px = 24) const;
  /// What the frame source reports (for a camera: what the driver accepted); nullopt before start().
  std::optional<vision::CameraReport> cameraReport() const;
  /// Exposure / gain / white balance for a running camera, applied between two frames. false when
  /// the source is not a camera or not started.
  bool applyCameraImageSettings(const vision::CameraImageSettings& settings);
  /// Latency per stage, frames, drops, link statistics.
  log::RunMetrics collectMetrics() const;
  /// collectMetrics() as metrics.json has it.
  nlohmann::json metrics() const;
  const std::string& outputDir() const { return out_dir_; }
  const Experiment& experiment() const { return experiment_; }
  std::vector<RobotId> robots() const;
  std::size_t safetyStops() const { return safety_stops_.load(); }

 private:
  struct Impl;
  Experiment experiment_;
  std::string out_dir_;
  std::unique_ptr<Impl> impl_;
  std::atomic<std::size_t> safety_stops_{0};
};

}  // namespace morepucks::app
