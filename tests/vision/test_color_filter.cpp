// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_calibration.hpp"
#include "morepucks/vision/color_filter.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/tracker.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

TEST(ColorClassifier, RecognisesEveryColourUnderIlluminationChanges) {
  const auto cfg = loadVisionConfig(morepucks::test::dataPath("arena640-12-lightdrop.json"));
  const ColorClassifier c(cfg.robots, cfg.tracking);
  for (std::size_t i = 0; i < cfg.robots.size(); ++i) {
    for (double gain : {0.75, 1.0, 1.25}) {
      const auto& m = cfg.robots[i].color.mean;
      const double r = std::min(255.0, m[0] * gain), g = std::min(255.0, m[1] * gain), b = std::min(255.0, m[2] * gain);
      EXPECT_EQ(c.classifyRgb(r, g, b), i + 1) << cfg.robots[i].name << " at gain " << gain;
      const std::uint8_t bgr[3] = {static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                                   static_cast<std::uint8_t>(r)};
      EXPECT_EQ(c.label(bgr), i + 1) << "lookup table disagrees for " << cfg.robots[i].name << " at gain " << gain;
    }
  }
}

TEST(ColorClassifier, RejectsBackgroundBodyAndTriangles) {
  const auto cfg = loadVisionConfig(morepucks::test::dataPath("arena640-12-lightdrop.json"));
  const ColorClassifier c(cfg.robots, cfg.tracking);
  for (const auto& [r, g, b] : {std::tuple{236, 232, 225},
                                {180, 176, 170},
                                {40, 40, 42},
                                {64, 60, 58},
                                {250, 250, 250},
                                {15, 15, 15},
                                {128, 128, 128}}) {
    EXPECT_EQ(c.classifyRgb(r, g, b), kNoRobot) << r << "," << g << "," << b;
  }
}

TEST(ColorClassifier, DistanceGrowsAwayFromTheMean) {
  const auto cfg = test::makeConfig(640, 480, 3);
  const ColorClassifier c(cfg.robots, cfg.tracking);
  const auto& m = cfg.robots[0].color.mean;
  EXPECT_LT(c.distance(0, m[0], m[1], m[2]), 0.5);
  EXPECT_GT(c.distance(0, m[0], m[1] + 40, m[2]), cfg.tracking.color_tolerance);
  EXPECT_GT(c.distance(0, m[0], m[1], m[2] + 40), c.distance(0, m[0], m[1], m[2] + 10));
}

TEST(ColorScan, SamplesEvenLatticeAndFindsEachMarker) {
  const auto cfg = test::makeConfig(640, 480, 4);
  const MockCamera cam(cfg);
  const std::vector<MarkerPose> poses = {{RobotId{1}, {0.5, 0.5, 0.0}},
                                         {RobotId{2}, {1.5, 0.4, 1.0}},
                                         {RobotId{3}, {1.0, 1.1, -2.0}},
                                         {RobotId{4}, {0.3, 1.2, 3.0}}};
  const cv::Mat frame = cam.render(poses);
  const ColorClassifier classifier(cfg.robots, cfg.tracking);
  ColorScan scan(cfg.robots.size());
  scan.scanAll(classifier, frame, cv::Rect(0, 0, frame.cols, frame.rows));
  const double side_px = cfg.marker.side_m * cam.calibration().pixelsPerMetre();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto& s = scan.samples(i);
    ASSERT_FALSE(s.empty()) << i;
    for (const auto& p : s) {
      ASSERT_EQ(p.x % 2, 0);
      ASSERT_EQ(p.y % 2, 0);
    }
    // About a quarter of the coloured pixels (square minus triangle) are sampled.
    const double expected = (side_px * side_px * (1.0 - 0.14)) / 4.0;
    EXPECT_GT(s.size(), 0.7 * expected);
    EXPECT_LT(s.size(), 1.3 * expected);
    const auto blobs = findBlobs(s, frame.size(), side_px, 10);
    ASSERT_EQ(blobs.size(), 1u) << "robot " << i;
    const Vec2 truth = cam.calibration().toImage(poses[i].pose.position(), 0.0);
    EXPECT_NEAR(blobs[0].center_px.x, truth.x, 0.25 * side_px);
    EXPECT_NEAR(blobs[0].center_px.y, truth.y, 0.25 * side_px);
  }
  // A window scan of one robot keeps only that robot's samples.
  const Vec2 p0 = cam.calibration().toImage(poses[0].pose.position(), 0.0);
  scan.scanOne(classifier, frame, cv::Rect(static_cast<int>(p0.x) - 20, static_cast<int>(p0.y) - 20, 41, 41), 0);
  EXPECT_FALSE(scan.samples(0).empty());
}

