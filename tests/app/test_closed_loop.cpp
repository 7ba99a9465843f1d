// SPDX-License-Identifier: GPL-3.0-or-later
// Closed-loop runs on the simulated arena: rendered camera frames, the real tracker, emulated
// e-pucks on pseudo-terminals behind the real serial links. These take real time (seconds each).
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "morepucks/app/replay.hpp"
#include "morepucks/app/run_description.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/app/simulated_world.hpp"
#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/robot_link.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/study/run_record.hpp"
#include "morepucks/study/study.hpp"

#include "app_test_util.hpp"
#include "arena_renderer.hpp"

namespace morepucks::closed_loop_test {

/// A gate the stall test closes: while closed, the controller below blocks inside step() (as a
/// controller that never returns would), freezing the control loop. Opens on its own after a
/// minute, so a failing test cannot hang the suite.
class Gate {
 public:
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = false;
    }
    cv_.notify_all();
  }
  void passOrBlock() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (closed_) {
      blocked_ = true;
    }
    cv_.wait_for(lock, std::chrono::seconds(60), [this] { return !closed_; });
  }
  bool blocked() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return blocked_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool closed_ = false;
  bool blocked_ = false;
};

Gate& gate() {
  static Gate g;
  return g;
}

/// Drives straight on, slowly, unless the gate is closed.
class Freezable final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit Freezable(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_closed_loop_freezable", "test", "drives on slowly; blocks in step() while the test's gate is closed",
            control::ViewScope::neighbourhood, control::CommandKind::wheel_speeds};
  }
  control::ControlOutput step(const control::ControlInput& /*input*/) override {
    gate().passOrBlock();
    return {control::Command::wheels(150.0, 150.0), {}, {}};
  }
};

}  // namespace morepucks::closed_loop_test
MOREPUCKS_REGISTER_CONTROLLER(morepucks::closed_loop_test::Freezable);

namespace morepucks::app {
namespace {

std::vector<std::vector<std::string>> csv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::string field;
    std::istringstream s(line);
    while (std::getline(s, field, ',')) {
      f.push_back(field);
    }
    if (!line.empty() && line.back() == ',') {
      f.emplace_back();  // an empty last field (a camera row's pos_std_m)
    }
    rows.push_back(f);
  }
  return rows;
}

using closed_loop_test::gate;
using morepucks::test::waitFor;

/// Deadline for a whole run to end (a video processed to its end, a closed loop's first hundred
/// control steps): seconds normally, more than a minute under TSan on a machine with twice as many
/// busy processes as cores (a recorded 240-frame run took 62-66 s there). Still below ctest's timeout.
constexpr std::chrono::seconds kRunDeadline{240};

/// Counts the runtime's control steps and keeps the stamp of the latest: the tests wait for the
/// loop's own progress (which load slows down but never skips), not for wall-clock time. Declare
/// it before the Runtime, so that it outlives the callback.
class Ticks {
 public:
  void attach(Runtime& rt) {
    rt.onControl([this](const ControlReport& r) {
      last_stamp_s_.store(toSeconds(r.tick.stamp));
      count_.fetch_add(1);
    });
  }
  std::uint64_t count() const { return count_.load(); }
  /// Stamp (runtime clock, s) of the latest control step; -1 before the first.
  double lastStamp() const { return last_stamp_s_.load(); }
  /// Waits until `n` more control steps have run.
  bool waitMore(std::uint64_t n) const {
    const std::uint64_t target = count_.load() + n;
    return waitFor([&] { return count_.load() >= target; }, kRunDeadline);
  }
  /// Waits until `n` control steps have run on snapshots stamped after `t_s` (runtime clock).
  bool waitAfter(double t_s, std::uint64_t n) const {
    return waitFor([&] { return lastStamp() > t_s; }) && waitMore(n);
  }

 private:
  std::atomic<std::uint64_t> count_{0};
  std::atomic<double> last_stamp_s_{-1.0};
};

double spreadAt(const std::vector<std::vector<std::string>>& truth, const std::string& t) {
  std::vector<Vec2> p;
  for (const auto& r : truth) {
    if (r[0] == t) {
      p.push_back({std::stod(r[2]), std::stod(r[3])});
    }
  }
  return spread(p);
}

TEST(ClosedLoop, SimulatedRendezvousTracksAccuratelyGathersAndReplaysExactly) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.duration_s = 15.0;
  {
    Runtime rt(e, dir.file("run"));
    rt.start();
    ASSERT_TRUE(waitFor([&] { return rt.finished(); }, std::chrono::seconds(150)));
    rt.stop();
    EXPECT_EQ(rt.safetyStops(), 0U) << "no safety stop fires on the shipped simulated rendezvous";
    const auto m = rt.metrics();
    const auto& err = m.at("tracking_vs_truth").at("position_error");
    // Enough poses compared for the percentiles to mean something (ten frames of the eight robots),
    // not a frame rate: a loaded TSan build tracks some 120 frames in these 15 s, a quiet one 450.
    EXPECT_GT(err.at("count").get<double>(), 80.0);
    EXPECT_LE(err.at("p50_mm").get<double>(), 3.0) << "median tracking error";
    EXPECT_LE(err.at("p99_mm").get<double>(), 10.0) << "p99 tracking error";
    // That the loop ran; how often it ran in 15 s of wall time is the machine's speed (199 under
    // TSan with four times as many busy processes as cores), a benchmark figure, not asserted here.
    EXPECT_GT(m.at("control_steps").get<double>(), 0.0);
  }
  // The recorded files agree too: poses.csv against truth.csv, frame by frame.
  const auto truth = csv(dir.file("run/truth.csv"));
  std::map<std::string, Vec2> truth_at;
  for (const auto& r : truth) {
    truth_at[r[0] + "/" + r[1]] = {std::stod(r[2]), std::stod(r[3])};
  }
  std::vector<double> errors_mm;
  for (const auto& r : csv(dir.file("run/poses.csv"))) {
    const auto it = truth_at.find(r[1] + "/" + r[2]);
    if (it != truth_at.end() && r[9] == "1" && r[11] == "camera") {
      errors_mm.push_back(distance({std::stod(r[3]), std::stod(r[4])}, it->second) * 1000.0);
    }
  }
  ASSERT_GT(errors_mm.size(), 80U);
  std::sort(errors_mm.begin(), errors_mm.end());
  EXPECT_LE(errors_mm[errors_mm.size() / 2], 3.0) << "median, mm";
  EXPECT_LE(errors_mm[errors_mm.size() * 99 / 100], 10.0) << "p99, mm";
  // The robots gathered (ground truth).
  ASSERT_FALSE(truth.empty());
  const double before = spreadAt(truth, truth.front()[0]);
  const double after = spreadAt(truth, truth.back()[0]);
  EXPECT_GT(before, 0.6);
  // The safety filter (on in this experiment) keeps the controlled points 0.14 m apart and slows
  // the last approach: in 15 s the eight gather to under half their spread (0.35 of it without).
  EXPECT_LT(after, 0.45 * before);
  // Replaying the logged poses gives the logged commands, bit for bit, except for the final rows
  // sent while stopping (gate "halted").
  const Experiment recorded = loadExperiment(dir.file("run/experiment.json"));
  replay(recorded, readPosesCsv(dir.file("run/poses.csv")), dir.file("replay.csv"), {},
         readOdometryCsv(dir.file("run/odometry.csv")));
  const auto live = csv(dir.file("run/commands.csv"));
  const auto again = csv(dir.file("replay.csv"));
  std::size_t compared = 0;
  for (std::size_t i = 0; i < live.size() && i < again.size(); ++i) {
    if (live[i].back() == "halted") {
      break;
    }
    ASSERT_EQ(live[i], again[i]) << "row " << i;
    ++compared;
  }
  EXPECT_GT(compared, 80U) << "the rows of ten control steps of the eight robots at least";
}

