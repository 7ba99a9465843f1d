// SPDX-License-Identifier: GPL-3.0-or-later
// Closed-loop runs on the simulated arena: rendered camera frames, the real tracker, emulated
// e-pucks on pseudo-terminals behind the real serial links. These take real time (seconds each).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>
#include <sys/wait.h>

#include "morepucks/app/replay.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

#include "app_test_util.hpp"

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
    rows.push_back(f);
  }
  return rows;
}

void runFor(Runtime& rt, double seconds) {
  const double until = rt.elapsedSeconds() + seconds;
  while (rt.elapsedSeconds() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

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
    while (!rt.finished()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    rt.stop();
    EXPECT_EQ(rt.safetyStops(), 0U) << "no safety stop fires on the shipped simulated rendezvous";
    const auto m = rt.metrics();
    const auto& err = m.at("tracking_vs_truth").at("position_error");
    EXPECT_GT(err.at("count").get<double>(), 1000.0);
    EXPECT_LE(err.at("p50_mm").get<double>(), 3.0) << "median tracking error";
    EXPECT_LE(err.at("p99_mm").get<double>(), 10.0) << "p99 tracking error";
    EXPECT_GT(m.at("control_steps").get<double>(), 200.0);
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
    if (it != truth_at.end() && r[9] == "1") {
      errors_mm.push_back(distance({std::stod(r[3]), std::stod(r[4])}, it->second) * 1000.0);
    }
  }
  ASSERT_GT(errors_mm.size(), 1000U);
  std::sort(errors_mm.begin(), errors_mm.end());
  EXPECT_LE(errors_mm[errors_mm.size() / 2], 3.0) << "median, mm";
  EXPECT_LE(errors_mm[errors_mm.size() * 99 / 100], 10.0) << "p99, mm";
  // The robots gathered (ground truth).
  ASSERT_FALSE(truth.empty());
  const double before = spreadAt(truth, truth.front()[0]);
  const double after = spreadAt(truth, truth.back()[0]);
  EXPECT_GT(before, 0.6);
  EXPECT_LT(after, 0.35 * before);
  // Replaying the logged poses gives the logged commands, bit for bit, except for the final rows
  // sent while stopping (gate "halted").
  const Experiment recorded = loadExperiment(dir.file("run/experiment.json"));
  replay(recorded, readPosesCsv(dir.file("run/poses.csv")), dir.file("replay.csv"));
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
  EXPECT_GT(compared, 1000U);
}

TEST(ClosedLoop, KillingOneEmulatedRobotStopsOnlyThatRobot) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  e.robots.resize(4);
  e.duration_s = 0;
  Runtime rt(e, dir.file("run"));
  rt.start();
  runFor(rt, 1.5);
  ASSERT_TRUE(rt.killSimulatedRobot(RobotId{2}));
  const double killed_at = rt.elapsedSeconds();
  runFor(rt, 2.5);
  rt.stop();
  // After the kill (and the link noticing it), robot 2's commands are gated, the others' are not.
  std::map<std::string, std::size_t> late_gates;
  for (const auto& r : csv(dir.file("run/commands.csv"))) {
    if (std::stod(r[0]) > killed_at + 1.5 && r.back() != "halted") {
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
  Runtime rt(e, dir.file("run"));
  EXPECT_EQ(rt.state(), RuntimeState::Ready);
  rt.start();
  EXPECT_EQ(rt.state(), RuntimeState::Running);
  EXPECT_THROW(rt.start(), Error);
  runFor(rt, 1.0);
  rt.addRobot(fourth);
  runFor(rt, 1.5);
  EXPECT_TRUE(rt.removeRobot(RobotId{1}));
  EXPECT_FALSE(rt.removeRobot(RobotId{1}));
  const double removed_at = rt.elapsedSeconds();
  runFor(rt, 1.0);
  rt.pause();
  EXPECT_EQ(rt.state(), RuntimeState::Paused);
  const double paused_at = rt.elapsedSeconds();
  runFor(rt, 0.5);
  rt.resume();
  runFor(rt, 0.5);
  rt.stop();
  rt.stop();  // idempotent
  EXPECT_EQ(rt.state(), RuntimeState::Stopped);
  bool robot4_commanded = false;
  bool robot1_after_removal = false;
  std::size_t paused_rows = 0;
  std::size_t paused_halted = 0;
  for (const auto& r : csv(dir.file("run/commands.csv"))) {
    const double t = std::stod(r[0]);
    robot4_commanded = robot4_commanded || (r[3] == "4" && r.back() == "none");
    robot1_after_removal = robot1_after_removal || (r[3] == "1" && t > removed_at + 0.1);
    if (t > paused_at + 0.1 && t < paused_at + 0.4) {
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
  runFor(rt, 2.0);
  rt.stop();
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GT(reports.size(), 20U);
  const ControlReport& last = reports.back();
  EXPECT_EQ(last.tick.commands.size(), e.robots.size());
  ASSERT_TRUE(last.tick.sensing_lambda2);
  EXPECT_GT(*last.tick.sensing_lambda2, 0.0) << "the shipped formation starts connected";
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
  Runtime rt(e, dir.file("v"));
  std::mutex frame_mutex;
  cv::Mat frame;
  rt.onFrame([&](const cv::Mat& bgr, Timestamp /*stamp*/) {
    std::lock_guard<std::mutex> lock(frame_mutex);
    bgr.copyTo(frame);
  });
  rt.start();
  runFor(rt, 1.0);
  const RobotId first = e.robots.front().id;
  {
    std::lock_guard<std::mutex> lock(frame_mutex);
    const auto preview = rt.markerPreview(frame, first, 20);
    ASSERT_TRUE(preview);
    EXPECT_GT(preview->matched_px, 40) << "the odometry preview shows the marker's matching pixels";
    EXPECT_TRUE(preview->triangle_px);
    EXPECT_FALSE(rt.markerPreview(frame, RobotId{99}));
  }
  auto visible = [&]() {
    const auto s = rt.latestSnapshot();
    const RobotObservation* o = s ? s->find(first) : nullptr;
    return o != nullptr && o->visible;
  };
  ASSERT_TRUE(visible());
  // Give the first robot a colour nobody wears: it is no longer found (and the gate holds it).
  vision::VisionConfig wrong = rt.visionConfig();
  const int index = wrong.indexOf(first);
  ASSERT_GE(index, 0);
  const vision::VisionConfig right = wrong;
  wrong.robots[static_cast<std::size_t>(index)].color.mean = {120.0, 80.0, 60.0};
  wrong.robots[static_cast<std::size_t>(index)].color.std = {2.0, 2.0, 2.0};
  rt.setVisionConfig(wrong);
  runFor(rt, 0.7);
  EXPECT_FALSE(visible());
  rt.setVisionConfig(right);
  runFor(rt, 0.7);
  EXPECT_TRUE(visible()) << "reacquired with its real colour";
  // A config for another frame size is refused, and the running one stays.
  vision::VisionConfig other = right;
  other.camera.width_px = 1280;
  other.camera.height_px = 960;
  EXPECT_THROW(rt.setVisionConfig(other), ConfigError);
  runFor(rt, 0.3);
  EXPECT_TRUE(visible());
  rt.stop();
  EXPECT_GT(rt.metrics().at("frames_processed").get<double>(), 60.0) << "frames of both trackers are counted";
  EXPECT_THROW(rt.setVisionConfig(right), InvalidArgument);
  std::string kinds;
  for (const auto& r : csv(dir.file("v/events.csv"))) {
    kinds += r[2] + " ";
  }
  EXPECT_NE(kinds.find("vision_reconfigured"), std::string::npos);
}

pid_t spawnRun(const std::string& out, const std::string& experiment) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string cli = morepucks::test::binaryPath("morepucks-cli");
    ::execl(cli.c_str(), "morepucks-cli", "--log-level", "warn", "run", "--experiment", experiment.c_str(), "--out",
            out.c_str(), "--no-progress", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

TEST(ClosedLoop, SigkillLeavesParseableLogs) {
  morepucks::test::TempDir dir;
  const pid_t pid = spawnRun(dir.file("k"), morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  for (const char* file : {"poses.csv", "commands.csv"}) {
    const auto rows = csv(dir.file(std::string("k/") + file));
    ASSERT_GT(rows.size(), 10U) << file;
    const std::size_t width = rows.front().size();
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), width) << file << " row " << i;
    }
  }
  EXPECT_GT(readPosesCsv(dir.file("k/poses.csv")).size(), 10U);
}

TEST(ClosedLoop, SigintStopsTheRobotsAndEndsCleanly) {
  morepucks::test::TempDir dir;
  const pid_t pid = spawnRun(dir.file("i"), morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string metrics = morepucks::test::readFile(dir.file("i/metrics.json"));
  EXPECT_NE(metrics.find("capture_to_written"), std::string::npos);
  const auto events = csv(dir.file("i/events.csv"));
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()[2], "stopped");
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
  for (int i = 0; i < 600 && !rt.finished(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(rt.finished()) << "the video ended";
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
}

}  // namespace
}  // namespace morepucks::app
