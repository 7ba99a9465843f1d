// SPDX-License-Identifier: GPL-3.0-or-later
// The odometry widget's preview: match mask and measured triangle on a rendered frame.
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/marker_preview.hpp"
#include "morepucks/vision/mock_camera.hpp"

#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

TEST(MarkerPreview, MaskCoversTheColouredSquareAndTheTriangleFollowsThePose) {
  const auto cfg = test::makeConfig(640, 480, 3);
  const MockCamera cam(cfg);
  const Pose2D pose{1.0, 0.75, 0.6};
  const cv::Mat frame = cam.render({{RobotId{1}, pose}, {RobotId{2}, {0.4, 0.4, 0.0}}});
  const ColorClassifier classifier(cfg.robots, cfg.tracking);
  const Calibration& cal = cam.calibration();
  const Vec2 centre = cal.toImage(pose.position(), cfg.marker.height_m);
  const auto p = previewMarker(frame, classifier, cal, cfg, 0, centre, 20, pose);
  ASSERT_EQ(p.image.size(), p.mask.size());
  EXPECT_EQ(p.window.width, 41);
  // Coloured area = square minus triangle, in pixels (edges blurred: within 30 %).
  const double ppm = cal.pixelsPerMetre();
  const double expected =
      (cfg.marker.side_m * cfg.marker.side_m - 0.5 * cfg.marker.triangle_base_m * cfg.marker.triangle_height_m) * ppm *
      ppm;
  EXPECT_NEAR(p.matched_px, expected, 0.3 * expected);
  // Every matched pixel lies on the marker (within its half-diagonal of the centre).
  const double reach = cfg.marker.side_m * ppm * 0.75 + 1.5;
  for (int y = 0; y < p.mask.rows; ++y) {
    for (int x = 0; x < p.mask.cols; ++x) {
      if (p.mask.at<std::uint8_t>(y, x) != 0) {
        ASSERT_LT(std::hypot(x + p.window.x - centre.x, y + p.window.y - centre.y), reach) << x << "," << y;
      }
    }
  }
  ASSERT_TRUE(p.triangle_px && p.barycentre_px);
  const Vec2 apex = cal.toImage(pose.position() + Vec2{std::cos(pose.theta_rad), std::sin(pose.theta_rad)} *
                                                      (2.0 * cfg.marker.triangle_height_m / 3.0),
                                cfg.marker.height_m);
  EXPECT_NEAR((*p.triangle_px)[0].x + p.window.x, apex.x, 1e-6);
  EXPECT_NEAR((*p.triangle_px)[0].y + p.window.y, apex.y, 1e-6);
  EXPECT_NEAR(p.barycentre_px->x + p.window.x, centre.x, 1e-6);
  // Robot 2's colour is not robot 1's: nothing of it matches here.
  const auto other = previewMarker(frame, classifier, cal, cfg, 1, centre, 20, std::nullopt);
  EXPECT_EQ(other.matched_px, 0);
  EXPECT_FALSE(other.triangle_px);
}

TEST(MarkerPreview, ClipsAtTheFrameBorderAndRejectsBadArguments) {
  const auto cfg = test::makeConfig(640, 480, 2);
  const MockCamera cam(cfg);
  const cv::Mat frame = cam.render({});
  const ColorClassifier classifier(cfg.robots, cfg.tracking);
  const auto p = previewMarker(frame, classifier, cam.calibration(), cfg, 0, {2.0, 3.0}, 10, std::nullopt);
  EXPECT_EQ(p.window, cv::Rect(0, 0, 13, 14));
  EXPECT_EQ(p.matched_px, 0);
  EXPECT_THROW(previewMarker(frame, classifier, cam.calibration(), cfg, 5, {100, 100}, 10, std::nullopt),
               InvalidArgument);
  EXPECT_THROW(previewMarker(cv::Mat(), classifier, cam.calibration(), cfg, 0, {100, 100}, 10, std::nullopt),
               InvalidArgument);
  EXPECT_THROW(previewMarker(frame, classifier, cam.calibration(), cfg, 0, {100, 100}, 2, std::nullopt),
               InvalidArgument);
}

}  // namespace
}  // namespace morepucks::vision
