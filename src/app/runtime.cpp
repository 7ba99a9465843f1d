// SPDX-License-Identifier: GPL-3.0-or-later
// The experiment runtime: wires the link pool, the vision pipeline, the control stage, the
// ground-truth comparison and the safety watchdog of one run, and keeps its state, its latest
// snapshot and its subscribers; every event goes through here to events.csv, the log and onEvent.
#include "morepucks/app/runtime.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "morepucks/app/recorder.hpp"
#include "morepucks/app/simulated_world.hpp"
#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/error.hpp"

#include "control_stage.hpp"
#include "link_pool.hpp"
#include "safety_watchdog.hpp"
#include "truth_comparison.hpp"
#include "vision_pipeline.hpp"

namespace morepucks::app {

const char* toString(RuntimeState state) {
  switch (state) {
    case RuntimeState::ready: return "ready";
    case RuntimeState::running: return "running";
    case RuntimeState::paused: return "paused";
    case RuntimeState::stopped: return "stopped";
  }
  return "?";
}

std::string unconfirmedText(const comm::StopReport& r) {
  if (!r.last_confirmed) {
    return "stop NOT confirmed: the robot never reported its speed";
  }
  return fmt::format("stop NOT confirmed: last confirmed speed {} {}", r.last_confirmed->first,
                     r.last_confirmed->second);
}

namespace {

const char* sourceName(SourceKind source) {
  switch (source) {
    case SourceKind::simulated: return "simulated";
    case SourceKind::camera: return "camera";
    case SourceKind::video: return "video";
  }
  return "?";
}

/// When the frame was captured, on the run's clock: the moment the capture thread received it.
/// (A file's frame stamps are presentation times, far from the run's clock when it is read
/// faster than real time.) Frames without that moment fall back to their stamp.
Timestamp capturedAt(const RunClock& clock, const WorldSnapshot& s, const vision::TrackResult& track) {
  if (track.received == std::chrono::steady_clock::time_point{}) {
    return s.stamp;
  }
  return std::chrono::duration_cast<Timestamp>(track.received - clock.t0);
}

}  // namespace

struct Runtime::Impl {
  Impl(Runtime& owner, const Experiment& e, const std::string& dir)
      : self(owner),
        running(dir),
        recorder(dir, e.source == SourceKind::simulated),
        links(
            [this](RobotId id, comm::LinkState s) {
              event({clock.now(), id, EventKind::link_state,
                     fmt::format("robot {} link {}", id.value, comm::toString(s))});
            },
            [this](RobotId id, const comm::StopReport& r) { event(stopEvent(id, r)); }),
        control(e, dir, clock, recorder, links),
        fusion(e),
        vision(e.vision) {
    for (const auto& r : e.robots) {
      robot_times[r.id] = {0.0, std::nullopt};  // part of the run from its start
    }
  }

  // Declared in the order they are needed; destroyed in reverse (threads before what they use).
  Runtime& self;
  log::RunningMarker running;  ///< the run folder's, until metrics.json is written (before any log)
  RunClock clock;
  Recorder recorder;
  std::unique_ptr<SimulatedWorld> world;
  LinkPool links;
  ControlStage control;
  Guarded<PoseFusion> fusion;  // the processing thread's, and the API's when robots change
  TruthComparison truth;
  std::atomic<std::uint64_t> counter_samples{0};
  LatencyStats fusion_ms;  // the pose fusion's compute per frame

  // The run's state, latest results and subscribers (state_mutex).
  mutable std::mutex state_mutex;
  RuntimeState state = RuntimeState::ready;
  std::optional<WorldSnapshot> latest;         ///< the poses the controllers got
  std::optional<WorldSnapshot> latest_camera;  ///< the camera's of the same frame
  std::optional<vision::TrackResult> latest_track;
  std::vector<SnapshotCallback> snapshot_callbacks;
  std::vector<EventCallback> event_callbacks;
  std::vector<FrameCallback> frame_callbacks;
  std::vector<ControlCallback> control_callbacks;
  std::size_t events = 0;
  std::map<RobotId, log::RobotTimes> robot_times;   ///< seconds on the run's clock
  std::map<RobotId, comm::StopReport> final_stops;  ///< stop()'s, stamped on the run's clock