TEST(ClosedLoop, TrackingMeetsTheAccuracyTargetsOnAnIndependentlyRenderedArena) {
  // The oracle shares no code with the tracker's geometry: ArenaRenderer has its own camera (pose,
  // intrinsics, lens distortion through projectPoints), its own robots and light field, and the
  // vision config is what a user would make of its frames (corners, lens, measured colours). The
  // emulated e-pucks' bodies are the ground truth. Targets of issue 20 at 640x480.
  morepucks::test::TempDir dir;
  vision::test::SceneConditions scene;
  scene.robots = 8;
  scene.wide_palette = false;
  scene.frames = 1 << 30;  // no light drop, shadow or hand: only vignetting, gradient, blur, noise
  const vision::test::ArenaRenderer renderer(scene);
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.duration_s = 0;
  e.vision = vision::visionConfigFromJson(JsonDocument::parse(renderer.configJson(), "<rendered config>").root());
  // Every robot drives a circle of about 5 cm radius (1.3 cm/s, 14 deg/s), forever: they keep moving and
  // never come close, however slowly the loop runs (a rendezvous would gather them, markers touching,
  // when a sanitizer build under load takes long to reach the step count).
  for (auto& r : e.robots) {
    r.controller = "constant_wheel_speeds";
    r.params = control::ControllerRegistry::instance().resolve(r.controller,
                                                               {{"left_steps_s", 150.0}, {"right_steps_s", 50.0}});
  }
  Ticks ticks;
  Runtime rt(e, dir.file("run"));
  ticks.attach(rt);
  ASSERT_TRUE(rt.setSimulatedRenderer([&renderer](const std::vector<RobotObservation>& truth, std::uint64_t index) {
    std::vector<vision::test::TruePose> poses;
    poses.reserve(truth.size());
    for (const auto& t : truth) {
      poses.push_back({0, t.id.value, t.pose.x_m, t.pose.y_m, t.pose.theta_rad, true, false});
    }
    return renderer.renderAt(static_cast<int>(index), poses);
  }));
  rt.start();
  ASSERT_TRUE(ticks.waitMore(120)) << "the loop never ran 120 control steps";
  rt.stop();
  EXPECT_FALSE(rt.setSimulatedRenderer({})) << "too late once started";

  // poses.csv against truth.csv, frame by frame (same stamps).
  std::map<std::string, std::vector<std::string>> truth_at;
  for (const auto& r : csv(dir.file("run/truth.csv"))) {
    truth_at[r[0] + "/" + r[1]] = r;
  }
  std::size_t compared = 0, detected = 0;
  double position_se = 0, heading_se = 0;
  for (const auto& r : csv(dir.file("run/poses.csv"))) {
    const auto it = truth_at.find(r[1] + "/" + r[2]);
    if (it == truth_at.end() || r[11] != "camera") {
      continue;  // the camera's rows: the estimator's follow them
    }
    ++compared;
    if (r[9] != "1") {
      continue;
    }
    ++detected;
    const Vec2 tracked{std::stod(r[3]), std::stod(r[4])};
    const Vec2 actual{std::stod(it->second[2]), std::stod(it->second[3])};
    position_se += std::pow(distance(tracked, actual), 2);
    heading_se += std::pow(angleDifference(std::stod(r[5]), std::stod(it->second[4])), 2);
  }
  ASSERT_GT(compared, 8U * 100U) << "at least 100 frames of 8 robots";
  EXPECT_GE(static_cast<double>(detected) / static_cast<double>(compared), 0.995) << detected << " of " << compared;
  const double position_rmse_mm = 1000.0 * std::sqrt(position_se / static_cast<double>(detected));
  const double heading_rmse_deg = radToDeg(std::sqrt(heading_se / static_cast<double>(detected)));
  EXPECT_LE(position_rmse_mm, 2.0);
  EXPECT_LE(heading_rmse_deg, 3.0);
  std::printf(
      "[ accuracy ] independent renderer: %zu of %zu robot-frames, position RMSE %.2f mm, heading RMSE %.2f deg\n",
      detected, compared, position_rmse_mm, heading_rmse_deg);
}

TEST(ClosedLoop, KillingOneEmulatedRobotStopsOnlyThatRobot) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  e.robots.resize(4);
  e.duration_s = 0;
  Ticks ticks;
  std::atomic<bool> killed{false};
  std::atomic<double> stopped_at{-1.0};  // stamp of robot 2's safety stop after the kill
  Runtime rt(e, dir.file("run"));
  ticks.attach(rt);
  rt.onEvent([&](const RuntimeEvent& ev) {
    if (killed.load() && ev.kind == EventKind::safety_stop && ev.robot == RobotId{2} && stopped_at.load() < 0) {
      stopped_at.store(toSeconds(ev.stamp));
    }
  });
  rt.start();
  ASSERT_TRUE(ticks.waitMore(20));
  killed.store(true);
  ASSERT_TRUE(rt.killSimulatedRobot(RobotId{2}));
  // The link notices the vanished port and the gate stops the robot: that event, not a guessed
  // delay, marks where "after the kill" starts. Then 30 more control steps.
  ASSERT_TRUE(waitFor([&] { return stopped_at.load() >= 0; })) << "robot 2 was never stopped";
  ASSERT_TRUE(ticks.waitAfter(stopped_at.load(), 30));
  rt.stop();
  // After the stop of robot 2, its commands are gated, the others' are not.
  std::map<std::string, std::size_t> late_gates;
  for (const auto& r : csv(dir.file("run/commands.csv"))) {
    if (std::stod(r[0]) > stopped_at.load() && r.back() != "halted") {
      late_gates[r[3] + ":" + r.back()] += 1;
    }
  }
  EXPECT_GT(late_gates["2:link_down"], 0U);
  EXPECT_EQ(late_gates["2:none"], 0U);
  for (const char* other : {"1", "3", "4"}) {
    EXPECT_GT(late_gates[std::string(other) + ":none"], 10U) << other;
    EXPECT_EQ(late_gates[std::string(other) + ":link_down"], 0U) << other;
  }
  bool logged = false;
  for (const auto& r : csv(dir.file("run/events.csv"))) {
    logged = logged || (r[1] == "2" && r[2] == "safety_stop");
  }
  EXPECT_TRUE(logged) << "the stop of robot 2 is in events.csv";
}

