// SPDX-License-Identifier: GPL-3.0-or-later
// The README's main job, checked from its screenshots: the demo (`--demo`) opens its window on the
// simulated arena and the robots move between two captures. Runs the GUI probe tool (the shipped
// main window with the screenshot harness, gui/tools/gui_probe.cpp) offscreen.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

namespace {

TEST(GuiDemo, WindowAppearsAndRobotsMoveBetweenTwoScreenshots) {
  morepucks::test::TempDir dir;
  const std::string a = dir.file("a.png");
  const std::string b = dir.file("b.png");
  // Under ASan, full allocation stacks let the leak suppressions recognise Qt's offscreen plugin.
  const char* asan = std::getenv("ASAN_OPTIONS");
  const std::string env = "ASAN_OPTIONS='" + std::string(asan == nullptr ? "" : asan) + ":fast_unwind_on_malloc=0' ";
  const std::string cmd = env + "QT_QPA_PLATFORM=offscreen " + morepucks::test::binaryPath("morepucks-gui-probe") +
                          " --demo --out " + dir.file("run") + " --after 3 --every 3 --screenshot " + a +
                          " --screenshot " + b + " 2>&1";
  const auto r = morepucks::test::runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat first = cv::imread(a);
  const cv::Mat second = cv::imread(b);
  ASSERT_FALSE(first.empty()) << r.output;
  ASSERT_FALSE(second.empty());
  ASSERT_EQ(first.size(), second.size());
  EXPECT_GE(first.cols, 800) << "the main window, not a blank or tiny surface";
  EXPECT_GE(first.rows, 500);
  // Not a blank window: the live view shows the rendered arena (many distinct grey levels).
  cv::Mat grey;
  cv::cvtColor(first, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(grey, mean, stddev);
  EXPECT_GT(stddev[0], 10.0);
  // The robots moved: a few hundred pixels changed between the captures (markers, trails,
  // plots), while most of the window stayed as it was.
  cv::Mat diff;
  cv::absdiff(first, second, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  const int changed = cv::countNonZero(diff > 40);
  EXPECT_GT(changed, 300) << "nothing moved between the two screenshots";
  EXPECT_LT(changed, first.rows * first.cols / 2) << "the whole window changed: not the same window";
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/poses.csv")));
}

}  // namespace
