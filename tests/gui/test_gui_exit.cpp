// SPDX-License-Identifier: GPL-3.0-or-later
// The GUI's ways out, from another process: the robots are emulated e-pucks in this test process
// (stock firmware: nothing but the host stops them), the `morepucks` executable drives them from a
// recorded video. SIGINT and SIGTERM must reach every robot as a stop before the GUI exits (130);
// after SIGKILL the guardian process stops them.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

bool driving(const comm::EmulatedEpuck& robot) {
  const auto s = robot.status();
  return s.left_command != 0 || s.right_command != 0;
}

/// The two-robot experiment on the recorded video, its robots on `a` and `b`.
std::string twoRobots(const std::string& a, const std::string& b) {
  return R"({"name": "two-robots", "source": {"type": "video", "path": ")" + test::dataPath("arena640-8.mp4") +
         R"(", "pacing": "realtime"}, "vision": ")" + test::dataPath("arena640-8.json") +
         R"(", "duration_s": 0, "robots": [
          {"id": 1, "port": ")" +
         a + R"(", "controller": {"name": "consensus_rendezvous"}},
          {"id": 2, "port": ")" +
         b + R"(", "controller": {"name": "consensus_rendezvous"}}]})";
}

void offscreen() {
  // Offscreen; under ASan, full allocation stacks let the leak suppressions recognise Qt's plugin.
  ::setenv("QT_QPA_PLATFORM", "offscreen", 1);
  const char* asan = std::getenv("ASAN_OPTIONS");
  ::setenv("ASAN_OPTIONS", (std::string(asan == nullptr ? "" : asan) + ":fast_unwind_on_malloc=0").c_str(), 1);
}

/// Two emulated robots in this process, and the GUI driving them from the recorded video.
struct TwoRobotGui {
  TwoRobotGui() : robot1(config()), robot2(config()) {
    offscreen();
    test::writeFile(dir.file("two.json"), twoRobots(robot1.devicePath(), robot2.devicePath()));
    gui = std::make_unique<test::ChildProcess>(std::vector<std::string>{
        test::binaryPath("morepucks"), "--experiment", dir.file("two.json"), "--start", "--out", dir.file("run")});
  }
  static comm::EmulatorConfig config() {
    comm::EmulatorConfig c;
    c.latency_ms = 5;
    return c;
  }
  bool anyDriving() const { return driving(robot1) || driving(robot2); }
  bool bothDriving() const { return driving(robot1) && driving(robot2); }

  test::TempDir dir;
  comm::EmulatedEpuck robot1;
  comm::EmulatedEpuck robot2;
  std::unique_ptr<test::ChildProcess> gui;
};

TEST(GuiExit, SigintAndSigtermStopEveryRobotOfAnotherProcess) {
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    TwoRobotGui run;
    // Driving robots prove the experiment runs, so the handlers (installed before the window) are in place.
    ASSERT_TRUE(test::waitFor([&] { return run.bothDriving(); })) << run.gui->output();
    run.gui->signal(sig);
    const auto code = run.gui->wait();
    ASSERT_TRUE(code.has_value()) << "the GUI did not exit: " << run.gui->output();
    EXPECT_FALSE(run.gui->signaled()) << run.gui->output();
    EXPECT_EQ(*code, 130) << run.gui->output();
    EXPECT_TRUE(test::waitFor([&] { return !run.anyDriving(); })) << "a robot drove on";
    EXPECT_NE(test::readFile(run.dir.file("run/events.csv")).find(",stopped,"), std::string::npos)
        << "the run ended as a stop, with its logs";
  }
}

TEST(GuiExit, AfterSigkillTheGuardianStopsEveryRobot) {
  // No handler runs on SIGKILL: only the guardian process the GUI started can stop the robots.
  TwoRobotGui run;
  ASSERT_TRUE(test::waitFor([&] { return run.bothDriving(); })) << run.gui->output();
  const auto killed = std::chrono::steady_clock::now();
  run.gui->signal(SIGKILL);
  ASSERT_TRUE(run.gui->wait().has_value());
  ASSERT_TRUE(test::waitFor([&] { return !run.anyDriving(); })) << "a robot drove on";
  std::printf("guardian: both robots at zero within %.1f ms of SIGKILL of the GUI (upper bound: polled)\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - killed).count());
}

}  // namespace
}  // namespace morepucks