TEST(ClosedLoop, RobotsAddedRemovedAndPausedWhileRunning) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  ExperimentRobot fourth = e.robots[3];
  e.robots.resize(3);
  e.duration_s = 0;
  Ticks ticks;
  std::atomic<bool> fourth_commanded{false};  // robot 4 controlled, not gated (its link is up)
  Runtime rt(e, dir.file("run"));
  ticks.attach(rt);
  rt.onControl([&](const ControlReport& r) {
    for (const auto& c : r.tick.commands) {
      if (c.id == RobotId{4} && c.gate == GateReason::none) fourth_commanded = true;
    }
  });
  EXPECT_EQ(rt.state(), RuntimeState::ready);
  rt.start();
  EXPECT_EQ(rt.state(), RuntimeState::running);
  EXPECT_THROW(rt.start(), Error);
  ASSERT_TRUE(ticks.waitMore(10));
  rt.addRobot(fourth);
  ASSERT_TRUE(waitFor([&] { return fourth_commanded.load(); })) << "the added robot was never controlled";
  ASSERT_TRUE(ticks.waitMore(10));
  EXPECT_TRUE(rt.removeRobot(RobotId{1}));
  EXPECT_FALSE(rt.removeRobot(RobotId{1}));
  const double removed_at = rt.elapsedSeconds();
  ASSERT_TRUE(ticks.waitAfter(removed_at, 10));
  rt.pause();
  EXPECT_EQ(rt.state(), RuntimeState::paused);
  // Snapshots stamped after pause() returned were taken, hence processed, while paused; those
  // processed before resume() is called are the ones up to the latest control step seen now.
  const double paused_at = rt.elapsedSeconds();
  ASSERT_TRUE(ticks.waitAfter(paused_at + 0.1, 5));
  const double last_paused_tick = ticks.lastStamp();
  rt.resume();
  ASSERT_TRUE(ticks.waitMore(5));
  rt.stop();
  rt.stop();  // idempotent
  EXPECT_EQ(rt.state(), RuntimeState::stopped);
  bool robot4_commanded = false;
  bool robot1_after_removal = false;
  std::size_t paused_rows = 0;
  std::size_t paused_halted = 0;
  for (const auto& r : csv(dir.file("run/commands.csv"))) {
    const double t = std::stod(r[0]);
    robot4_commanded = robot4_commanded || (r[3] == "4" && r.back() == "none");
    robot1_after_removal = robot1_after_removal || (r[3] == "1" && t > removed_at + 0.1);
    if (t > paused_at + 0.1 && t <= last_paused_tick) {
      ++paused_rows;
      paused_halted += r.back() == "halted" ? 1 : 0;
    }
  }
  EXPECT_TRUE(robot4_commanded) << "the robot added while running was controlled";
  EXPECT_FALSE(robot1_after_removal) << "the removed robot got no more commands";
  EXPECT_GT(paused_rows, 0U);
  EXPECT_EQ(paused_rows, paused_halted) << "every robot is held while paused";
  std::string kinds;
  for (const auto& r : csv(dir.file("run/events.csv"))) {
    kinds += r[2] + " ";
  }
  EXPECT_NE(kinds.find("robot_added"), std::string::npos);
  EXPECT_NE(kinds.find("robot_removed"), std::string::npos);
  EXPECT_NE(kinds.find("stopped"), std::string::npos);
  const auto m = nlohmann::json::parse(morepucks::test::readFile(dir.file("run/metrics.json")));
  const auto& times = m.at("robot_times");
  EXPECT_DOUBLE_EQ(times.at("2").at("joined_s").get<double>(), 0.0);
  EXPECT_TRUE(times.at("2").at("left_s").is_null());
  EXPECT_GT(times.at("4").at("joined_s").get<double>(), 0.0) << "added while running";
  EXPECT_GT(times.at("1").at("left_s").get<double>(), times.at("4").at("joined_s").get<double>());
  EXPECT_LE(times.at("1").at("left_s").get<double>(), removed_at);
  EXPECT_TRUE(m.at("diagnostics").is_object());
  EXPECT_TRUE(m.at("control_effort").contains("velocity")) << "the rendezvous spent velocity effort";
}

TEST(ClosedLoop, ControlReportsCarryCommandsConnectivityAndTrackingError) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  e.duration_s = 0;
  Runtime rt(e, dir.file("c"));
  std::mutex mutex;
  std::vector<ControlReport> reports;
  rt.onControl([&](const ControlReport& r) {
    std::lock_guard<std::mutex> lock(mutex);
    reports.push_back(r);
  });
  rt.start();
  const auto reported = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return reports.size();
  };
  // Enough control steps, and every link has answered the battery query made at connect.
  const auto batteries = [&] {
    const auto links = rt.metrics().at("links");
    for (const auto& link : links) {
      if (!link.contains("battery")) return false;
    }
    return links.size() == e.robots.size();
  };
  EXPECT_TRUE(waitFor([&] { return reported() > 20U && batteries(); }));
  rt.stop();
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GT(reports.size(), 20U);
  const ControlReport& last = reports.back();
  EXPECT_EQ(last.tick.commands.size(), e.robots.size());
  ASSERT_TRUE(last.tick.lambda2_true);
  EXPECT_GT(*last.tick.lambda2_true, 0.0) << "the shipped formation starts connected";
  bool formation_error = false;
  for (const auto& c : last.tick.commands) {
    for (const auto& d : c.diagnostics) {
      formation_error = formation_error || d.name == "formation_error_m";
    }
  }
  EXPECT_TRUE(formation_error) << "the formation controller reports its error";
  EXPECT_EQ(last.position_error_m.size(), e.robots.size());
  for (const auto& [id, err] : last.position_error_m) {
    EXPECT_LT(err, 0.01) << "robot " << id.value;
  }
  const auto links = rt.metrics().at("links");
  ASSERT_EQ(links.size(), e.robots.size());
  for (const auto& [id, link] : links.items()) {
    EXPECT_EQ(link.value("battery", std::string()), "3650 (87%)") << "robot " << id << ": the emulator's battery reply";
  }
  const auto camera = rt.cameraReport();
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->width_px, e.vision.camera.width_px);
  EXPECT_FALSE(rt.applyCameraImageSettings({})) << "the simulated camera has no exposure to set";
}