  VisionPipeline vision;
  SimulatedCameraSource::Renderer simulated_renderer;  ///< empty: the mock camera
  std::unique_ptr<SafetyWatchdog> watchdog;
  bool capture_reported = false;  // the watchdog thread's: a failed capture was reported

  void event(const Event& e) {
    recorder.event(e);
    if (e.kind == EventKind::safety_stop) {
      ++self.safety_stops_;
      log::logger()->warn("t={:.3f} s: {}", toSeconds(e.stamp), e.message);
    } else {
      log::logger()->info("t={:.3f} s: {}", toSeconds(e.stamp), e.message);
    }
    std::vector<EventCallback> cbs;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      ++events;
      cbs = event_callbacks;
      if (e.kind == EventKind::robot_added) {
        robot_times[e.robot] = {toSeconds(e.stamp), std::nullopt};
      } else if (e.kind == EventKind::robot_removed) {
        robot_times[e.robot].left_s = toSeconds(e.stamp);
      }
    }
    for (const auto& cb : cbs) {
      cb(e);
    }
  }

  /// What a robot confirmed of its stop, on the run's clock.
  Event stopEvent(RobotId id, const comm::StopReport& r) const {
    const Timestamp at = clock.fromSteady(r.at);
    if (r.confirmed) {
      return {at, id, EventKind::stop_confirmed,
              fmt::format("robot {} stopped (confirmed at t = {:.3f} s)", id.value, toSeconds(at))};
    }
    return {at, id, EventKind::stop_unconfirmed, fmt::format("robot {} {}", id.value, unconfirmedText(r))};
  }

  void reportEvents(const std::vector<Event>& list) {
    for (const auto& e : list) {
      event(e);
    }
  }

  void takeLoopEvents() {
    reportEvents(control.withLoop([](ControlLoop& loop) { return loop.takeEvents(); }));
  }

  void halt(bool on) {
    control.withLoop([on](ControlLoop& loop) { loop.haltAll(on); });
  }

  /// The counters the links received since the last frame, on the run's clock.
  std::vector<OdometrySample> takeCounters() {
    std::vector<OdometrySample> samples = links.takeOdometry();
    for (auto& o : samples) {
      o.t = clock.fromSteady(o.t);
    }
    counter_samples += samples.size();
    return samples;
  }

