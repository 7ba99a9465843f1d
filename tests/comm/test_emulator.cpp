// SPDX-License-Identifier: GPL-3.0-or-later
// The emulated e-puck on a real pseudo-terminal: its protocol bytes, its quirks, and RobotLink /
// SerialPort against it, including fault injection (robot killed, port vanishing, slow robot).
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/robot_link.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

/// Minimal raw client for byte-level checks.
class RawTty {
 public:
  explicit RawTty(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY);
    if (fd_ < 0) return;
    termios t{};
    tcgetattr(fd_, &t);
    cfmakeraw(&t);
    tcsetattr(fd_, TCSANOW, &t);
  }
  ~RawTty() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  void write(const std::string& s) { write(Bytes(s.begin(), s.end())); }
  void write(const Bytes& b) { ASSERT_EQ(::write(fd_, b.data(), b.size()), static_cast<ssize_t>(b.size())); }
  /// Reads until `n` bytes arrived or `timeout` passed.
  Bytes read(std::size_t n, std::chrono::milliseconds timeout) {
    Bytes out;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (out.size() < n) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      std::uint8_t buf[256];
      const ssize_t r = ::read(fd_, buf, std::min(sizeof buf, n - out.size()));
      if (r <= 0) break;
      out.insert(out.end(), buf, buf + r);
    }
    return out;
  }
  std::string readText(std::size_t n, std::chrono::milliseconds timeout) {
    const Bytes b = read(n, timeout);
    return {b.begin(), b.end()};
  }

 private:
  int fd_ = -1;
};

EmulatorConfig fastEmu() {
  EmulatorConfig c;
  c.latency_ms = 1.0;
  c.initial_parser = ParserState::idle;  // byte-level tests start from a clean parser
  return c;
}

LinkConfig fastLink(const std::string& name) {
  LinkConfig c;
  c.name = name;
  c.reply_timeout_ms = 150;
  c.drain_ms = 30;
  c.backoff_initial_ms = 30;
  c.backoff_max_ms = 120;
  c.heartbeat_ms = 200;
  return c;
}

// Upper bounds only: generous so that a loaded CI machine does not turn slowness into failures.
template <class Pred>
bool eventually(Pred p, int timeout_ms = 8000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return p();
}

TEST(Emulator, FirstCommandAfterConnectMeetsTheStaleLineThenAsciiWorks) {
  EmulatorConfig c = fastEmu();
  c.initial_parser = ParserState::mid_line;  // the default: a previous host left half a line
  EmulatedEpuck emu(c);
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  std::this_thread::sleep_for(20ms);  // the emulator notices the open
  tty.write("V\r");
  EXPECT_EQ(tty.readText(21, 500ms), "z,Command not found\r\n");  // V ended the stale line
  tty.write("V\r");
  const std::string v = "v,Version 1.2.2 August 2008 GCtronic\r\nHW version: 1300\r\n";
  EXPECT_EQ(tty.readText(v.size(), 500ms), v);
  tty.write("D,300,-300\r");
  EXPECT_EQ(tty.readText(3, 500ms), "d\r\n");
  tty.write("E\r");
  EXPECT_EQ(tty.readText(12, 500ms), "e,300,-300\r\n");
  tty.write("X9\r");
  EXPECT_EQ(tty.readText(21, 500ms), "z,Command not found\r\n");
  tty.write("n\r");  // case-folded
  EXPECT_EQ(tty.readText(23, 500ms), "n,30,12,6,3,3,6,12,30\r\n");
  tty.write("b\r");  // lower-case b is the battery
  EXPECT_EQ(tty.readText(14, 500ms), "b,3650 (87%)\r\n");
  tty.write("S\r");
  EXPECT_EQ(tty.readText(3, 500ms), "s\r\n");
  EXPECT_EQ(emu.status().left_command, 0);
  EXPECT_EQ(emu.status().connects, 1);
  EXPECT_EQ(emu.status().parser, ParserState::idle);
}