TEST(ClosedLoop, TrackerIsReconfiguredWhileRunning) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.duration_s = 0;
  Ticks ticks;
  Runtime rt(e, dir.file("v"));
  ticks.attach(rt);
  std::mutex frame_mutex;
  cv::Mat frame;
  rt.onFrame([&](const cv::Mat& bgr, Timestamp /*stamp*/) {
    std::lock_guard<std::mutex> lock(frame_mutex);
    bgr.copyTo(frame);
  });
  rt.start();
  const RobotId first = e.robots.front().id;
  auto visible = [&]() {
    const auto s = rt.latestSnapshot();
    const RobotObservation* o = s ? s->find(first) : nullptr;
    return o != nullptr && o->visible;
  };
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(frame_mutex);
    return !frame.empty() && visible();
  }));
  {
    std::lock_guard<std::mutex> lock(frame_mutex);
    const auto preview = rt.markerPreview(frame, first, 20);
    ASSERT_TRUE(preview);
    EXPECT_GT(preview->matched_px, 40) << "the odometry preview shows the marker's matching pixels";
    EXPECT_TRUE(preview->triangle_px);
    EXPECT_FALSE(rt.markerPreview(frame, RobotId{99}));
  }
  ASSERT_TRUE(visible());
  // Give the first robot a colour nobody wears: it is no longer found (and the gate holds it).
  vision::VisionConfig wrong = rt.visionConfig();
  const int index = wrong.indexOf(first);
  ASSERT_GE(index, 0);
  const vision::VisionConfig right = wrong;
  wrong.robots[static_cast<std::size_t>(index)].color.mean = {120.0, 80.0, 60.0};
  wrong.robots[static_cast<std::size_t>(index)].color.std = {2.0, 2.0, 2.0};
  rt.setVisionConfig(wrong);
  EXPECT_TRUE(waitFor([&] { return !visible(); })) << "lost with a colour nobody wears";
  rt.setVisionConfig(right);
  EXPECT_TRUE(waitFor(visible)) << "reacquired with its real colour";
  // A config for another frame size is refused, and the running one stays.
  vision::VisionConfig other = right;
  other.camera.width_px = 1280;
  other.camera.height_px = 960;
  EXPECT_THROW(rt.setVisionConfig(other), ConfigError);
  ASSERT_TRUE(ticks.waitMore(10));
  EXPECT_TRUE(visible());
  EXPECT_TRUE(waitFor([&] { return rt.metrics().at("frames_processed").get<double>() > 60.0; }));
  EXPECT_TRUE(waitFor([&] { return rt.collectMetrics().arena->capture_fps > 1.0; }))
      << "the camera's rate over the last second, while it delivers";
  rt.stop();
  EXPECT_GT(rt.metrics().at("frames_processed").get<double>(), 60.0) << "frames of both trackers are counted";
  EXPECT_THROW(rt.setVisionConfig(right), InvalidArgument);
  std::string kinds;
  for (const auto& r : csv(dir.file("v/events.csv"))) {
    kinds += r[2] + " ";
  }
  EXPECT_NE(kinds.find("vision_reconfigured"), std::string::npos);
}

std::unique_ptr<morepucks::test::ChildProcess> spawnRun(const std::string& out, const std::string& experiment) {
  return std::make_unique<morepucks::test::ChildProcess>(
      std::vector<std::string>{morepucks::test::binaryPath("morepucks-cli"), "--log-level", "warn", "run",
                               "--experiment", experiment, "--out", out, "--no-progress"});
}

/// True once `file` in `dir` has more than `rows` rows (after its header).
bool hasRows(const std::string& dir, const char* file, std::size_t rows) {
  return morepucks::test::countLines(dir + "/" + file) > rows + 1;
}

TEST(ClosedLoop, SigkillLeavesParseableLogs) {
  morepucks::test::TempDir dir;
  const std::string out = dir.file("k");
  auto child = std::make_unique<morepucks::test::ChildProcess>(std::vector<std::string>{
      morepucks::test::binaryPath("morepucks-cli"), "run", "--experiment",
      morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"), "--out", out, "--no-progress"});
  // Killed while running, once both logs have rows on disk (not after a guessed time).
  // (poses.csv has one row per robot and frame: 8 robots, so 200 rows are about 25 snapshots.)
  ASSERT_TRUE(waitFor([&] { return hasRows(out, "poses.csv", 200) && hasRows(out, "commands.csv", 11); }))
      << child->output();
  child->signal(SIGKILL);
  ASSERT_TRUE(child->wait().has_value());
  ASSERT_TRUE(child->signaled()) << child->output();
  for (const char* file : {"poses.csv", "commands.csv"}) {
    const auto rows = csv(dir.file(std::string("k/") + file));
    ASSERT_GT(rows.size(), 10U) << file;
    const std::size_t width = rows.front().size();
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), width) << file << " row " << i;
    }
  }
  EXPECT_GT(readPosesCsv(dir.file("k/poses.csv")).size(), 10U);
  // log.txt holds what was logged before the kill (each line is written as it is logged), and the
  // folder says the run did not end.
  EXPECT_GT(std::filesystem::file_size(dir.file("k/log.txt")), 0U);
  EXPECT_TRUE(std::filesystem::exists(dir.file("k/RUNNING")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("k/metrics.json")));
}

