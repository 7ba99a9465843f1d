// SPDX-License-Identifier: GPL-3.0-or-later
// Charts: points land where the frame's closed-form mapping puts them, in their series' colour;
// bands are shaded; bad paths are IoErrors.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "morepucks/log/chart.hpp"
#include "morepucks/model/error.hpp"

#include "support/test_support.hpp"

namespace morepucks::log {
namespace {

TEST(Chart, PointsAndBandsAreDrawnWhereTheFrameSays) {
  test::TempDir dir;
  Chart c{"t", "x", "y", {}, {}};
  c.series.push_back({"points", {0.0, 1.0, 2.0}, {0.0, 4.0, 2.0}, {}, {}, true});
  c.series.push_back({"band", {0.0, 2.0}, {1.0, 1.0}, {0.5, 0.5}, {1.5, 1.5}, false});
  writeChart(dir.file("c.png"), c);
  const cv::Mat img = cv::imread(dir.file("c.png"));
  ASSERT_FALSE(img.empty());
  const ChartFrame f = chartFrame(c);
  // The ranges: x [0, 2] and y [0, 4] widened by 5 % on each side.
  EXPECT_NEAR(f.x_min, -0.1, 1e-12);
  EXPECT_NEAR(f.y_max, 4.2, 1e-12);
  const cv::Vec3b p =
      img.at<cv::Vec3b>(static_cast<int>(std::lround(f.py(4.0))), static_cast<int>(std::lround(f.px(1.0))));
  EXPECT_EQ(p, cv::Vec3b(180, 119, 31)) << "the first series' colour at (1, 4)";
  const cv::Vec3b band =
      img.at<cv::Vec3b>(static_cast<int>(std::lround(f.py(0.7))), static_cast<int>(std::lround(f.px(1.25))));
  EXPECT_LT(band[0], 250) << "inside the band: shaded";
  EXPECT_GT(band[0], 150) << "but light";
  const cv::Vec3b outside =
      img.at<cv::Vec3b>(static_cast<int>(std::lround(f.py(3.5))), static_cast<int>(std::lround(f.px(1.25))));
  EXPECT_EQ(outside, cv::Vec3b(255, 255, 255)) << "outside: white";
  MOREPUCKS_EXPECT_THROW_WITH(writeChart("/no/such/dir/c.png", c), IoError, "/no/such/dir/c.png: cannot write");
}

}  // namespace
}  // namespace morepucks::log
