// SPDX-License-Identifier: GPL-3.0-or-later
// The tracker on frames rendered independently of its geometry and colour code (ArenaRenderer: own
// camera model and lens through OpenCV's projectPoints, a 12-colour palette with close pairs whose
// colours are measured from the frames, light drops, gradients, a moving shadow, a hand, parallax):
// the accuracy targets of issue 20 on short sequences.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/vision/tracker.hpp"

#include "arena_renderer.hpp"

namespace morepucks::vision {
namespace {

struct Scores {
  long truth_visible = 0, detected = 0, false_detections = 0;
  double position_se = 0, heading_se = 0;
  std::vector<double> heading_errors;
  std::vector<Event> events;

  double rate() const { return truth_visible > 0 ? static_cast<double>(detected) / truth_visible : 0.0; }
  double positionRmseMm() const { return detected > 0 ? 1000.0 * std::sqrt(position_se / detected) : 0.0; }
  double headingRmseDeg() const { return detected > 0 ? radToDeg(std::sqrt(heading_se / detected)) : 0.0; }
  double headingP95Deg() {
    if (heading_errors.empty()) return 0.0;
    std::sort(heading_errors.begin(), heading_errors.end());
    return radToDeg(heading_errors[static_cast<std::size_t>(0.95 * (heading_errors.size() - 1))]);
  }
};

/// Tracks the rendered sequence and scores it against the renderer's truth (2 cm identity radius).
Scores trackRendered(const test::SceneConditions& c, const std::string& label) {
  const test::ArenaRenderer renderer(c);
  const auto doc = JsonDocument::parse(renderer.configJson(), "<rendered config>");
  Tracker tracker(visionConfigFromJson(doc.root()));
  Scores s;
  std::vector<test::TruePose> truth;
  for (int k = 0; k < c.frames; ++k) {
    const cv::Mat frame = renderer.render(k, truth);
    const TrackResult r = tracker.process(frame, fromSeconds(k / c.fps));
    s.events.insert(s.events.end(), r.events.begin(), r.events.end());
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const test::TruePose& g = truth[i];
      const TrackedRobot& t = r.robots[i];
      if (g.visible) ++s.truth_visible;
      if (!t.visible) continue;
      const double d = std::hypot(t.pose.x_m - g.x_m, t.pose.y_m - g.y_m);
      if (!g.visible && g.partly && d <= 0.02) continue;  // partly hidden: either answer is right
      if (!g.visible || d > 0.02) {
        ++s.false_detections;
        continue;
      }
      ++s.detected;
      const double dh = std::abs(angleDifference(t.pose.theta_rad, g.theta_rad));
      s.position_se += d * d;
      s.heading_se += dh * dh;
      s.heading_errors.push_back(dh);
    }
  }
  std::printf("[ rendered ] %s: %.2f %% detected, %ld false, position RMSE %.3f mm, heading RMSE %.3f deg (p95 %.3f)\n",
              label.c_str(), 100.0 * s.rate(), s.false_detections, s.positionRmseMm(), s.headingRmseDeg(),
              s.headingP95Deg());
  return s;
}

struct Case {
  const char* name;
  int width_px;
  double drop, shadow, marker_height_m;
  bool hand;
  int frames;
};

class RenderedFrames : public ::testing::TestWithParam<Case> {};

TEST_P(RenderedFrames, MeetTheTargetsOfIssue20) {
  const Case k = GetParam();
  test::SceneConditions c;
  c.width_px = k.width_px;
  c.height_px = k.width_px * 3 / 4;
  c.drop = k.drop;
  c.shadow = k.shadow;
  c.marker_height_m = k.marker_height_m;
  c.hand = k.hand;
  c.frames = k.frames;
  if (k.drop > 0) c.noise_sigma = 5.0;
  if (k.width_px > 640) c.robots = 8;
  Scores s = trackRendered(c, k.name);
  const bool large = k.width_px > 640;
  EXPECT_GE(s.rate(), large ? 0.999 : 0.995);
  EXPECT_EQ(s.false_detections, 0);
  EXPECT_LE(s.positionRmseMm(), large ? 1.0 : 2.0);
  EXPECT_LE(s.headingRmseDeg(), large ? 1.5 : 3.0);
  EXPECT_LE(s.headingP95Deg(), large ? 1.5 : 3.0);
}

INSTANTIATE_TEST_SUITE_P(Sequences, RenderedFrames,
                         ::testing::Values(Case{"spread640", 640, 0.0, 0.0, 0.0, false, 45},
                                           Case{"drop30_640", 640, 0.3, 0.0, 0.0, false, 45},
                                           Case{"shadow640", 640, 0.0, 0.45, 0.0, false, 45},
                                           Case{"occlusion1280", 1280, 0.0, 0.0, 0.0, true, 30},
                                           Case{"parallax1280", 1280, 0.0, 0.0, 0.05, false, 20}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(RenderedFrames, ALightDropIsFollowedAndALongLossIsReported) {
  test::SceneConditions c;
  c.frames = 50;
  c.drop = 0.3;  // from frame 25 on
  c.robots = 4;
  const test::ArenaRenderer renderer(c);
  const auto doc = JsonDocument::parse(renderer.configJson(), "<rendered config>");
  VisionConfig cfg = visionConfigFromJson(doc.root());
  cfg.tracking.lost_event_s = 0.3;
  cfg.tracking.drift_limit = 0.2;  // the 30 % drop exceeds it
  Tracker tracker(cfg);
  std::vector<test::TruePose> truth;
  std::vector<Event> events;
  cv::Point hidden_at;
  double gain_before = 0;
  for (int k = 0; k < c.frames; ++k) {
    cv::Mat frame = renderer.render(k, truth);
    // Robot 2's marker is covered (a sheet of paper) during frames 10-29: lost for 0.67 s.
    if (k >= 10 && k < 30) cv::circle(frame, hidden_at, 30, cv::Scalar(200, 200, 200), cv::FILLED);
    const TrackResult r = tracker.process(frame, fromSeconds(k / c.fps));
    if (k == 9) {
      ASSERT_TRUE(r.robots[1].visible);
      hidden_at = cv::Point(static_cast<int>(r.robots[1].image_px.x), static_cast<int>(r.robots[1].image_px.y));
    }
    for (const auto& e : r.events) events.push_back(e);
    if (k == 24) gain_before = tracker.lightingGain(0);
    if (k >= 12 && k < 30) {
      EXPECT_FALSE(r.robots[1].visible) << k;
    }
    // The state the operator sees: lost from 0.3 s after it was last seen until it is back.
    if (k >= 21 && k < 30) {
      EXPECT_TRUE(r.robots[1].lost) << k;
    }
    if (k < 15 || k >= 31) {
      EXPECT_FALSE(r.robots[1].lost) << k;
    }
    EXPECT_DOUBLE_EQ(r.robots[0].lighting_gain, tracker.lightingGain(0));
    EXPECT_EQ(r.robots[0].adapted_colour, tracker.adaptedColor(0));
    if (k == c.frames - 1) {
      EXPECT_TRUE(r.robots[0].drifted) << "a 30 % drop is beyond the 20 % limit";
    }
    if (k >= 31) {
      EXPECT_TRUE(r.robots[0].visible && r.robots[1].visible && r.robots[2].visible) << k;
    }
  }
  EXPECT_NEAR(tracker.lightingGain(0) / gain_before, 0.7, 0.03) << "the adapted gain follows the 30 % drop";
  EXPECT_NEAR(tracker.globalGain() / gain_before, 0.7, 0.1);
  int lost = 0, reacquired = 0, drift = 0;
  for (const auto& e : events) {
    lost += e.kind == EventKind::robot_lost && e.robot == RobotId{2};
    reacquired += e.kind == EventKind::robot_reacquired && e.robot == RobotId{2};
    drift += e.kind == EventKind::colour_drift;
    if (e.kind == EventKind::robot_lost) {  // last seen in frame 9, reported once unseen for 0.3 s
      EXPECT_GE(toSeconds(e.stamp), 9 / c.fps + 0.3 - 1.0 / c.fps);
      EXPECT_LE(toSeconds(e.stamp), 9 / c.fps + 0.3 + 1.5 / c.fps);
    }
  }
  EXPECT_EQ(lost, 1);
  EXPECT_EQ(reacquired, 1);
  EXPECT_GE(drift, 3) << "every robot seen after the drop drifted beyond 20 %";
}

}  // namespace
}  // namespace morepucks::vision
