// SPDX-License-Identifier: GPL-3.0-or-later
// Replays the recorded videos in tests/data through the whole pipeline and asserts the accuracy
// targets of issue 3 against the ground truth (accuracy only; timing is the benchmark's job).
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "morepucks/model/angles.hpp"
#include "morepucks/vision/track_video.hpp"
#include "morepucks/vision/tracker.hpp"
#include "morepucks/vision/vision_config.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

struct Target {
  const char* name;
  double min_detection;
  double max_position_rmse_m;
  double max_heading_rmse_deg;
};

test::Accuracy replay(const std::string& name, morepucks::test::TempDir& dir) {
  TrackVideoOptions o;
  o.video_path = morepucks::test::dataPath(name + ".mp4");
  o.config_path = morepucks::test::dataPath(name + ".json");
  o.out_csv = dir.file(name + ".csv");
  o.progress = false;
  const auto stats = trackVideo(o);
  EXPECT_EQ(stats.frames, 300u);
  const auto truth = test::readPoseCsv(morepucks::test::dataPath(name + ".gt.csv"));
  const auto tracked = test::readPoseCsv(o.out_csv);
  EXPECT_EQ(tracked.size(), truth.size()) << "one row per frame and robot";
  const auto a = test::compare(truth, tracked);
  std::printf("[ replay   ] %s: %.3f %% detected, %ld false, position RMSE %.3f mm, heading RMSE %.3f deg\n",
              name.c_str(), 100.0 * a.detection_rate(), a.false_positives, 1000.0 * a.position_rmse_m,
              radToDeg(a.heading_rmse_rad));
  return a;
}

class Replay : public ::testing::TestWithParam<Target> {};

TEST_P(Replay, MeetsTheAccuracyTargets) {
  const Target t = GetParam();
  morepucks::test::TempDir dir;
  const auto a = replay(t.name, dir);
  EXPECT_GE(a.detection_rate(), t.min_detection);
  EXPECT_EQ(a.false_positives, 0) << "false or swapped identities";
  EXPECT_LE(a.position_rmse_m, t.max_position_rmse_m);
  EXPECT_LE(radToDeg(a.heading_rmse_rad), t.max_heading_rmse_deg);
}

INSTANTIATE_TEST_SUITE_P(Videos, Replay,
                         ::testing::Values(Target{"arena640-8", 0.995, 0.0020, 3.0},
                                           Target{"arena640-12-lightdrop", 0.995, 0.0020, 3.0},
                                           Target{"arena640-12-spread", 0.995, 0.0020, 3.0},
                                           Target{"arena640-12-drop30", 0.995, 0.0020, 3.0},
                                           Target{"arena1280-8-occlusion", 0.999, 0.0010, 1.5},
                                           Target{"arena1280-8-parallax", 0.999, 0.0010, 1.5}),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           for (auto& c : n) c = (c == '-') ? '_' : c;
                           return n;
                         });

TEST(ReplayOcclusion, HiddenRobotIsNotVisibleAndReacquiredWithinTwoFrames) {
  morepucks::test::TempDir dir;
  const std::string name = "arena1280-8-occlusion";
  TrackVideoOptions o;
  o.video_path = morepucks::test::dataPath(name + ".mp4");
  o.config_path = morepucks::test::dataPath(name + ".json");
  o.out_csv = dir.file("occ.csv");
  o.progress = false;
  trackVideo(o);
  const auto truth = test::readPoseCsv(morepucks::test::dataPath(name + ".gt.csv"));
  const auto tracked = test::readPoseCsv(o.out_csv);
  int hidden_frames = 0, reappearances = 0;
  for (const auto& [key, g] : truth) {
    const auto& r = tracked.at(key);
    if (!g.visible) {
      ++hidden_frames;
      EXPECT_FALSE(r.visible) << "frame " << key.first << " robot " << key.second << " reported while hidden";
      continue;
    }
    const auto prev = truth.find({key.first - 1, key.second});
    if (prev != truth.end() && !prev->second.visible) {
      ++reappearances;
      bool seen = false;
      for (long k = key.first; k <= key.first + 2; ++k) seen = seen || tracked.at({k, key.second}).visible;
      EXPECT_TRUE(seen) << "robot " << key.second << " not reacquired within 2 frames of frame " << key.first;
    }
  }
  EXPECT_GT(hidden_frames, 10) << "the video should contain an occlusion";
  EXPECT_GE(reappearances, 1);
}

TEST(ReplayParallax, UncorrectedTrackingWouldMissTheTarget) {
  // The same video tracked as if the markers were on the floor: proves the correction matters.
  morepucks::test::TempDir dir;
  std::string cfg = morepucks::test::readFile(morepucks::test::dataPath("arena1280-8-parallax.json"));
  const auto pos = cfg.find("\"height_m\": 0.05");
  ASSERT_NE(pos, std::string::npos);
  cfg.replace(pos, 16, "\"height_m\": 0.0");
  morepucks::test::writeFile(dir.file("floor.json"), cfg);
  TrackVideoOptions o;
  o.video_path = morepucks::test::dataPath("arena1280-8-parallax.mp4");
  o.config_path = dir.file("floor.json");
  o.out_csv = dir.file("floor.csv");
  o.progress = false;
  trackVideo(o);
  const auto a = test::compare(test::readPoseCsv(morepucks::test::dataPath("arena1280-8-parallax.gt.csv")),
                               test::readPoseCsv(o.out_csv));
  // Errors beyond 2 cm count as false identities in compare(); either way the target is missed.
  EXPECT_TRUE(a.position_rmse_m > 0.003 || a.false_positives > 100) << a.position_rmse_m;
}

TEST(ReplayLightDrop, ColourDriftIsRaisedOncePerRobotAndDoesNotToggle) {
  // The light drops by 25 %: the adapted gains settle near 0.67, just at the default drift limit
  // (1/1.5). A robot's colour_drift may be raised, but not cleared and raised again every few frames.
  const std::string name = "arena640-12-lightdrop";
  cv::VideoCapture video(morepucks::test::dataPath(name + ".mp4"));
  ASSERT_TRUE(video.isOpened());
  Tracker tracker(loadVisionConfig(morepucks::test::dataPath(name + ".json")));
  std::map<int, int> raised, cleared;
  cv::Mat frame;
  for (int k = 0; video.read(frame); ++k) {
    for (const auto& e : tracker.process(frame, fromSeconds(k / 30.0)).events) {
      raised[e.robot.value] += e.kind == EventKind::colour_drift;
      cleared[e.robot.value] += e.kind == EventKind::colour_drift_cleared;
      EXPECT_NE(e.kind, EventKind::robot_lost) << e.message;
    }
  }
  int total = 0;
  for (const auto& [robot, n] : raised) {
    EXPECT_LE(n, 1) << "robot " << robot;
    EXPECT_EQ(cleared[robot], 0) << "robot " << robot << ": the light stays low";
    total += n;
  }
  EXPECT_GE(total, 1) << "a 25 % drop reaches the default limit for some robots";
}

}  // namespace
}  // namespace morepucks::vision
