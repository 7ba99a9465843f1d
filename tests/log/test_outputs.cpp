// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/trajectory_plot.hpp"
#include "morepucks/model/error.hpp"

#include "support/test_support.hpp"

namespace morepucks::log {
namespace {

TEST(AtomicFile, ReplacesContentWholly) {
  test::TempDir dir;
  writeFileAtomically(dir.file("m.json"), "{\"a\": 1}\n");
  writeFileAtomically(dir.file("m.json"), "{\"a\": 2}\n");
  EXPECT_EQ(test::readFile(dir.file("m.json")), "{\"a\": 2}\n");
  MOREPUCKS_EXPECT_THROW_WITH(writeFileAtomically(dir.file("no/such/dir/x"), "x"), IoError, "cannot create");
}

TEST(OutputDir, RunFoldersAreNeverReused) {
  test::TempDir dir;
  const std::string a = createUniqueRunDir(dir.path().string(), "run");
  const std::string b = createUniqueRunDir(dir.path().string(), "run");
  EXPECT_NE(a, b);
  EXPECT_TRUE(std::filesystem::is_directory(a));
  EXPECT_TRUE(std::filesystem::is_directory(b));
}

TEST(OutputDir, EarlierRunIsProtected) {
  test::TempDir dir;
  prepareOutputDir(dir.file("out"), "trajectory.csv", false);
  test::writeFile(dir.file("out/trajectory.csv"), "x\n");
  MOREPUCKS_EXPECT_THROW_WITH(prepareOutputDir(dir.file("out"), "trajectory.csv", false), IoError, "--force");
  EXPECT_NO_THROW(prepareOutputDir(dir.file("out"), "trajectory.csv", true));
}

TEST(TrajectoryPlot, WritesADecodablePngWithTheArenaAspect) {
  test::TempDir dir;
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.1});
  std::vector<TrajectorySeries> series{{RobotId{1}, "a", {{0.2, 0.2, 0.0}, {0.5, 0.4, 0.5}, {0.9, 0.7, 1.0}}},
                                       {RobotId{2}, "b", {{1.8, 1.3, 3.0}, {1.2, 0.9, 3.1}}}};
  writeTrajectoryPlot(dir.file("p.png"), arena, series, "test", 1000);
  const cv::Mat img = cv::imread(dir.file("p.png"));
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1000);
  // plot area is 760 px wide for 2.0 m, so 570 px high for 1.5 m, plus margins
  EXPECT_EQ(img.rows, 570 + 110);
  // the first robot's path is drawn in its palette colour somewhere near its midpoint
  const cv::Vec3b ink = img.at<cv::Vec3b>(50 + static_cast<int>((1.5 - 0.4) * 380), 70 + static_cast<int>(0.5 * 380));
  EXPECT_NE(ink, cv::Vec3b(255, 255, 255));
}

/// True when the two images differ within `radius_px` of pixel (x, y).
bool differsNear(const cv::Mat& a, const cv::Mat& b, cv::Point at, int radius_px) {
  for (int dy = -radius_px; dy <= radius_px; ++dy) {
    for (int dx = -radius_px; dx <= radius_px; ++dx) {
      if (a.at<cv::Vec3b>(at.y + dy, at.x + dx) != b.at<cv::Vec3b>(at.y + dy, at.x + dx)) {
        return true;
      }
    }
  }
  return false;
}

TEST(TrajectoryPlot, DrawsSharedGeometry) {
  test::TempDir dir;
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.7, 0.3}, 0.1});
  const std::vector<TrajectorySeries> series{{RobotId{1}, "a", {{0.2, 0.2, 0.0}, {0.3, 0.25, 0.5}}}};
  GeometrySet geometry;
  const Vec2 c{1.0, 0.75};
  geometry.add("track", ClosedCurve::ellipse(c, 0.6, 0.4, 0.3));
  geometry.add("tri", Polygon{{{0.1, 1.0}, {0.4, 1.0}, {0.25, 1.3}}});
  geometry.add("goals", PointSet{{1.8, 1.3}});
  writeTrajectoryPlot(dir.file("bare.png"), arena, series, "test", 1000);
  writeTrajectoryPlot(dir.file("geometry.png"), arena, geometry, series, "test", 1000);
  const cv::Mat bare = cv::imread(dir.file("bare.png"));
  const cv::Mat drawn = cv::imread(dir.file("geometry.png"));
  ASSERT_FALSE(bare.empty());
  ASSERT_EQ(drawn.size(), bare.size());
  // 380 px per metre, origin at (70, 50 + 570) px, y up
  auto px = [](Vec2 p) {
    return cv::Point(static_cast<int>(std::lround(70 + p.x * 380)),
                     static_cast<int>(std::lround(50 + (1.5 - p.y) * 380)));
  };
  // the ellipse, by its own closed form: a dashed outline touches most of its points
  int touched = 0;
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * 3.14159265358979 * k / n;
    const Vec2 local{0.6 * std::cos(t), 0.4 * std::sin(t)};
    const Vec2 p =
        c + Vec2{std::cos(0.3) * local.x - std::sin(0.3) * local.y, std::sin(0.3) * local.x + std::cos(0.3) * local.y};
    touched += differsNear(bare, drawn, px(p), 1) ? 1 : 0;
  }
  EXPECT_GT(touched, n / 2);
  // the polygon's edges, the point's marker; nothing at the ellipse's centre or beside the curve
  EXPECT_TRUE(differsNear(bare, drawn, px({0.25, 1.0}), 2) || differsNear(bare, drawn, px({0.2, 1.0}), 2));
  EXPECT_TRUE(differsNear(bare, drawn, px({1.8, 1.3}), 1));
  EXPECT_FALSE(differsNear(bare, drawn, px(c), 3));
  EXPECT_FALSE(differsNear(bare, drawn, px({1.0, 0.75 + 0.2}), 3));
  // thin: the outline is not thicker than a few pixels across
  const cv::Point top = px(c + Vec2{-std::sin(0.3) * 0.4, std::cos(0.3) * 0.4});
  EXPECT_FALSE(differsNear(bare, drawn, top + cv::Point(0, 8), 2));
  EXPECT_FALSE(differsNear(bare, drawn, top + cv::Point(0, -8), 2));
}

}  // namespace
}  // namespace morepucks::log
