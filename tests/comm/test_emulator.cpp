// SPDX-License-Identifier: GPL-3.0-or-later
// The emulated e-puck on a real pseudo-terminal: its protocol bytes, its quirks, and RobotLink /
// SerialPort against it, including fault injection (robot killed, port vanishing, slow robot).
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <sys/wait.h>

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
  /// Reads until the text received ends with `suffix` or `timeout` passed.
  std::string readUntil(const std::string& suffix, std::chrono::milliseconds timeout) {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (out.size() < suffix.size() || out.compare(out.size() - suffix.size(), suffix.size(), suffix) != 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char c = 0;
      if (::read(fd_, &c, 1) != 1) break;
      out += c;
    }
    return out;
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

// Short drain and backoff keep the tests quick; the reply timeout is long because a reply that is
// merely late on a loaded machine must not count as a timeout (a timeout stops the wheels and
// resyncs, which would break assertions that have nothing to do with timeouts).
LinkConfig fastLink(const std::string& name) {
  LinkConfig c;
  c.name = name;
  c.reply_timeout_ms = 5000;
  c.drain_ms = 30;
  c.backoff_initial_ms = 30;
  c.backoff_max_ms = 120;
  c.heartbeat_ms = 200;
  return c;
}

constexpr auto kReply = test::kDeadline;  // a reply that is due; only a hang reaches this

using test::kDeadlineMs;
using test::waitFor;

/// Waits until the emulator has noticed that a client opened its device.
bool opened(const EmulatedEpuck& emu) {
  return waitFor([&] { return emu.status().connected; });
}

TEST(Emulator, FirstCommandAfterConnectMeetsTheStaleLineThenAsciiWorks) {
  EmulatorConfig c = fastEmu();
  c.initial_parser = ParserState::mid_line;  // the default: a previous host left half a line
  EmulatedEpuck emu(c);
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  ASSERT_TRUE(opened(emu));
  tty.write("V\r");
  EXPECT_EQ(tty.readText(21, kReply), "z,Command not found\r\n");  // V ended the stale line
  tty.write("V\r");
  const std::string v = "v,Version 1.2.2 August 2008 GCtronic\r\nHW version: 1300\r\n";
  EXPECT_EQ(tty.readText(v.size(), kReply), v) << "one reply: the first V was not answered";
  tty.write("D,300,-300\r");
  EXPECT_EQ(tty.readText(3, kReply), "d\r\n");
  tty.write("E\r");
  EXPECT_EQ(tty.readText(12, kReply), "e,300,-300\r\n");
  tty.write("X9\r");
  EXPECT_EQ(tty.readText(21, kReply), "z,Command not found\r\n");
  tty.write("n\r");  // case-folded
  EXPECT_EQ(tty.readText(23, kReply), "n,30,12,6,3,3,6,12,30\r\n");
  tty.write("b\r");  // lower-case b is the battery
  EXPECT_EQ(tty.readText(14, kReply), "b,3650 (87%)\r\n");
  tty.write("S\r");
  EXPECT_EQ(tty.readText(3, kReply), "s\r\n");
  EXPECT_EQ(emu.status().left_command, 0);
  EXPECT_EQ(emu.status().connects, 1);
  EXPECT_EQ(emu.status().parser, ParserState::idle);
}

TEST(Emulator, BinaryModeRepliesAfterTheTerminator) {
  EmulatedEpuck emu(fastEmu());
  RawTty tty(emu.devicePath());
  ASSERT_TRUE(tty.ok());
  ASSERT_TRUE(opened(emu));
  // §4.2: D 300 -300, then proximity + step counters in one sequence.
  tty.write(Bytes{0xBC, 0x2C, 0x01, 0xD4, 0xFE, 0xB2, 0xAF, 0x00});
  const Bytes r = tty.read(20, kReply);
  ASSERT_EQ(r.size(), 20U);
  EXPECT_EQ(readInt16(&r[0]), 30);  // proximity 0
  EXPECT_EQ(emu.status().left_command, 300);
  EXPECT_EQ(emu.status().right_command, -300);
  // Setters only: no reply bytes at all; a 0 byte argument is not a terminator. D 0 0 first, so
  // that the counters P sets do not move on (however late the next command is).
  // The proof that the setters were not answered is the next reply: it comes first and whole.
  tty.write(Bytes{0xBC, 0, 0, 0, 0, 0xB0, 0x00, 0x00, 0x10, 0x00, 0x00});  // D 0 0, P 0 16
  tty.write(Bytes{0xAF, 0x00});
  const Bytes q = tty.read(4, kReply);
  ASSERT_EQ(q.size(), 4U) << "a reply to the setters would have shifted this one";
  EXPECT_EQ(readInt16(&q[0]), 0);  // the counters P set, exactly
  EXPECT_EQ(readInt16(&q[2]), 16);
  EXPECT_EQ(emu.status().left_command, 0);
  // Unknown binary commands and ASCII letters inside a binary sequence are ignored.
  tty.write(Bytes{0xC5, 'N', 0xBB, 0x00});
  const Bytes e = tty.read(4, kReply);
  ASSERT_EQ(e.size(), 4U);
  EXPECT_EQ(readInt16(&e[0]), 0);
  // Nothing more was answered: the counters asked for again are the next bytes, exactly.
  tty.write(Bytes{0xAF, 0x00});
  const Bytes again = tty.read(4, kReply);
  ASSERT_EQ(again.size(), 4U);
  EXPECT_EQ(readInt16(&again[0]), 0);
  EXPECT_EQ(readInt16(&again[2]), 16);
}

TEST(Emulator, AKilledRobotsDeviceIsGoneBeforeItsTerminalCanBeHandedOn) {
  // A private link by default: a host that reopens it after the kill finds no device, while the
  // /dev/pts/N behind it may already serve the next emulator (another test, another study run).
  auto a = std::make_unique<EmulatedEpuck>(fastEmu());
  const std::string path = a->devicePath();
  EXPECT_EQ(path.rfind("/dev/pts/", 0), std::string::npos) << path;
  const std::string pts = std::filesystem::read_symlink(path).string();
  EXPECT_EQ(pts.rfind("/dev/pts/", 0), 0U) << pts;
  a->kill();
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(path))) << path;
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(path).parent_path()));
  EmulatedEpuck b(fastEmu());  // (very likely on the same /dev/pts/N: the system hands out the lowest)
  EXPECT_NE(b.devicePath(), path);
  RawTty stale(path);
  EXPECT_FALSE(stale.ok()) << "the old link must not reach the new robot";
  // private_link false gives the terminal itself, as `emulate` prints it.
  EmulatorConfig plain = fastEmu();
  plain.private_link = false;
  EmulatedEpuck c(plain);
  EXPECT_EQ(c.devicePath().rfind("/dev/pts/", 0), 0U) << c.devicePath();
}