// A full disk, as RLIMIT_FSIZE makes it (SIGXFSZ ignored, so writes fail with EFBIG): the run ends at
// once, every robot stopped and confirmed, one error line naming the file, no metrics.json, and the
// folder marked as cut short.
TEST(ClosedLoop, AFullDiskStopsEveryRobotAndEndsTheRunWithOneLine) {
  morepucks::test::TempDir dir;
  const std::string out = dir.file("full");
  const auto r = morepucks::test::runCommand("sh -c \"trap '' XFSZ; ulimit -f 200; exec " +
                                             morepucks::test::binaryPath("morepucks-cli") + " run --experiment " +
                                             morepucks::test::sourcePath("config/experiments/sim-rendezvous.json") +
                                             " --out " + out + " --no-progress --duration 600\" 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  std::size_t error_lines = 0;
  for (const auto& line : morepucks::test::splitLines(r.output)) {
    error_lines += line.find(": error: ") != std::string::npos ? 1 : 0;
  }
  EXPECT_EQ(error_lines, 1U) << r.output;
  EXPECT_NE(r.output.find("write failed: File too large"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out + "/RUNNING"));
  EXPECT_FALSE(std::filesystem::exists(out + "/metrics.json"));
  const std::string events = morepucks::test::readFile(out + "/events.csv");
  EXPECT_NE(events.find("experiment stopped; 8 of 8 robots confirmed their stop"), std::string::npos) << events;
  EXPECT_NE(morepucks::test::readFile(out + "/log.txt").find("File too large"), std::string::npos)
      << "log.txt says why";
}

TEST(ClosedLoop, SigintStopsTheRobotsAndEndsCleanly) {
  morepucks::test::TempDir dir;
  const std::string out = dir.file("i");
  auto child = spawnRun(out, morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  // The CLI installs its SIGINT handler before the run starts; commands on disk prove the control
  // loop is running (and that there is a capture-to-written latency to report).
  ASSERT_TRUE(waitFor([&] { return hasRows(out, "commands.csv", 11); })) << child->output();
  child->signal(SIGINT);
  const auto code = child->wait();
  ASSERT_TRUE(code.has_value()) << "SIGINT did not end the run: " << child->output();
  ASSERT_FALSE(child->signaled()) << child->output();
  EXPECT_EQ(*code, 130) << child->output();
  const std::string metrics = morepucks::test::readFile(dir.file("i/metrics.json"));
  EXPECT_NE(metrics.find("capture_to_written"), std::string::npos);
  const auto events = csv(dir.file("i/events.csv"));
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()[2], "stopped");
}

/// The two-robot experiment on the recorded video, its robots on `a` and `b`.
std::string twoRobotExperiment(const std::string& a, const std::string& b) {
  return R"({"name": "two-robots", "source": {"type": "video", "path": ")" +
         morepucks::test::dataPath("arena640-8.mp4") + R"(", "pacing": "realtime"}, "vision": ")" +
         morepucks::test::dataPath("arena640-8.json") + R"(", "duration_s": 0, "robots": [
          {"id": 1, "port": ")" +
         a + R"(", "controller": {"name": "consensus_rendezvous"}},
          {"id": 2, "port": ")" +
         b + R"(", "controller": {"name": "consensus_rendezvous"}}]})";
}

bool driving(const comm::EmulatedEpuck& r) {
  const auto s = r.status();
  return s.left_command != 0 || s.right_command != 0;
}

/// Two emulated robots in this process (stock firmware: nothing but the host can stop them), and
/// `run` in a child driving them from a recorded video.
struct TwoRobotRun {
  TwoRobotRun() : robot1(config()), robot2(config()) {
    morepucks::test::writeFile(dir.file("two.json"), twoRobotExperiment(robot1.devicePath(), robot2.devicePath()));
    child = spawnRun(dir.file("run"), dir.file("two.json"));
  }
  static comm::EmulatorConfig config() {
    comm::EmulatorConfig c;
    c.latency_ms = 5;
    return c;
  }
  bool anyDriving() const { return driving(robot1) || driving(robot2); }
  bool bothDriving() const { return driving(robot1) && driving(robot2); }

  morepucks::test::TempDir dir;
  comm::EmulatedEpuck robot1;
  comm::EmulatedEpuck robot2;
  std::unique_ptr<morepucks::test::ChildProcess> child;
};

TEST(ClosedLoop, SigintAndSigtermOfRunStopRobotsOfAnotherProcess) {
  // Each signal must reach the robots as a stop, and each robot confirm it.
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    TwoRobotRun run;
    ASSERT_TRUE(waitFor([&] { return run.bothDriving(); })) << run.child->output();
    run.child->signal(sig);
    const auto code = run.child->wait();
    ASSERT_TRUE(code.has_value()) << run.child->output();
    EXPECT_EQ(*code, 130) << run.child->output();
    EXPECT_TRUE(waitFor([&] { return !run.anyDriving(); })) << "a robot drove on";
    EXPECT_NE(run.child->output().find("robot 1: stopped (confirmed at t = "), std::string::npos)
        << run.child->output();
    EXPECT_NE(run.child->output().find("robot 2: stopped (confirmed at t = "), std::string::npos)
        << run.child->output();
    const std::string events = morepucks::test::readFile(run.dir.file("run/events.csv"));
    EXPECT_NE(events.find(",stop_confirmed,"), std::string::npos) << events;
  }
}

