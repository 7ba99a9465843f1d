// SPDX-License-Identifier: GPL-3.0-or-later
// `morepucks-cli track` end to end, including the bad inputs of issue 3.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "morepucks/vision/calibration.hpp"
#include "morepucks/vision/mock_camera.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

namespace mt = morepucks::test;
namespace fs = std::filesystem;

std::string cli() {
  return mt::binaryPath("morepucks-cli");
}

std::string track(const std::string& video, const std::string& config, const std::string& out,
                  const std::string& extra = "") {
  return cli() + " track --no-progress --video '" + video + "' --config '" + config + "' --out '" + out + "' " + extra;
}

int countLines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n' ? 1 : 0;
  return n;
}

/// Writes a short MJPEG AVI rendered by the mock camera; returns false if this OpenCV cannot write.
bool writeMockVideo(const std::string& path, int frames) {
  const auto cfg = test::makeConfig(640, 480, 2);
  const MockCamera cam(cfg);
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, cv::Size(640, 480));
  if (!w.isOpened()) return false;
  for (int k = 0; k < frames; ++k) {
    w.write(cam.render({{RobotId{1}, {0.5 + 0.003 * k, 0.5, 0.1 * k}}, {RobotId{2}, {1.4, 1.0, -0.02 * k}}}));
  }
  return true;
}

