// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/runtime.hpp"

#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "morepucks/app/latency.hpp"
#include "morepucks/app/recorder.hpp"
#include "morepucks/app/simulated_world.hpp"
#include "morepucks/comm/codec.hpp"
#include "morepucks/comm/port.hpp"
#include "morepucks/comm/robot_link.hpp"
#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/group_diagnostics.hpp"
#include "morepucks/vision/marker_preview.hpp"
#include "morepucks/vision/runners.hpp"
#include "morepucks/vision/tracker.hpp"

namespace morepucks::app {

const char* toString(RuntimeState state) {
  switch (state) {
    case RuntimeState::Ready: return "ready";
    case RuntimeState::Running: return "running";
    case RuntimeState::Paused: return "paused";
    case RuntimeState::Stopped: return "stopped";
    case RuntimeState::Failed: return "failed";
  }
  return "?";
}

namespace {

LinkHealth healthOf(comm::LinkState s) {
  switch (s) {
    case comm::LinkState::ready: return LinkHealth::Ready;
    case comm::LinkState::connecting:
    case comm::LinkState::degraded: return LinkHealth::Degraded;
    case comm::LinkState::disconnected:
    case comm::LinkState::stopped: return LinkHealth::Down;
  }
  return LinkHealth::Down;
}

/// Passes frames through, hands them to the frame subscribers and records them (optionally with
/// the latest tracking overlaid).
class RecordingSource : public vision::FrameSource {
 public:
  RecordingSource(vision::FrameSource& inner, Recorder* recorder, bool overlay,
                  std::function<std::optional<vision::TrackResult>()> latest, std::vector<Runtime::FrameCallback> taps)
      : inner_(inner), recorder_(recorder), overlay_(overlay), latest_(std::move(latest)), taps_(std::move(taps)) {}
  bool read(vision::Frame& frame) override {
    if (!inner_.read(frame)) {
      return false;
    }
    for (const auto& tap : taps_) {
      tap(frame.image, frame.stamp);
    }
    if (recorder_ == nullptr) {
      return true;
    }
    if (!overlay_) {
      recorder_->frame(frame.image, inner_.info().fps);
      return true;
    }
    cv::Mat img = frame.image.clone();
    if (auto t = latest_()) {
      for (const auto& r : t->robots) {
        if (r.visible) {
          const cv::Point p(static_cast<int>(r.image_px.x), static_cast<int>(r.image_px.y));
          cv::circle(img, p, 12, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
          cv::putText(img, std::to_string(r.id.value), p + cv::Point(10, -10), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                      cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
        }
      }
    }
    recorder_->frame(img, inner_.info().fps);
    return true;
  }
  vision::SourceInfo info() const override { return inner_.info(); }
  std::string endProblem() const override { return inner_.endProblem(); }

 private:
  vision::FrameSource& inner_;
  Recorder* recorder_;
  bool overlay_;
  std::function<std::optional<vision::TrackResult>()> latest_;
  std::vector<Runtime::FrameCallback> taps_;
};

}  // namespace

struct Runtime::Impl {
  explicit Impl(Runtime& owner, const Experiment& e, const std::string& dir)
      : self(owner),
        tracker(std::make_unique<vision::Tracker>(e.vision)),
        loop(e),
        recorder(dir, e.source == SourceKind::Simulated),
        diagnostics((std::filesystem::path(dir) / "diagnostics.csv").string(), false) {
    for (const auto& r : e.robots) {
      robot_times[r.id] = {0.0, std::nullopt};  // part of the run from its start
    }
  }

  Runtime& self;
  /// diagnostics.csv rows and the metrics aggregates of one control step (robots that the gate let
  /// through: a stopped robot reports nothing and spends no effort).
  void recordDiagnostics(const TickResult& tick) {
    std::vector<sim::DiagnosticsRecorder::RobotDiagnostics> reported;
    std::lock_guard<std::mutex> lock(diagnostics_mutex);
    for (const auto& c : tick.commands) {
      if (c.gate == GateReason::None) {
        reported.emplace_back(c.id, &c.diagnostics);
        diagnostics.effort(c.command, tick.dt_s);
      }
    }
    sim::GroupGraph group;
    group.lambda2_true = tick.lambda2_true;
    group.components = tick.components;
    diagnostics.tick(toSeconds(tick.stamp), tick.dt_s, reported, group);
    if (tick.obstacle_clearance_m) {
      diagnostics.clearance(*tick.obstacle_clearance_m);
    }
  }
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  Timestamp clock() const { return std::chrono::duration_cast<Timestamp>(std::chrono::steady_clock::now() - t0); }

