// SPDX-License-Identifier: GPL-3.0-or-later
// The pose sources: what PoseFusion gives the controllers (camera, fused, predicted), the gate's
// rule on predicted poses, the wheel-slip watch, poses.csv and odometry.csv read back, and the
// wheel calibration recovering known wheels from a synthetic run.
#include <cmath>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/odometry_calibration.hpp"
#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/app/recorder.hpp"
#include "morepucks/app/replay.hpp"
#include "morepucks/model/angles.hpp"

#include "app_test_util.hpp"

namespace morepucks::app {
namespace {

constexpr double kPi = 3.14159265358979323846;

Experiment oneRobot(PoseSourceMode mode) {
  Experiment e = test::simExperiment(
      R"([{"id": 1, "initial_pose": [1.0, 0.75, 0.0], "controller": {"name": "constant_wheel_speeds"}}])",
      R"("safety_filter": {"enabled": false})");
  e.pose_source = mode;
  return e;
}

WorldSnapshot frame(std::uint64_t n, double t_s, RobotId id, std::optional<Pose2D> seen) {
  WorldSnapshot s;
  s.sequence = n;
  s.stamp = fromSeconds(t_s);
  RobotObservation o;
  o.id = id;
  o.visible = seen.has_value();
  o.pose = seen.value_or(Pose2D{});
  s.robots.push_back(o);
  return s;
}

/// A robot driving straight along x at `speed_steps_s` from (0.5, 0.5): frames at 30 Hz, counters
/// at 10 Hz; hidden over [hide_from, hide_to). Calls `each` with every fused snapshot.
template <class F>
void drive(PoseFusion& f, RobotId id, double speed_steps_s, double t_end, double hide_from, double hide_to, F&& each,
           double camera_speed_factor = 1.0) {
  const double m = kPi * 0.041 / 1000.0;
  double next_counters = 0.0;
  std::uint64_t n = 0;
  for (double t = 0.0; t <= t_end + 1e-9; t += 1.0 / 30.0, ++n) {
    std::vector<OdometrySample> samples;
    while (next_counters <= t + 1e-9) {
      const auto steps = static_cast<std::int64_t>(std::floor(speed_steps_s * next_counters));
      samples.push_back({id, fromSeconds(next_counters), steps, steps});
      next_counters += 0.1;
    }
    const bool hidden = t >= hide_from && t < hide_to;
    const Pose2D truth{0.5 + camera_speed_factor * speed_steps_s * m * t, 0.5, 0.0};
    each(f.update(frame(n, t, id, hidden ? std::nullopt : std::make_optional(truth)), samples), truth, t);
  }
}

TEST(PoseFusion, TheCameraSourcePassesTheCameraThrough) {
  PoseFusion f(oneRobot(PoseSourceMode::camera));
  drive(f, RobotId{1}, 400, 1.0, 0.5, 0.7, [](const WorldSnapshot& s, const Pose2D&, double t) {
    EXPECT_EQ(s.robots[0].source, PoseSource::camera);
    EXPECT_EQ(s.robots[0].visible, !(t >= 0.5 && t < 0.7));
  });
}

TEST(PoseFusion, AHiddenRobotIsPredictedAndASeenOneFused) {
  PoseFusion f(oneRobot(PoseSourceMode::fused));
  std::size_t predicted = 0;
  drive(f, RobotId{1}, 400, 4.0, 2.0, 3.0, [&](const WorldSnapshot& s, const Pose2D& truth, double t) {
    const RobotObservation& o = s.robots[0];
    if (t >= 2.0 && t < 3.0) {
      ASSERT_EQ(o.source, PoseSource::predicted) << "t = " << t;
      EXPECT_FALSE(o.visible);
      EXPECT_TRUE(o.hasPose());
      EXPECT_NEAR(o.pose.x_m, truth.x_m, 0.005) << "t = " << t;
      EXPECT_LT(o.age_s, 0.12) << "the counters keep it fresh";
      EXPECT_GT(o.pos_std_m, 0.0);
      ++predicted;
    } else if (t > 0.2) {
      EXPECT_EQ(o.source, PoseSource::fused) << "t = " << t;
      EXPECT_NEAR(o.pose.x_m, truth.x_m, 0.003);
    }
  });
  EXPECT_NEAR(static_cast<double>(predicted), 30.0, 1.0);  // one second of 30 Hz frames
}

TEST(PoseFusion, WithoutCountersTheCameraPoseStays) {
  PoseFusion f(oneRobot(PoseSourceMode::fused));
  const WorldSnapshot out = f.update(frame(0, 0.0, RobotId{1}, Pose2D{1.0, 0.7, 0.1}), {});
  EXPECT_EQ(out.robots[0].source, PoseSource::camera);
  const WorldSnapshot hidden = f.update(frame(1, 0.1, RobotId{1}, std::nullopt), {});
  EXPECT_FALSE(hidden.robots[0].hasPose());
}

TEST(PoseFusion, WheelsTurningWhileTheCameraSeesNoMotionIsASlip) {
  PoseFusion f(oneRobot(PoseSourceMode::fused));
  // The wheels drive at 600 steps/s (7.7 cm/s) but from t = 2 s the body stays where it is.
  std::vector<Event> events;
  const double m = kPi * 0.041 / 1000.0;
  double next_counters = 0.0;
  std::uint64_t n = 0;
  for (double t = 0.0; t <= 6.0; t += 1.0 / 30.0, ++n) {
    std::vector<OdometrySample> samples;
    while (next_counters <= t + 1e-9) {
      const double driven = next_counters < 4.0 ? next_counters : 4.0;  // the wheels stop at 4 s
      const auto steps = static_cast<std::int64_t>(std::floor(600 * driven));
      samples.push_back({RobotId{1}, fromSeconds(next_counters), steps, steps});
      next_counters += 0.1;
    }
    const double moved = std::min(t, 2.0);
    f.update(frame(n, t, RobotId{1}, Pose2D{0.5 + 600 * m * moved, 0.5, 0.0}), samples);
    for (auto& e : f.takeEvents()) {
      events.push_back(std::move(e));
    }
  }
  ASSERT_EQ(events.size(), 2U);
  EXPECT_EQ(events[0].kind, EventKind::wheel_slip);
  EXPECT_EQ(events[0].robot, RobotId{1});
  EXPECT_GT(toSeconds(events[0].stamp), 2.0);
  EXPECT_LT(toSeconds(events[0].stamp), 3.0);
  EXPECT_GT(std::stod(events[0].reason), 0.015) << "the discrepancy in metres";
  EXPECT_EQ(events[1].kind, EventKind::wheel_slip_cleared);
  EXPECT_GT(toSeconds(events[1].stamp), 4.0);
  EXPECT_EQ(f.report().at(RobotId{1}).slips, 1U);
}

TEST(PoseFusion, TheGateLetsAPredictedPoseDriveUntilItIsUncertainOrItsCountersStop) {
  Experiment e = oneRobot(PoseSourceMode::fused);
  ControlLoop loop(e);
  WorldSnapshot s = frame(0, 0.0, RobotId{1}, std::nullopt);
  RobotObservation& o = s.robots[0];
  o.source = PoseSource::predicted;
  o.pose = {1.0, 0.75, 0.0};
  o.pos_std_m = 0.005;
  o.age_s = 0.05;
  auto tick = loop.process(s, {});
  ASSERT_TRUE(tick);
  EXPECT_EQ(tick->commands[0].gate, GateReason::none);
  s.stamp = fromSeconds(0.05);
  o.pos_std_m = 0.03;
  tick = loop.process(s, {});
  ASSERT_TRUE(tick);
  EXPECT_EQ(tick->commands[0].gate, GateReason::uncertain_pose);
  s.stamp = fromSeconds(0.10);
  o.pos_std_m = 0.005;
  o.age_s = 0.5;
  tick = loop.process(s, {});
  ASSERT_TRUE(tick);
  EXPECT_EQ(tick->commands[0].gate, GateReason::stale_pose);
  bool said = false;
  for (const auto& ev : loop.takeEvents()) {
    said = said || ev.reason.find("no step counters") != std::string::npos;
  }
  EXPECT_TRUE(said);
}

TEST(PoseFusion, PosesAndCountersReadBackAsWritten) {
  WorldSnapshot camera = frame(7, 1.25, RobotId{2}, std::nullopt);
  camera.robots[0].age_s = 0.4;
  WorldSnapshot fused = camera;
  fused.robots[0].source = PoseSource::predicted;
  fused.robots[0].pose = {0.1 + 1.0 / 3.0, 0.2, -0.3};
  fused.robots[0].pos_std_m = 0.0042;
  std::stringstream poses;
  poses << kPosesHeader << "\n"
        << formatPoseRow(camera, camera.robots[0]) << "\n"
        << formatPoseRow(fused, fused.robots[0]) << "\n";
  std::vector<WorldSnapshot> estimated;
  const auto back = readPosesCsv(poses, "p.csv", &estimated);
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].robots[0].source, PoseSource::camera);
  EXPECT_FALSE(back[0].robots[0].visible);
  ASSERT_EQ(estimated.size(), 1U);
  EXPECT_EQ(estimated[0].sequence, 7U);
  EXPECT_EQ(estimated[0].robots[0].source, PoseSource::predicted);
  EXPECT_EQ(estimated[0].robots[0].pose, fused.robots[0].pose);
  EXPECT_EQ(estimated[0].robots[0].pos_std_m, 0.0042);