  /// Every processed frame: the pose fusion, poses and counters, the control step, the truth
  /// comparison, the subscribers.
  void onSnapshot(const WorldSnapshot& s, const vision::TrackResult& track) {
    const Timestamp processed = clock.now();
    const std::vector<OdometrySample> counters = takeCounters();
    std::vector<Event> fusion_events;
    const auto fusion_began = std::chrono::steady_clock::now();
    const WorldSnapshot poses = fusion.with([&](PoseFusion& f) {
      WorldSnapshot out = f.update(s, counters);
      fusion_events = f.takeEvents();
      return out;
    });
    fusion_ms.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - fusion_began).count());
    recorder.odometry(s.sequence, counters);
    recorder.poses(s, poses);
    reportEvents(fusion_events);
    std::vector<Event> loop_events;
    const Timestamp captured = capturedAt(clock, s, track);
    const std::optional<TickResult> tick = control.step(poses, captured, processed, loop_events);
    reportEvents(loop_events);
    if (!track.events.empty()) {  // robot_lost, colour_drift, ... of the run's robots, on its clock
      const auto in_run = control.withLoop([](const ControlLoop& loop) { return loop.robots(); });
      for (Event e : track.events) {
        if (std::find(in_run.begin(), in_run.end(), e.robot) != in_run.end()) {
          e.stamp = captured;
          event(e);
        }
      }
    }
    truth.compare(s);
    truth.compareEstimates(poses);
    publish(poses, s, track, tick);
  }

  void publish(const WorldSnapshot& s, const WorldSnapshot& camera, const vision::TrackResult& track,
               const std::optional<TickResult>& tick) {
    std::vector<SnapshotCallback> cbs;
    std::vector<ControlCallback> control_cbs;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      latest = s;
      latest_camera = camera;
      latest_track = track;
      cbs = snapshot_callbacks;
      if (tick) {
        control_cbs = control_callbacks;
      }
    }
    for (const auto& cb : cbs) {
      cb(s);
    }
    if (!control_cbs.empty()) {
      ControlReport report;
      report.tick = *tick;
      report.position_error_m = truth.lastErrors();
      for (const auto& cb : control_cbs) {
        cb(report);
      }
    }
  }

  /// Capture ended with an error (a camera failing, a truncated file): stop every robot, say so.
  void checkCapture() {
    if (capture_reported) {
      return;
    }
    const std::string error = vision.captureError();
    if (error.empty()) {
      return;
    }
    capture_reported = true;
    links.stopAllWheels();
    event({clock.now(), RobotId{0}, EventKind::capture_failed,
           fmt::format("capture failed: {}; all robots stopped", error), error});
  }

  void onStall(bool stale) {
    if (stale) {
      links.stopAllWheels();
      event({clock.now(), RobotId{0}, EventKind::safety_stop,
             "no control step for too long (camera or processing stalled); all robots stopped", "no_control_step"});
    } else {
      event({clock.now(), RobotId{0}, EventKind::safety_clear, "control steps resumed"});
    }
  }

  void startWatchdog(const Experiment& e) {
    // No control step for longer than the pose-age limit (camera stalled, processing died): stop all.
    const Timestamp limit = fromSeconds(e.safety.max_pose_age_s) + fromSeconds(1.0 / e.control_rate_hz);
    SafetyWatchdog::Hooks hooks;
    hooks.clock = [this]() { return clock.now(); };
    hooks.last_tick = [this]() { return control.lastTick(); };
    hooks.check_capture = [this]() { checkCapture(); };
    hooks.poll_batteries = [this]() { links.pollBatteries(); };
    hooks.on_change = [this](bool stale) { onStall(stale); };
    watchdog = std::make_unique<SafetyWatchdog>(limit, std::move(hooks));
    watchdog->start();
  }

  std::unique_ptr<vision::FrameSource> makeSource(const Experiment& e, SimulatedCameraSource*& simulated) {
    if (e.source == SourceKind::simulated) {
      auto sim = std::make_unique<SimulatedCameraSource>(
          *world, e.vision, e.simulation.noise_sigma, [this]() { return clock.now(); },
          [this](Timestamp stamp, const std::vector<RobotObservation>& robots) {
            recorder.truth(stamp, robots);
            truth.addTruth(stamp, robots);
          },
          simulated_renderer, e.simulation.occlusions, e.simulation.camera_stalls);
      simulated = sim.get();
      return sim;
    }
    if (e.source == SourceKind::camera) {
      return std::make_unique<vision::CameraSource>(e.camera);
    }
    return std::make_unique<vision::VideoFileSource>(e.video_path, e.video_pacing);
  }

  /// The frame source behind the recording tap (when recording video or someone subscribed).
  void openVision(const Experiment& e) {
    SimulatedCameraSource* simulated = nullptr;
    vision.open(makeSource(e, simulated), simulated, e.vision);
    std::vector<FrameCallback> taps;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      taps = frame_callbacks;
    }
    if (e.record.video || !taps.empty()) {
      vision.tap(
          e.record.video ? &recorder : nullptr, e.record.video_overlay,
          [this]() {
            std::lock_guard<std::mutex> lock(state_mutex);
            return latest_track;
          },
          std::move(taps));
    }
    vision.build([this](const WorldSnapshot& s, const vision::TrackResult& t) { onSnapshot(s, t); });
  }

  void flushRecords() {
    recorder.flush();
    control.flush();
  }
};

Runtime::Runtime(Experiment experiment, std::string out_dir)
    : experiment_(std::move(experiment)), out_dir_(std::move(out_dir)) {
  log::prepareOutputDir(out_dir_, "poses.csv", false);
  impl_ = std::make_unique<Impl>(*this, experiment_, out_dir_);
}

Runtime::~Runtime() {
  try {
    stop();
  } catch (...) {  // NOLINT(bugprone-empty-catch): destructors must not throw; stop() logged already
  }
}

void Runtime::start(double connect_timeout_s) {
  start(experiment_, connect_timeout_s);
}