  std::unique_ptr<comm::IoThread> io;
  std::unique_ptr<SimulatedWorld> world;
  mutable std::mutex links_mutex;
  std::map<RobotId, std::shared_ptr<comm::RobotLink>> links;
  std::map<RobotId, ExperimentRobot> setups;  // what each link was opened with

  std::unique_ptr<vision::FrameSource> source;
  SimulatedCameraSource* sim_source = nullptr;
  std::unique_ptr<RecordingSource> recording_source;
  vision::FrameBuffer buffer{2};
  std::unique_ptr<vision::Tracker> tracker;  // replaced by setVisionConfig (pipeline_mutex)
  std::unique_ptr<vision::CaptureRunner> capture;
  std::unique_ptr<vision::ProcessingRunner> processing;
  std::mutex pipeline_mutex;                 // the processing runner and the tracker it uses
  vision::ProcessingStats processed_before;  // by processing runners retired by setVisionConfig

  mutable std::mutex control_mutex;
  ControlLoop loop;
  Recorder recorder;
  /// When each robot joined (start or added) and left (removed), seconds on the run's clock (state_mutex).
  std::map<RobotId, std::pair<std::optional<double>, std::optional<double>>> robot_times;
  mutable std::mutex diagnostics_mutex;
  sim::DiagnosticsRecorder diagnostics;  // diagnostics.csv and the aggregates of metrics.json

  LatencyStats to_processed;
  LatencyStats to_commanded;
  LatencyStats to_written;
  LatencyStats position_error_mm;
  LatencyStats heading_error_deg;
  std::mutex truth_mutex;
  std::deque<std::pair<Timestamp, std::vector<RobotObservation>>> truth_frames;
  std::map<RobotId, double> last_position_error_m;  // guarded by truth_mutex

  mutable std::mutex state_mutex;
  RuntimeState state = RuntimeState::Ready;
  std::optional<WorldSnapshot> latest;
  std::optional<vision::TrackResult> latest_track;
  std::vector<SnapshotCallback> snapshot_callbacks;
  std::vector<EventCallback> event_callbacks;
  std::vector<FrameCallback> frame_callbacks;
  std::vector<ControlCallback> control_callbacks;
  std::size_t events = 0;
  Timestamp started{0};
  std::atomic<bool> source_ended{false};
  std::atomic<Timestamp::rep> last_tick_ns{0};

  std::thread watchdog;
  std::atomic<bool> stop_watchdog{false};
  std::mutex battery_mutex;
  std::map<RobotId, std::string> battery;  // the last battery reply of each robot ("3650 (87%)")

  // Asks every ready link for its battery state (ASCII b, between two polls); replies on the io thread.
  void queryBatteries() {
    std::map<RobotId, std::shared_ptr<comm::RobotLink>> copy;
    {
      std::lock_guard<std::mutex> lock(links_mutex);
      copy = links;
    }
    for (const auto& [id, l] : copy) {
      if (l->state() != comm::LinkState::ready) {
        continue;
      }
      const RobotId robot = id;
      l->queryAscii(comm::ascii::battery(), 'b', [this, robot](std::optional<std::string> reply) {
        if (!reply) {
          return;
        }
        std::string text = *reply;
        if (text.rfind("b,", 0) == 0) {
          text = text.substr(2);
        } else if (text.rfind("z,", 0) == 0) {
          text = "not reported by this firmware";
        }
        std::lock_guard<std::mutex> lock(battery_mutex);
        battery[robot] = text;
      });
    }
  }

  void event(Timestamp stamp, RobotId robot, const std::string& kind, const std::string& message) {
    recorder.event(stamp, robot, kind, message);
    if (kind == "safety_stop") {
      ++self.safety_stops_;
      log::logger()->warn("t={:.3f} s: {}", toSeconds(stamp), message);
    } else {
      log::logger()->info("t={:.3f} s: {}", toSeconds(stamp), message);
    }
    std::vector<EventCallback> cbs;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      ++events;
      cbs = event_callbacks;
      if (kind == "robot_added") {
        robot_times[robot] = {toSeconds(stamp), std::nullopt};
      } else if (kind == "robot_removed") {
        robot_times[robot].second = toSeconds(stamp);
      }
    }
    for (const auto& cb : cbs) {
      cb({stamp, robot, kind, message});
    }
  }