TEST(ClosedLoop, AfterSigkillOfRunTheGuardianStopsItsRobots) {
  TwoRobotRun run;
  ASSERT_TRUE(waitFor([&] { return run.bothDriving(); })) << run.child->output();
  const auto killed = std::chrono::steady_clock::now();
  run.child->signal(SIGKILL);
  ASSERT_TRUE(run.child->wait().has_value());
  ASSERT_TRUE(waitFor([&] { return !run.anyDriving(); })) << "a robot drove on";
  std::printf("guardian: both robots at zero within %.1f ms of SIGKILL of run (upper bound: polled)\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - killed).count());
}

TEST(ClosedLoop, Epuck2RobotsRunTheShippedRendezvousOverBluetoothAndWifi) {
  // The shipped experiment with every robot an emulated e-puck 2, over its Bluetooth interpreter
  // and over Wi-Fi: they connect, drive, and each confirms its stop at the end.
  for (const std::string radio : {"bluetooth", "wifi"}) {
    SCOPED_TRACE(radio);
    morepucks::test::TempDir dir;
    auto e = nlohmann::json::parse(
        morepucks::test::readFile(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json")));
    e["vision"] = morepucks::test::sourcePath("config/arenas/sim-arena-640.json");
    e["duration_s"] = 6.0;
    for (auto& r : e["robots"]) {
      r["firmware"] = "epuck2";
      r["radio"] = radio;
    }
    morepucks::test::writeFile(dir.file("e2.json"), e.dump(2));
    auto child = spawnRun(dir.file("run"), dir.file("e2.json"));
    const auto code = child->wait(std::chrono::seconds(240));
    ASSERT_TRUE(code.has_value()) << child->output();
    EXPECT_EQ(*code, 0) << child->output();
    std::size_t confirmed = 0;
    for (std::size_t at = child->output().find(": stopped (confirmed at t = "); at != std::string::npos;
         at = child->output().find(": stopped (confirmed at t = ", at + 1)) {
      ++confirmed;
    }
    EXPECT_EQ(confirmed, e["robots"].size()) << child->output();
    const auto metrics = nlohmann::json::parse(morepucks::test::readFile(dir.file("run/metrics.json")));
    for (const auto& [id, link] : metrics.at("links").items()) {
      EXPECT_EQ(link.at("firmware"), radio == "wifi" ? "e-puck2 Wi-Fi (TCP)" : "Version 2.0 January 2018 GCtronic")
          << "robot " << id;
    }
    const std::string recorded = morepucks::test::readFile(dir.file("run/experiment.json"));
    EXPECT_NE(recorded.find("\"radio\": \"" + radio + "\""), std::string::npos);
    EXPECT_GT(morepucks::test::countLines(dir.file("run/commands.csv")), 50U) << "the loop ran";
  }
}

TEST(ClosedLoop, RobotsOnOneBluetoothAdapterConnectOneAtATime) {
  // BlueZ opens one connection at a time per adapter: each robot's link starts once the previous
  // one on its adapter is ready, so the links become ready at least one connection (its 300 ms
  // drain) apart; robots on no adapter connect at once.
  for (const bool one_adapter : {true, false}) {
    SCOPED_TRACE(one_adapter ? "hci0" : "no adapter");
    morepucks::test::TempDir dir;
    auto e = nlohmann::json::parse(
        morepucks::test::readFile(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json")));
    e["vision"] = morepucks::test::sourcePath("config/arenas/sim-arena-640.json");
    e["robots"].erase(e["robots"].begin() + 3, e["robots"].end());
    for (auto& r : e["robots"]) {
      if (one_adapter) r["adapter"] = "hci0";
    }
    morepucks::test::writeFile(dir.file("a.json"), e.dump(2));
    Runtime rt(loadExperiment(dir.file("a.json")), dir.file("run"));
    rt.start();
    rt.stop();
    std::vector<double> ready;
    for (const auto& row : csv(dir.file("run/events.csv"))) {
      if (row.size() > 3 && row[2] == "link_state" && row[3].find("link ready") != std::string::npos) {
        ready.push_back(std::stod(row[0]));
      }
    }
    ASSERT_EQ(ready.size(), 3U);
    std::sort(ready.begin(), ready.end());
    if (one_adapter) {
      EXPECT_GE(ready[1] - ready[0], 0.28);
      EXPECT_GE(ready[2] - ready[1], 0.28);
    }
    const std::string recorded = morepucks::test::readFile(dir.file("run/experiment.json"));
    EXPECT_EQ(recorded.find("\"adapter\": \"hci0\"") != std::string::npos, one_adapter);
  }
}

TEST(ClosedLoop, RecordedVideoDrivesTheLoopWithoutRobotsAndIsRecorded) {
  morepucks::test::TempDir dir;
  const std::string text = R"({"name": "video-dry-run", "source": {"type": "video", "path": ")" +
                           morepucks::test::dataPath("arena640-8.mp4") + R"(", "pacing": "fast"},
      "vision": ")" + morepucks::test::dataPath("arena640-8.json") +
                           R"(", "duration_s": 0,
      "record": {"video": true, "video_overlay": true},
      "robots": [{"id": 1, "port": "none", "controller": {"name": "consensus_rendezvous"}},
                 {"id": 2, "port": "none", "controller": {"name": "consensus_rendezvous"}}]})";
  const Experiment e = parseExperiment(text, "video.json", "");
  Runtime rt(e, dir.file("run"));
  rt.start();
  EXPECT_TRUE(waitFor([&] { return rt.finished(); }, kRunDeadline)) << "the video ended";
  rt.stop();
  const auto poses = readPosesCsv(dir.file("run/poses.csv"));
  EXPECT_GT(poses.size(), 100U);
  std::size_t visible = 0;
  for (const auto& s : poses) {
    for (const auto& r : s.robots) {
      visible += r.visible ? 1 : 0;
    }
  }
  EXPECT_GT(visible, poses.size() * 7);  // 8 robots, nearly all seen
  const auto commands = csv(dir.file("run/commands.csv"));
  ASSERT_FALSE(commands.empty());
  EXPECT_EQ(commands.front().back(), "none") << "robots without a link are not gated";
  cv::VideoCapture video(dir.file("run/video.avi"));
  ASSERT_TRUE(video.isOpened());
  EXPECT_GT(video.get(cv::CAP_PROP_FRAME_COUNT), 100.0);
  // Read as fast as it decodes, the file's presentation times run ahead of the run's clock: the
  // latency is measured from when each frame was captured, never negative.
  const auto m = nlohmann::json::parse(morepucks::test::readFile(dir.file("run/metrics.json")));
  for (const char* stage : {"capture_to_processed", "capture_to_commanded", "capture_to_written"}) {
    EXPECT_GE(m.at("latency").at(stage).at("min_ms").get<double>(), 0.0) << stage;
  }
  EXPECT_TRUE(m.at("capture_error").is_null()) << "a complete video is no failure";
}

TEST(ClosedLoop, AFrozenControlLoopStopsEveryRobot) {
  // The stall watchdog: a controller that never returns freezes the control loop; every robot must
  // then be sent a stop (the emulators' wheel speeds are the ground truth), and the loop resumes
  // when the controller does.
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.robots.resize(3);
  e.duration_s = 0;
  for (auto& r : e.robots) {
    r.controller = "test_closed_loop_freezable";
    r.params = control::ParamSet{};
  }
  Ticks ticks;
  std::atomic<double> last_before_freeze_s{-1.0};
  std::atomic<double> stopped_at_s{-1.0};
  std::atomic<bool> cleared{false};
  Runtime rt(e, dir.file("run"));
  ticks.attach(rt);
  rt.onEvent([&](const RuntimeEvent& ev) {
    if (ev.kind == EventKind::safety_stop && ev.robot == RobotId{0} && gate().blocked() && stopped_at_s.load() < 0) {
      stopped_at_s.store(toSeconds(ev.stamp));
    }
    if (ev.kind == EventKind::safety_clear && stopped_at_s.load() >= 0) {
      cleared = true;
    }
  });
  const auto allDriving = [&](bool driving) {
    const auto wheels = rt.simulatedWheelCommands();
    return wheels.size() == 3 && std::all_of(wheels.begin(), wheels.end(), [&](const auto& w) {
             return (w.second.first != 0 && w.second.second != 0) == driving;
           });
  };
  rt.start();
  ASSERT_TRUE(ticks.waitMore(5));
  ASSERT_TRUE(waitFor([&] { return allDriving(true); })) << "the robots never drove";
  gate().close();
  ASSERT_TRUE(waitFor([&] { return gate().blocked(); })) << "the controller was never called again";
  last_before_freeze_s.store(ticks.lastStamp());
  ASSERT_TRUE(waitFor([&] { return stopped_at_s.load() >= 0; })) << "the watchdog never tripped";
  EXPECT_TRUE(waitFor([&] { return allDriving(false); })) << "a robot kept driving after the safety stop";
  // Not before the limit: the last control step was at least max_pose_age_s earlier.
  EXPECT_GE(stopped_at_s.load() - last_before_freeze_s.load(), e.safety.max_pose_age_s);
  RecordProperty("stall_to_stop_s", std::to_string(stopped_at_s.load() - last_before_freeze_s.load()));
  gate().open();
  EXPECT_TRUE(waitFor([&] { return cleared.load(); })) << "control steps resumed without a safety_clear";
  EXPECT_TRUE(ticks.waitMore(5));
  rt.stop();
  std::string kinds;
  for (const auto& r : csv(dir.file("run/events.csv"))) {
    kinds += r[2] + " ";
  }
  EXPECT_NE(kinds.find("safety_stop"), std::string::npos);
  EXPECT_NE(kinds.find("safety_clear"), std::string::npos);
}

TEST(ClosedLoop, ATruncatedVideoEndsTheRunAsAFailure) {
  // A video cut in half ends early: the run says why (failure(), a capture_failed event,
  // metrics.json) instead of passing for a complete run, and `run` exits non-zero. The cut needs
  // the index at the start of the file (so the container still announces every frame):
  // arena640-8-faststart.mp4 is arena640-8.mp4 with its moov box moved ahead of mdat and the chunk
  // offsets shifted by the box's size; the frames are the same bytes.
  morepucks::test::TempDir dir;
  const std::string bytes = morepucks::test::readFile(morepucks::test::dataPath("arena640-8-faststart.mp4"));
  {
    std::ofstream out(dir.file("cut.mp4"), std::ios::binary);
    out << bytes.substr(0, bytes.size() / 2);
  }
  const std::string text = R"({"name": "cut-video", "source": {"type": "video", "path": ")" + dir.file("cut.mp4") +
                           R"(", "pacing": "fast"}, "vision": ")" + morepucks::test::dataPath("arena640-8.json") +
                           R"(", "duration_s": 0,
      "robots": [{"id": 1, "port": "none", "controller": {"name": "consensus_rendezvous"}}]})";
  morepucks::test::writeFile(dir.file("cut.json"), text);
  const Experiment e = parseExperiment(text, "cut.json", "");
  Runtime rt(e, dir.file("run"));
  rt.start();
  ASSERT_TRUE(waitFor([&] { return rt.finished(); }, kRunDeadline)) << "the cut video never ended";
  ASSERT_TRUE(waitFor([&] {
    for (const auto& r : csv(dir.file("run/events.csv"))) {
      if (r.size() > 2 && r[2] == "capture_failed") return true;
    }
    return false;
  })) << "no capture_failed event";
  rt.stop();
  EXPECT_NE(rt.failure().find("is truncated: "), std::string::npos) << rt.failure();
  const auto m = nlohmann::json::parse(morepucks::test::readFile(dir.file("run/metrics.json")));
  ASSERT_TRUE(m.at("capture_error").is_string());
  EXPECT_NE(m.at("capture_error").get<std::string>().find("cut.mp4"), std::string::npos);
  EXPECT_GT(m.at("frames_captured").get<int>(), 0);

  const auto r =
      morepucks::test::runCommand(morepucks::test::binaryPath("morepucks-cli") + " run --no-progress --experiment " +
                                  dir.file("cut.json") + " --out " + dir.file("cli-run"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("ended early: capture failed: video"), std::string::npos) << r.output;
  EXPECT_TRUE(nlohmann::json::parse(morepucks::test::readFile(dir.file("cli-run/metrics.json")))
                  .at("capture_error")
                  .is_string());
}

