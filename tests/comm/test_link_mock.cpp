// SPDX-License-Identifier: GPL-3.0-or-later
// RobotLink state machine against the in-memory MockPort and a scripted robot.
#include <algorithm>
#include <atomic>
#include <future>
#include <mutex>
#include <optional>

#include <gtest/gtest.h>

#include "morepucks/comm/robot_link.hpp"
#include "morepucks/model/epuck.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using Bytes = std::vector<std::uint8_t>;
using namespace std::chrono_literals;

/// A scripted robot behind a MockPort: understands the commands the link sends (resync bytes,
/// V, #, Q in ASCII; D + getters in binary). Runs on the io thread (inside MockPort::asyncWrite).
struct ScriptedRobot {
  std::mutex m;
  int swallow_v = 0;       // V commands answered with z,Command not found
  bool silent = false;     // never answers
  bool streaming = false;  // supports the extension
  std::chrono::milliseconds delay{0};
  std::size_t fragment = 1 << 20;
  std::int16_t left_steps = 0, right_steps = 0;
  int step_increment = 0;                   // added to the counters on every Q
  std::vector<std::pair<int, int>> speeds;  // D commands received
  std::pair<int, int> echo{0, 0};           // what E reports: the last D as parsed (S keeps it)
  std::vector<std::string> ascii_lines;
  int binary_getters = 0;
  MockPort* port = nullptr;
  int ports_made = 0;
  bool fail_open = false;
  std::string version_reply = "v,Version 1.2.2 August 2008 GCtronic\r\nHW version: 1300\r\n";
  std::string line;

  PortFactory factory() {
    return [this](boost::asio::io_context& ctx, std::string& err) -> std::unique_ptr<Port> {
      std::lock_guard<std::mutex> lock(m);
      ++ports_made;
      if (fail_open) {
        err = "cannot open /dev/mock: No such file or directory";
        return nullptr;
      }
      auto p = std::make_unique<MockPort>(ctx, [this](MockPort& mp, const Bytes& w) { onWrite(mp, w); });
      p->setFragmentBytes(fragment);
      port = p.get();
      return p;
    };
  }

  void respond(MockPort& mp, const Bytes& b) {
    if (!silent) mp.reply(b, delay);
  }
  void respond(MockPort& mp, const std::string& s) { respond(mp, Bytes(s.begin(), s.end())); }

  void onWrite(MockPort& mp, const Bytes& w) {
    std::lock_guard<std::mutex> lock(m);
    std::size_t i = 0;
    while (i < w.size()) {
      const std::uint8_t b = w[i];
      if (!line.empty() || (b != 0 && !(b & 0x80U) && b != '\r' && b != '\n')) {
        // ASCII line
        if (b == '\r' || b == '\n') {
          onLine(mp, line);
          line.clear();
        } else {
          line += static_cast<char>(b);
        }
        ++i;
        continue;
      }
      if (b & 0x80U) {  // binary sequence up to 0x00
        Bytes reply;
        while (i < w.size() && w[i] != 0) {
          const std::uint8_t c = w[i++];
          if (c == binaryCommandByte('D')) {
            speeds.emplace_back(readInt16(&w[i]), readInt16(&w[i + 2]));
            echo = speeds.back();
            i += 4;
          } else if (c == binaryCommandByte('E')) {
            appendInt16(reply, static_cast<std::int16_t>(echo.first));
            appendInt16(reply, static_cast<std::int16_t>(echo.second));
          } else if (c == binaryCommandByte('N')) {
            for (int k = 0; k < 8; ++k) appendInt16(reply, static_cast<std::int16_t>(k * 10));
            ++binary_getters;
          } else if (c == binaryCommandByte('Q')) {
            left_steps = static_cast<std::int16_t>(left_steps + step_increment);
            right_steps = static_cast<std::int16_t>(right_steps + step_increment);
            appendInt16(reply, left_steps);
            appendInt16(reply, right_steps);
            ++binary_getters;
          }
        }
        ++i;  // terminator
        if (!reply.empty()) respond(mp, reply);
        continue;
      }
      ++i;  // 0x00 / CR / LF at top level
    }
  }