TEST(FindBlobs, CompactClusterEndsWhereTheMeanShiftEnds) {
  // Random lattice samples of one disc-shaped marker-sized cluster (sometimes with a stray sample far
  // away): the densest blob holds all the cluster's samples and is where the mean shift from the
  // cluster's edge ends.
  std::mt19937 rng(3);
  const double cell = 19.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<cv::Point> samples;
    const cv::Point c(100 + 2 * static_cast<int>(rng() % 200), 80 + 2 * static_cast<int>(rng() % 150));
    const int reach = 4 + static_cast<int>(rng() % 3);  // cluster radius in samples (8-12 px)
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        if (dx * dx + dy * dy <= reach * reach && rng() % 5 != 0) samples.emplace_back(c.x + 2 * dx, c.y + 2 * dy);
      }
    }
    const bool stray = trial % 3 == 0;
    if (stray) samples.emplace_back(c.x + 300 > 640 ? c.x - 300 : c.x + 300, c.y);
    std::sort(samples.begin(), samples.end(), [](const cv::Point& a, const cv::Point& b) {
      return a.y != b.y ? a.y < b.y : a.x < b.x;  // scan order
    });
    const auto blobs = findBlobs(samples, cv::Size(640, 480), cell, 5, 4);
    ASSERT_FALSE(blobs.empty()) << "trial " << trial;
    const std::size_t cluster = samples.size() - (stray ? 1 : 0);
    EXPECT_EQ(blobs[0].count, static_cast<int>(cluster)) << "trial " << trial;
    const ColorBlob shifted =
        meanShiftBlob(samples, cv::Point2d(c.x + 2 * reach, c.y - 2 * reach), kBlobRadiusPerSide * cell);
    EXPECT_EQ(shifted.count, blobs[0].count) << "trial " << trial;
    EXPECT_NEAR(blobs[0].center_px.x, shifted.center_px.x, 0.05) << "trial " << trial;
    EXPECT_NEAR(blobs[0].center_px.y, shifted.center_px.y, 0.05) << "trial " << trial;
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(ColorCalibration, SamplesTheMarkerColourAndIgnoresTheTriangle) {
  const auto cfg = test::makeConfig(1280, 960, 2);
  const MockCamera cam(cfg);
  RenderEffects fx;
  fx.noise_sigma = 3.0;
  const cv::Mat frame = cam.render({{RobotId{1}, {1.0, 0.75, 0.3}}}, fx);
  const Vec2 c = cam.calibration().toImage({1.0, 0.75}, 0.0);
  const ColorModel m = sampleColor(frame, cv::Point2d(c.x, c.y), 20.0);
  const auto& truth = cfg.robots[0].color.mean;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(m.mean[k], truth[k], 4.0) << k;
    EXPECT_GT(m.std[k], 1.5);
    EXPECT_LT(m.std[k], 8.0);
  }
  EXPECT_THROW(sampleColor(frame, cv::Point2d(-100, -100), 5.0), InvalidArgument);
}

TEST(ColorCalibration, WarnsAboutConfusableColours) {
  auto cfg = test::makeConfig(640, 480, 3);
  EXPECT_TRUE(findColorConflicts(cfg).empty());
  cfg.robots[2].color.mean = {cfg.robots[0].color.mean[0] + 6, cfg.robots[0].color.mean[1] + 3,
                              cfg.robots[0].color.mean[2]};
  const auto conflicts = findColorConflicts(cfg);
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_EQ(conflicts[0].a, RobotId{1});
  EXPECT_EQ(conflicts[0].b, RobotId{3});
  EXPECT_NE(conflicts[0].message.find("can be confused"), std::string::npos);
  EXPECT_NE(conflicts[0].message.find("resample"), std::string::npos);
  // A darker copy of a colour is the same colour under the illumination-tolerant model.
  cfg.robots[2].color.mean = {cfg.robots[0].color.mean[0] * 0.8, cfg.robots[0].color.mean[1] * 0.8,
                              cfg.robots[0].color.mean[2] * 0.8};
  EXPECT_EQ(findColorConflicts(cfg).size(), 1u);
}

TEST(ColorCalibration, WarnsOnlyAboutPairsTheClassifierCannotTellApart) {
  // The replay palettes, close pairs included (orange/brown, blue/navy, magenta/purple: 60-100 levels
  // apart), are tracked without a confusion (Videos/Replay.*), and none is reported.
  for (const char* name : {"arena640-8.json", "arena640-12-spread.json", "arena1280-8-occlusion.json"}) {
    const auto conflicts = findColorConflicts(loadVisionConfig(morepucks::test::dataPath(name)));
    for (const auto& c : conflicts) ADD_FAILURE() << name << ": " << c.message;
  }
}

}  // namespace
}  // namespace morepucks::vision
