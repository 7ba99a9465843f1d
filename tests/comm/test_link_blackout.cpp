// SPDX-License-Identifier: GPL-3.0-or-later
// Confirmed stops on a radio that goes dark (every byte lost both ways for a while), against the
// emulated stock firmware: during the connection with the robot left driving, at the end of a run,
// and while the safety gate holds a robot at zero. In each the wheels are at zero soon after the
// radio returns, and the link never reports a stop the robot did not confirm.
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/robot_link.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using test::waitFor;

/// The CLI's link settings (drain 200 ms, reply timeout 500 ms, no reconnect).
LinkConfig cliLink() {
  LinkConfig c;
  c.name = "blackout";
  c.reply_timeout_ms = 500;
  c.drain_ms = 200;
  c.poll_period_ms = 50;
  c.reconnect = false;
  c.stop_confirm_ms = 800;
  return c;
}

/// An emulated stock e-puck behind a 5 ms radio that records when its wheels last reached zero.
struct Robot {
  Robot() : emu(config()) {
    emu.onSpeedApplied([this](int l, int r, Clock::time_point t) {
      std::lock_guard<std::mutex> lock(m);
      if (l == 0 && r == 0) {
        if (!zero_at) zero_at = t;
      } else {
        zero_at.reset();
      }
    });
  }
  static EmulatorConfig config() {
    EmulatorConfig c;
    c.latency_ms = 5;
    return c;  // the parser holds a stale half line, as a previous host left it
  }
  bool wheelsAt(int l, int r) const {
    const auto s = emu.status();
    return s.left_command == l && s.right_command == r;
  }
  std::optional<Clock::time_point> zeroAt() {
    std::lock_guard<std::mutex> lock(m);
    return zero_at;
  }
  /// Milliseconds from `t` to the wheels' last stop (negative: they were at zero before `t`).
  double zeroMsAfter(Clock::time_point t) {
    const auto z = zeroAt();
    return z ? std::chrono::duration<double, std::milli>(*z - t).count() : -1e9;
  }

  std::mutex m;
  std::optional<Clock::time_point> zero_at;
  EmulatedEpuck emu;
};

/// A link that remembers every stop report, and checks each confirmed one against the robot.
struct Watched {
  Watched(IoThread& io, Robot& robot, LinkConfig c) : robot_(robot) {
    link = RobotLink::create(io, serialPortFactory(robot.emu.devicePath()), std::move(c));
    link->onStop([this](const StopReport& r) {
      std::lock_guard<std::mutex> lock(m);
      reports.push_back(r);
      // A confirmed stop is a robot at zero: the emulator is the ground truth.
      if (r.confirmed && !robot_.wheelsAt(0, 0)) false_claims++;
    });
  }
  /// Connects and drives at (l, r) until the robot confirmed it.
  void connectAndDrive(int l, int r) {
    link->start();
    ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
    link->setSpeed(l, r);
    ASSERT_TRUE(waitFor([&] { return robot_.wheelsAt(l, r) && link->wheels().matches(); }));
  }
  std::vector<StopReport> all() {
    std::lock_guard<std::mutex> lock(m);
    return reports;
  }
  int falseClaims() {
    std::lock_guard<std::mutex> lock(m);
    return false_claims;
  }

  Robot& robot_;
  std::mutex m;
  std::vector<StopReport> reports;
  int false_claims = 0;
  std::shared_ptr<RobotLink> link;
};

TEST(LinkBlackout, ConnectingThroughABlackoutStopsARobotLeftDriving) {
  // The report's case: a robot left at 300/300 by a previous host, the radio out for 0.6 s while
  // `link --speed 0 0` connects. The old link's V retry carried no stop and its connect-time stop
  // counted as sent: it reported ready while the robot drove on.
  Robot robot;
  robot.emu.remoteControl(300, 300);
  IoThread io;
  Watched w(io, robot, cliLink());
  robot.emu.blackout(0.6);
  const auto back = Clock::now() + 600ms;
  w.link->start();
  ASSERT_TRUE(waitFor([&] {
    w.link->setSpeed(0, 0);
    return w.link->state() == LinkState::ready;
  })) << w.link->lastError();
  ASSERT_TRUE(waitFor([&] { return robot.wheelsAt(0, 0); })) << "the robot drove on after the radio came back";
  ASSERT_TRUE(waitFor([&] { return w.link->wheels().stopConfirmed(); }));
  EXPECT_TRUE(robot.wheelsAt(0, 0));
  EXPECT_EQ(w.falseClaims(), 0);
  std::printf("blackout at connect: wheels at zero %.0f ms after the radio returned\n", robot.zeroMsAfter(back));
  w.link->stop(2000);
}