TEST(TrackCli, WritesOneRowPerFrameAndRobotAndStats) {
  mt::TempDir dir;
  const auto r =
      mt::runCommand(track(mt::dataPath("arena640-8.mp4"), mt::dataPath("arena640-8.json"), dir.file("p.csv"),
                           "--stats '" + dir.file("s.json") + "' --truth '" + mt::dataPath("arena640-8.gt.csv") + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = mt::readFile(dir.file("p.csv"));
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "frame,t,robot,x_m,y_m,theta_rad,visible");
  EXPECT_EQ(countLines(csv), 1 + 300 * 8);
  EXPECT_FALSE(fs::exists(dir.file("p.csv.partial")));
  const auto stats = nlohmann::json::parse(mt::readFile(dir.file("s.json")));
  EXPECT_EQ(stats.at("frames").get<int>(), 300);
  EXPECT_GT(stats.at("processing_ms_mean").get<double>(), 0.0);
  EXPECT_GE(stats.at("processing_ms_p99").get<double>(), stats.at("processing_ms_mean").get<double>() * 0.5);
  EXPECT_EQ(stats.at("dropped_frames").get<int>(), 0);
  // --truth: the accuracy against the ground truth, as the independent comparison of the tests finds it.
  const auto& acc = stats.at("accuracy");
  const auto oracle =
      test::compare(test::readPoseCsv(mt::dataPath("arena640-8.gt.csv")), test::readPoseCsv(dir.file("p.csv")));
  EXPECT_EQ(acc.at("detected").get<long>(), oracle.detected);
  EXPECT_EQ(acc.at("truth_visible").get<long>(), oracle.visible);
  EXPECT_EQ(acc.at("false_positives").get<long>(), oracle.false_positives);
  EXPECT_NEAR(acc.at("position_rmse_mm").get<double>(), 1000.0 * oracle.position_rmse_m, 1e-6);
  EXPECT_NEAR(acc.at("heading_rmse_deg").get<double>(), oracle.heading_rmse_rad * 180.0 / M_PI, 1e-6);
  EXPECT_LE(acc.at("heading_p95_deg").get<double>(), acc.at("heading_max_deg").get<double>());
  EXPECT_EQ(acc.at("per_robot").size(), 8u);
  EXPECT_NE(r.output.find("vs truth:"), std::string::npos) << r.output;
  // A second run refuses to replace the outputs without --force.
  const auto again =
      mt::runCommand(track(mt::dataPath("arena640-8.mp4"), mt::dataPath("arena640-8.json"), dir.file("p.csv")));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
}

TEST(TrackCli, NotVisibleRowsHaveEmptyPoses) {
  mt::TempDir dir;
  const std::string video = dir.file("mock.avi");
  if (!writeMockVideo(video, 10)) GTEST_SKIP() << "OpenCV cannot write MJPEG AVI here";
  // Config with a third robot that never appears.
  mt::writeFile(dir.file("cfg.json"), test::makeConfigJson(640, 480, 3));
  const auto r = mt::runCommand(track(video, dir.file("cfg.json"), dir.file("p.csv")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = test::readPoseCsv(dir.file("p.csv"));
  ASSERT_EQ(rows.size(), 30u);
  for (long f = 0; f < 10; ++f) {
    EXPECT_TRUE(rows.at({f, 1}).visible);
    EXPECT_TRUE(rows.at({f, 2}).visible);
    EXPECT_FALSE(rows.at({f, 3}).visible);
  }
  EXPECT_NE(mt::readFile(dir.file("p.csv")).find("\n0,0.000000,3,,,,0\n"), std::string::npos);
}

struct BadCase {
  const char* label;
  std::string video, config, expect;
};

void expectCleanFailure(const BadCase& c) {
  mt::TempDir dir;
  const std::string out = dir.file("out.csv");
  const auto r = mt::runCommand(track(c.video, c.config, out, "--stats '" + dir.file("s.json") + "'"));
  EXPECT_NE(r.exit_code, 0) << c.label << ": " << r.output;
  EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.label << ": " << r.output;
  EXPECT_LE(countLines(r.output), 2) << c.label << ": one clear error line expected, got\n" << r.output;
  EXPECT_FALSE(fs::exists(out)) << c.label << ": no output may look complete";
  EXPECT_FALSE(fs::exists(out + ".partial")) << c.label;
  EXPECT_FALSE(fs::exists(dir.file("s.json"))) << c.label;
}

TEST(TrackCli, BadInputsFailCleanly) {
  mt::TempDir dir;
  const std::string cfg640 = mt::dataPath("arena640-8.json");
  const std::string video640 = mt::dataPath("arena640-8.mp4");
  // Corrupt: random bytes with a video name.
  mt::writeFile(dir.file("corrupt.mp4"), std::string(50000, '\x5a'));
  // Truncated: the first half of a real file (its index is at the end, so it cannot be opened).
  {
    const std::string bytes = mt::readFile(video640);
    mt::writeFile(dir.file("truncated.mp4"), bytes.substr(0, bytes.size() / 2));
  }
  // Config errors.
  std::string empty_robots = test::makeConfigJson(640, 480, 1);
  empty_robots = empty_robots.substr(0, empty_robots.find("\"robots\": [")) + "\"robots\": []}";
  mt::writeFile(dir.file("empty.json"), empty_robots);
  mt::writeFile(dir.file("malformed.json"), "{\"arena\": [");
  std::string unknown = test::makeConfigJson(640, 480, 2);
  unknown.replace(unknown.find("\"fps\": 30"), 9, "\"fps\": 30, \"zoom\": 2");
  mt::writeFile(dir.file("unknown.json"), unknown);

  const std::vector<BadCase> cases = {
      {"missing video", dir.file("nope.mp4"), cfg640, "does not exist"},
      {"corrupt video", dir.file("corrupt.mp4"), cfg640, "cannot decode"},
      {"truncated video", dir.file("truncated.mp4"), cfg640, "truncated.mp4"},
      {"size mismatch", mt::dataPath("arena1280-8-parallax.mp4"), cfg640,
       "640x480 px frames but the video delivers 1280x960"},
      {"empty robot list", video640, dir.file("empty.json"), "robot list is empty"},
      {"malformed config", video640, dir.file("malformed.json"), "malformed.json"},
      {"unknown field", video640, dir.file("unknown.json"), "/camera/zoom"},
      {"missing config", video640, dir.file("none.json"), "none.json"},
  };
  for (const auto& c : cases) expectCleanFailure(c);
}

TEST(TrackCli, VideoEndingBeforeItsAnnouncedLengthIsAnError) {
  mt::TempDir dir;
  const std::string video = dir.file("mock.avi");
  if (!writeMockVideo(video, 60)) GTEST_SKIP() << "OpenCV cannot write MJPEG AVI here";
  // Cut the file in the middle of the frame data: the AVI header still announces 60 frames.
  const std::string bytes = mt::readFile(video);
  mt::writeFile(dir.file("cut.avi"), bytes.substr(0, bytes.size() / 2));
  mt::writeFile(dir.file("cfg.json"), test::makeConfigJson(640, 480, 2));
  const std::string out = dir.file("out.csv");
  const auto r = mt::runCommand(track(dir.file("cut.avi"), dir.file("cfg.json"), out));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("is truncated: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" of 60 frames could be decoded"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
}

TEST(TrackCli, MissingArgumentsAreUsageErrors) {
  const auto r = mt::runCommand(cli() + " track --video x.mp4");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--config"), std::string::npos) << r.output;
}

TEST(CalibrateCli, SamplesAColourAndWarnsAboutConfusableOnes) {
  // Robot 4 (yellow) of arena640-8 is at (1.3075, 0.5664) m, heading -0.185 rad in frame 0 (ground
  // truth); sample the marker colour 22 mm behind the barycentre, beyond the triangle's base.
  const auto cfg = loadVisionConfig(mt::dataPath("arena640-8.json"));
  const Calibration cal(cfg);
  const double th = -0.1848;
  const Vec2 px = cal.toImage({1.3075 - 0.022 * std::cos(th), 0.5664 - 0.022 * std::sin(th)}, 0.0);
  const auto r = mt::runCommand(cli() + " calibrate --video '" + mt::dataPath("arena640-8.mp4") + "' --frame 0 --at " +
                                std::to_string(px.x) + "," + std::to_string(px.y) + " --radius 1.5 --config '" +
                                mt::dataPath("arena640-8.json") + "' --id 7");
  const auto brace = r.output.find('{');
  ASSERT_NE(brace, std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(brace, r.output.find('\n', brace) - brace));
  EXPECT_GT(j.at("mean")[0].get<double>(), 180.0);  // yellow: strong R and G, weak B
  EXPECT_GT(j.at("mean")[1].get<double>(), 160.0);
  EXPECT_LT(j.at("mean")[2].get<double>(), 90.0);
  // Given to robot 7 (orange), the yellow sample makes the two robots the same colour.
  EXPECT_EQ(r.exit_code, 1) << "robot 7 now has robot 4's colour (bad input): " << r.output;
  EXPECT_NE(r.output.find("warning: robots 4 (epuck-yellow) and 7 (epuck-orange) can be confused"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("resample"), std::string::npos) << r.output;
  // As configured, the palette is told apart (the tracker finds 99.9 % of this video's robot-frames).
  const auto as_is = mt::runCommand(cli() + " calibrate --config '" + mt::dataPath("arena640-8.json") + "'");
  EXPECT_EQ(as_is.exit_code, 0) << as_is.output;

  const auto ok = mt::runCommand(cli() + " calibrate --config '" + mt::dataPath("arena1280-8-occlusion.json") + "'");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("8 colours are distinguishable"), std::string::npos) << ok.output;
  const auto bad = mt::runCommand(cli() + " calibrate --at 10,10");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
}

}  // namespace
}  // namespace morepucks::vision