  void connect(const ExperimentRobot& r) {
    if (r.port == "none") {
      return;  // dry run: commands are computed and logged, never sent
    }
    std::string port = r.port;
    if (port == "emulated") {
      port = world->devicePath(r.id);
      if (port.empty()) {
        port = world->addRobot(r);
      }
    }
    comm::LinkConfig cfg;
    cfg.name = r.name;
    cfg.poll_period_ms = 100;
    auto link = comm::RobotLink::create(*io, comm::serialPortFactory(port), cfg);
    const RobotId id = r.id;
    link->onStateChange([this, id](comm::LinkState s) {
      event(clock(), id, "link_state", fmt::format("robot {} link {}", id.value, comm::toString(s)));
    });
    link->start();
    std::lock_guard<std::mutex> lock(links_mutex);
    links[r.id] = std::move(link);
    setups[r.id] = r;
  }

  void stopAllLinks(bool zero_first) {
    std::map<RobotId, std::shared_ptr<comm::RobotLink>> copy;
    {
      std::lock_guard<std::mutex> lock(links_mutex);
      copy = links;
    }
    if (zero_first) {
      for (auto& [id, l] : copy) {
        l->setSpeed(0, 0);
      }
    }
  }

  /// When the frame was captured, on the run's clock: the moment the capture thread received it.
  /// (A file's frame stamps are presentation times, far from the run's clock when it is read
  /// faster than real time.) Frames without that moment fall back to their stamp.
  Timestamp capturedAt(const WorldSnapshot& s, const vision::TrackResult& track) const {
    if (track.received == std::chrono::steady_clock::time_point{}) {
      return s.stamp;
    }
    return std::chrono::duration_cast<Timestamp>(track.received - t0);
  }

  void onSnapshot(const WorldSnapshot& s, const vision::TrackResult& track) {
    const Timestamp processed = clock();
    recorder.poses(s);
    const Timestamp captured = capturedAt(s, track);
    to_processed.add(toSeconds(processed - captured) * 1000.0);
    std::map<RobotId, LinkHealth> health;
    std::map<RobotId, std::shared_ptr<comm::RobotLink>> link_copy;
    {
      std::lock_guard<std::mutex> lock(links_mutex);
      link_copy = links;
    }
    for (const auto& [id, l] : link_copy) {
      health[id] = healthOf(l->state());
    }
    // The IR readings the links polled, when fresh (under half a second old).
    std::map<RobotId, std::array<double, 8>> proximity;
    for (const auto& [id, l] : link_copy) {
      const comm::SensorSnapshot sensors = l->sensors();
      if (sensors.values.proximity && comm::steadyNow() - sensors.proximity_time < std::chrono::milliseconds(500)) {
        std::array<double, 8> p{};
        for (std::size_t k = 0; k < 8; ++k) {
          p[k] = (*sensors.values.proximity)[k];
        }
        proximity[id] = p;
      }
    }
    std::optional<TickResult> tick;
    std::vector<ControlEvent> control_events;
    {
      std::lock_guard<std::mutex> lock(control_mutex);
      tick = loop.process(s, health, proximity);
      control_events = loop.takeEvents();
    }
    if (tick) {
      const Timestamp commanded = clock();
      for (const auto& c : tick->commands) {
        auto it = link_copy.find(c.id);
        if (it != link_copy.end()) {
          it->second->setSpeed(c.wheels.left_steps_s, c.wheels.right_steps_s);
        }
      }
      recorder.commands(*tick);
      recordDiagnostics(*tick);
      const Timestamp written = clock();
      to_commanded.add(toSeconds(commanded - captured) * 1000.0);
      to_written.add(toSeconds(written - captured) * 1000.0);
      last_tick_ns.store(written.count());
    }
    for (const auto& e : control_events) {
      event(e.stamp, e.robot, e.kind, e.message);
    }
    for (const auto& e : track.events) {  // robot_lost, colour_drift, ... (vision::TrackingEvent)
      event(captured, e.robot, e.kind, e.message);
    }
    // Tracking error against the simulator's ground truth of the same frame.
    {
      std::lock_guard<std::mutex> lock(truth_mutex);
      while (!truth_frames.empty() && truth_frames.front().first < s.stamp) {
        truth_frames.pop_front();
      }
      if (!truth_frames.empty() && truth_frames.front().first == s.stamp) {
        last_position_error_m.clear();
        for (const auto& t : truth_frames.front().second) {
          const RobotObservation* o = s.find(t.id);
          if (o != nullptr && o->visible) {
            const double error_m = distance(o->pose.position(), t.pose.position());
            last_position_error_m[t.id] = error_m;
            position_error_mm.add(error_m * 1000.0);
            heading_error_deg.add(std::abs(radToDeg(angleDifference(o->pose.theta_rad, t.pose.theta_rad))));
          }
        }
      }
    }
    std::vector<SnapshotCallback> cbs;
    std::vector<ControlCallback> control_cbs;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      latest = s;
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
      {
        std::lock_guard<std::mutex> lock(truth_mutex);
        report.position_error_m = last_position_error_m;
      }
      for (const auto& cb : control_cbs) {
        cb(report);
      }
    }
  }