TEST(ClosedLoop, ACameraStallDeliversNoFrameForItsTimeAndTheIndicesGoOn) {
  Experiment e =
      test::simExperiment(R"([{"id": 1, "initial_pose": [1.0, 0.75, 0.0], "controller": {"name": "stop"}}])");
  SimulatedWorld world(e);
  // A clock that moves 40 ms at every look: the stall from 0.5 s to 1.5 s is sat out at once.
  std::atomic<std::int64_t> looks{0};
  const auto clock = [&] { return fromSeconds(0.04 * static_cast<double>(looks++)); };
  SimulatedCameraSource source(world, e.vision, 0.0, clock, nullptr, {}, {}, {{0.5, 1.0}});
  std::vector<double> stamps;
  std::uint64_t expected_index = 0;
  for (vision::Frame frame; stamps.size() < 200 && source.read(frame);) {
    ASSERT_EQ(frame.index, expected_index++) << "no gap in the indices";
    stamps.push_back(toSeconds(frame.stamp));
    if (stamps.back() > 2.5) break;
  }
  ASSERT_GT(stamps.back(), 2.5);
  for (const double t : stamps) {
    EXPECT_FALSE(t >= 0.5 && t < 1.5) << "a frame at " << t << " s, inside the stall";
  }
  EXPECT_TRUE(std::any_of(stamps.begin(), stamps.end(), [](double t) { return t < 0.5; }));
  EXPECT_TRUE(std::any_of(stamps.begin(), stamps.end(), [](double t) { return t >= 1.5; }));
}

TEST(ClosedLoop, SimulatedArenaSetsTheIrValuesTheLinkPolls) {
  // Robot 1: its body 15 mm from the left wall, IR0 square to it (axis -0.30 rad from the heading).
  // Robot 2: alone in the middle. Robots 3 and 4: face to face, bodies 10 mm apart.
  const Experiment e = test::simExperiment(R"([
    {"id": 1, "initial_pose": [0.05, 0.75, 3.4415926535897931], "controller": {"name": "stop"}},
    {"id": 2, "initial_pose": [1.0, 0.4, 0.0], "controller": {"name": "stop"}},
    {"id": 3, "initial_pose": [1.0, 1.0, 0.0], "controller": {"name": "stop"}},
    {"id": 4, "initial_pose": [1.08, 1.0, 3.1415926535897931], "controller": {"name": "stop"}}])");
  SimulatedWorld world(e);
  SimulatedCameraSource source(
      world, e.vision, 0.0, [] { return Timestamp{0}; }, nullptr);
  vision::Frame frame;
  ASSERT_TRUE(source.read(frame));  // a frame refreshes the IR values
  // The closed form of the default curve 3500 (e^{-d/0.01} - e^{-6}) / (1 - e^{-6}) at d = 15 mm.
  const double f = std::exp(-6.0);
  const auto wall = static_cast<std::int16_t>(std::lround(3500 * (std::exp(-1.5) - f) / (1 - f)));
  ASSERT_EQ(wall, 774);
  comm::IoThread io;
  std::map<int, std::shared_ptr<comm::RobotLink>> links;
  for (int id : {1, 2, 3, 4}) {
    comm::LinkConfig c;
    c.name = "r" + std::to_string(id);
    c.reply_timeout_ms = 5000;
    links[id] = comm::RobotLink::create(io, comm::serialPortFactory(world.devicePath(RobotId{id})), c);
    links[id]->start();
  }
  const auto polled = [&](int id) {
    return links[id]->sensors().values.proximity.value_or(
        std::array<std::int16_t, 8>{{-1, -1, -1, -1, -1, -1, -1, -1}});
  };
  ASSERT_TRUE(waitFor([&] { return polled(1)[0] == wall; })) << "robot 1 polls " << polled(1)[0];
  EXPECT_EQ(polled(1)[3], 0);
  EXPECT_EQ(polled(1)[4], 0);
  ASSERT_TRUE(waitFor([&] { return polled(2) == std::array<std::int16_t, 8>{}; }));
  ASSERT_TRUE(waitFor([&] { return polled(3)[0] > 0 && polled(4)[0] > 0; }));
  EXPECT_EQ(polled(3)[0], polled(3)[7]);
  EXPECT_EQ(polled(3)[0], polled(4)[0]);  // the mirror image of each other
  EXPECT_EQ(polled(3)[3], 0);
  for (auto& [id, link] : links) link->stop(morepucks::test::kDeadlineMs);
}