  void onLine(MockPort& mp, const std::string& l) {
    ascii_lines.push_back(l);
    if (l == "V") {
      if (swallow_v > 0) {
        --swallow_v;
        respond(mp, "z,Command not found\r\n");
      } else {
        respond(mp, version_reply);
      }
    } else if (l == "#") {
      respond(mp, streaming ? "#,MP,1,31\r\n" : "z,Command not found\r\n");
    } else if (l.rfind("#,S,", 0) == 0) {
      respond(mp, "#,s," + l.substr(4) + "\r\n");
    } else if (l == "Q") {
      respond(mp, "q," + std::to_string(left_steps) + "," + std::to_string(right_steps) + "\r\n");
    } else if (l == "S") {
      speeds.emplace_back(0, 0);
      respond(mp, "s\r\n");
    } else if (l == "E") {
      respond(mp, "e," + std::to_string(echo.first) + "," + std::to_string(echo.second) + "\r\n");
    } else {
      respond(mp, "z,Command not found\r\n");
    }
  }

  // Accessors for the test thread.
  std::vector<std::pair<int, int>> speedLog() {
    std::lock_guard<std::mutex> lock(m);
    return speeds;
  }
  std::vector<std::string> lines() {
    std::lock_guard<std::mutex> lock(m);
    return ascii_lines;
  }
  int portsMade() {
    std::lock_guard<std::mutex> lock(m);
    return ports_made;
  }
};

// Short drain and backoff keep the tests quick. The reply timeout is long: on a loaded machine a
// reply can be late, and a timeout (wheels stopped, resync) would break tests that are not about
// timeouts. The tests that are use timeoutConfig().
LinkConfig fastConfig() {
  LinkConfig c;
  c.name = "mock";
  c.reply_timeout_ms = 5000;
  c.drain_ms = 10;
  c.backoff_initial_ms = 20;
  c.backoff_max_ms = 80;
  c.heartbeat_ms = 200;
  return c;
}

/// For the tests of timeouts themselves: a silent robot times out after 80 ms.
LinkConfig timeoutConfig() {
  LinkConfig c = fastConfig();
  c.reply_timeout_ms = 80;
  return c;
}

using test::kDeadlineMs;
using test::waitFor;

/// Returns once every handler posted to the io thread before the call has run.
void drain(IoThread& io) {
  std::promise<void> done;
  io.post([&] { done.set_value(); });
  done.get_future().wait();
}

TEST(RobotLinkMock, ConnectSequenceResyncsThenChecksVersion) {
  IoThread io;
  ScriptedRobot robot;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  EXPECT_EQ(link->version(), "Version 1.2.2 August 2008 GCtronic");
  EXPECT_FALSE(link->streaming());
  // Golden connection bytes: 6 zeros + CR + the text stop (resync and stop from any parser state),
  // the binary speed 0/0 (so that E reports the stop), then V, the capability query, then Q.
  Bytes expected{0, 0, 0, 0, 0, 0, '\r', 'S', '\r', 0xBC, 0, 0, 0, 0, 0, 'V', '\r', '#', '\r', 'Q', '\r'};
  std::promise<Bytes> written;
  io.post([&] { written.set_value(robot.port->written()); });
  const Bytes w = written.get_future().get();
  ASSERT_GE(w.size(), expected.size());
  EXPECT_EQ(Bytes(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(expected.size())), expected);
  EXPECT_EQ(link->stats().timeouts, 0U);
  link->stop(kDeadlineMs);
  EXPECT_TRUE(waitFor([&] { return link->state() == LinkState::stopped; }));
}

TEST(RobotLinkMock, SurvivesSwallowedVersionCommands) {
  IoThread io;
  ScriptedRobot robot;
  robot.swallow_v = 2;  // first-command-lost, twice
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  const auto lines = robot.lines();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), "V"), 3);
  EXPECT_EQ(robot.portsMade(), 1);
}

