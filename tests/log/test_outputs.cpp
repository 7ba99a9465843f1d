// SPDX-License-Identifier: GPL-3.0-or-later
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

}  // namespace
}  // namespace morepucks::log
