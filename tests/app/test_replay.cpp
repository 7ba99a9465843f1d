// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/app/recorder.hpp"
#include "morepucks/app/replay.hpp"
#include "morepucks/model/error.hpp"

#include "app_test_util.hpp"

namespace morepucks::app {
namespace {

std::vector<WorldSnapshot> wanderingSnapshots() {
  std::vector<WorldSnapshot> out;
  for (int k = 0; k < 90; ++k) {
    WorldSnapshot s;
    s.stamp = fromSeconds(0.0333333 * k + 1e-7 * (k % 7));  // awkward values on purpose
    s.sequence = static_cast<std::uint64_t>(k);
    for (int id = 1; id <= 4; ++id) {
      const double a = 0.01 * k + id;
      RobotObservation o{
          RobotId{id}, {1.0 + 0.3 * std::cos(a), 0.75 + 0.3 * std::sin(a), a}, {0.01 * id, -0.02, 0.1}, true, 0.0};
      if (id == 3 && k % 10 == 0) {
        o.visible = false;
        o.age_s = 0.0333;
      }
      s.robots.push_back(o);
    }
    out.push_back(std::move(s));
  }
  return out;
}

const char* kRobots = R"([
  {"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "consensus_rendezvous"}},
  {"id": 2, "initial_pose": [1.0, 1.0, 0], "controller": {"name": "consensus_formation"}},
  {"id": 3, "initial_pose": [1.5, 1.0, 0], "controller": {"name": "consensus_rendezvous"}},
  {"id": 4, "initial_pose": [1.5, 0.5, 0], "controller": {"name": "go_to_goal"}}])";

TEST(Replay, PosesRoundTripExactly) {
  morepucks::test::TempDir dir;
  const auto snaps = wanderingSnapshots();
  {
    Recorder rec(dir.path().string(), false);
    for (const auto& s : snaps) {
      rec.poses(s);
    }
  }
  const auto back = readPosesCsv(dir.file("poses.csv"));
  ASSERT_EQ(back.size(), snaps.size());
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    EXPECT_EQ(back[i].stamp, snaps[i].stamp);
    ASSERT_EQ(back[i].robots.size(), snaps[i].robots.size());
    for (std::size_t j = 0; j < snaps[i].robots.size(); ++j) {
      EXPECT_EQ(back[i].robots[j].pose, snaps[i].robots[j].pose);
      EXPECT_EQ(back[i].robots[j].visible, snaps[i].robots[j].visible);
      EXPECT_EQ(back[i].robots[j].velocity.vx_m_s, snaps[i].robots[j].velocity.vx_m_s);
    }
  }
}

TEST(Replay, ReproducesTheLiveControlLoopBitForBit) {
  morepucks::test::TempDir dir;
  const auto e = test::simExperiment(kRobots, R"("channel": {"sensing_range_m": 0.5, "loss_probability": 0.2})");
  const auto snaps = wanderingSnapshots();
  // "live": the loop fed directly, rows recorded as the runtime does
  {
    Recorder rec(dir.path().string(), false);
    ControlLoop live(e);
    for (const auto& s : snaps) {
      rec.poses(s);
      if (auto t = live.process(s, {})) {
        rec.commands(*t);
      }
    }
  }
  replay(e, readPosesCsv(dir.file("poses.csv")), dir.file("replay-a.csv"));
  replay(e, readPosesCsv(dir.file("poses.csv")), dir.file("replay-b.csv"));
  const std::string live = morepucks::test::readFile(dir.file("commands.csv"));
  EXPECT_GT(live.size(), 1000U);
  EXPECT_EQ(morepucks::test::readFile(dir.file("replay-a.csv")), live);
  EXPECT_EQ(morepucks::test::readFile(dir.file("replay-b.csv")), live);
}

TEST(Replay, BadPosesFilesAreNamedWithTheLine) {
  morepucks::test::TempDir dir;
  morepucks::test::writeFile(dir.file("a.csv"), "nope\n");
  MOREPUCKS_EXPECT_THROW_WITH(readPosesCsv(dir.file("a.csv")), ConfigError, "line 1: expected the header");
  morepucks::test::writeFile(
      dir.file("b.csv"),
      std::string(kPosesHeader) + "\n0,0.1,1,abc,0,0,0,0,0,1,0,camera,\n1,0.2,1,0,0,0,0,0,0,1,0,camera,\n");
  MOREPUCKS_EXPECT_THROW_WITH(readPosesCsv(dir.file("b.csv")), ConfigError,
                              "line 2: column x_m: \"abc\" is not a number");
  // A run killed mid-write may leave an unfinished last line (no newline): it is ignored, even when
  // the cut falls inside its last field and the column count looks right.
  morepucks::test::writeFile(dir.file("c.csv"),
                             std::string(kPosesHeader) + "\n0,0.1,1,0.5,0.5,0,0,0,0,1,0,camera,\n1,0.2,1,0.");
  EXPECT_EQ(readPosesCsv(dir.file("c.csv")).size(), 1U);
  morepucks::test::writeFile(
      dir.file("d.csv"),
      std::string(kPosesHeader) + "\n0,0.1,1,0.5,0.5,0,0,0,0,1,0,camera,\n1,0.2,1,0.5,0.5,0,0,0,0,1,0.0,camera");
  EXPECT_EQ(readPosesCsv(dir.file("d.csv")).size(), 1U);
  // A short line that is terminated is an error, not a cut.
  morepucks::test::writeFile(dir.file("e.csv"),
                             std::string(kPosesHeader) + "\n0,0.1,1,0.5\n1,0.2,1,0.5,0.5,0,0,0,0,1,0\n");
  MOREPUCKS_EXPECT_THROW_WITH(readPosesCsv(dir.file("e.csv")), ConfigError, "line 2: expected 13 columns, got 4");
  EXPECT_THROW(readPosesCsv(dir.file("missing.csv")), IoError);
}

}  // namespace
}  // namespace morepucks::app