TEST(RobotLinkMock, SilentRobotFailsQuicklyAndReconnectsWithBackoff) {
  IoThread io;
  ScriptedRobot robot;
  robot.silent = true;
  // "Quickly" is counted in attempts, not in seconds: the link gives up on the port after its 3 V
  // tries (each one reply timeout), it does not wait longer.
  std::mutex sm;
  std::optional<long> v_tries_at_disconnect;
  auto link = RobotLink::create(io, robot.factory(), timeoutConfig());
  link->onStateChange([&](LinkState s) {
    std::lock_guard<std::mutex> lock(sm);
    if (s == LinkState::disconnected && !v_tries_at_disconnect) {
      const auto lines = robot.lines();
      v_tries_at_disconnect = std::count(lines.begin(), lines.end(), "V");
    }
  });
  link->start();
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(sm);
    return v_tries_at_disconnect.has_value();
  }));
  {
    std::lock_guard<std::mutex> lock(sm);
    EXPECT_EQ(*v_tries_at_disconnect, link->config().sync_attempts);
  }
  EXPECT_NE(link->lastError().find("no reply to the version command"), std::string::npos) << link->lastError();
  ASSERT_TRUE(waitFor([&] { return robot.portsMade() >= 3; }));
  EXPECT_GE(link->stats().timeouts, 6U);
  link->stop();
}

TEST(RobotLinkMock, MissingPortIsReportedAndRetried) {
  IoThread io;
  ScriptedRobot robot;
  robot.fail_open = true;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(waitFor([&] { return robot.portsMade() >= 3 && link->state() == LinkState::disconnected; }));
  EXPECT_NE(link->lastError().find("No such file"), std::string::npos);
  EXPECT_GE(link->stats().connect_failures, 3U);
  // The port appears: the link connects on its own.
  {
    std::lock_guard<std::mutex> lock(robot.m);
    robot.fail_open = false;
  }
  EXPECT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
}

TEST(RobotLinkMock, FragmentedDelayedRepliesAreReassembled) {
  IoThread io;
  ScriptedRobot robot;
  robot.fragment = 1;
  robot.delay = 5ms;
  robot.step_increment = 7;
  auto cfg = fastConfig();
  cfg.poll_period_ms = 0;
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 10; }));
  const SensorSnapshot s = link->sensors();
  ASSERT_TRUE(s.values.proximity.has_value());
  EXPECT_EQ((*s.values.proximity)[7], 70);
  ASSERT_TRUE(s.values.steps.has_value());
  EXPECT_EQ((*s.values.steps)[0] % 7, 0);
  EXPECT_GT(s.steps_time.count(), 0);
  EXPECT_EQ(link->stats().protocol_errors, 0U);
  EXPECT_EQ(link->stats().timeouts, 0U);
  EXPECT_GT(link->stats().rtt_mean_ms, 4.0);  // the scripted delay
}

TEST(RobotLinkMock, AReplyToTheResyncStopLaterThanTheDrainIsNotAProtocolError) {
  // Every reply takes 40 ms, the drain 10 ms: the robot's "s" (to the stop the resync sends) always
  // arrives after the drain, while the link waits for its V reply (or, on a host so loaded that the
  // drain ends late, during the drain). Either way it is the robot answering what the link sent.
  IoThread io;
  ScriptedRobot robot;
  robot.fragment = 1;
  robot.delay = 40ms;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 3; }));
  EXPECT_EQ(link->stats().protocol_errors, 0U);
  EXPECT_EQ(link->stats().timeouts, 0U);
}

TEST(RobotLinkMock, StepCountersAreUnwrappedAcross16Bits) {
  IoThread io;
  ScriptedRobot robot;
  robot.left_steps = 32000;
  robot.right_steps = -32000;
  robot.step_increment = 500;  // left wraps to negative, right counts up through zero
  auto cfg = fastConfig();
  cfg.poll = {Getter::steps};
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 20; }));
  link->stop();
  const SensorSnapshot s = link->sensors();
  std::int16_t raw_left;
  {
    std::lock_guard<std::mutex> lock(robot.m);
    raw_left = robot.left_steps;
  }
  // Every Q advanced the robot's counter by 500, so the unwrapped total is linear.
  EXPECT_EQ(s.left_steps_total - 32000, s.right_steps_total + 32000);
  EXPECT_GT(s.left_steps_total, 32767);  // went past the 16-bit limit
  EXPECT_EQ(wrapStepCounter(s.left_steps_total), raw_left);
}