  /// Capture ended with an error (a camera failing, a truncated file): stop every robot, say so.
  void checkCapture(bool& reported) {
    if (reported || !capture || capture->running() || capture->error().empty()) {
      return;
    }
    reported = true;
    stopAllLinks(true);
    event(clock(), RobotId{0}, "capture_failed",
          fmt::format("capture failed: {}; all robots stopped", capture->error()));
  }

  void watchdogLoop() {
    // No control step for longer than the pose-age limit (camera stalled, processing died): stop all.
    bool tripped = false;
    bool capture_reported = false;
    const auto limit = fromSeconds(loop.experiment().safety.max_pose_age_s);
    auto next_battery = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (!stop_watchdog.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (std::chrono::steady_clock::now() >= next_battery) {
        queryBatteries();
        next_battery += std::chrono::seconds(10);
      }
      checkCapture(capture_reported);
      const Timestamp last{last_tick_ns.load()};
      if (last == Timestamp{0}) {
        continue;
      }
      const bool stale = clock() - last > limit + fromSeconds(1.0 / loop.experiment().control_rate_hz);
      if (stale && !tripped) {
        stopAllLinks(true);
        event(clock(), RobotId{0}, "safety_stop",
              "no control step for too long (camera or processing stalled); all robots stopped");
      } else if (!stale && tripped) {
        event(clock(), RobotId{0}, "safety_clear", "control steps resumed");
      }
      tripped = stale;
    }
  }
};

Runtime::Runtime(Experiment experiment, std::string out_dir)
    : experiment_(std::move(experiment)), out_dir_(std::move(out_dir)) {
  log::prepareOutputDir(out_dir_, "poses.csv", false);
  impl_ = std::make_unique<Impl>(*this, experiment_, out_dir_);
  log::writeFileAtomically((std::filesystem::path(out_dir_) / "experiment.json").string(),
                           experiment_.document.dump(2) + "\n");
}

Runtime::~Runtime() {
  try {
    stop();
  } catch (...) {  // NOLINT(bugprone-empty-catch): destructors must not throw; stop() logged already
  }
}

void Runtime::start(double connect_timeout_s) {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state != RuntimeState::Ready) {
      throw InvalidArgument(fmt::format("cannot start a runtime that is {}", toString(m.state)));
    }
  }
  m.t0 = std::chrono::steady_clock::now();
  m.io = std::make_unique<comm::IoThread>();
  if (experiment_.source == SourceKind::Simulated) {
    m.world = std::make_unique<SimulatedWorld>(experiment_);
  }
  for (const auto& r : experiment_.robots) {
    m.connect(r);
  }
  // Wait for the links: a robot that does not connect in time stays gated (link_down) and is logged.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(connect_timeout_s);
  std::map<RobotId, std::shared_ptr<comm::RobotLink>> copy;
  {
    std::lock_guard<std::mutex> lock(m.links_mutex);
    copy = m.links;
  }
  for (const auto& [id, link] : copy) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (!link->waitFor(comm::LinkState::ready, static_cast<int>(std::max<std::int64_t>(0, left.count())))) {
      m.event(
          m.clock(), id, "link_timeout",
          fmt::format("robot {} did not connect within {:.1f} s: {}", id.value, connect_timeout_s, link->lastError()));
    }
  }
  // Frame source.
  if (experiment_.source == SourceKind::Simulated) {
    auto sim = std::make_unique<SimulatedCameraSource>(
        *m.world, experiment_.vision, experiment_.simulation.noise_sigma, [&m]() { return m.clock(); },
        [&m](Timestamp stamp, const std::vector<RobotObservation>& truth) {
          m.recorder.truth(stamp, truth);
          std::lock_guard<std::mutex> lock(m.truth_mutex);
          m.truth_frames.emplace_back(stamp, truth);
          while (m.truth_frames.size() > 30) {
            m.truth_frames.pop_front();
          }
        });
    m.sim_source = sim.get();
    m.source = std::move(sim);
  } else if (experiment_.source == SourceKind::Camera) {
    m.source = std::make_unique<vision::CameraSource>(experiment_.camera);
  } else {
    m.source = std::make_unique<vision::VideoFileSource>(experiment_.video_path, experiment_.video_pacing);
  }
  const auto info = m.source->info();
  vision::checkFrameSize(experiment_.vision, info.width_px, info.height_px);
  vision::FrameSource* feed = m.source.get();
  std::vector<FrameCallback> taps;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    taps = m.frame_callbacks;
  }
  if (experiment_.record.video || !taps.empty()) {
    m.recording_source = std::make_unique<RecordingSource>(
        *m.source, experiment_.record.video ? &m.recorder : nullptr, experiment_.record.video_overlay,
        [&m]() {
          std::lock_guard<std::mutex> lock(m.state_mutex);
          return m.latest_track;
        },
        std::move(taps));
    feed = m.recording_source.get();
  }
  m.capture = std::make_unique<vision::CaptureRunner>(*feed, m.buffer);
  m.processing = std::make_unique<vision::ProcessingRunner>(
      m.buffer, *m.tracker, [&m](const WorldSnapshot& s, const vision::TrackResult& t) { m.onSnapshot(s, t); });
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    m.state = RuntimeState::Running;
    m.started = m.clock();
  }
  m.event(m.clock(), RobotId{0}, "started",
          fmt::format("experiment \"{}\" started with {} robots ({})", experiment_.name, experiment_.robots.size(),
                      info.description));
  m.processing->start();
  m.capture->start();
  m.watchdog = std::thread([&m]() { m.watchdogLoop(); });
}