TEST(ClosedLoop, AStudyRunsAnExperimentOnTheSimulatedArenaOncePerSeed) {
  morepucks::test::TempDir dir;
  study::StudyOptions o;
  o.scenario_path = morepucks::test::sourcePath("config/experiments/sim-rendezvous.json");
  o.experiments = true;
  o.seeds = study::parseSeeds("2");
  o.grid = {study::parseSet("/duration_s=[2]")};
  o.jobs = 4;  // ignored: experiments run one at a time, in real time
  o.out_dir = dir.file("study");
  o.progress = false;
  const auto r = study::runStudy(o);
  EXPECT_EQ(r.done, 2U);
  EXPECT_EQ(r.failed, 0U);
  const auto records = study::readRecords(dir.file("study/runs.jsonl"));
  ASSERT_EQ(records.size(), 2U);
  for (const auto& rec : records) {
    EXPECT_TRUE(rec.ok) << rec.error;
    ASSERT_TRUE(rec.metrics.count("frames_captured"));
    // That they ran at all, not how much: a sanitizer build under load renders few frames in 2 s.
    EXPECT_GE(*rec.metrics.at("frames_captured"), 1.0) << "the rendered camera ran";
    ASSERT_TRUE(rec.metrics.count("control_steps"));
    EXPECT_GE(*rec.metrics.at("control_steps"), 1.0) << "the control loop ran";
    EXPECT_TRUE(rec.metrics.count("tracking_vs_truth.position_error.p50_mm")) << "the real tracker ran";
  }
  EXPECT_EQ(records[0].spec.seed, 1U);
  EXPECT_EQ(records[1].spec.seed, 2U);
  MOREPUCKS_EXPECT_THROW_WITH(
      [&] {
        study::StudyOptions video = o;
        video.out_dir = dir.file("video");
        video.scenario_path = dir.file("video.json");
        std::ofstream(video.scenario_path)
            << R"({"name": "v", "source": {"type": "video", "path": "x.avi"}, "vision": ")"
            << morepucks::test::sourcePath("config/arenas/sim-arena-640.json")
            << R"(", "robots": [{"id": 1, "port": "none", "controller": {"name": "stop"}}]})";
        study::runStudy(video);
      }(),
      InvalidArgument, "a study runs experiments on the simulated arena");
}

}  // namespace
}  // namespace morepucks::app

namespace morepucks::app {
namespace {

// run --experiment on a scenario: its robots as emulated e-pucks on the simulated arena, the one
// metrics writer's arena part, an experiment.json that reads back; a scenario the arena cannot show
// is refused in one line naming the robot, before any robot is started.
TEST(ClosedLoop, RunTakesAScenarioOnTheSimulatedArena) {
  morepucks::test::TempDir dir;
  const std::string cli = morepucks::test::binaryPath("morepucks-cli");
  const auto r = morepucks::test::runCommand(cli + " run --no-progress --duration 2 --experiment " +
                                             morepucks::test::sourcePath("config/scenarios/formation.json") +
                                             " --out " + dir.file("run") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = nlohmann::json::parse(morepucks::test::readFile(dir.file("run/metrics.json")));
  EXPECT_EQ(m.at("experiment"), "formation");
  EXPECT_EQ(m.at("source"), "simulated");
  EXPECT_EQ(m.at("links").size(), 8U);
  EXPECT_GT(m.at("frames_processed").get<int>(), 10);
  const RunDescription back = loadRun(dir.file("run/experiment.json"));
  ASSERT_EQ(back.kind, RunKind::experiment);
  EXPECT_EQ(back.experiment->robots.size(), 8U);
  EXPECT_NE(r.output.find("note: the simulated arena does not use the scenario's"), std::string::npos) << r.output;

  const auto refused = morepucks::test::runCommand(
      cli + " run --no-progress --experiment " + morepucks::test::sourcePath("config/scenarios/thesis/polygon-5.json") +
      " --out " + dir.file("no") + " 2>&1");
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(
      refused.output.find("/robots/0: robot 1 is a double_integrator model: the simulated arena shows e-pucks only"),
      std::string::npos)
      << refused.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("no/poses.csv")));
}

}  // namespace
}  // namespace morepucks::app

namespace morepucks::app {
namespace {

// The safety filter in the experiment loop: four emulated e-pucks of safety-swap.json cross the
// middle head-on in two pairs, seen through the rendered camera and the tracker, driven through the
// serial links. The ground truth of the rendered frames keeps them D_s apart (less the 5 mm a
// 50 ms period and the tracking noise allow), and the gate never has to stop one.
TEST(ClosedLoop, TheSafetyFilterKeepsEmulatedRobotsApartThroughTheTrackerAndLinks) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/safety-swap.json"));
  ASSERT_TRUE(e.safety_filter.enabled);
  std::vector<ExperimentRobot> crossing;
  for (const auto& r : e.robots) {
    if (r.id.value % 2 == 1) crossing.push_back(r);  // 1 and 5, 3 and 7: antipodal pairs at right angles
  }
  e.robots = crossing;
  e.duration_s = 15.0;
  Runtime rt(e, dir.file("run"));
  rt.start();
  ASSERT_TRUE(waitFor([&] { return rt.finished(); }, std::chrono::seconds(150)));
  rt.stop();
  const auto m = rt.metrics();
  EXPECT_EQ(m.at("safety_stops"), 0);
  EXPECT_GE(m.at("min_inter_robot_distance_m").get<double>(), e.safety_filter.safety_distance_m - 0.005);
  EXPECT_GT(m.at("safety_filter").at("active_fraction").get<double>(), 0.0) << "it had something to do";
  EXPECT_EQ(m.at("safety_filter").at("infeasible_count"), 0.0);
}

}  // namespace
}  // namespace morepucks::app