TEST(RobotLinkMock, MotorCommandsAreCoalescedWhileARequestIsOutstanding) {
  IoThread io;
  ScriptedRobot robot;
  robot.delay = 60ms;  // slow replies: the poll stays outstanding
  auto cfg = fastConfig();
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  const auto before = robot.speedLog().size();
  const auto requests_before = link->stats().requests;
  for (int i = 1; i <= 200; ++i) {
    link->setSpeed(i, -i);
  }
  ASSERT_TRUE(waitFor([&] {
    const auto log = robot.speedLog();
    return !log.empty() && log.back() == std::make_pair(200, -200);
  }));
  const auto sent = robot.speedLog().size() - before;
  // 200 commands, a handful of writes: while one getter is outstanding at most
  // max_setters_in_flight motor-only writes go out, plus one with the next getter. Bounded by the
  // getters sent meanwhile, not by the clock (a loaded machine stretches the loop).
  const auto getters = link->stats().requests - requests_before + 1;
  EXPECT_LE(sent, (static_cast<std::uint64_t>(cfg.max_setters_in_flight) + 1) * getters)
      << sent << " writes for " << getters << " getters";
  EXPECT_LT(sent, 200U);
  EXPECT_EQ(link->stats().motor_commands, 200U);
  EXPECT_EQ(link->stats().timeouts, 0U);
}

TEST(RobotLinkMock, TimeoutStopsTheWheelsAndResyncs) {
  IoThread io;
  ScriptedRobot robot;
  std::vector<LinkState> states;  // before the link: its callback may run until the link is gone
  std::mutex sm;
  // 1 s reply timeout: the resync after the timeout (3 V tries) then lasts seconds, so the test
  // answers again well before the link would give up on the port, however slow the machine.
  auto cfg = timeoutConfig();
  cfg.reply_timeout_ms = 1000;
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->onStateChange([&](LinkState s) {
    std::lock_guard<std::mutex> lock(sm);
    states.push_back(s);
  });
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  link->setSpeed(500, 500);
  ASSERT_TRUE(waitFor([&] { return !robot.speedLog().empty() && robot.speedLog().back().first == 500; }));
  {
    std::lock_guard<std::mutex> lock(robot.m);
    robot.silent = true;  // the next poll times out
  }
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(sm);
    return std::find(states.begin(), states.end(), LinkState::degraded) != states.end();
  }));
  // The resync carries a stop command.
  ASSERT_TRUE(waitFor([&] { return robot.speedLog().back() == std::make_pair(0, 0); }));
  {
    std::lock_guard<std::mutex> lock(robot.m);
    robot.silent = false;
  }
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  EXPECT_GE(link->stats().timeouts, 1U);
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(sm);
    return states.size() >= 3U;
  }));
  std::lock_guard<std::mutex> lock(sm);
  EXPECT_EQ(states[0], LinkState::ready);  // start() itself enters connecting
  EXPECT_EQ(states[1], LinkState::degraded);
  EXPECT_EQ(states[2], LinkState::ready);
}

TEST(RobotLinkMock, PortFailureReconnects) {
  IoThread io;
  ScriptedRobot robot;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  io.post([&] { robot.port->fail(); });
  ASSERT_TRUE(link->waitFor(LinkState::disconnected, kDeadlineMs));
  EXPECT_NE(link->lastError().find("read failed"), std::string::npos) << link->lastError();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  EXPECT_EQ(robot.portsMade(), 2);
  EXPECT_EQ(link->stats().connects, 2U);
}

