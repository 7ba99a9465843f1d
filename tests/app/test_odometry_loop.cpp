// SPDX-License-Identifier: GPL-3.0-or-later
// Pose fusion on the simulated arena, end to end: the shipped occlusion-hand experiment drives
// through a hand with its fused poses (checked against the emulators' true bodies) and stops with
// camera poses; replay re-runs the estimator to the same commands; a robot pushing a wall slips;
// and the wheels of a robot whose configured diameter is 2 % off are calibrated from its run.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/app/odometry_calibration.hpp"
#include "morepucks/app/replay.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/model/angles.hpp"

#include "app_test_util.hpp"

namespace morepucks::app {
namespace {

using morepucks::test::waitFor;

/// The rows of a CSV file, by column name.
std::vector<std::map<std::string, std::string>> rowsOf(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string n;
    while (std::getline(h, n, ',')) names.push_back(n);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::istringstream s(line);
    std::string field;
    for (const auto& n : names) {
      if (!std::getline(s, field, ',')) field.clear();
      row[n] = field;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

/// Runs `e` to its end in `dir`; returns its metrics.
nlohmann::json runToEnd(const Experiment& e, const std::string& dir) {
  Runtime rt(e, dir);
  rt.start();
  EXPECT_TRUE(waitFor([&] { return rt.finished(); }, std::chrono::seconds(200)));
  rt.stop();
  return rt.metrics();
}

Experiment occlusionHand(double duration_s) {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/occlusion-hand.json"));
  e.duration_s = duration_s;  // the first hand (10-12 s) only
  return e;
}

TEST(OdometryLoop, TheFusedPosesCarryTwoRobotsThroughAHand) {
  morepucks::test::TempDir dir;
  const Experiment e = occlusionHand(13.0);
  ASSERT_EQ(e.pose_source, PoseSourceMode::fused);
  const nlohmann::json m = runToEnd(e, dir.file("run"));
  // The estimator against the emulators' bodies, independently of it, frame by frame.
  std::map<std::string, std::map<std::string, std::string>> truth;
  for (auto& r : rowsOf(dir.file("run/truth.csv"))) {
    truth[r["t"] + "/" + r["robot"]] = r;
  }
  std::map<std::string, std::size_t> predicted;
  double worst_mm = 0.0;
  double worst_deg = 0.0;
  for (auto& r : rowsOf(dir.file("run/poses.csv"))) {
    if (r["source"] != "predicted") continue;
    ++predicted[r["robot"]];
    const auto t = truth.find(r["t"] + "/" + r["robot"]);
    ASSERT_NE(t, truth.end()) << "a frame's truth";
    const double dx = std::stod(r["x_m"]) - std::stod(t->second["x_m"]);
    const double dy = std::stod(r["y_m"]) - std::stod(t->second["y_m"]);
    worst_mm = std::max(worst_mm, 1000.0 * std::hypot(dx, dy));
    worst_deg = std::max(
        worst_deg, std::abs(radToDeg(angleDifference(std::stod(r["theta_rad"]), std::stod(t->second["theta_rad"])))));
  }
  ASSERT_EQ(predicted.size(), 2U) << "the hand hides robots 1 and 2 only";
  EXPECT_GT(predicted["1"], 10U);
  EXPECT_GT(predicted["2"], 10U);
  EXPECT_LE(worst_mm, 10.0);
  EXPECT_LE(worst_deg, 3.0);
  // They drove on under the hand: the gate let (nearly) every command of theirs through. (A loaded
  // sanitizer build may let a counter reading come late and hold a robot for a step.)
  std::size_t driven = 0;
  std::size_t steps = 0;
  for (auto& r : rowsOf(dir.file("run/commands.csv"))) {
    const double t = std::stod(r["t"]);
    if ((r["robot"] == "1" || r["robot"] == "2") && t > 10.2 && t < 11.8) {
      ++steps;
      driven += r["gate"] == "none" ? 1 : 0;
    }
  }
  ASSERT_GT(steps, 10U);
  EXPECT_GE(static_cast<double>(driven), 0.8 * static_cast<double>(steps)) << driven << " of " << steps;
  EXPECT_LT(m.at("diagnostics").at("formation_error_m").at("max").get<double>(), 0.02) << "the ring held";
  EXPECT_GT(m.at("odometry").at("counter_samples").get<double>(), 100.0);
  // Replay re-runs the estimator from the logged frames and counters: the same commands.
  const Experiment recorded = loadExperiment(dir.file("run/experiment.json"));
  replay(recorded, readPosesCsv(dir.file("run/poses.csv")), dir.file("replay.csv"), {},
         readOdometryCsv(dir.file("run/odometry.csv")));
  const auto live = rowsOf(dir.file("run/commands.csv"));
  const auto again = rowsOf(dir.file("replay.csv"));
  std::size_t compared = 0;
  for (std::size_t i = 0; i < live.size() && i < again.size(); ++i) {
    if (live[i].at("gate") == "halted") break;
    ASSERT_EQ(live[i], again[i]) << "row " << i;
    ++compared;
  }
  EXPECT_GT(compared, 600U) << "ten seconds of commands at least";
}

TEST(OdometryLoop, WithCameraPosesTheSameHandStopsThem) {
  morepucks::test::TempDir dir;
  Experiment e = occlusionHand(12.5);
  e.pose_source = PoseSourceMode::camera;
  runToEnd(e, dir.file("run"));
  std::map<std::string, std::string> stopped;
  for (auto& r : rowsOf(dir.file("run/events.csv"))) {
    if (r["kind"] == "safety_stop") stopped[r["robot"]] = r["message"];
  }
  ASSERT_EQ(stopped.size(), 2U);
  EXPECT_NE(stopped["1"].find("not_visible"), std::string::npos) << stopped["1"];
  EXPECT_NE(stopped["2"].find("not_visible"), std::string::npos) << stopped["2"];
  for (auto& r : rowsOf(dir.file("run/poses.csv"))) {
    ASSERT_EQ(r["source"], "camera");
  }
}

TEST(OdometryLoop, PushingAWallIsASlipAndCirclesCalibrateTheWheels) {
  morepucks::test::TempDir dir;
  // Robot 1 drives into the wall below it; robot 2 circles with wheels truly 41 mm while its entry
  // says 2 % less (and no drawn wheel errors): the calibration must find the 41 mm.
  const double configured = 0.041 / 1.02;
  Experiment e = test::simExperiment(
      R"([{"id": 1, "initial_pose": [0.5, 0.2, -1.5707963], "controller": {"name": "constant_wheel_speeds",
           "params": {"left_steps_s": 500, "right_steps_s": 500}}},
          {"id": 2, "initial_pose": [1.3, 0.75, 0.0], "wheel_diameter_m": )" +
          std::to_string(configured) + R"(, "controller": {"name": "constant_wheel_speeds",
           "params": {"left_steps_s": 300, "right_steps_s": 500}}}])",
      // The wall margin at 0: pushing the wall, the fused pose runs ahead of the camera's until the
      // slip watch concludes, and with a slow camera (a sanitizer build) the default 20 mm margin
      // latched the robot before that, so it stopped pushing.
      R"("duration_s": 12, "safety_filter": {"enabled": false}, "safety": {"arena_margin_m": 0},
         "simulation": {"wheel_diameter_error": 0, "wheel_error": 0})");
  const nlohmann::json m = runToEnd(e, dir.file("run"));
  std::vector<std::map<std::string, std::string>> slips;
  for (auto& r : rowsOf(dir.file("run/events.csv"))) {
    if (r["kind"] == "wheel_slip") slips.push_back(r);
  }
  ASSERT_FALSE(slips.empty()) << "robot 1 pushes the wall from about 2 s";
  EXPECT_EQ(slips.front()["robot"], "1");
  EXPECT_EQ(m.at("odometry").at("robots").at("2").at("wheel_slips").get<int>(), 0);
  const auto cal = calibrateRun(dir.file("run"));
  const WheelCalibration& c = cal.at(RobotId{2});
  ASSERT_TRUE(c.wheel_diameter_m && c.axle_length_m);
  EXPECT_NEAR(*c.wheel_diameter_m / 0.041, 1.0, 0.003) << "the 2 % found to within 0.3 %";
  EXPECT_NEAR(*c.axle_length_m / 0.053, 1.0, 0.01);
}

}  // namespace
}  // namespace morepucks::app
