// SPDX-License-Identifier: GPL-3.0-or-later
// Every way the link stops a robot, against the emulated GCtronic firmware on a pseudo-terminal:
// connect, timeout resync, stop() during a drain, stop() (Ctrl-C), the link's destructor (host
// exit) and a reconnect after the link died — each with the robot's parser left in every state
// a lost or stray byte can leave it in, on the e-puck 1 and on the e-puck 2. The wheels must be at 0
// afterwards.
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/robot_link.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using namespace std::chrono_literals;

using test::waitFor;

LinkConfig quickLink() {
  LinkConfig c;
  c.name = "stops";
  c.reply_timeout_ms = 1000;  // long enough that a loaded machine causes no spurious resync
  c.drain_ms = 30;
  c.backoff_initial_ms = 30;
  c.backoff_max_ms = 120;
  c.heartbeat_ms = 200;
  return c;
}

/// One emulated robot (declared first: it outlives the link, which stops it on destruction).
struct Rig {
  explicit Rig(ParserState initial = ParserState::idle, LinkConfig lc = quickLink(),
               FirmwareModel firmware = FirmwareModel::epuck1)
      : emu(config(initial, firmware)) {
    link = RobotLink::create(io, serialPortFactory(emu.devicePath()), std::move(lc));
  }
  static EmulatorConfig config(ParserState initial, FirmwareModel firmware = FirmwareModel::epuck1) {
    EmulatorConfig c;
    c.latency_ms = 1.0;
    c.initial_parser = initial;
    c.firmware = firmware;
    return c;
  }
  bool wheelsAt(int left, int right) const {
    const auto s = emu.status();
    return s.left_command == left && s.right_command == right;
  }
  /// Connects and drives the wheels at (300, -300) through the link.
  void connectAndDrive() {
    link->start();
    ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
    link->setSpeed(300, -300);
    ASSERT_TRUE(waitFor([&] { return wheelsAt(300, -300); }));
  }

  EmulatedEpuck emu;
  IoThread io;
  std::shared_ptr<RobotLink> link;
};

using StopsCase = std::tuple<ParserState, FirmwareModel>;
class LinkStops : public ::testing::TestWithParam<StopsCase> {
 protected:
  static ParserState state() { return std::get<0>(GetParam()); }
  static FirmwareModel firmware() { return std::get<1>(GetParam()); }
};

TEST_P(LinkStops, ConnectingStopsWheelsLeftTurningByAPreviousHost) {
  Rig rig(state(), quickLink(), firmware());
  rig.emu.driveAsPreviousHost(400, 400);  // whatever the previous host left running
  rig.link->start();
  ASSERT_TRUE(rig.link->waitFor(LinkState::ready, test::kDeadlineMs)) << rig.link->lastError();
  // The firmware runs commands in order: the stop ran before the V that made the link ready.
  EXPECT_TRUE(rig.wheelsAt(0, 0));
  EXPECT_GE(rig.link->stats().stops_sent, 1U);
}

TEST_P(LinkStops, ATimeoutResyncStopsTheWheels) {
  Rig rig(ParserState::idle, quickLink(), firmware());
  rig.connectAndDrive();
  const auto connects = rig.link->stats().connects;
  rig.emu.leaveParserIn(state());  // what the next request lands in
  rig.emu.loseReplies(1);          // and its reply is lost: the link times out
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().connects > connects; })) << rig.link->lastError();
  EXPECT_GE(rig.link->stats().timeouts + rig.link->stats().protocol_errors, 1U);
  EXPECT_TRUE(rig.wheelsAt(0, 0));
}

TEST_P(LinkStops, StopDuringTheDrainStopsTheWheels) {
  LinkConfig lc = quickLink();
  lc.drain_ms = 3000;  // the resync's drain lasts long enough to stop in it (connecting drains too)
  Rig rig(ParserState::idle, lc, firmware());
  rig.connectAndDrive();
  rig.emu.loseReplies(1);
  ASSERT_TRUE(rig.link->waitFor(LinkState::degraded, test::kDeadlineMs));
  ASSERT_TRUE(waitFor([&] { return rig.wheelsAt(0, 0); }));  // the resync's own stop
  rig.emu.driveAsPreviousHost(300, 300);                     // the wheels turn again during the drain ...
  rig.emu.leaveParserIn(state());                            // ... and the parser is anywhere
  ASSERT_EQ(rig.link->state(), LinkState::degraded);
  rig.link->stop(5000);
  EXPECT_EQ(rig.link->state(), LinkState::stopped);
  EXPECT_TRUE(waitFor([&] { return rig.wheelsAt(0, 0); }));
}