bool Runtime::setCameraSettings(const vision::CameraSettings& settings) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state != RuntimeState::Ready) {
    return false;
  }
  experiment_.camera = settings;
  return true;
}

bool Runtime::setRecordVideo(bool video, bool overlay) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  if (impl_->state != RuntimeState::Ready) {
    return false;
  }
  experiment_.record.video = video;
  experiment_.record.video_overlay = overlay;
  return true;
}

void Runtime::pause() {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    m.loop.haltAll(true);
  }
  m.stopAllLinks(true);
  std::lock_guard<std::mutex> lock(m.state_mutex);
  if (m.state == RuntimeState::Running) {
    m.state = RuntimeState::Paused;
  }
}

void Runtime::resume() {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    m.loop.haltAll(false);
  }
  std::lock_guard<std::mutex> lock(m.state_mutex);
  if (m.state == RuntimeState::Paused) {
    m.state = RuntimeState::Running;
  }
}

void Runtime::emergencyStop() {
  pause();
  impl_->event(impl_->clock(), RobotId{0}, "emergency_stop", "emergency stop: every robot stopped");
}

void Runtime::stop() {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state == RuntimeState::Stopped) {
      return;
    }
    if (m.state == RuntimeState::Ready) {
      m.state = RuntimeState::Stopped;
      m.recorder.flush();
      {
        std::lock_guard<std::mutex> dlock(m.diagnostics_mutex);
        m.diagnostics.flush();
      }
      return;
    }
  }
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    m.loop.haltAll(true);
  }
  m.stop_watchdog = true;
  if (m.watchdog.joinable()) {
    m.watchdog.join();
  }
  // Robots first: stop them while the links are still up, then give the writes time to leave.
  m.stopAllLinks(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  if (m.sim_source != nullptr) {
    m.sim_source->close();
  }
  if (m.capture) {
    m.capture->stop();
  }
  {
    std::lock_guard<std::mutex> lock(m.pipeline_mutex);
    if (m.processing) {
      m.processing->stop();
    }
  }
  std::map<RobotId, std::shared_ptr<comm::RobotLink>> copy;
  {
    std::lock_guard<std::mutex> lock(m.links_mutex);
    copy = m.links;
  }
  for (auto& [id, l] : copy) {
    l->stop(300);
    l->onStateChange({});  // a link too wedged to report in time must not log after "stopped"
  }
  m.event(m.clock(), RobotId{0}, "stopped", "experiment stopped; every robot was sent a stop command");
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    m.state = RuntimeState::Stopped;
  }
  m.recorder.closeVideo();
  m.recorder.flush();
  {
    std::lock_guard<std::mutex> lock(m.diagnostics_mutex);
    m.diagnostics.flush();
  }
  log::writeFileAtomically((std::filesystem::path(out_dir_) / "metrics.json").string(), metrics().dump(2) + "\n");
}