TEST(Emulator, TheLinkFoldersOfAKilledProcessAreSweptAway) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::_exit(0);
  }
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // gone: its pid names no process now
  const auto left = std::filesystem::temp_directory_path() / ("morepucks-epuck-" + std::to_string(child) + "-test");
  std::filesystem::create_directories(left);
  std::filesystem::create_symlink("/dev/pts/0", left / "epuck");
  EmulatedEpuck emu(fastEmu());
  EXPECT_FALSE(std::filesystem::exists(left)) << left;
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
  ASSERT_TRUE(opened(emu));
  // H produces a long reply (about 60 ms at 115200 baud); while the robot transmits it, twenty
  // distinct speed commands (about 160 bytes) arrive in its 64-byte ring.
  std::string flood = "H\r";
  for (int i = 1; i <= 20; ++i) flood += "D," + std::to_string(100 + i) + ",0\r";
  tty.write(flood);
  // Every byte of the flood read by the firmware: only then is the outcome fixed (a byte written
  // earlier would land in the flooded ring too).
  ASSERT_TRUE(waitFor([&] {
    const auto st = emu.status();
    return st.bytes_in == flood.size() && st.rx_pending == 0 && st.ring_overflows > 0U;
  }));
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
  ASSERT_TRUE(opened(emu));
  const auto t0 = std::chrono::steady_clock::now();
  tty.write("H\r");
  const std::string out = tty.readUntil("(emulator only)\r\n", kReply);
  ASSERT_GT(out.size(), 600U);
  // The reply takes out.size() * 86.8 us; we waited at least that long to read it all. A lower
  // bound only: load can only make it longer. (The throughput figure is in bench_comm.)
  tty.write("V\r");
  const auto v = tty.readText(56, kReply);
  ASSERT_EQ(v.size(), 56U);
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
  for (auto& l : links) ASSERT_TRUE(l->waitFor(LinkState::ready, kDeadlineMs)) << l->lastError();
  for (int i = 0; i < 3; ++i) links[i]->setSpeed(100 * (i + 1), -100 * (i + 1));
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(waitFor([&] { return emus[i]->status().left_command == 100 * (i + 1); }));
    EXPECT_EQ(emus[i]->status().right_command, -100 * (i + 1));
  }
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(waitFor([&] { return links[i]->sensors().left_steps_total > 0; })) << "steps are polled";
  }
  // Unwrapped steps follow the emulator's counters: with the wheels held, the polled totals reach
  // the emulator's counters exactly.
  for (int i = 0; i < 3; ++i) links[i]->setSpeed(0, 0);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(waitFor([&] { return emus[i]->status().left_command == 0; }));
    EXPECT_TRUE(waitFor([&] { return links[i]->sensors().left_steps_total == emus[i]->status().left_steps; }))
        << "link " << links[i]->sensors().left_steps_total << ", robot " << emus[i]->status().left_steps;
    const auto s = links[i]->sensors();
    ASSERT_TRUE(s.values.proximity.has_value());
    EXPECT_EQ((*s.values.proximity)[0], 30);
    EXPECT_GT(s.left_steps_total, 0);
    EXPECT_EQ(links[i]->stats().timeouts, 0U);
  }
  for (int i = 0; i < 3; ++i) links[i]->setSpeed(100 * (i + 1), -100 * (i + 1));
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(waitFor([&] { return emus[i]->status().left_command == 100 * (i + 1); }));
  }
  for (auto& l : links) l->stop(kDeadlineMs);
  for (int i = 0; i < 3; ++i) {  // stopped on shutdown
    EXPECT_TRUE(waitFor([&] { return emus[i]->status().left_command == 0; }));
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
  ASSERT_TRUE(la->waitFor(LinkState::ready, kDeadlineMs));
  ASSERT_TRUE(lb->waitFor(LinkState::ready, kDeadlineMs));
  lb->setSpeed(200, 200);
  ASSERT_TRUE(waitFor([&] { return b.status().left_command == 200; }));
  a->kill();  // mid-run: its pseudo-terminal disappears
  ASSERT_TRUE(waitFor([&] { return la->state() == LinkState::disconnected; })) << toString(la->state());
  const auto before = lb->stats().replies;
  EXPECT_TRUE(waitFor([&] { return lb->stats().replies > before + 10; })) << "b keeps answering";
  EXPECT_EQ(lb->state(), LinkState::ready);
  EXPECT_EQ(lb->stats().timeouts, 0U);
  EXPECT_EQ(b.status().left_command, 200);
  // The dead link keeps trying to reopen a device that no longer exists.
  ASSERT_TRUE(waitFor([&] { return la->stats().connect_failures >= 2; }));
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
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  emu.reset();  // robot switched off: device gone
  ASSERT_TRUE(waitFor([&] { return link->state() == LinkState::disconnected; }));
  emu = std::make_unique<EmulatedEpuck>(c);  // switched on again (new /dev/pts, same link)
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  EXPECT_EQ(link->stats().connects, 2U);
  link->setSpeed(-150, 150);
  ASSERT_TRUE(waitFor([&] { return emu->status().left_command == -150; }));
}