TEST(RobotLinkMock, StreamingExtensionIsNegotiatedAndReplacesPolling) {
  IoThread io;
  ScriptedRobot robot;
  robot.streaming = true;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  EXPECT_TRUE(link->streaming());
  const auto lines = robot.lines();
  EXPECT_NE(std::find(lines.begin(), lines.end(), "#,S,3,20"), lines.end());
  // The robot pushes frames; the link publishes them without any request.
  io.post([&] { robot.port->reply(std::string("!n,9,8,7,6,5,4,3,2\r\n!q,11,12\r\n")); });
  ASSERT_TRUE(waitFor([&] { return link->stats().stream_frames >= 2; }));
  const auto s = link->sensors();
  EXPECT_EQ((*s.values.proximity)[0], 9);
  EXPECT_EQ((*s.values.steps)[1], 12);
  EXPECT_EQ(robot.binary_getters, 0);
  link->setSpeed(100, 200);
  ASSERT_TRUE(
      waitFor([&] { return !robot.speedLog().empty() && robot.speedLog().back() == std::make_pair(100, 200); }));
  link->stop(kDeadlineMs);
  // The subscription is cancelled on the way out, then the wheels are stopped (S, then the binary
  // 0/0 that E reports) and E asks the robot to confirm.
  const auto after = robot.lines();
  ASSERT_GE(after.size(), 3U);
  EXPECT_EQ(after[after.size() - 3], "#,S,0,0");
  EXPECT_EQ(after[after.size() - 2], "S");
  EXPECT_EQ(after.back(), "E");
  EXPECT_EQ(robot.speedLog().back(), std::make_pair(0, 0));
}

TEST(RobotLinkMock, GarbageTextTriggersAResync) {
  IoThread io;
  ScriptedRobot robot;
  auto cfg = fastConfig();
  cfg.poll_period_ms = -1;  // no polling: the link is idle
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  io.post([&] { robot.port->reply(std::string("%%noise%%\r\n")); });
  ASSERT_TRUE(waitFor([&] { return link->stats().protocol_errors >= 1; }));
  // Text in binary mode means the stream cannot be trusted: resync, then ready again.
  ASSERT_TRUE(waitFor([&] { return link->stats().connects == 2 && link->state() == LinkState::ready; }));
  const auto lines = robot.lines();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), "V"), 2);  // connect + resync
}

TEST(RobotLinkMock, StrayBytesBeforeABinaryReplyTriggerAResync) {
  IoThread io;
  ScriptedRobot robot;
  auto cfg = fastConfig();
  cfg.poll_period_ms = 50;
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 3; }));
  // A reply completes; then three stray bytes without a line end arrive before the next poll.
  io.post([&] { robot.port->reply(Bytes{0x55, 0x66, 0x77}, std::chrono::milliseconds(20)); });
  ASSERT_TRUE(waitFor([&] { return link->stats().protocol_errors >= 1; }));
  ASSERT_TRUE(waitFor([&] { return link->state() == LinkState::ready; }));
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 8; }));
  const auto s = link->sensors();
  EXPECT_EQ((*s.values.proximity)[7], 70);  // values are not shifted
  const auto lines = robot.lines();
  EXPECT_GE(std::count(lines.begin(), lines.end(), "V"), 2);
}

TEST(RobotLinkMock, StopSendsAStopCommand) {
  IoThread io;
  ScriptedRobot robot;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  link->setSpeed(300, 300);
  ASSERT_TRUE(waitFor([&] { return robot.speedLog().back() == std::make_pair(300, 300); }));
  link->stop(kDeadlineMs);
  ASSERT_TRUE(waitFor([&] { return link->state() == LinkState::stopped; }));
  EXPECT_EQ(robot.speedLog().back(), std::make_pair(0, 0));
  link->setSpeed(100, 100);  // ignored after stop
  drain(io);                 // anything it could have posted has run
  EXPECT_EQ(robot.speedLog().back(), std::make_pair(0, 0));
}

