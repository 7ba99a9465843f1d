// SPDX-License-Identifier: GPL-3.0-or-later
// Simulated hardware: every robot is an emulated e-puck on a pseudo-terminal (it integrates its own
// kinematic body from the wheel commands it receives over the real serial protocol), and an overhead
// camera renders what it would see. The tracker, the control loop and the robot links then run
// exactly as on the real arena, and the emulators' bodies are the ground truth. Each camera frame
// also sets every emulator's IR proximity values (what its N command reports) to the readings
// sim::emulateProximity gives its body against the arena's walls, obstacles and the other robots.
// What makes odometry real is modelled too: each robot's wheels are a little larger or smaller than
// nominal (drawn from the seed), bodies that meet are pushed apart and walls hold them (their wheels
// then slip), and scheduled hands occlude the camera's view.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "morepucks/app/experiment.hpp"
#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/wifi_emulator.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/sim/proximity.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/mock_camera.hpp"

namespace morepucks::app {

/// The emulated robots. Thread-safe.
class SimulatedWorld {
 public:
  explicit SimulatedWorld(const Experiment& experiment);
  /// Starts an emulator for the robot (its "radio" and "firmware"); returns the port its link opens:
  /// a pseudo-terminal's path, or tcp://127.0.0.1:PORT. @throws Error
  std::string addRobot(const ExperimentRobot& robot);
  void removeRobot(RobotId id);
  /// Kills a robot's emulator (as if its battery died): its link goes down. false when unknown.
  bool killRobot(RobotId id);
  std::string devicePath(RobotId id) const;
  /// Current true poses of every robot.
  std::vector<RobotObservation> truth() const;
  /// The true wheel scale factors of robot `id` (left, right: 1.01 is a wheel 1 % larger than the
  /// nominal diameter); nullopt when unknown.
  std::optional<std::pair<double, double>> wheelScales(RobotId id) const;
  /// Pushes overlapping bodies apart (each by half the overlap) and back out of walls and
  /// obstacles, without turning their wheels; nothing when the experiment's collisions are off.
  void resolveCollisions();
  /// The wheel speeds (steps/s) each emulated robot is driving at now, by robot: left, right.
  std::map<RobotId, std::pair<int, int>> wheelCommands() const;
  /// Sets every emulated robot's IR proximity values to the noiseless emulated readings of its body
  /// at the poses in `truth` (the arena of the experiment's vision configuration, the other robots
  /// of `truth`); returns what it set, by robot. Robots of `truth` no longer simulated are skipped.
  std::map<RobotId, std::array<std::int16_t, kEpuckProximitySensors>> refreshProximity(
      const std::vector<RobotObservation>& truth);

 private:
  Experiment experiment_;
  sim::ProximityModel proximity_model_;
  double body_radius_m_;
  mutable std::mutex mutex_;
  /// One emulated robot: on Bluetooth (a pseudo-terminal) or on Wi-Fi (a loopback TCP server).
  struct SimRobot {
    std::unique_ptr<comm::EmulatedEpuck> bluetooth;
    std::unique_ptr<comm::EmulatedWifiEpuck> wifi;
    std::string port() const;
    Pose2D pose() const;
    std::pair<int, int> wheels() const;
    void kill();
    void setProximity(const std::array<std::int16_t, 8>& values);
    void push(Vec2 by_m);
  };
  std::map<RobotId, SimRobot> robots_;
  std::map<RobotId, std::pair<double, double>> wheel_scales_;
};

/// The wheel scale factors of robot `id` in an experiment (left, right): one common error drawn in
/// +-wheel_diameter_error and one per wheel in +-wheel_error, from the simulation seed.
std::pair<double, double> drawWheelScales(const SimulationSetup& simulation, RobotId id);
/// The hands of `occlusions` over the arena at `t_s`, drawn at `height_m` above the floor.
std::vector<vision::Occluder> occludersAt(const std::vector<Occlusion>& occlusions, double t_s, double height_m);

/// A frame source that renders the simulated world at the camera's frame rate, in real time.
/// Frames are stamped with the runtime clock (`clock()` = time since the run started); each frame's
/// ground truth is handed to `on_truth` with the same stamp. Every frame refreshes the robots' IR
/// proximity values from that ground truth (SimulatedWorld::refreshProximity).
class SimulatedCameraSource : public vision::FrameSource {
 public:
  using Clock = std::function<Timestamp()>;
  using TruthSink = std::function<void(Timestamp, const std::vector<RobotObservation>&)>;
  /// Renders frame `index` of the robots at their true poses (BGR, the configured size).
  using Renderer = std::function<cv::Mat(const std::vector<RobotObservation>& truth, std::uint64_t index)>;
  /// Frames come from `renderer` when given, else from the mock camera of `config` (with the hands of
  /// `occlusions` drawn at their times on the run's clock). During each of `stalls` no frame comes
  /// (read() waits it out); frame indices go on without a gap.
  SimulatedCameraSource(SimulatedWorld& world, const vision::VisionConfig& config, double noise_sigma, Clock clock,
                        TruthSink on_truth, Renderer renderer = {}, std::vector<Occlusion> occlusions = {},
                        std::vector<CameraStall> stalls = {});
  bool read(vision::Frame& frame) override;
  vision::SourceInfo info() const override;
  /// Makes read() return false (end of stream) from now on.
  void close() { closed_ = true; }

 private:
  /// Waits while the run's clock is inside a stall; the first reading outside every stall.
  Timestamp sitOutStalls();

  SimulatedWorld& world_;
  vision::MockCamera camera_;
  double noise_sigma_;
  Clock clock_;
  TruthSink on_truth_;
  Renderer renderer_;
  std::vector<Occlusion> occlusions_;
  std::vector<CameraStall> stalls_;
  std::uint64_t index_ = 0;
  Timestamp next_{0};
  std::atomic<bool> closed_{false};
};

}  // namespace morepucks::app
