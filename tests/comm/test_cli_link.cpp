// SPDX-License-Identifier: GPL-3.0-or-later
// `morepucks-cli link` and `morepucks-cli emulate` end to end, on real pseudo-terminals.
#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <future>
#include <thread>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using namespace std::chrono_literals;
using test::binaryPath;
using test::runCommand;

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(CliLink, ChecksARobotAndSpinsItsWheels) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  const auto r = runCommand(binaryPath("morepucks-cli") + " link --port " + emu.devicePath() +
                            " --speed 200 -200 --seconds 0.5 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("firmware:  Version 1.2.2 August 2008 GCtronic"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("proximity: 30 12 6 3 3 6 12 30"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("steps:     left"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("battery:   raw 3650 (87%)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wheels:    stopped"), std::string::npos) << r.output;
  std::this_thread::sleep_for(50ms);
  const auto s = emu.status();
  EXPECT_EQ(s.left_command, 0);  // stopped at the end
  EXPECT_GT(s.left_steps, 60);   // ~0.5 s at 200 steps/s
  EXPECT_LT(s.right_steps, -60);
}

TEST(CliLink, MissingPortFailsFast) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = runCommand(binaryPath("morepucks-cli") + " link --port /dev/nonexistent-epuck 2>&1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("serial port /dev/nonexistent-epuck does not exist"), std::string::npos) << r.output;
  EXPECT_LT(secondsSince(t0), 3.0);
}

TEST(CliLink, SilentRobotFailsWithinAFewSeconds) {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);  // nobody ever answers
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = runCommand(binaryPath("morepucks-cli") + " link --port " + name + " 2>&1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("did not connect: no reply to the version command"), std::string::npos) << r.output;
  EXPECT_LT(secondsSince(t0), 5.0);
  ::close(master);
  ::close(slave);
}

TEST(CliLink, LinkDyingMidRunIsReported) {
  EmulatorConfig c;
  c.latency_ms = 5;
  auto emu = std::make_unique<EmulatedEpuck>(c);
  const std::string dev = emu->devicePath();
  const auto t0 = std::chrono::steady_clock::now();
  auto fut = std::async(std::launch::async, [&] {
    return runCommand(binaryPath("morepucks-cli") + " link --port " + dev + " --speed 300 300 --seconds 10 2>&1");
  });
  // Wait until the wheels turn, then switch the robot off.
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (emu->status().left_command != 300 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ(emu->status().left_command, 300);
  emu->kill();
  const auto r = fut.get();
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("died mid-run"), std::string::npos) << r.output;
  EXPECT_LT(secondsSince(t0), 8.0);  // well before the 10 s run would have ended
}

TEST(CliLink, SigintStopsTheWheels) {
  EmulatorConfig c;
  c.latency_ms = 5;
  EmulatedEpuck emu(c);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = runCommand("timeout --preserve-status -s INT 1.5 " + binaryPath("morepucks-cli") + " link --port " +
                            emu.devicePath() + " --speed 400 400 --seconds 20 2>&1");
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("interrupted; wheels stopped"), std::string::npos) << r.output;
  EXPECT_LT(secondsSince(t0), 5.0);
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(emu.status().left_command, 0);
  EXPECT_GT(emu.status().left_steps, 100);  // it did spin before the interrupt
}

TEST(CliEmulate, PrintsDevicesAndStopsOnSigint) {
  const auto r = runCommand("timeout --preserve-status -s INT 1 " + binaryPath("morepucks-cli") +
                            " emulate --robots 3 --latency-ms 30 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("robot 0: /dev/pts/"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("robot 2: /dev/pts/"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("serving 3 emulated"), std::string::npos) << r.output;
}

TEST(CliEmulate, RejectsBadArguments) {
  const auto r = runCommand(binaryPath("morepucks-cli") + " emulate --robots 0 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--robots must be between 1 and 64"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace morepucks::comm