TEST(EmulatorLink, SlowRobotDoesNotSlowDownFastOnes) {
  IoThread io;
  EmulatorConfig slow_cfg = fastEmu();
  slow_cfg.latency_ms = 100.0;
  EmulatedEpuck slow(slow_cfg);
  EmulatedEpuck fast1(fastEmu());
  EmulatedEpuck fast2(fastEmu());
  auto cfg = fastLink("slow");
  auto ls = RobotLink::create(io, serialPortFactory(slow.devicePath()), cfg);
  auto l1 = RobotLink::create(io, serialPortFactory(fast1.devicePath()), fastLink("f1"));
  auto l2 = RobotLink::create(io, serialPortFactory(fast2.devicePath()), fastLink("f2"));
  for (auto* l : {&ls, &l1, &l2}) (*l)->start();
  for (auto* l : {&ls, &l1, &l2}) ASSERT_TRUE((*l)->waitFor(LinkState::ready, kDeadlineMs)) << (*l)->lastError();
  // Counted against the slow robot's own round trips (each at least 200 ms of emulated latency)
  // rather than against the clock: while the slow one completes 5, each fast one, whose round
  // trips take ~5 ms, completes several times more. If the slow robot held up the io thread, the
  // fast ones would do about one round trip per slow one.
  const auto s0 = ls->stats().replies, a0 = l1->stats().replies, b0 = l2->stats().replies;
  ASSERT_TRUE(waitFor([&] { return ls->stats().replies >= s0 + 5; }));
  const auto ds = ls->stats().replies - s0, da = l1->stats().replies - a0, db = l2->stats().replies - b0;
  EXPECT_GE(da, 4 * ds) << "slow " << ds << ", fast " << da;
  EXPECT_GE(db, 4 * ds) << "slow " << ds << ", fast " << db;
  // Lower bounds only (the emulated latency is a floor; load only adds to it). The fast links'
  // RTT percentiles are measured by bench_comm (docs/benchmarks.md), not asserted here.
  EXPECT_GT(l1->stats().rttPercentile(50), 1.0);
  EXPECT_GT(ls->stats().rttPercentile(50), 190.0);
  for (auto* l : {&ls, &l1, &l2}) EXPECT_EQ((*l)->stats().timeouts, 0U);
}