  std::stringstream odometry;
  odometry << kOdometryHeader << "\n"
           << formatOdometryRow({RobotId{2}, fromSeconds(1.2), -40000, 123}, 7) << "\n"
           << "1.3,2,5,6";  // a cut last line (no newline) is what a kill leaves
  const OdometryLog log = readOdometryCsv(odometry, "o.csv");
  ASSERT_EQ(log.size(), 1U);
  ASSERT_EQ(log.at(7).size(), 1U);
  EXPECT_EQ(log.at(7)[0].left_steps, -40000);
  EXPECT_EQ(log.at(7)[0].t, fromSeconds(1.2));

  std::stringstream bad;
  bad << kOdometryHeader << "\n1.2,2,5.5,6,1\n";
  EXPECT_THROW(readOdometryCsv(bad, "o.csv"), ConfigError);
  std::stringstream bad_source;
  bad_source << kPosesHeader << "\n1,0.5,1,0,0,0,0,0,0,1,0,guessed,\n";
  EXPECT_THROW(readPosesCsv(bad_source, "p.csv"), ConfigError);
}

TEST(PoseFusion, TheOlderPosesFileStillReads) {
  std::stringstream poses;
  poses << kPosesHeaderV1 << "\n3,0.1,1,0.5,0.6,0.7,0,0,0,1,0\n";
  const auto back = readPosesCsv(poses, "old.csv");
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].robots[0].pose.x_m, 0.5);
  EXPECT_EQ(back[0].robots[0].source, PoseSource::camera);
}

