// SPDX-License-Identifier: GPL-3.0-or-later
// Localisation on frames rendered by the mock camera at known poses.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/vision/localizer.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/tracker.hpp"

#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

struct Errors {
  int trials = 0, found = 0;
  double pos_rmse_m = 0, head_rmse_rad = 0, head_max_rad = 0;
};

Errors measureRandomPoses(int width, int height, LocalizerMethod method, const RenderEffects& fx, int trials,
                          std::uint32_t seed) {
  auto cfg = test::makeConfig(width, height, 8);
  cfg.tracking.localizer = method;
  const MockCamera cam(cfg);
  Tracker tracker(cfg);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05), ut(-kPi, kPi);
  Errors e;
  double se = 0, sh = 0;
  for (int k = 0; k < trials; ++k) {
    std::vector<MarkerPose> poses;
    for (int i = 0; i < 8; ++i) {
      // Spread robots on a grid with random jitter so they never overlap.
      const double x = 0.25 + 0.5 * (i % 4) + jitter(rng);
      const double y = 0.4 + 0.7 * std::floor(i / 4.0) + jitter(rng);
      poses.push_back({RobotId{i + 1}, {x, y, ut(rng)}});
    }
    RenderEffects f = fx;
    f.noise_seed = seed + static_cast<std::uint64_t>(k);
    const cv::Mat frame = cam.render(poses, f);
    tracker.reset();  // every trial is found from scratch
    const auto result = tracker.process(frame, Timestamp{0});
    for (std::size_t i = 0; i < poses.size(); ++i) {
      ++e.trials;
      const auto& r = result.robots[i];
      if (!r.visible) continue;
      ++e.found;
      const double d = distance(r.pose.position(), poses[i].pose.position());
      const double dh = angleDifference(r.pose.theta_rad, poses[i].pose.theta_rad);
      se += d * d;
      sh += dh * dh;
      e.head_max_rad = std::max(e.head_max_rad, std::abs(dh));
    }
  }
  if (e.found > 0) {
    e.pos_rmse_m = std::sqrt(se / e.found);
    e.head_rmse_rad = std::sqrt(sh / e.found);
  }
  return e;
}

RenderEffects camerish() {
  RenderEffects fx;
  fx.blur_sigma_px = 0.7;
  fx.noise_sigma = 3.0;
  fx.vignetting = 0.2;
  return fx;
}

TEST(Localizer, ModelFitMeetsTheTargetsAt640) {
  const Errors e = measureRandomPoses(640, 480, LocalizerMethod::model_fit, camerish(), 25, 11);
  EXPECT_EQ(e.found, e.trials);
  EXPECT_LT(e.pos_rmse_m, 0.0010);
  EXPECT_LT(radToDeg(e.head_rmse_rad), 2.0);
  EXPECT_LT(radToDeg(e.head_max_rad), 10.0) << "a heading flipped";
}

TEST(Localizer, ModelFitMeetsTheTargetsAt1280) {
  const Errors e = measureRandomPoses(1280, 960, LocalizerMethod::model_fit, camerish(), 15, 12);
  EXPECT_EQ(e.found, e.trials);
  EXPECT_LT(e.pos_rmse_m, 0.0005);
  EXPECT_LT(radToDeg(e.head_rmse_rad), 1.0);
}

TEST(Localizer, CornerDetectorWorksButIsLessAccurate) {
  const Errors corners = measureRandomPoses(1280, 960, LocalizerMethod::corners, camerish(), 10, 13);
  const Errors moments = measureRandomPoses(1280, 960, LocalizerMethod::model_fit, camerish(), 10, 13);
  EXPECT_GT(corners.found, 0.9 * corners.trials);
  EXPECT_LT(corners.pos_rmse_m, 0.003);
  EXPECT_GT(corners.head_rmse_rad, moments.head_rmse_rad);
}

TEST(Localizer, ModelFitIsTheMostAccurateHeadingAt640) {
  const Errors fit = measureRandomPoses(640, 480, LocalizerMethod::model_fit, camerish(), 12, 31);
  const Errors moments = measureRandomPoses(640, 480, LocalizerMethod::moments, camerish(), 12, 31);
  const Errors corners = measureRandomPoses(640, 480, LocalizerMethod::corners, camerish(), 12, 31);
  std::printf(
      "[ methods  ] 640x480 heading RMSE: model fit %.2f deg, moments %.2f deg, corners %.2f deg (%d/%d found)\n",
      radToDeg(fit.head_rmse_rad), radToDeg(moments.head_rmse_rad), radToDeg(corners.head_rmse_rad), corners.found,
      corners.trials);
  EXPECT_LT(fit.head_rmse_rad, moments.head_rmse_rad);
  EXPECT_LT(fit.head_rmse_rad, corners.head_rmse_rad);
  // Same barycentre estimator for model fit and moments.
  EXPECT_DOUBLE_EQ(fit.pos_rmse_m, moments.pos_rmse_m);
}