TEST(Emulator, BinaryModeRepliesAfterTheTerminator) {
  EmulatedEpuck emu(fastEmu());
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  std::this_thread::sleep_for(20ms);
  // §4.2: D 300 -300, then proximity + step counters in one sequence.
  tty.write(Bytes{0xBC, 0x2C, 0x01, 0xD4, 0xFE, 0xB2, 0xAF, 0x00});
  const Bytes r = tty.read(20, 500ms);
  ASSERT_EQ(r.size(), 20U);
  EXPECT_EQ(readInt16(&r[0]), 30);  // proximity 0
  EXPECT_EQ(emu.status().left_command, 300);
  EXPECT_EQ(emu.status().right_command, -300);
  // Setters only: no reply bytes at all; a 0 byte argument is not a terminator.
  tty.write(Bytes{0xB0, 0x00, 0x00, 0x10, 0x00, 0x00});  // P 0 16
  EXPECT_TRUE(tty.read(1, 80ms).empty());
  tty.write(Bytes{0xBC, 0, 0, 0, 0, 0x00, 0xAF, 0x00});
  const Bytes q = tty.read(4, 500ms);
  ASSERT_EQ(q.size(), 4U);
  EXPECT_NEAR(readInt16(&q[0]), 0, 40);  // counters were reset by P (robot moves a little)
  EXPECT_NEAR(readInt16(&q[2]), 16, 40);
  // Unknown binary commands and ASCII letters inside a binary sequence are ignored.
  tty.write(Bytes{0xC5, 'N', 0xBB, 0x00});
  const Bytes e = tty.read(4, 500ms);
  ASSERT_EQ(e.size(), 4U);
  EXPECT_EQ(readInt16(&e[0]), 0);
  EXPECT_TRUE(tty.read(1, 50ms).empty());
}

TEST(Emulator, FloodedReceiveRingReReadsStaleBytes) {
  EmulatedEpuck emu(fastEmu());
  std::mutex m;
  std::vector<int> applied;
  emu.onSpeedApplied([&](int left, int, std::chrono::steady_clock::time_point) {
    std::lock_guard<std::mutex> lock(m);
    applied.push_back(left);
  });
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  std::this_thread::sleep_for(20ms);
  // H produces a long reply (about 60 ms at 115200 baud); while the robot transmits it, twenty
  // distinct speed commands (about 150 bytes) arrive in its 64-byte ring.
  std::string flood = "H\r";
  for (int i = 1; i <= 20; ++i) flood += "D," + std::to_string(100 + i) + ",0\r";
  tty.write(flood);
  tty.readText(8000, 800ms);
  EXPECT_GT(emu.status().ring_overflows, 0U);
  std::lock_guard<std::mutex> lock(m);
  std::vector<int> in_order(20);
  for (int i = 0; i < 20; ++i) in_order[static_cast<std::size_t>(i)] = 101 + i;
  EXPECT_NE(applied, in_order) << "some commands were overwritten";
  // The ring does not just drop the oldest bytes: the reader's count runs past the overwritten
  // slots, so the newest bytes are read more than once and their commands run again.
  const auto repeats = std::count(applied.begin(), applied.end(), 120);
  EXPECT_GE(repeats, 2) << "the last command is re-read from stale slots";
}

TEST(Emulator, ByteRateIs115200Baud) {
  EmulatorConfig c;  // no latency, pacing only
  c.initial_parser = ParserState::idle;
  EmulatedEpuck emu(c);
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  std::this_thread::sleep_for(20ms);
  const auto t0 = std::chrono::steady_clock::now();
  tty.write("H\r");
  const std::string out = tty.readText(4000, 300ms);
  ASSERT_GT(out.size(), 600U);
  // The reply takes out.size() * 86.8 us; we waited at least that long to read it all.
  tty.write("V\r");
  const auto v = tty.readText(56, 300ms);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(ms, static_cast<double>(out.size() + v.size()) * 10.0 / 115.2 * 0.9);
}