void Runtime::addRobot(const ExperimentRobot& robot) {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    m.loop.addRobot(robot, m.clock());
  }
  if (robot.port == "emulated" && m.world) {
    m.world->addRobot(robot);
  }
  if (m.io) {
    m.connect(robot);
  }
}

bool Runtime::removeRobot(RobotId id) {
  auto& m = *impl_;
  bool removed = false;
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    removed = m.loop.removeRobot(id, m.clock());
  }
  std::shared_ptr<comm::RobotLink> link;
  {
    std::lock_guard<std::mutex> lock(m.links_mutex);
    auto it = m.links.find(id);
    if (it != m.links.end()) {
      link = it->second;
      m.links.erase(it);
    }
  }
  if (link) {
    link->setSpeed(0, 0);
    link->stop(300);
  }
  if (m.world) {
    m.world->removeRobot(id);
  }
  std::vector<ControlEvent> events;
  {
    std::lock_guard<std::mutex> lock(m.control_mutex);
    events = m.loop.takeEvents();
  }
  for (const auto& e : events) {
    m.event(e.stamp, e.robot, e.kind, e.message);
  }
  return removed;
}

bool Runtime::setController(RobotId id, const std::string& name, const control::ParamSet& params) {
  auto& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  return m.loop.setController(id, name, params, m.clock());
}

bool Runtime::disconnectRobot(RobotId id) {
  auto& m = *impl_;
  std::shared_ptr<comm::RobotLink> link;
  {
    std::lock_guard<std::mutex> lock(m.links_mutex);
    auto it = m.links.find(id);
    if (it == m.links.end()) {
      return false;
    }
    link = it->second;
  }
  link->setSpeed(0, 0);
  link->stop(300);
  return true;
}

bool Runtime::connectRobot(RobotId id, const std::string& port) {
  auto& m = *impl_;
  std::optional<ExperimentRobot> robot;
  {
    std::lock_guard<std::mutex> lock(m.links_mutex);
    auto it = m.setups.find(id);
    if (it != m.setups.end()) {
      robot = it->second;
    }
  }
  if (!robot || !m.io) {
    return false;
  }
  if (!port.empty()) {
    robot->port = port;
  }
  disconnectRobot(id);
  m.connect(*robot);
  return true;
}

bool Runtime::jog(RobotId id, std::optional<control::WheelSpeeds> wheels) {
  auto& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  return m.loop.setManual(id, wheels, m.clock());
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
  if (impl_->state == RuntimeState::Ready) {
    return 0.0;
  }
  return toSeconds(impl_->clock());  // the run's clock: every logged stamp uses it too
}

bool Runtime::finished() const {
  const auto& capture = impl_->capture;
  if (capture && !capture->running() && (capture->framesCaptured() > 0 || !capture->error().empty())) {
    return true;  // the source ended (video file) or failed
  }
  return experiment_.duration_s > 0.0 && elapsedSeconds() >= experiment_.duration_s;
}

