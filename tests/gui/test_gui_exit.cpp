// SPDX-License-Identifier: GPL-3.0-or-later
// The GUI's ways out, from another process: the robots are emulated e-pucks in this test process
// (stock firmware: nothing but the host stops them), the `morepucks` executable drives them from a
// recorded video. SIGINT and SIGTERM must reach every robot as a stop before the GUI exits (130).
#include <signal.h>

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

bool driving(const comm::EmulatedEpuck& robot) {
  const auto s = robot.status();
  return s.left_command != 0 || s.right_command != 0;
}

TEST(GuiExit, SigintAndSigtermStopEveryRobotOfAnotherProcess) {
  // Offscreen; under ASan, full allocation stacks let the leak suppressions recognise Qt's plugin.
  ::setenv("QT_QPA_PLATFORM", "offscreen", 1);
  const char* asan = std::getenv("ASAN_OPTIONS");
  ::setenv("ASAN_OPTIONS", (std::string(asan == nullptr ? "" : asan) + ":fast_unwind_on_malloc=0").c_str(), 1);
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    test::TempDir dir;
    comm::EmulatorConfig c;
    c.latency_ms = 5;
    comm::EmulatedEpuck robot1(c);
    comm::EmulatedEpuck robot2(c);
    const std::string text = R"({"name": "two-robots", "source": {"type": "video", "path": ")" +
                             test::dataPath("arena640-8.mp4") + R"(", "pacing": "realtime"}, "vision": ")" +
                             test::dataPath("arena640-8.json") + R"(", "duration_s": 0, "robots": [
          {"id": 1, "port": ")" +
                             robot1.devicePath() +
                             R"(", "controller": {"name": "consensus_rendezvous"}},
          {"id": 2, "port": ")" +
                             robot2.devicePath() + R"(", "controller": {"name": "consensus_rendezvous"}}]})";
    test::writeFile(dir.file("two.json"), text);
    test::ChildProcess gui(
        {test::binaryPath("morepucks"), "--experiment", dir.file("two.json"), "--start", "--out", dir.file("run")});
    // Driving robots prove the experiment runs, so the handlers (installed before the window) are in place.
    ASSERT_TRUE(test::waitFor([&] { return driving(robot1) && driving(robot2); })) << gui.output();
    gui.signal(sig);
    const auto code = gui.wait();
    ASSERT_TRUE(code.has_value()) << "the GUI did not exit: " << gui.output();
    EXPECT_FALSE(gui.signaled()) << gui.output();
    EXPECT_EQ(*code, 130) << gui.output();
    EXPECT_TRUE(test::waitFor([&] { return !driving(robot1) && !driving(robot2); })) << "a robot drove on";
    EXPECT_NE(test::readFile(dir.file("run/events.csv")).find(",stopped,"), std::string::npos)
        << "the run ended as a stop, with its logs";
  }
}

}  // namespace
}  // namespace morepucks