void Runtime::start(const Experiment& as_edited, double connect_timeout_s) {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state != RuntimeState::ready) {
      throw InvalidArgument(fmt::format("cannot start a runtime that is {}", toString(m.state)));
    }
  }
  if (robotIds(as_edited) != robots()) {
    throw InvalidArgument("the experiment to record does not have the runtime's robots");
  }
  saveExperiment(as_edited, (std::filesystem::path(out_dir_) / "experiment.json").string());
  m.clock.t0 = std::chrono::steady_clock::now();
  if (experiment_.source == SourceKind::simulated) {
    m.world = std::make_unique<SimulatedWorld>(experiment_);
  }
  m.links.start(m.world.get());
  for (const auto& r : experiment_.robots) {
    m.links.open(r);
  }
  // A robot that does not connect in time stays gated (link_down) and is logged.
  m.links.waitReady(connect_timeout_s, [&](RobotId id, const comm::Link& link) {
    m.event(
        {m.clock.now(), id, EventKind::link_timeout,
         fmt::format("robot {} did not connect within {:.1f} s: {}", id.value, connect_timeout_s, link.lastError())});
  });
  m.openVision(experiment_);
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    m.state = RuntimeState::running;
  }
  m.event({m.clock.now(), RobotId{0}, EventKind::started,
           fmt::format("experiment \"{}\" started with {} robots ({})", experiment_.name, experiment_.robots.size(),
                       m.vision.info().description)});
  m.vision.run();
  m.startWatchdog(experiment_);
}

bool Runtime::setCameraSettings(const vision::CameraSettings& settings) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state != RuntimeState::ready) {
    return false;
  }
  experiment_.camera = settings;
  return true;
}

bool Runtime::setSimulatedRenderer(SimulatedCameraSource::Renderer renderer) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state != RuntimeState::ready || experiment_.source != SourceKind::simulated) {
    return false;
  }
  impl_->simulated_renderer = std::move(renderer);
  return true;
}

bool Runtime::setRecordVideo(bool video, bool overlay) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state != RuntimeState::ready) {
    return false;
  }
  experiment_.record.video = video;
  experiment_.record.video_overlay = overlay;
  return true;
}

void Runtime::pause() {
  auto& m = *impl_;
  m.halt(true);
  m.links.stopAllWheels();
  std::lock_guard<std::mutex> lock(m.state_mutex);
  if (m.state == RuntimeState::running) {
    m.state = RuntimeState::paused;
  }
}

void Runtime::resume() {
  auto& m = *impl_;
  m.halt(false);
  std::lock_guard<std::mutex> lock(m.state_mutex);
  if (m.state == RuntimeState::paused) {
    m.state = RuntimeState::running;
  }
}

void Runtime::emergencyStop() {
  pause();
  impl_->event({impl_->clock.now(), RobotId{0}, EventKind::emergency_stop, "emergency stop: every robot stopped"});
}

void Runtime::stop() {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state == RuntimeState::stopped) {
      return;
    }
    if (m.state == RuntimeState::ready) {
      m.state = RuntimeState::stopped;
      m.flushRecords();
      return;
    }
  }
  m.halt(true);
  if (m.watchdog) {
    m.watchdog->stop();
  }
  // Robots first, while the links are still up: the next control step holds every robot (its
  // zero commands go out through the gate), then every link has handed its stop to the port; at
  // most 150 ms in all when no frame comes.
  m.links.stopAllWheels();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(150);
  m.control.waitForNextStep(deadline);
  m.links.waitWheelCommandsSent(deadline);
  m.vision.stop();
  const std::map<RobotId, comm::StopReport> stops = m.links.closeAll();
  const auto confirmed = static_cast<std::size_t>(
      std::count_if(stops.begin(), stops.end(), [](const auto& s) { return s.second.confirmed; }));
  m.event({m.clock.now(), RobotId{0}, EventKind::stopped,
           fmt::format("experiment stopped; {} of {} robots confirmed their stop", confirmed, stops.size())});
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    for (const auto& [id, r] : stops) {
      m.final_stops[id] = {r.confirmed, m.clock.fromSteady(r.at), r.last_confirmed};
    }
  }
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    m.state = RuntimeState::stopped;
  }
  m.recorder.closeVideo();
  m.flushRecords();
  log::writeFileAtomically((std::filesystem::path(out_dir_) / "metrics.json").string(), metrics().dump(2) + "\n");
  m.running.finish();
}