std::string Runtime::failure() const {
  auto& m = *impl_;
  if (m.capture && !m.capture->running() && !m.capture->error().empty()) {
    return "capture failed: " + m.capture->error();
  }
  std::lock_guard<std::mutex> lock(m.pipeline_mutex);
  if (m.processing && !m.processing->error().empty()) {
    return "processing failed: " + m.processing->error();
  }
  return {};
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

std::vector<RobotId> Runtime::robots() const {
  std::lock_guard<std::mutex> lock(impl_->control_mutex);
  return impl_->loop.robots();
}

nlohmann::json Runtime::metrics() const {
  auto& m = *impl_;
  nlohmann::json j;
  j["experiment"] = experiment_.name;
  j["source"] = experiment_.source == SourceKind::Simulated ? "simulated"
                : experiment_.source == SourceKind::Camera  ? "camera"
                                                            : "video";
  j["duration_s"] = elapsedSeconds();
  j["frames_captured"] = m.capture ? m.capture->framesCaptured() : 0;
  j["capture_error"] = m.capture && !m.capture->running() && !m.capture->error().empty()
                           ? nlohmann::json(m.capture->error())
                           : nlohmann::json(nullptr);
  j["dropped_frames"] = m.buffer.dropped();
  {
    std::lock_guard<std::mutex> lock(m.pipeline_mutex);
    if (m.processing) {
      const auto ps = m.processing->stats();
      const auto& before = m.processed_before;
      const std::uint64_t frames = before.frames + ps.frames;
      j["frames_processed"] = frames;
      j["processing_ms_mean"] = frames == 0 ? 0.0
                                            : (before.processing_ms_mean * static_cast<double>(before.frames) +
                                               ps.processing_ms_mean * static_cast<double>(ps.frames)) /
                                                  static_cast<double>(frames);
      j["processing_ms_max"] = std::max(before.processing_ms_max, ps.processing_ms_max);
      j["processing_error"] = m.processing->error();
    }
  }
  j["control_steps"] = m.to_written.count();
  j["safety_stops"] = safety_stops_.load();
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    j["events"] = m.events;
    nlohmann::json times = nlohmann::json::object();
    for (const auto& [id, t] : m.robot_times) {
      times[std::to_string(id.value)] = {{"joined_s", t.first ? nlohmann::json(*t.first) : nlohmann::json(nullptr)},
                                         {"left_s", t.second ? nlohmann::json(*t.second) : nlohmann::json(nullptr)}};
    }
    j["robot_times"] = std::move(times);
  }
  j["latency"] = {{"capture_to_processed", m.to_processed.summary()},
                  {"capture_to_commanded", m.to_commanded.summary()},
                  {"capture_to_written", m.to_written.summary()}};
  if (experiment_.source == SourceKind::Simulated) {
    j["tracking_vs_truth"] = {{"position_error", m.position_error_mm.summary("mm")},
                              {"heading_error", m.heading_error_deg.summary("deg")}};
  }
  nlohmann::json links = nlohmann::json::object();
  std::map<RobotId, std::string> battery;
  {
    std::lock_guard<std::mutex> lock(m.battery_mutex);
    battery = m.battery;
  }
  std::lock_guard<std::mutex> lock(m.links_mutex);
  for (const auto& [id, l] : m.links) {
    const auto st = l->stats();
    links[std::to_string(id.value)] = {{"state", comm::toString(l->state())},
                                       {"requests", st.requests},
                                       {"replies", st.replies},
                                       {"timeouts", st.timeouts},
                                       {"motor_writes", st.motor_writes},
                                       {"rtt_mean_ms", st.rtt_mean_ms},
                                       {"rtt_p99_ms", st.rttPercentile(99)},
                                       {"motor_watchdog_ms", l->motorWatchdogMs()},
                                       {"last_error", l->lastError()}};
    if (auto b = battery.find(id); b != battery.end()) {
      links[std::to_string(id.value)]["battery"] = b->second;
    }
  }
  j["links"] = links;
  {
    std::lock_guard<std::mutex> dlock(m.diagnostics_mutex);
    m.diagnostics.addToMetrics(j);
  }
  return j;
}

void Runtime::onControl(ControlCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->state_mutex);
  impl_->control_callbacks.push_back(std::move(cb));
}

