// SPDX-License-Identifier: GPL-3.0-or-later
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/tracker.hpp"

#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

Timestamp frameTime(int k) {
  return fromSeconds(k / 30.0);
}

TEST(Tracker, FollowsMovingRobotsWithLocalSearch) {
  const auto cfg = test::makeConfig(640, 480, 4);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  int full_scans = 0;
  for (int k = 0; k < 30; ++k) {
    const double t = k / 30.0;
    std::vector<MarkerPose> poses;
    for (int i = 0; i < 4; ++i) {
      poses.push_back({RobotId{i + 1}, {0.4 + 0.4 * i + 0.1 * t, 0.5 + 0.3 * std::sin(t + i), 0.5 * i + t}});
    }
    const auto r = tracker.process(cam.render(poses), frameTime(k));
    full_scans += r.full_scan ? 1 : 0;
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(r.robots[i].visible) << "frame " << k << " robot " << i << ": " << r.robots[i].reason;
      EXPECT_LT(distance(r.robots[i].pose.position(), poses[i].pose.position()), 0.002);
      EXPECT_LT(std::abs(angleDifference(r.robots[i].pose.theta_rad, poses[i].pose.theta_rad)), degToRad(4.0));
      // The localisation ROI (drawn by the GUI) holds the marker and little more.
      const cv::Rect roi = r.robots[i].roi_px;
      const double side_px = cfg.marker.side_m * tracker.calibration().pixelsPerMetre();
      EXPECT_TRUE(
          roi.contains(cv::Point(static_cast<int>(r.robots[i].image_px.x), static_cast<int>(r.robots[i].image_px.y))));
      EXPECT_GE(roi.width, side_px * 0.9);
      EXPECT_LE(roi.width, side_px * 3.0);
    }
  }
  EXPECT_EQ(full_scans, 1) << "only the first frame should need the full-frame pass";
  const WorldSnapshot snap = tracker.snapshot();
  ASSERT_EQ(snap.robots.size(), 4u);
  EXPECT_EQ(snap.stamp, frameTime(29));
  EXPECT_TRUE(snap.robots[0].visible);
  EXPECT_NEAR(snap.robots[0].velocity.vx_m_s, 0.1, 0.05);
  EXPECT_DOUBLE_EQ(snap.robots[0].age_s, 0.0);
}

TEST(Tracker, HiddenRobotIsNotVisibleAndIsReacquiredAtOnce) {
  const auto cfg = test::makeConfig(1280, 960, 3);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  const std::vector<MarkerPose> base = {
      {RobotId{1}, {0.5, 0.5, 0.0}}, {RobotId{2}, {1.0, 0.8, 1.0}}, {RobotId{3}, {1.5, 1.1, 2.0}}};
  for (int k = 0; k < 40; ++k) {
    auto poses = base;
    poses[1].pose.x_m += 0.002 * k;  // robot 2 keeps moving while hidden
    RenderEffects fx;
    if (k >= 10 && k < 25) fx.occluders.push_back({{poses[1].pose.x_m, 0.8}, {0.09, 0.07}, 0.3});
    const auto r = tracker.process(cam.render(poses, fx), frameTime(k));
    EXPECT_TRUE(r.robots[0].visible && r.robots[2].visible) << k;
    if (k >= 10 && k < 25) {
      EXPECT_FALSE(r.robots[1].visible) << "frame " << k << ": a hidden robot must not be reported";
      EXPECT_TRUE(std::isnan(r.robots[1].pose.x_m));
    } else {
      ASSERT_TRUE(r.robots[1].visible) << "frame " << k << ": " << r.robots[1].reason;
      EXPECT_LT(distance(r.robots[1].pose.position(), poses[1].pose.position()), 0.001);
    }
    if (k == 24) {
      const auto snap = tracker.snapshot();
      EXPECT_FALSE(snap.robots[1].visible);
      EXPECT_NEAR(snap.robots[1].age_s, 15.0 / 30.0, 1e-9);
    }
  }
}