/// A synthetic run: a robot with wheels 2 % larger than nominal and an axle of 55 mm drives
/// changing arcs; 1.5 mm of camera noise.
TEST(OdometryCalibration, RecoversKnownWheelsFromASyntheticRun) {
  const double true_diameter = 0.041 * 1.02;
  const double true_axle = 0.055;
  const double m = kPi * true_diameter / 1000.0;
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.0015);
  std::vector<WorldSnapshot> camera;
  std::map<RobotId, std::vector<OdometrySample>> counters;
  Pose2D p{1.0, 0.75, 0.0};
  double left = 0.0;
  double right = 0.0;
  const double dt = 0.001;
  std::uint64_t n = 0;
  for (int k = 0; k <= 40000; ++k) {
    const double t = k * dt;
    const int phase = static_cast<int>(t / 2.0);
    const double ls = 350.0 + 200.0 * std::sin(1.7 * phase);
    const double rs = 350.0 + 200.0 * std::cos(1.1 * phase);
    if (k % 100 == 0) {
      counters[RobotId{1}].push_back({RobotId{1}, fromSeconds(t), static_cast<std::int64_t>(std::floor(left)),
                                      static_cast<std::int64_t>(std::floor(right))});
    }
    if (k % 33 == 0) {
      camera.push_back(
          frame(n++, t, RobotId{1},
                Pose2D{p.x_m + noise(rng), p.y_m + noise(rng), wrapToPi(p.theta_rad + 0.01 * noise(rng) / 0.0015)}));
    }
    const double vl = ls * m;
    const double vr = rs * m;
    const double v = 0.5 * (vl + vr);
    const double w = (vr - vl) / true_axle;
    p.x_m += v * dt * std::cos(p.theta_rad + 0.5 * w * dt);
    p.y_m += v * dt * std::sin(p.theta_rad + 0.5 * w * dt);
    p.theta_rad = wrapToPi(p.theta_rad + w * dt);
    left += ls * dt;
    right += rs * dt;
  }
  const auto result = calibrateOdometry(camera, counters);
  const WheelCalibration& c = result.at(RobotId{1});
  ASSERT_TRUE(c.wheel_diameter_m);
  ASSERT_TRUE(c.axle_length_m);
  EXPECT_NEAR(*c.wheel_diameter_m / true_diameter, 1.0, 0.003);
  EXPECT_NEAR(*c.axle_length_m / true_axle, 1.0, 0.01);
  EXPECT_GT(c.windows, 50U);
  const nlohmann::json j = calibrationToJson(result, {});
  EXPECT_EQ(j.at("robots").at("1").at("wheel_diameter_m").get<double>(), *c.wheel_diameter_m);
}

TEST(OdometryCalibration, SaysSoWhenTheRobotDidNotMove) {
  std::vector<WorldSnapshot> camera;
  std::map<RobotId, std::vector<OdometrySample>> counters;
  for (int k = 0; k <= 100; ++k) {
    camera.push_back(frame(static_cast<std::uint64_t>(k), k * 0.05, RobotId{1}, Pose2D{1.0, 0.75, 0.0}));
    counters[RobotId{1}].push_back({RobotId{1}, fromSeconds(k * 0.05), 0, 0});
  }
  const WheelCalibration c = calibrateOdometry(camera, counters).at(RobotId{1});
  EXPECT_FALSE(c.wheel_diameter_m);
  EXPECT_FALSE(c.axle_length_m);
}

}  // namespace
}  // namespace morepucks::app