void Runtime::setVisionConfig(const vision::VisionConfig& config) {
  auto& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    if (m.state == RuntimeState::Stopped || m.state == RuntimeState::Failed) {
      throw InvalidArgument(fmt::format("cannot reconfigure the tracker of a runtime that is {}", toString(m.state)));
    }
  }
  if (m.source) {
    const auto info = m.source->info();
    vision::checkFrameSize(config, info.width_px, info.height_px);
  }
  auto next = std::make_unique<vision::Tracker>(config);  // builds the colour table off the lock
  std::lock_guard<std::mutex> lock(m.pipeline_mutex);
  if (!m.processing) {
    m.tracker = std::move(next);  // not started yet
    return;
  }
  m.processing->stop();
  const auto ps = m.processing->stats();
  auto& before = m.processed_before;
  const std::uint64_t frames = before.frames + ps.frames;
  if (frames > 0) {
    before.processing_ms_mean = (before.processing_ms_mean * static_cast<double>(before.frames) +
                                 ps.processing_ms_mean * static_cast<double>(ps.frames)) /
                                static_cast<double>(frames);
  }
  before.frames = frames;
  before.processing_ms_max = std::max(before.processing_ms_max, ps.processing_ms_max);
  m.tracker = std::move(next);
  m.processing = std::make_unique<vision::ProcessingRunner>(
      m.buffer, *m.tracker, [&m](const WorldSnapshot& s, const vision::TrackResult& t) { m.onSnapshot(s, t); });
  m.processing->start();
  m.event(m.clock(), RobotId{0}, "vision_reconfigured", "tracker reconfigured (marker colours or arena corners)");
}

vision::VisionConfig Runtime::visionConfig() const {
  std::lock_guard<std::mutex> lock(impl_->pipeline_mutex);
  return impl_->tracker->config();
}

std::optional<vision::CameraReport> Runtime::cameraReport() const {
  auto& m = *impl_;
  if (!m.source) {
    return std::nullopt;
  }
  if (const auto* camera = dynamic_cast<const vision::CameraSource*>(m.source.get())) {
    return camera->report();
  }
  const auto info = m.source->info();
  vision::CameraReport r;
  r.width_px = info.width_px;
  r.height_px = info.height_px;
  r.fps = info.fps;
  r.backend = experiment_.source == SourceKind::Simulated ? "simulated camera (rendered frames)" : "video file";
  r.warnings.push_back("not a camera: exposure, gain and white balance do not apply");
  return r;
}

bool Runtime::applyCameraImageSettings(const vision::CameraImageSettings& settings) {
  auto& m = *impl_;
  auto* camera = dynamic_cast<vision::CameraSource*>(m.source.get());
  if (camera == nullptr) {
    return false;
  }
  camera->requestImageSettings(settings);
  m.event(m.clock(), RobotId{0}, "camera_settings", "camera exposure / gain / white balance change requested");
  return true;
}

std::optional<vision::MarkerPreview> Runtime::markerPreview(const cv::Mat& frame, RobotId id, int half_px) const {
  auto& m = *impl_;
  std::optional<vision::TrackResult> track;
  std::optional<WorldSnapshot> snapshot;
  {
    std::lock_guard<std::mutex> lock(m.state_mutex);
    track = m.latest_track;
    snapshot = m.latest;
  }
  if (frame.empty() || !snapshot) {
    return std::nullopt;
  }
  const RobotObservation* o = snapshot->find(id);
  std::optional<Pose2D> pose;
  if (o != nullptr && o->visible) {
    pose = o->pose;
  }
  std::lock_guard<std::mutex> lock(m.pipeline_mutex);
  const vision::Tracker& tracker = *m.tracker;
  const int index = tracker.config().indexOf(id);
  if (index < 0) {
    return std::nullopt;
  }
  std::optional<Vec2> centre;
  if (track) {
    for (const auto& r : track->robots) {
      if (r.id == id && r.visible) {
        centre = r.image_px;
      }
    }
  }
  if (!centre && o != nullptr && std::isfinite(o->pose.x_m) && std::isfinite(o->pose.y_m)) {
    centre = tracker.calibration().toImage(o->pose.position(), tracker.config().marker.height_m);  // last seen
  }
  if (!centre) {
    return std::nullopt;
  }
  return vision::previewMarker(frame, tracker.classifier(), tracker.calibration(), tracker.config(),
                               static_cast<std::size_t>(index), *centre, half_px, pose);
}

}  // namespace morepucks::app