TEST(EmulatorLink, ThreeRobotsOnOneIoThread) {
  IoThread io;
  std::vector<std::unique_ptr<EmulatedEpuck>> emus;
  std::vector<std::shared_ptr<RobotLink>> links;
  for (int i = 0; i < 3; ++i) {
    emus.push_back(std::make_unique<EmulatedEpuck>(fastEmu()));
    links.push_back(
        RobotLink::create(io, serialPortFactory(emus.back()->devicePath()), fastLink("r" + std::to_string(i))));
    links.back()->start();
  }
  for (auto& l : links) ASSERT_TRUE(l->waitFor(LinkState::ready, 3000)) << l->lastError();
  for (int i = 0; i < 3; ++i) links[i]->setSpeed(100 * (i + 1), -100 * (i + 1));
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(eventually([&] { return emus[i]->status().left_command == 100 * (i + 1); }));
    EXPECT_EQ(emus[i]->status().right_command, -100 * (i + 1));
  }
  std::this_thread::sleep_for(300ms);
  for (int i = 0; i < 3; ++i) {
    const auto s = links[i]->sensors();
    ASSERT_TRUE(s.values.proximity.has_value());
    EXPECT_EQ((*s.values.proximity)[0], 30);
    // Unwrapped steps follow the emulator's counters (robot keeps moving: within 40 ms of motion).
    EXPECT_NEAR(static_cast<double>(s.left_steps_total), emus[i]->status().left_steps, 0.04 * 100 * (i + 1) + 5);
    EXPECT_GT(s.left_steps_total, 0);
    EXPECT_EQ(links[i]->stats().timeouts, 0U);
  }
  for (auto& l : links) l->stop();
  for (int i = 0; i < 3; ++i) {  // stopped on shutdown
    EXPECT_TRUE(eventually([&] { return emus[i]->status().left_command == 0; }));
    EXPECT_EQ(emus[i]->status().right_command, 0);
  }
}

TEST(EmulatorLink, KilledRobotDoesNotDisturbTheOthers) {
  IoThread io;
  auto a = std::make_unique<EmulatedEpuck>(fastEmu());
  EmulatedEpuck b(fastEmu());
  auto la = RobotLink::create(io, serialPortFactory(a->devicePath()), fastLink("a"));
  auto lb = RobotLink::create(io, serialPortFactory(b.devicePath()), fastLink("b"));
  la->start();
  lb->start();
  ASSERT_TRUE(la->waitFor(LinkState::ready, 3000));
  ASSERT_TRUE(lb->waitFor(LinkState::ready, 3000));
  lb->setSpeed(200, 200);
  a->kill();  // mid-run: its pseudo-terminal disappears
  ASSERT_TRUE(eventually([&] { return la->state() == LinkState::disconnected; }, 8000)) << toString(la->state());
  const auto before = lb->stats().replies;
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(lb->state(), LinkState::ready);
  EXPECT_GT(lb->stats().replies, before + 10);
  EXPECT_EQ(b.status().left_command, 200);
  // The dead link keeps trying to reopen a device that no longer exists.
  ASSERT_TRUE(eventually([&] { return la->stats().connect_failures >= 2; }, 8000));
  EXPECT_NE(la->lastError().find("cannot open"), std::string::npos) << la->lastError();
}

TEST(EmulatorLink, VanishedPortComesBackAndTheLinkReconnects) {
  test::TempDir dir;
  const std::string path = dir.file("epuck0");
  EmulatorConfig c = fastEmu();
  c.link_path = path;
  auto emu = std::make_unique<EmulatedEpuck>(c);
  IoThread io;
  auto link = RobotLink::create(io, serialPortFactory(path), fastLink("v"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, 3000)) << link->lastError();
  emu.reset();  // robot switched off: device gone
  ASSERT_TRUE(eventually([&] { return link->state() == LinkState::disconnected; }, 8000));
  emu = std::make_unique<EmulatedEpuck>(c);  // switched on again (new /dev/pts, same link)
  ASSERT_TRUE(link->waitFor(LinkState::ready, 3000)) << link->lastError();
  EXPECT_EQ(link->stats().connects, 2U);
  link->setSpeed(-150, 150);
  ASSERT_TRUE(eventually([&] { return emu->status().left_command == -150; }));
}

TEST(EmulatorLink, SlowRobotDoesNotSlowDownFastOnes) {
  IoThread io;
  EmulatorConfig slow_cfg = fastEmu();
  slow_cfg.latency_ms = 100.0;
  EmulatedEpuck slow(slow_cfg);
  EmulatedEpuck fast1(fastEmu());
  EmulatedEpuck fast2(fastEmu());
  auto cfg = fastLink("slow");
  cfg.reply_timeout_ms = 600;
  auto ls = RobotLink::create(io, serialPortFactory(slow.devicePath()), cfg);
  auto l1 = RobotLink::create(io, serialPortFactory(fast1.devicePath()), fastLink("f1"));
  auto l2 = RobotLink::create(io, serialPortFactory(fast2.devicePath()), fastLink("f2"));
  for (auto* l : {&ls, &l1, &l2}) (*l)->start();
  for (auto* l : {&ls, &l1, &l2}) ASSERT_TRUE((*l)->waitFor(LinkState::ready, 4000)) << (*l)->lastError();
  const auto s0 = ls->stats().replies, a0 = l1->stats().replies, b0 = l2->stats().replies;
  std::this_thread::sleep_for(600ms);
  const auto ds = ls->stats().replies - s0, da = l1->stats().replies - a0, db = l2->stats().replies - b0;
  EXPECT_LE(ds, 4U);   // ~200 ms round trips
  EXPECT_GT(da, 40U);  // ~5 ms round trips, unaffected by the slow one
  EXPECT_GT(db, 40U);
  EXPECT_GT(l1->stats().rttPercentile(50), 1.0);
  EXPECT_LT(l1->stats().rttPercentile(99), 30.0);
  EXPECT_GT(ls->stats().rttPercentile(50), 190.0);
}

