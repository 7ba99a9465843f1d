// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/vision/calibration.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

TEST(Calibration, ArenaCornersMapToTheConfiguredPixels) {
  const auto cfg = loadVisionConfig(morepucks::test::dataPath("arena640-8.json"));
  const Calibration cal(cfg);
  const Vec2 arena[4] = {{0, 0}, {2.0, 0}, {2.0, 1.5}, {0, 1.5}};
  for (int i = 0; i < 4; ++i) {
    // Config corners are continuous coordinates; detections use pixel centres (0.5 px less).
    const Vec2 px = cfg.image_corners_px[i] - Vec2{0.5, 0.5};
    const Vec2 back = cal.toArena(px);
    EXPECT_NEAR(back.x, arena[i].x, 1e-9);
    EXPECT_NEAR(back.y, arena[i].y, 1e-9);
  }
  EXPECT_LT(cal.cornerResidualPx(), 1e-6);
  EXPECT_NEAR(cal.pixelsPerMetre(), 295.0, 15.0);
}

TEST(Calibration, HeadingIsTheDirectionOfTheMappedStep) {
  // The heading of an image direction is that of the arena step a tiny image step maps to (the
  // derivative of the perspective map), with and without parallax correction.
  for (const double marker_height_m : {0.0, 0.05}) {
    const auto cfg = test::makeConfig(640, 480, 1, marker_height_m);
    const Calibration cal(cfg);
    for (const Vec2 px : {Vec2{20.0, 30.0}, Vec2{320.0, 240.0}, Vec2{610.0, 455.0}}) {
      for (double a = -3.0; a < 3.2; a += 0.7) {
        const Vec2 dir{std::cos(a), std::sin(a)};
        const Vec2 p0 = cal.toArena(px - dir * 1e-4), p1 = cal.toArena(px + dir * 1e-4);
        EXPECT_NEAR(cal.headingToArena(px, dir * 3.0), std::atan2(p1.y - p0.y, p1.x - p0.x), 1e-6)
            << px.x << "," << px.y << " at " << a << ", marker height " << marker_height_m;
      }
    }
  }
}

TEST(Calibration, RoundTripsAndKeepsHeadings) {
  const auto cfg = test::makeConfig(1280, 960, 1);
  const Calibration cal(cfg);
  for (const Vec2 p : {Vec2{0.1, 0.1}, Vec2{1.0, 0.75}, Vec2{1.9, 1.4}}) {
    const Vec2 back = cal.toArena(cal.toImage(p, 0.0));
    EXPECT_NEAR(back.x, p.x, 1e-9);
    EXPECT_NEAR(back.y, p.y, 1e-9);
    for (double theta : {0.0, 1.0, -2.5}) {
      const Vec2 a = cal.toImage(p, 0.0), b = cal.toImage(p + Vec2{std::cos(theta), std::sin(theta)} * 0.01, 0.0);
      EXPECT_NEAR(cal.headingToArena(a, b - a), theta, 2e-3);
    }
  }
  // Image y grows downward while arena y grows upward: +y in the arena is -y in the image.
  const Vec2 a = cal.toImage({1.0, 0.7}, 0.0), b = cal.toImage({1.0, 0.8}, 0.0);
  EXPECT_LT(b.y, a.y);
}

TEST(Calibration, ParallaxIsCorrectedForMarkerHeight) {
  const double h = 0.05;
  const auto raised = test::makeConfig(1280, 960, 1, h);
  const auto floor = test::makeConfig(1280, 960, 1, 0.0);
  const Calibration cal_raised(raised), cal_floor(floor);
  const Vec2 corner_marker{1.9, 1.4};
  const Vec2 px = cal_raised.toImage(corner_marker, h);
  // Corrected: exact.
  const Vec2 corrected = cal_raised.toArena(px);
  EXPECT_NEAR(corrected.x, corner_marker.x, 1e-9);
  EXPECT_NEAR(corrected.y, corner_marker.y, 1e-9);
  // Uncorrected: the error is r*h/(H-h) away from the nadir (~20 mm here).
  const Vec2 naive = cal_floor.toArena(px);
  const double r = distance(corner_marker, raised.camera.nadir_m);
  EXPECT_NEAR(distance(naive, corner_marker), r * h / (1.7 - h), 1e-6);
  // At the nadir there is no parallax.
  const Vec2 nadir_px = cal_raised.toImage(raised.camera.nadir_m, h);
  EXPECT_NEAR(distance(cal_floor.toArena(nadir_px), raised.camera.nadir_m), 0.0, 1e-9);
}

TEST(Calibration, LensDistortionIsRemovedFromPoints) {
  auto cfg = test::makeConfig(640, 480, 1);
  cfg.camera.camera_matrix = std::array<double, 9>{600, 0, 320, 0, 600, 240, 0, 0, 1};
  cfg.camera.distortion = {-0.25, 0.08, 0.0, 0.0};
  const Calibration undistorted_model(test::makeConfig(640, 480, 1));
  const Calibration cal(cfg);
  for (const Vec2 p : {Vec2{0.2, 0.2}, Vec2{1.0, 0.75}, Vec2{1.8, 1.3}}) {
    const Vec2 px = cal.toImage(p, 0.0);
    const Vec2 back = cal.toArena(px);
    EXPECT_NEAR(back.x, p.x, 1e-6);
    EXPECT_NEAR(back.y, p.y, 1e-6);
  }
  // The lens moves off-centre points noticeably compared with the pinhole model.
  const Vec2 p{1.0, 1.45};  // mid-edge: straight in the pinhole model, bent by the lens
  EXPECT_GT(distance(cal.toImage(p, 0.0), undistorted_model.toImage(p, 0.0)), 2.0);
}

}  // namespace
}  // namespace morepucks::vision
