// SPDX-License-Identifier: GPL-3.0-or-later
#include <chrono>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/frame_source.hpp"

#include "support/test_support.hpp"

namespace morepucks::vision {
namespace {

TEST(VideoFileSource, ReportsTheStreamAndStampsFramesByIndex) {
  VideoFileSource src(morepucks::test::dataPath("arena640-8.mp4"));
  const SourceInfo info = src.info();
  EXPECT_EQ(info.width_px, 640);
  EXPECT_EQ(info.height_px, 480);
  EXPECT_DOUBLE_EQ(info.fps, 30.0);
  EXPECT_EQ(info.frame_count, 300);
  Frame f;
  std::uint64_t n = 0;
  while (src.read(f)) {
    ASSERT_EQ(f.index, n);
    ASSERT_EQ(f.stamp, fromSeconds(static_cast<double>(n) / 30.0));
    ASSERT_EQ(f.image.type(), CV_8UC3);
    ++n;
  }
  EXPECT_EQ(n, 300u);
  EXPECT_FALSE(src.truncated());
  EXPECT_FALSE(src.read(f)) << "stays at the end";
}

TEST(VideoFileSource, RealTimePacingFollowsTheFrameRate) {
  VideoFileSource src(morepucks::test::dataPath("arena640-8.mp4"), Pacing::real_time);
  Frame f;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(src.read(f));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // A lower bound only (load can only make reading slower): frame 10 is not handed out before its
  // time. How closely pacing follows the clock is not asserted (docs/testing.md).
  EXPECT_GE(elapsed, 9.0 / 30.0 - 0.005);
}

TEST(VideoFileSource, MissingOrCorruptFilesThrow) {
  MOREPUCKS_EXPECT_THROW_WITH(VideoFileSource("/nonexistent/video.mp4"), IoError, "does not exist");
  morepucks::test::TempDir dir;
  morepucks::test::writeFile(dir.file("junk.mp4"), std::string(4096, 'x'));
  EXPECT_THROW(VideoFileSource(dir.file("junk.mp4")), IoError);
}

TEST(GeneratedSource, EndsAfterItsFrameCount) {
  GeneratedSource src([](Timestamp, std::uint64_t i) { return cv::Mat(4, 4, CV_8UC1, cv::Scalar::all(double(i))); },
                      10.0, 3, Pacing::as_fast_as_possible, SourceInfo{"gen", 4, 4, 10.0, 3});
  Frame f;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(src.read(f));
    EXPECT_EQ(f.image.type(), CV_8UC3) << "grey frames are converted to BGR";
    EXPECT_EQ(f.stamp, fromSeconds(i / 10.0));
  }
  EXPECT_FALSE(src.read(f));
  EXPECT_EQ(src.info().frame_count, 3);
}

TEST(CameraSource, AMissingDeviceIsAClearError) {
  CameraSettings s;
  s.device = "/dev/morepucks-no-such-camera";
  MOREPUCKS_EXPECT_THROW_WITH(CameraSource{s}, IoError, "cannot open camera");
}

}  // namespace
}  // namespace morepucks::vision
