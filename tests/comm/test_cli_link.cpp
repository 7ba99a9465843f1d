// SPDX-License-Identifier: GPL-3.0-or-later
// `morepucks-cli link` and `morepucks-cli emulate` end to end, on real pseudo-terminals.
#include <pty.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <optional>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using namespace std::chrono_literals;
using test::binaryPath;
using test::runCommand;

std::string cli() {
  return binaryPath("morepucks-cli");
}

TEST(CliLink, ChecksARobotAndSpinsItsWheels) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  const auto r = runCommand(cli() + " link --port " + emu.devicePath() + " --speed 200 -200 --seconds 0.5 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("firmware:  Version 1.2.2 August 2008 GCtronic"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("proximity: 30 12 6 3 3 6 12 30"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("steps:     left"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("battery:   raw 3650 (87%)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wheels:    stopped"), std::string::npos) << r.output;
  // Stopped at the end (the stop crosses the emulated latency after the CLI wrote it).
  EXPECT_TRUE(test::waitFor([&] { return emu.status().left_command == 0; }));
  const auto s = emu.status();
  EXPECT_EQ(s.right_command, 0);
  // It spun, left forwards and right backwards at the same rate: how far depends on how long the
  // command was applied (the machine's load), not on the test.
  EXPECT_GT(s.left_steps, 0);
  EXPECT_LT(s.right_steps, 0);
  EXPECT_NEAR(s.left_steps, -s.right_steps, 2);
}

TEST(CliLink, MissingPortFailsFast) {
  // "Fast": the port is checked before any link is made, so there is no connection attempt (and
  // no retry) to wait for. The deadline of the helper only catches a hang.
  test::ChildProcess child({cli(), "link", "--port", "/dev/nonexistent-epuck"});
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << "hung: " << child.output();
  EXPECT_NE(*code, 0);
  EXPECT_NE(child.output().find("serial port /dev/nonexistent-epuck does not exist"), std::string::npos)
      << child.output();
  EXPECT_EQ(child.output().find("did not connect"), std::string::npos) << child.output();
}

TEST(CliLink, SilentRobotFailsWithinAFewSeconds) {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);  // nobody ever answers
  // The CLI bounds the connection itself (its budget is a few reply timeouts); the test's deadline
  // only catches a CLI that would wait forever.
  test::ChildProcess child({cli(), "link", "--port", name});
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << "the CLI did not give up on a silent robot: " << child.output();
  EXPECT_NE(*code, 0);
  EXPECT_NE(child.output().find("did not connect: no reply to the version command"), std::string::npos)
      << child.output();
  ::close(master);
  ::close(slave);
}

TEST(CliLink, LinkDyingMidRunIsReported) {
  EmulatorConfig c;
  c.latency_ms = 5;
  auto emu = std::make_unique<EmulatedEpuck>(c);
  // A 600 s run: the CLI must end because the link died, long before the run would have ended.
  test::ChildProcess child({cli(), "link", "--port", emu->devicePath(), "--speed", "300", "300", "--seconds", "600"});
  // Wait until the wheels turn, then switch the robot off.
  ASSERT_TRUE(test::waitFor([&] { return emu->status().left_command == 300; })) << child.output();
  emu->kill();
  const auto code = child.wait(std::chrono::seconds(120));
  ASSERT_TRUE(code.has_value()) << "still running 120 s after the robot died: " << child.output();
  // The robot is off: its stop cannot be confirmed either, which the exit code says first.
  EXPECT_EQ(*code, 4) << child.output();
  EXPECT_NE(child.output().find("died mid-run"), std::string::npos) << child.output();
  EXPECT_NE(child.output().find("did not confirm its stop"), std::string::npos) << child.output();
}

TEST(CliLink, SigtermStopsTheWheels) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  test::ChildProcess child({cli(), "link", "--port", emu.devicePath(), "--speed", "400", "400", "--seconds", "600"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_command == 400; })) << child.output();
  child.signal(SIGTERM);
  const auto code = child.wait(std::chrono::seconds(120));
  ASSERT_TRUE(code.has_value()) << "SIGTERM did not end the run: " << child.output();
  EXPECT_EQ(*code, 130) << child.output();
  EXPECT_TRUE(test::waitFor([&] { return emu.status().left_command == 0; }));
  EXPECT_EQ(emu.status().right_command, 0);
}