TEST(EmulatorLink, StreamingExtensionWithExtendedFirmware) {
  IoThread io;
  EmulatorConfig c = fastEmu();
  c.streaming_extension = true;
  EmulatedEpuck emu(c);
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("s"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  EXPECT_TRUE(link->streaming());
  EXPECT_TRUE(emu.status().streaming);
  link->setSpeed(400, 400);
  ASSERT_TRUE(waitFor([&] { return link->stats().stream_frames > 10; }));
  EXPECT_TRUE(waitFor([&] { return link->sensors().left_steps_total > 20; })) << "streamed while moving";
  EXPECT_EQ(emu.status().proximity[0], 30);  // the firmware's default values until set
  emu.setProximity({{100, 0, 0, 0, 0, 0, 0, 0}});
  EXPECT_EQ(emu.status().proximity[0], 100);
  ASSERT_TRUE(waitFor([&] { return (*link->sensors().values.proximity)[0] == 100; }));
  EXPECT_EQ(link->stats().timeouts, 0U);
  link->stop(kDeadlineMs);  // the stop reaches the robot one latency later
  EXPECT_TRUE(waitFor([&] { return emu.status().left_command == 0; }));
  ASSERT_TRUE(waitFor([&] { return !emu.status().streaming; }));
}

TEST(EmulatorLink, MultiLineAndUnsupportedQueries) {
  IoThread io;
  EmulatedEpuck emu(fastEmu());
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("k"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  std::promise<std::optional<std::string>> k, z;
  // K answers with two lines, the second after the calibration (150 ms in the emulator).
  link->queryAscii(
      ascii::calibrateProximity(), 'K', [&](std::optional<std::string> r) { k.set_value(r); }, 2, 10000);
  link->queryAscii("G\r", 'G', [&](std::optional<std::string> r) { z.set_value(r); });
  auto kf = k.get_future();
  ASSERT_EQ(kf.wait_for(test::kDeadline), std::future_status::ready);
  EXPECT_EQ(kf.get().value_or("none"),
            "k, Starting calibration - Remove any object in sensors range\nk, Calibration finished");
  auto zf = z.get_future();
  ASSERT_EQ(zf.wait_for(test::kDeadline), std::future_status::ready);
  EXPECT_EQ(zf.get().value_or("none"), "z,Command not found");
  EXPECT_EQ(link->stats().timeouts, 0U);
  EXPECT_EQ(link->state(), LinkState::ready);
}

TEST(EmulatorLink, StockFirmwareFallsBackToPolling) {
  IoThread io;
  EmulatedEpuck emu(fastEmu());  // stock: '#' -> z,Command not found
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), fastLink("p"));
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs));
  EXPECT_FALSE(link->streaming());
  ASSERT_TRUE(waitFor([&] { return link->stats().replies > 20; }));
  EXPECT_EQ(link->stats().stream_frames, 0U);
}

TEST(EmulatorLink, LineNoiseIsSurvived) {
  IoThread io;
  EmulatorConfig c = fastEmu();
  c.noise_probability = 0.01;
  EmulatedEpuck emu(c);
  // A corrupted reply can end in a timeout: a short one keeps the test quick, and a spurious one
  // (a loaded machine) is just one more fault the link survives.
  auto cfg = fastLink("n");
  cfg.reply_timeout_ms = 300;
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), cfg);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, kDeadlineMs)) << link->lastError();
  // Some traffic under 1 % noise (counted in bytes received, not in time), then a burst of noise.
  const auto noisy0 = link->stats().bytes_received;
  ASSERT_TRUE(waitFor([&] { return link->stats().bytes_received > noisy0 + 2000; }));
  const auto burst0 = link->stats().bytes_received;
  emu.injectNoise(30);
  // The emulator sends in order, and at most a reply or two was queued before the burst: 500
  // bytes more than the burst means it has been delivered, and traffic went on after it.
  ASSERT_TRUE(waitFor([&] { return link->stats().bytes_received >= burst0 + 30 + 500; }));
  emu.setNoiseProbability(0.0);
  ASSERT_TRUE(waitFor([&] { return link->state() == LinkState::ready; }));
  const auto r0 = link->stats().replies;
  ASSERT_TRUE(waitFor([&] { return link->stats().replies > r0 + 10; }));
  link->setSpeed(250, 250);
  ASSERT_TRUE(waitFor([&] { return emu.status().left_command == 250; }));
}

}  // namespace
}  // namespace morepucks::comm