TEST(RobotLinkMock, SpeedIsSentOnlyWhenItChanges) {
  IoThread io;
  ScriptedRobot robot;
  auto link = RobotLink::create(io, robot.factory(), fastConfig());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  // The connection's stop is the first speed the robot got: S, then the binary 0/0 that E echoes.
  ASSERT_EQ(robot.speedLog(), (std::vector<std::pair<int, int>>{{0, 0}, {0, 0}}));
  link->setSpeed(0, 0);  // what the robot already runs: nothing to send
  for (int i = 0; i < 50; ++i) link->setSpeed(300, -300);
  ASSERT_TRUE(waitFor([&] { return robot.speedLog().back() == std::make_pair(300, -300); }));
  // Let many polls go by: an unchanged command rides on none of them.
  const auto replies = link->stats().replies;
  for (int i = 0; i < 50; ++i) link->setSpeed(300.2, -299.8);  // the same integer command
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= replies + 20; }));
  link->setSpeed(100, 100);
  ASSERT_TRUE(waitFor([&] { return robot.speedLog().back() == std::make_pair(100, 100); }));
  EXPECT_EQ(robot.speedLog(), (std::vector<std::pair<int, int>>{{0, 0}, {0, 0}, {300, -300}, {100, 100}}));
  EXPECT_EQ(link->stats().speed_resends, 0U);
  EXPECT_EQ(link->stats().motor_commands, 102U);
  EXPECT_EQ(link->stats().motor_writes, 2U);
  EXPECT_EQ(link->stats().stops_sent, 1U);
  link->stop();
  EXPECT_EQ(link->stats().stops_sent, 2U);
}

TEST(RobotLinkMock, StreamingHeartbeatsNeverHoldBackMotorCommands) {
  // While streaming, the only requests are ASCII heartbeats; the motor-only writes allowed behind
  // an outstanding request must be counted per request there too, or after the first few every
  // command waits for a heartbeat's reply.
  IoThread io;
  ScriptedRobot robot;
  robot.streaming = true;
  robot.delay = 150ms;  // slow replies ...
  auto cfg = fastConfig();
  cfg.reply_timeout_ms = 5000;
  cfg.heartbeat_ms = 10;  // ... and a heartbeat nearly always outstanding
  cfg.min_motor_interval_ms = 0;
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  ASSERT_TRUE(link->streaming());
  int waited_for_a_reply = 0;
  for (int i = 1; i <= 12; ++i) {
    // Each command is issued just after a fresh heartbeat went out (it stays outstanding 150 ms).
    const auto requests = link->stats().requests;
    ASSERT_TRUE(waitFor([&] { return link->stats().requests > requests; }));
    const auto replies = link->stats().replies;
    link->setSpeed(10 * i, -10 * i);
    ASSERT_TRUE(waitFor([&] { return robot.speedLog().back() == std::make_pair(10 * i, -10 * i); }));
    waited_for_a_reply += link->stats().replies > replies ? 1 : 0;
  }
  // Counted once per connection instead of per request, commands 5 to 12 each wait (8 of 12).
  EXPECT_LT(waited_for_a_reply, 6) << waited_for_a_reply << " of 12 commands waited for a heartbeat's reply";
}

TEST(RobotLinkMock, GettersTheFirmwareLacksAreNotPolled) {
  IoThread io;
  ScriptedRobot robot;
  robot.version_reply = "v,Version 2.0.0 January 2008\r\n";  // BTcom: no battery getter, no HW line
  auto cfg = fastConfig();
  cfg.poll = {Getter::proximity, Getter::battery};
  auto link = RobotLink::create(io, robot.factory(), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  EXPECT_EQ(link->firmware(), FirmwareVariant::btcom);
  ASSERT_TRUE(waitFor([&] { return link->stats().replies >= 10; }));
  EXPECT_EQ(link->stats().timeouts, 0U);
  EXPECT_TRUE(link->sensors().values.proximity.has_value());
  EXPECT_FALSE(link->sensors().values.battery_raw.has_value());
}

TEST(RobotLinkMock, RejectsBadConfig) {
  IoThread io;
  ScriptedRobot robot;
  LinkConfig c;
  c.reply_timeout_ms = 0;
  MOREPUCKS_EXPECT_THROW_WITH(RobotLink::create(io, robot.factory(), c), InvalidArgument, "timeouts");
}

}  // namespace
}  // namespace morepucks::comm