TEST(LinkBlackout, AStopAtTheEndOfARunIsRepeatedUntilTheRobotConfirmsIt) {
  Robot robot;
  IoThread io;
  Watched w(io, robot, cliLink());
  ASSERT_NO_FATAL_FAILURE(w.connectAndDrive(300, -300));
  // The radio goes out for the end of the run: the last zero command and the first stops are lost.
  robot.emu.blackout(1.5);
  const auto back = Clock::now() + 1500ms;
  w.link->setSpeed(0, 0);
  const StopReport r = w.link->stop(6000);  // the budget outlasts the blackout
  EXPECT_TRUE(r.confirmed) << "the stop was repeated until the radio came back";
  EXPECT_TRUE(robot.wheelsAt(0, 0));
  EXPECT_GE(robot.zeroMsAfter(back), -50.0) << "the wheels stopped only once the radio was back";
  EXPECT_EQ(w.falseClaims(), 0);
  std::printf("blackout at the end of a run: wheels at zero %.0f ms after the radio returned\n",
              robot.zeroMsAfter(back));
}

TEST(LinkBlackout, AStopTheRadioNeverCarriesIsReportedNotConfirmed) {
  Robot robot;
  IoThread io;
  Watched w(io, robot, cliLink());
  ASSERT_NO_FATAL_FAILURE(w.connectAndDrive(300, -300));
  robot.emu.blackout(600.0);  // longer than anything below: it ends by hand
  w.link->setSpeed(0, 0);
  const StopReport r = w.link->stop(1000);
  EXPECT_FALSE(r.confirmed);
  ASSERT_TRUE(r.last_confirmed.has_value());
  EXPECT_EQ(*r.last_confirmed, (WheelPair{300, -300})) << "the last speed the robot confirmed";
  EXPECT_TRUE(robot.wheelsAt(300, -300)) << "and the robot does run it: the report is true";
  EXPECT_GE(w.link->stats().unconfirmed_s, 0.9);
  const auto reports = w.all();
  ASSERT_FALSE(reports.empty());
  EXPECT_FALSE(reports.back().confirmed);
  EXPECT_EQ(w.falseClaims(), 0);
  robot.emu.blackout(0);
}

TEST(LinkBlackout, ARobotTheGateHoldsAtZeroStopsOnceTheRadioReturns) {
  // The runtime's gate commands 0/0 at every control step; the zero command and the poll carrying
  // it are lost, so the link must learn from the robot that it still drives and stop it again.
  Robot robot;
  IoThread io;
  LinkConfig c = cliLink();
  c.reconnect = true;  // as in `run`
  Watched w(io, robot, c);
  w.link->start();
  ASSERT_TRUE(w.link->waitFor(LinkState::ready, test::kDeadlineMs)) << w.link->lastError();
  ASSERT_TRUE(waitFor([&] {
    w.link->setSpeed(300, 300);
    return robot.wheelsAt(300, 300) && w.link->wheels().matches();
  }));
  robot.emu.blackout(0.8);
  const auto back = Clock::now() + 800ms;
  ASSERT_TRUE(waitFor([&] {
    w.link->setSpeed(0, 0);  // the gate, at every control step
    return Clock::now() > back && w.link->wheels().stopConfirmed();
  })) << "no confirmed stop after the radio came back: "
      << w.link->lastError();
  EXPECT_TRUE(robot.wheelsAt(0, 0));
  EXPECT_EQ(w.falseClaims(), 0);
  std::printf("gate holding a robot through a blackout: wheels at zero %.0f ms after the radio returned\n",
              robot.zeroMsAfter(back));
  w.link->stop(2000);
}

TEST(LinkBlackout, ASpeedTheRobotDidNotTakeIsSentAgain) {
  // The TV remote changes the wheels with no message to the PC (FS §5.5): the next poll's E shows
  // it and the link sends the commanded speed again, once.
  Robot robot;
  IoThread io;
  Watched w(io, robot, cliLink());
  w.link->start();
  ASSERT_TRUE(w.link->waitFor(LinkState::ready, test::kDeadlineMs)) << w.link->lastError();
  w.link->setSpeed(200, 200);
  ASSERT_TRUE(waitFor([&] { return robot.wheelsAt(200, 200) && w.link->wheels().matches(); }));
  robot.emu.remoteControl(-400, 400);
  ASSERT_TRUE(waitFor([&] { return robot.wheelsAt(200, 200); })) << "the commanded speed was not restored";
  EXPECT_GE(w.link->stats().speed_resends, 1U);
  w.link->stop(2000);
}

}  // namespace
}  // namespace morepucks::comm