TEST(CliLink, SigintStopsTheWheels) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  test::ChildProcess child({cli(), "link", "--port", emu.devicePath(), "--speed", "400", "400", "--seconds", "600"});
  // The CLI prints "spinning:" after installing its SIGINT handler; the emulator's counters show
  // the wheels really turned.
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_steps > 100; })) << child.output();
  child.signal(SIGINT);
  const auto code = child.wait(std::chrono::seconds(120));
  ASSERT_TRUE(code.has_value()) << "SIGINT did not end the run: " << child.output();
  EXPECT_EQ(*code, 130) << child.output();
  EXPECT_NE(child.output().find("interrupted; stopped (confirmed at t = "), std::string::npos) << child.output();
  EXPECT_TRUE(test::waitFor([&] { return emu.status().left_command == 0; }));
  EXPECT_EQ(emu.status().right_command, 0);
}

TEST(CliLink, AKilledHostStopsARobotWithTheMotorWatchdog) {
  // The host process dies outright (SIGKILL: no handler, no stop sent); the robot (extended
  // firmware, in this process) stops its own wheels once no command has arrived for the watchdog
  // timeout the link negotiated. While the host lives, its keep-alive holds the watchdog off.
  // The guardian process would stop it first: this test is of the robot's own watchdog.
  EmulatorConfig c;
  c.latency_ms = 5;
  c.streaming_extension = true;
  EmulatedEpuck emu(c);
  test::ChildProcess child({"/usr/bin/env", "MOREPUCKS_NO_GUARDIAN=1", cli(), "link", "--port", emu.devicePath(),
                            "--speed", "400", "400", "--seconds", "600"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  EXPECT_NE(child.output().find("watchdog:  the robot stops its wheels after 600 ms without a command"),
            std::string::npos)
      << child.output();
  // Over four watchdog timeouts of driving (1000 steps at 400 steps/s), never stopped by it.
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_steps > 1000; })) << child.output();
  EXPECT_EQ(emu.status().watchdog_ms, 600);
  EXPECT_EQ(emu.status().watchdog_stops, 0U) << "the live host's keep-alive failed";
  EXPECT_EQ(emu.status().left_command, 400);
  child.signal(SIGKILL);
  ASSERT_TRUE(child.wait().has_value());
  EXPECT_TRUE(test::waitFor([&] { return emu.status().left_command == 0; })) << "the robot drove on";
  const auto s = emu.status();
  EXPECT_EQ(s.right_command, 0);
  EXPECT_EQ(s.watchdog_stops, 1U);
}

TEST(CliLink, WithoutTheGuardianAKilledHostLeavesAStockFirmwareRobotDriving) {
  // What stock firmware (no watchdog) does when the guardian is refused: the robot keeps its last
  // speed. The next test is the same with the guardian.
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  test::ChildProcess child({"/usr/bin/env", "MOREPUCKS_NO_GUARDIAN=1", cli(), "link", "--port", emu.devicePath(),
                            "--speed", "400", "400", "--seconds", "600"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  EXPECT_NE(child.output().find("watchdog:  none (stock firmware)"), std::string::npos) << child.output();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_steps > 100; })) << child.output();
  child.signal(SIGKILL);
  ASSERT_TRUE(child.wait().has_value());
  ASSERT_TRUE(test::waitFor([&] { return !emu.status().connected; }));
  // Well past any watchdog time (1.5 s of driving after the hang-up), still driving.
  const int after_kill = emu.status().left_steps;
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_steps > after_kill + 600; }));
  EXPECT_EQ(emu.status().left_command, 400);
  EXPECT_EQ(emu.status().watchdog_stops, 0U);
}

TEST(CliLink, TheGuardianStopsAStockFirmwareRobotWhenTheHostIsKilled) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  std::mutex m;
  std::optional<std::chrono::steady_clock::time_point> stopped_at;
  emu.onSpeedApplied([&](int left, int right, std::chrono::steady_clock::time_point t) {
    std::lock_guard<std::mutex> lock(m);
    if (left == 0 && right == 0 && !stopped_at) stopped_at = t;
    if (left != 0 || right != 0) stopped_at.reset();
  });
  test::ChildProcess child({cli(), "link", "--port", emu.devicePath(), "--speed", "400", "400", "--seconds", "600"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_steps > 100; })) << child.output();
  ASSERT_EQ(emu.status().left_command, 400);
  const auto killed = std::chrono::steady_clock::now();
  child.signal(SIGKILL);
  ASSERT_TRUE(child.wait().has_value());
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_command == 0 && emu.status().right_command == 0; }))
      << "the robot drove on after its host was killed";
  std::lock_guard<std::mutex> lock(m);
  ASSERT_TRUE(stopped_at.has_value());
  // How soon (docs/benchmarks.md, goal 200 ms): printed for the record, not asserted (a loaded
  // machine may be slower; that the wheels stop at all is the behaviour).
  std::printf("guardian: wheels at zero %.1f ms after SIGKILL of link\n",
              std::chrono::duration<double, std::milli>(*stopped_at - killed).count());
}