TEST(Localizer, SurvivesLightingChanges) {
  for (double gain : {0.75, 1.25}) {
    RenderEffects fx = camerish();
    fx.gain = gain;
    const Errors e = measureRandomPoses(640, 480, LocalizerMethod::model_fit, fx, 8, 21);
    EXPECT_EQ(e.found, e.trials) << "gain " << gain;
    EXPECT_LT(e.pos_rmse_m, 0.0015) << "gain " << gain;
    EXPECT_LT(radToDeg(e.head_rmse_rad), 3.0) << "gain " << gain;
  }
}

// The ROI's bit rows span 1, 2 or 4 words depending on its width; the result must not depend on it.
// Without bounds the default square is 67 px wide at 1280x960 (2 words) and 143 px at 2880x2160
// (4 words); the tracker's bounds (the box of the filter's samples) shrink it to 1 and 2 words.
TEST(Localizer, SameResultWhateverTheRoiWidth) {
  for (const int width : {1280, 2880}) {
    const auto cfg = test::makeConfig(width, width * 3 / 4, 4);
    const MockCamera cam(cfg);
    std::vector<MarkerPose> poses;
    for (int i = 0; i < 4; ++i) poses.push_back({RobotId{i + 1}, {0.4 + 0.4 * i, 0.5 + 0.2 * i, -2.0 + 1.3 * i}});
    RenderEffects fx = camerish();
    const cv::Mat frame = cam.render(poses, fx);
    const ColorClassifier classifier(cfg.robots, cfg.tracking);
    const Localizer loc(cfg, classifier, cam.calibration().pixelsPerMetre());
    ColorScan scan(cfg.robots.size());
    scan.scanAll(classifier, frame, cv::Rect(0, 0, frame.cols, frame.rows));
    for (std::size_t i = 0; i < poses.size(); ++i) {
      SCOPED_TRACE(testing::Message() << width << " px, robot " << i + 1);
      const Vec2 c = cam.calibration().toImage(poses[i].pose.position(), 0.0);
      const MarkerMeasurement square = loc.measure(frame, i, cv::Point2d(c.x, c.y), LocalizerMethod::model_fit);
      cv::Rect box;
      for (const auto& q : scan.samples(i)) {
        if (std::abs(q.x - c.x) <= loc.roiHalfPx() && std::abs(q.y - c.y) <= loc.roiHalfPx()) {
          box |= cv::Rect(q, q + cv::Point(1, 1));
        }
      }
      const MarkerMeasurement bounded = loc.measure(frame, i, cv::Point2d(c.x, c.y), LocalizerMethod::model_fit,
                                                    cv::Rect(box.x - 3, box.y - 3, box.width + 6, box.height + 6));
      ASSERT_TRUE(square.ok) << square.reject_reason;
      ASSERT_TRUE(bounded.ok) << bounded.reject_reason;
      EXPECT_GT(square.roi.width, width == 1280 ? 64 : 128);
      EXPECT_GT(square.roi.width, bounded.roi.width);
      EXPECT_NEAR(square.barycentre_px.x, c.x, 0.5);
      EXPECT_NEAR(square.barycentre_px.y, c.y, 0.5);
      EXPECT_NEAR(square.barycentre_px.x, bounded.barycentre_px.x, 1e-3);
      EXPECT_NEAR(square.barycentre_px.y, bounded.barycentre_px.y, 1e-3);
      EXPECT_NEAR(square.heading_px.x, bounded.heading_px.x, 1e-4);
      EXPECT_NEAR(square.heading_px.y, bounded.heading_px.y, 1e-4);
      EXPECT_EQ(square.color_pixels, bounded.color_pixels);
    }
  }
}

TEST(Localizer, RejectsAMarkerTooLargeForItsBitRows) {
  const auto cfg = test::makeConfig(640, 480, 1);
  const ColorClassifier classifier(cfg.robots, cfg.tracking);
  EXPECT_NO_THROW(Localizer(cfg, classifier, 4000.0));                // a 240 px marker
  EXPECT_THROW(Localizer(cfg, classifier, 6000.0), InvalidArgument);  // 360 px: ROI over 512 px
}

TEST(Localizer, RejectsAMarkerWithoutTriangle) {
  const auto cfg = test::makeConfig(640, 480, 1);
  const MockCamera cam(cfg);
  // A plain coloured square (no triangle): draw the marker and paint the triangle over in marker colour.
  cv::Mat frame = cam.render({{RobotId{1}, {1.0, 0.75, 0.0}}});
  const Vec2 c = cam.calibration().toImage({1.0, 0.75}, 0.0);
  const auto& m = cfg.robots[0].color.mean;
  cv::circle(frame, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), 6, cv::Scalar(m[2], m[1], m[0]),
             cv::FILLED);
  const ColorClassifier classifier(cfg.robots, cfg.tracking);
  const Localizer loc(cfg, classifier, cam.calibration().pixelsPerMetre());
  const auto r = loc.measure(frame, 0, cv::Point2d(c.x, c.y), LocalizerMethod::model_fit);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reject_reason, "no triangle inside the marker");
}

}  // namespace
}  // namespace morepucks::vision