void Runtime::addRobot(const ExperimentRobot& robot) {
  auto& m = *impl_;
  m.control.withLoop([&](ControlLoop& loop) { loop.addRobot(robot, m.clock.now()); });
  m.fusion.with([&](PoseFusion& f) { f.setRobot(robot); });
  if (state() == RuntimeState::ready) {
    experiment_.robots.push_back(robot);  // start() opens its link and, simulated, its emulator
  }
  if (robot.port == "emulated" && m.world) {
    m.world->addRobot(robot);
  }
  if (m.links.started()) {
    m.links.open(robot);
  }
}

bool Runtime::removeRobot(RobotId id) {
  auto& m = *impl_;
  const bool removed = m.control.withLoop([&](ControlLoop& loop) { return loop.removeRobot(id, m.clock.now()); });
  m.fusion.with([&](PoseFusion& f) { f.removeRobot(id); });
  if (state() == RuntimeState::ready) {
    auto& robots = experiment_.robots;
    robots.erase(std::remove_if(robots.begin(), robots.end(), [id](const ExperimentRobot& r) { return r.id == id; }),
                 robots.end());
  }
  m.links.remove(id);
  if (m.world) {
    m.world->removeRobot(id);
  }
  m.takeLoopEvents();
  return removed;
}

bool Runtime::setController(RobotId id, const std::string& name, const control::ParamSet& params) {
  auto& m = *impl_;
  return m.control.withLoop([&](ControlLoop& loop) { return loop.setController(id, name, params, m.clock.now()); });
}

bool Runtime::disconnectRobot(RobotId id) {
  return impl_->links.close(id);
}

bool Runtime::connectRobot(RobotId id, const std::string& port) {
  auto& m = *impl_;
  std::optional<ExperimentRobot> robot = m.links.setup(id);
  if (!robot || !m.links.started()) {
    return false;
  }
  if (!port.empty()) {
    robot->port = port;
  }
  m.links.close(id);
  m.links.open(*robot);
  return true;
}

bool Runtime::jog(RobotId id, std::optional<control::WheelSpeeds> wheels) {
  auto& m = *impl_;
  return m.control.withLoop([&](ControlLoop& loop) { return loop.setManual(id, wheels, m.clock.now()); });
}

bool Runtime::killSimulatedRobot(RobotId id) {
  return impl_->world && impl_->world->killRobot(id);
}

std::map<RobotId, std::pair<int, int>> Runtime::simulatedWheelCommands() const {
  return impl_->world ? impl_->world->wheelCommands() : std::map<RobotId, std::pair<int, int>>{};
}

RuntimeState Runtime::state() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  return impl_->state;
}

double Runtime::elapsedSeconds() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state == RuntimeState::ready) {
    return 0.0;
  }
  return toSeconds(impl_->clock.now());  // the run's clock: every logged stamp uses it too
}

bool Runtime::finished() const {
  if (impl_->vision.captureEnded()) {
    return true;  // the source ended (video file) or failed
  }
  if (!impl_->vision.failure().empty()) {
    return true;  // the processing failed (a log that cannot be written: a full disk): nothing is recorded any more
  }
  return experiment_.duration_s > 0.0 && elapsedSeconds() >= experiment_.duration_s;
}

std::string Runtime::failure() const {
  return impl_->vision.failure();
}

std::optional<WorldSnapshot> Runtime::latestSnapshot() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  return impl_->latest;
}

std::optional<vision::TrackResult> Runtime::latestTrack() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  return impl_->latest_track;
}

void Runtime::onSnapshot(SnapshotCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  impl_->snapshot_callbacks.push_back(std::move(cb));
}

void Runtime::onFrame(FrameCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  impl_->frame_callbacks.push_back(std::move(cb));
}

void Runtime::onEvent(EventCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  impl_->event_callbacks.push_back(std::move(cb));
}