TEST(CliLink, ConnectingThroughABlackoutStopsARobotLeftDriving) {
  // The report's run: a robot left at 300/300, the radio out for 0.6 s while `link --speed 0 0`
  // connects. The robot must stop once the radio is back, and the CLI say so only then.
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  emu.remoteControl(300, 300);
  emu.blackout(0.6);
  test::ChildProcess child({cli(), "link", "--port", emu.devicePath(), "--speed", "0", "0", "--seconds", "2"});
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << child.output();
  EXPECT_EQ(*code, 0) << child.output();
  EXPECT_NE(child.output().find("wheels:    stopped (confirmed at t = "), std::string::npos) << child.output();
  EXPECT_EQ(emu.status().left_command, 0);
  EXPECT_EQ(emu.status().right_command, 0);
  // It did not drive on at full speed through the run (973 steps in the report).
  EXPECT_LT(std::abs(emu.status().left_steps), 400) << child.output();
}

TEST(CliLink, AStopTheRadioNeverCarriesExitsFourAndTheGuardianStopsTheRobotLater) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  test::ChildProcess child(
      {cli(), "link", "--port", emu.devicePath(), "--speed", "300", "300", "--seconds", "3", "--timeout-ms", "200"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_command == 300; })) << child.output();
  emu.blackout(20.0);  // out for the end of the run and the whole stop budget (about 3 + 2 + 2 s)
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << child.output();
  EXPECT_EQ(*code, 4) << child.output();
  // The last speed the robot confirmed: 300 300, or still the connection's 0 0 if no poll was
  // answered between the speed command and the blackout. Never "stopped".
  EXPECT_NE(child.output().find("wheels:    stop NOT confirmed: last confirmed speed "), std::string::npos)
      << child.output();
  EXPECT_EQ(child.output().find("wheels:    stopped"), std::string::npos) << child.output();
  EXPECT_EQ(emu.status().left_command, 300) << "the report is true: the robot is still driving";
  // The CLI has exited; its guardian repeats the stop until the robot confirms it.
  ASSERT_TRUE(emu.inBlackout()) << "the blackout must outlast the CLI for this test";
  ASSERT_TRUE(test::waitFor([&] { return !emu.inBlackout(); }));
  const auto back = std::chrono::steady_clock::now();
  ASSERT_TRUE(test::waitFor([&] { return emu.status().left_command == 0 && emu.status().right_command == 0; }))
      << "nobody stopped the robot when the radio came back: " << emu.status().bytes_in << " bytes in, "
      << emu.status().blackout_bytes_lost << " lost, parser " << toString(emu.status().parser) << ", connected "
      << emu.status().connected << ", pending " << emu.status().rx_pending;
  std::printf("guardian: wheels at zero %.1f ms after the radio returned (the CLI had exited with 4)\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - back).count());
}

TEST(CliEmulate, AnEpuck2IsCheckedByLink) {
  test::TempDir dir;
  test::ChildProcess emu({cli(), "emulate", "--robots", "1", "--variant", "epuck2", "--latency-ms", "5", "--link-dir",
                          dir.path().string()});
  ASSERT_TRUE(emu.waitForOutput("serving 1 emulated")) << emu.output();
  EXPECT_NE(emu.output().find("e-puck 2"), std::string::npos) << emu.output();
  const auto r = runCommand(cli() + " link --port " + dir.file("epuck0") + " --speed 500 -500 --seconds 0.5 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("firmware:  Version 2.0 January 2018 GCtronic (e-puck2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("battery:   raw 3441 (100%)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wheels:    stopped (confirmed at t = "), std::string::npos) << r.output;
  emu.signal(SIGINT);
  const auto code = emu.wait();
  ASSERT_TRUE(code.has_value()) << emu.output();
  EXPECT_EQ(*code, 0) << emu.output();
}

TEST(CliEmulate, PrintsDevicesAndStopsOnSigint) {
  test::ChildProcess child({cli(), "emulate", "--robots", "3", "--latency-ms", "30"});
  // "serving" is printed (and flushed) after the SIGINT handler was installed.
  ASSERT_TRUE(child.waitForOutput("serving 3 emulated")) << child.output();
  child.signal(SIGINT);
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << "SIGINT did not stop the emulator: " << child.output();
  EXPECT_EQ(*code, 0) << child.output();
  const std::string out = child.output();
  EXPECT_NE(out.find("robot 0: /dev/pts/"), std::string::npos) << out;
  EXPECT_NE(out.find("robot 2: /dev/pts/"), std::string::npos) << out;
  EXPECT_NE(out.find("robot 2: 0 commands"), std::string::npos) << "the statistics printed on the way out: " << out;
}

TEST(CliEmulate, RejectsBadArguments) {
  const auto r = runCommand(binaryPath("morepucks-cli") + " emulate --robots 0 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--robots must be between 1 and 64"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace morepucks::comm