TEST(Tracker, RejectsImplausibleJumps) {
  const auto cfg = test::makeConfig(640, 480, 2);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  const MarkerPose other{RobotId{2}, {1.5, 1.0, 0.0}};
  ASSERT_TRUE(tracker.process(cam.render({{RobotId{1}, {0.5, 0.5, 0.0}}, other}), frameTime(0)).robots[0].visible);
  // One frame later robot 1 appears 1 m away: faster than max_speed_m_s allows.
  const auto r = tracker.process(cam.render({{RobotId{1}, {1.5, 0.4, 0.0}}, other}), frameTime(1));
  EXPECT_FALSE(r.robots[0].visible);
  EXPECT_EQ(r.robots[0].reason, "implausible jump");
  EXPECT_TRUE(r.robots[1].visible);
  EXPECT_EQ(tracker.counters().rejected_jumps, 1u);
  // After enough time the same position becomes plausible and is accepted.
  const auto later = tracker.process(cam.render({{RobotId{1}, {1.5, 0.4, 0.0}}, other}), fromSeconds(2.0));
  EXPECT_TRUE(later.robots[0].visible);
}

TEST(Tracker, AbsentRobotsAreNeverGuessed) {
  const auto cfg = test::makeConfig(640, 480, 3);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  const auto r = tracker.process(cam.render({{RobotId{2}, {1.0, 0.7, 0.2}}}), frameTime(0));
  EXPECT_FALSE(r.robots[0].visible);
  EXPECT_TRUE(r.robots[1].visible);
  EXPECT_FALSE(r.robots[2].visible);
  EXPECT_TRUE(std::isinf(tracker.snapshot().robots[0].age_s));
}

TEST(Tracker, RobotsTouchingEachOtherAreBothLocalised) {
  // e-pucks are 70 mm wide: bodies touching, the ROIs overlap the neighbour's marker.
  const auto cfg = test::makeConfig(640, 480, 3);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  RenderEffects fx;
  fx.noise_sigma = 2.0;
  fx.blur_sigma_px = 0.6;
  for (int k = 0; k < 12; ++k) {
    const double a = 0.5 * k;
    const std::vector<MarkerPose> poses = {
        {RobotId{1}, {1.0, 0.75, a}},
        {RobotId{2}, {1.0 + 0.071 * std::cos(a), 0.75 + 0.071 * std::sin(a), -a}},
        {RobotId{3}, {1.0 - 0.071 * std::sin(a), 0.75 + 0.071 * std::cos(a), 2 * a}}};
    tracker.reset();
    const auto r = tracker.process(cam.render(poses, fx), Timestamp{0});
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(r.robots[i].visible) << "k " << k << " robot " << i << ": " << r.robots[i].reason;
      EXPECT_LT(distance(r.robots[i].pose.position(), poses[i].pose.position()), 0.002) << k << "/" << i;
      EXPECT_LT(std::abs(angleDifference(r.robots[i].pose.theta_rad, poses[i].pose.theta_rad)), degToRad(5.0))
          << k << "/" << i;
    }
  }
}

TEST(Tracker, RejectsFramesOfTheWrongSize) {
  Tracker tracker(test::makeConfig(640, 480, 1));
  EXPECT_THROW(tracker.process(cv::Mat(960, 1280, CV_8UC3, cv::Scalar::all(200)), Timestamp{0}), InvalidArgument);
  EXPECT_THROW(tracker.process(cv::Mat(480, 640, CV_8UC1, cv::Scalar::all(200)), Timestamp{0}), InvalidArgument);
}

TEST(Tracker, ParallaxCorrectedOnRaisedMarkers) {
  const auto cfg = test::makeConfig(1280, 960, 2, 0.05);
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  const std::vector<MarkerPose> poses = {{RobotId{1}, {0.15, 0.15, 0.4}}, {RobotId{2}, {1.85, 1.35, -2.0}}};
  const auto r = tracker.process(cam.render(poses), Timestamp{0});
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(r.robots[i].visible);
    EXPECT_LT(distance(r.robots[i].pose.position(), poses[i].pose.position()), 0.001);
  }
}

}  // namespace
}  // namespace morepucks::vision