void Runtime::onControl(ControlCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  impl_->control_callbacks.push_back(std::move(cb));
}

std::map<RobotId, comm::StopReport> Runtime::stopReports() const {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  return impl_->final_stops;
}

std::vector<RobotId> Runtime::robots() const {
  return impl_->control.withLoop([](const ControlLoop& loop) { return loop.robots(); });
}

nlohmann::json Runtime::metrics() const {
  return toJson(collectMetrics());
}

log::RunMetrics Runtime::collectMetrics() const {
  auto& m = *impl_;
  log::RunMetrics r;
  log::ArenaMetrics& a = r.arena.emplace();
  r.name = experiment_.name;
  r.source = sourceName(experiment_.source);
  r.duration_s = elapsedSeconds();
  a.frames_captured = m.vision.framesCaptured();
  a.capture_fps = m.vision.captureRate_hz();
  if (const std::string e = m.vision.captureError(); !e.empty()) {
    a.capture_error = e;
  }
  a.dropped_frames = m.vision.droppedFrames();
  a.processing = m.vision.processing();
  r.control_steps = m.control.steps();
  a.safety_stops = safety_stops_.load();
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    r.events = m.events;
    r.robot_times = m.robot_times;
  }
  m.control.latencies(a.capture_to_processed, a.capture_to_commanded, a.capture_to_written);
  if (experiment_.source == SourceKind::simulated) {
    a.tracking_vs_truth = m.truth.summaries();
    a.min_inter_robot_distance_m = m.truth.minimumDistance_m();
    a.odometry.fused_vs_truth = m.truth.fusedSummaries();
    a.odometry.predicted_vs_truth = m.truth.predictedSummaries();
  }
  a.odometry.pose_source = toString(experiment_.pose_source);
  a.odometry.fusion_ms = m.fusion_ms.summarize();
  a.odometry.counter_samples = m.counter_samples.load();
  a.odometry.counter_samples_dropped = m.links.odometryDropped();
  for (const auto& [id, o] : m.fusion.with([](const PoseFusion& f) { return f.report(); })) {
    a.odometry.robots[id] = {o.left_scale, o.right_scale, o.slips, std::nullopt};
    if (m.world) {
      a.odometry.robots[id].true_wheel_scales = m.world->wheelScales(id);
    }
  }
  a.links = m.links.metrics();
  m.control.addGroupMetrics(r.group);
  if (experiment_.success) {
    r.success = experiment_.success->met(toJson(r));  // it may judge any other metric
  }
  return r;
}

void Runtime::setVisionConfig(const vision::VisionConfig& config) {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state == RuntimeState::stopped) {
      throw InvalidArgument(fmt::format("cannot reconfigure the tracker of a runtime that is {}", toString(m.state)));
    }
  }
  if (m.vision.reconfigure(config)) {
    m.event({m.clock.now(), RobotId{0}, EventKind::vision_reconfigured,
             "tracker reconfigured (marker colours or arena corners)"});
  }
}

vision::VisionConfig Runtime::visionConfig() const {
  return impl_->vision.config();
}

std::optional<vision::CameraReport> Runtime::cameraReport() const {
  return impl_->vision.cameraReport(experiment_.source == SourceKind::simulated ? "simulated camera (rendered frames)"
                                                                                : "video file");
}

bool Runtime::applyCameraImageSettings(const vision::CameraImageSettings& settings) {
  auto& m = *impl_;
  if (!m.vision.applyImageSettings(settings)) {
    return false;
  }
  m.event({m.clock.now(), RobotId{0}, EventKind::camera_settings,
           "camera exposure / gain / white balance change requested"});
  return true;
}

std::optional<vision::MarkerPreview> Runtime::markerPreview(const cv::Mat& frame, RobotId id, int half_px) const {
  auto& m = *impl_;
  std::optional<vision::TrackResult> track;
  std::optional<WorldSnapshot> snapshot;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    track = m.latest_track;
    snapshot = m.latest_camera;  // the triangle of the pose the camera measured
  }
  if (frame.empty() || !snapshot) {
    return std::nullopt;
  }
  return m.vision.preview(frame, id, half_px, track, *snapshot);
}

}  // namespace morepucks::app