TEST(EmulatorLink, StreamingExtensionWithExtendedFirmware) {
  IoThread io;
  EmulatorConfig c = fastEmu();
  c.streaming_extension = true;
  EmulatedEpuck emu(c);
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("s"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, 3000)) << link->lastError();
  EXPECT_TRUE(link->streaming());
  EXPECT_TRUE(emu.status().streaming);
  link->setSpeed(400, 400);
  ASSERT_TRUE(eventually([&] { return link->stats().stream_frames > 10; }));
  std::this_thread::sleep_for(200ms);
  const auto s = link->sensors();
  EXPECT_GT(s.left_steps_total, 20);  // streamed while moving
  emu.setProximity({{100, 0, 0, 0, 0, 0, 0, 0}});
  ASSERT_TRUE(eventually([&] { return (*link->sensors().values.proximity)[0] == 100; }));
  EXPECT_EQ(link->stats().timeouts, 0U);
  link->stop();  // the stop reaches the robot one latency later
  EXPECT_TRUE(eventually([&] { return emu.status().left_command == 0; }));
  ASSERT_TRUE(eventually([&] { return !emu.status().streaming; }));
}

TEST(EmulatorLink, MultiLineAndUnsupportedQueries) {
  IoThread io;
  EmulatedEpuck emu(fastEmu());
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("k"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, 3000));
  std::promise<std::optional<std::string>> k, z;
  // K answers with two lines, the second after the calibration (150 ms in the emulator).
  link->queryAscii(
      ascii::calibrateProximity(), 'K', [&](std::optional<std::string> r) { k.set_value(r); }, 2, 1000);
  link->queryAscii("G\r", 'G', [&](std::optional<std::string> r) { z.set_value(r); });
  auto kf = k.get_future();
  ASSERT_EQ(kf.wait_for(2s), std::future_status::ready);
  EXPECT_EQ(kf.get().value_or("none"),
            "k, Starting calibration - Remove any object in sensors range\nk, Calibration finished");
  auto zf = z.get_future();
  ASSERT_EQ(zf.wait_for(2s), std::future_status::ready);
  EXPECT_EQ(zf.get().value_or("none"), "z,Command not found");
  EXPECT_EQ(link->stats().timeouts, 0U);
  EXPECT_EQ(link->state(), LinkState::ready);
}

TEST(EmulatorLink, StockFirmwareFallsBackToPolling) {
  IoThread io;
  EmulatedEpuck emu(fastEmu());  // stock: '#' -> z,Command not found
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("p"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, 3000));
  EXPECT_FALSE(link->streaming());
  ASSERT_TRUE(eventually([&] { return link->stats().replies > 20; }));
  EXPECT_EQ(link->stats().stream_frames, 0U);
}

TEST(EmulatorLink, LineNoiseIsSurvived) {
  IoThread io;
  EmulatorConfig c = fastEmu();
  c.noise_probability = 0.01;
  EmulatedEpuck emu(c);
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("n"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, 5000)) << link->lastError();
  std::this_thread::sleep_for(800ms);
  emu.injectNoise(30);
  std::this_thread::sleep_for(400ms);
  emu.setNoiseProbability(0.0);
  ASSERT_TRUE(eventually([&] { return link->state() == LinkState::ready; }, 8000));
  const auto r0 = link->stats().replies;
  ASSERT_TRUE(eventually([&] { return link->stats().replies > r0 + 10; }));
  link->setSpeed(250, 250);
  ASSERT_TRUE(eventually([&] { return emu.status().left_command == 250; }));
}

}  // namespace
}  // namespace morepucks::comm