TEST_P(LinkStops, StopStopsTheWheels) {  // what Ctrl-C in `morepucks-cli link` and the runtime call
  Rig rig(ParserState::idle, quickLink(), firmware());
  rig.connectAndDrive();
  rig.emu.leaveParserIn(state());
  rig.link->stop(5000);
  EXPECT_EQ(rig.link->state(), LinkState::stopped);
  EXPECT_TRUE(waitFor([&] { return rig.wheelsAt(0, 0); }));
}

TEST_P(LinkStops, DestroyingTheLinkStopsTheWheels) {  // the host shutting down
  Rig rig(ParserState::idle, quickLink(), firmware());
  rig.connectAndDrive();
  rig.emu.leaveParserIn(state());
  rig.link.reset();
  EXPECT_TRUE(waitFor([&] { return rig.wheelsAt(0, 0); }));
}

TEST_P(LinkStops, AReconnectAfterTheLinkDiedStopsTheWheels) {
  LinkConfig lc = quickLink();
  lc.sync_attempts = 1;  // give up on a silent robot after one V
  Rig rig(ParserState::idle, lc, firmware());
  rig.connectAndDrive();
  rig.emu.setSilent(true);  // the radio is gone: nothing the link sends arrives
  ASSERT_TRUE(rig.link->waitFor(LinkState::disconnected, test::kDeadlineMs));
  // No watchdog in the firmware: the last speed holds while the link is down.
  EXPECT_TRUE(rig.wheelsAt(300, -300));
  const auto stops = rig.link->stats().stops_sent;
  rig.emu.leaveParserIn(state());
  rig.emu.setSilent(false);
  ASSERT_TRUE(rig.link->waitFor(LinkState::ready, test::kDeadlineMs)) << rig.link->lastError();
  EXPECT_TRUE(rig.wheelsAt(0, 0));
  EXPECT_GT(rig.link->stats().stops_sent, stops);
}

INSTANTIATE_TEST_SUITE_P(EveryParserState, LinkStops,
                         ::testing::Combine(::testing::Values(ParserState::idle, ParserState::after_cr,
                                                              ParserState::mid_line, ParserState::binary,
                                                              ParserState::binary_args),
                                            ::testing::Values(FirmwareModel::epuck1, FirmwareModel::epuck2)),
                         [](const ::testing::TestParamInfo<StopsCase>& p) {
                           return std::string(toString(std::get<0>(p.param))) + "_" +
                                  (std::get<1>(p.param) == FirmwareModel::epuck2 ? "epuck2" : "epuck1");
                         });

TEST(LinkStopsStats, AnUnchangedSpeedIsNotResentToTheRobot) {
  Rig rig;
  rig.connectAndDrive();
  const auto applied = rig.emu.status().speed_commands;
  const auto replies = rig.link->stats().replies;
  for (int i = 0; i < 200; ++i) rig.link->setSpeed(300, -300);
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().replies >= replies + 20; }));  // polls went by
  EXPECT_EQ(rig.emu.status().speed_commands, applied);
  rig.link->setSpeed(-100, 100);
  ASSERT_TRUE(waitFor([&] { return rig.wheelsAt(-100, 100); }));
  EXPECT_EQ(rig.emu.status().speed_commands, applied + 1);
}

TEST(LinkStopsStats, EveryStopRunsWhenManyRepliesAreLost) {
  // The report's case: a robot that follows the firmware's main loop and loses 15 % of its
  // replies. Every stop the link sends (each resync's, and stop()'s) must run on the robot.
  EmulatorConfig ec = Rig::config(ParserState::mid_line);
  ec.reply_loss_probability = 0.15;
  ec.seed = 7;
  EmulatedEpuck emu(ec);
  std::mutex m;
  int zeros_applied = 0;
  emu.onSpeedApplied([&](int left, int right, std::chrono::steady_clock::time_point) {
    std::lock_guard<std::mutex> lock(m);
    zeros_applied += left == 0 && right == 0 ? 1 : 0;
  });
  IoThread io;
  LinkConfig lc = quickLink();
  lc.reply_timeout_ms = 200;
  lc.reconnect = true;
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), lc);
  link->start();
  // The controller keeps commanding (300, -300); after each resync the link sends it again.
  ASSERT_TRUE(waitFor([&] {
    link->setSpeed(300, -300);
    return link->stats().stops_sent >= 5;
  }));
  link->stop(5000);
  const auto stops = link->stats().stops_sent;
  // A stop sent while the port was being closed may not have reached the robot yet. Each stop
  // applies 0/0 twice: its S and the binary 0/0 that E then echoes.
  EXPECT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(m);
    return static_cast<std::uint64_t>(zeros_applied) == 2 * stops;
  })) << zeros_applied
      << " zero speeds applied for " << stops << " stops";
  EXPECT_EQ(emu.status().left_command, 0);
}

}  // namespace
}  // namespace morepucks::comm
