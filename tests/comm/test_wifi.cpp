// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck 2's Wi-Fi protocol: the codec against the byte examples of docs/protocol.md §10.4.1
// (taken from the radio firmware and GCtronic's clients, not from this code), the emulated robot's
// server as the firmware behaves, and the Wi-Fi link: connect, drive, stops confirmed by the step
// counters, a radio blackout, a robot switched off and back on, and `link` / `emulate --wifi`.
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include "morepucks/comm/link.hpp"
#include "morepucks/comm/wifi_codec.hpp"
#include "morepucks/comm/wifi_emulator.hpp"
#include "morepucks/comm/wifi_link.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using Bytes = std::vector<std::uint8_t>;
using test::waitFor;

Bytes hex(const std::string& s) {
  Bytes b;
  for (std::size_t i = 0; i + 1 < s.size(); i += 3) {
    b.push_back(static_cast<std::uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
  }
  return b;
}

TEST(WifiCodec, TheMonitorsFirstPacketAsksForTheSensorStream) {  // oracle 1
  wifi::Command c;                                               // sensors on, everything else zero
  const auto b = wifi::encodeCommand(c);
  EXPECT_EQ(Bytes(b.begin(), b.end()), hex("80 02 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "));
}

TEST(WifiCodec, SpeedsLedsAndTheCalibrationBitAreWhereTheFirmwareReadsThem) {  // oracles 2 and 3
  wifi::Command c;
  c.left = 300;
  c.right = -300;
  c.small_leds = 0x10;  // body LED
  c.rgb[3] = 100;       // LED4 red
  const auto b = wifi::encodeCommand(c);
  EXPECT_EQ(Bytes(b.begin(), b.end()), hex("80 02 00 2C 01 D4 FE 10 00 00 00 64 00 00 00 00 00 00 00 00 00 "));
  const auto back = wifi::decodeCommand(b.data(), b.size());
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(*back, c);
  wifi::Command calibrate;
  calibrate.calibrate_ir = true;
  const auto cb = wifi::encodeCommand(calibrate);
  EXPECT_EQ(Bytes(cb.begin(), cb.end()), hex("80 02 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "));
  EXPECT_FALSE(wifi::decodeCommand(hex("81 02 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 ").data(), 21));
}

TEST(WifiCodec, TheSensorPacketsOffsetsAndFloats) {  // oracle 5
  Bytes p(wifi::kSensorBytes, 0);
  p[37] = 0x34;  // proximity 0 = payload[37] + 256 payload[38]
  p[38] = 0x12;
  p[69] = 0xD0;  // ToF
  p[70] = 0x07;
  p[102] = 1;  // button
  const Bytes f800 = hex("00 00 48 44 ");
  std::copy(f800.begin(), f800.end(), p.begin() + 6);  // magnitude 800.0
  const Bytes f90 = hex("00 00 B4 42 ");
  std::copy(f90.begin(), f90.end(), p.begin() + 14);  // inclination 90.0
  p[79] = 0xFF;                                       // left steps -1
  p[80] = 0xFF;
  const wifi::Sensors s = wifi::decodeSensors(p.data(), p.size());
  EXPECT_EQ(s.proximity[0], 0x1234);
  EXPECT_EQ(s.tof_mm, 2000);
  EXPECT_EQ(s.button, 1);
  EXPECT_FLOAT_EQ(s.accel_magnitude, 800.0F);
  EXPECT_FLOAT_EQ(s.inclination_deg, 90.0F);
  EXPECT_EQ(s.steps[0], -1);
  EXPECT_EQ(wifi::encodeSensors(s), p) << "the encoder is the decoder's inverse";
  EXPECT_THROW(wifi::decodeSensors(p.data(), 103), ProtocolError);
}

TEST(WifiCodec, TheReaderSplitsPacketsAndRefusesAStrayByte) {
  Bytes stream = {wifi::kEmptyId, wifi::kSensorsId};
  stream.resize(stream.size() + wifi::kSensorBytes, 0);
  stream.push_back(wifi::kEmptyId);
  wifi::PacketReader r;
  std::vector<wifi::PacketReader::Packet> out;
  ASSERT_TRUE(r.feed(stream.data(), 50, out));  // in two pieces
  ASSERT_TRUE(r.feed(stream.data() + 50, stream.size() - 50, out));
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[1].payload.size(), wifi::kSensorBytes);
  const Bytes bad = {0x07};
  EXPECT_FALSE(r.feed(bad.data(), bad.size(), out));
  EXPECT_EQ(wifi::parseTcpPort("tcp://10.0.0.5"), std::make_pair(std::string("10.0.0.5"), 1000));
  EXPECT_EQ(wifi::parseTcpPort("tcp://localhost:2000"), std::make_pair(std::string("localhost"), 2000));
  EXPECT_FALSE(wifi::parseTcpPort("tcp://host:99999"));
  EXPECT_FALSE(wifi::parseTcpPort("/dev/rfcomm0"));
}

/// A raw TCP client of the emulated robot.
struct RawClient {
  explicit RawClient(int port) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawClient() { ::close(fd); }
  void send(const wifi::Command& c) {
    const auto b = wifi::encodeCommand(c);
    ASSERT_EQ(::send(fd, b.data(), b.size(), 0), static_cast<ssize_t>(b.size()));
  }
  /// Reads for up to `ms`; what came.
  Bytes read(int ms) {
    Bytes all;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 10) > 0) {
        std::uint8_t buf[65536];
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        all.insert(all.end(), buf, buf + n);
      }
    }
    return all;
  }
  int fd = -1;
  bool ok = false;
};

TEST(WifiEmulator, NothingIsSentBeforeTheFirstCommandThenOnePacketPerCycle) {
  EmulatedWifiEpuck robot;
  RawClient c(robot.port());
  ASSERT_TRUE(c.ok);
  ASSERT_TRUE(waitFor([&] { return robot.status().connected; }));
  EXPECT_TRUE(c.read(100).empty()) << "the stream starts with the first valid command";
  wifi::Command cmd;
  cmd.left = 500;
  cmd.right = 500;
  c.send(cmd);
  const Bytes got = c.read(500);
  wifi::PacketReader r;
  std::vector<wifi::PacketReader::Packet> packets;
  ASSERT_TRUE(r.feed(got.data(), got.size(), packets));
  ASSERT_GE(packets.size(), 5U);
  EXPECT_LE(packets.size(), 30U) << "at most one packet per 20 ms cycle";
  for (const auto& p : packets) EXPECT_EQ(p.id, wifi::kSensorsId);
  EXPECT_EQ(robot.status().left_command, 500);
  wifi::Command quiet;  // neither stream: the empty packet, every cycle
  quiet.sensor_stream = false;
  c.send(quiet);
  ASSERT_TRUE(waitFor([&] {
    const Bytes b = c.read(60);
    return !b.empty() && b.back() == wifi::kEmptyId;
  }));
  EXPECT_EQ(robot.status().left_command, 0);
}

TEST(WifiEmulator, ADroppedConnectionLeavesTheWheelsDriving) {  // stock behaviour: no watchdog
  EmulatedWifiEpuck robot;
  {
    RawClient c(robot.port());
    wifi::Command cmd;
    cmd.left = 400;
    cmd.right = -400;
    c.send(cmd);
    ASSERT_TRUE(waitFor([&] { return robot.status().left_command == 400; }));
  }
  ASSERT_TRUE(waitFor([&] { return !robot.status().connected; }));
  const auto steps = robot.status().left_steps;
  ASSERT_TRUE(waitFor([&] { return robot.status().left_steps > steps + 100; }));
  EXPECT_EQ(robot.status().left_command, 400);
}

LinkConfig wifiLink() {
  LinkConfig c;
  c.name = "wifi";
  c.reply_timeout_ms = 1000;
  c.backoff_initial_ms = 30;
  c.backoff_max_ms = 200;
  c.stop_confirm_ms = 1500;
  return c;
}

TEST(WifiLinkTest, ConnectsDrivesAndConfirmsItsStopByTheCounters) {
  EmulatedWifiEpuck robot;
  IoThread io;
  auto link = openLink(io, robot.address(), wifiLink());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
  EXPECT_EQ(link->firmware(), FirmwareVariant::epuck2);
  link->setSpeed(300, -300);
  ASSERT_TRUE(waitFor([&] { return link->wheels().matches(); })) << "the counters show 300 / -300";
  EXPECT_EQ(robot.status().left_command, 300);
  const auto s = link->sensors();
  ASSERT_TRUE(s.values.proximity.has_value());
  EXPECT_EQ((*s.values.proximity)[0], 30);
  const StopReport r = link->stop(5000);
  EXPECT_TRUE(r.confirmed);
  EXPECT_EQ(robot.status().left_command, 0);
  EXPECT_EQ(link->stats().protocol_errors, 0U);
}

TEST(WifiLinkTest, AStopDuringABlackoutIsConfirmedOnlyAfterTheRadioReturns) {
  EmulatedWifiEpuck robot;
  IoThread io;
  auto link = openLink(io, robot.address(), wifiLink());
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
  link->setSpeed(400, 400);
  ASSERT_TRUE(waitFor([&] { return link->wheels().matches(); }));
  robot.blackout(1.0);  // the stream stalls both ways; TCP holds the stop
  link->setSpeed(0, 0);
  const StopReport r = link->stop(8000);
  EXPECT_TRUE(r.confirmed);
  EXPECT_FALSE(robot.inBlackout()) << "no stop is confirmed while the radio is out";
  EXPECT_EQ(robot.status().left_command, 0);
}

TEST(WifiLinkTest, ARobotSwitchedOffIsReportedAndTheStopNotConfirmed) {
  auto robot = std::make_unique<EmulatedWifiEpuck>();
  IoThread io;
  LinkConfig c = wifiLink();
  c.reconnect = false;
  auto link = openLink(io, robot->address(), c);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
  link->setSpeed(200, 200);
  ASSERT_TRUE(waitFor([&] { return link->wheels().matches(); }));
  robot->kill();
  ASSERT_TRUE(link->waitFor(LinkState::disconnected, test::kDeadlineMs));
  const StopReport r = link->stop(500);
  EXPECT_FALSE(r.confirmed);
  ASSERT_TRUE(r.last_confirmed.has_value());
  EXPECT_EQ(*r.last_confirmed, (WheelPair{200, 200}));
}

TEST(WifiLinkTest, CliLinkDrivesAndStopsAWifiEpuck2FromEmulate) {
  test::ChildProcess emu({test::binaryPath("morepucks-cli"), "emulate", "--wifi", "--robots", "1"});
  ASSERT_TRUE(emu.waitForOutput("serving 1 emulated e-puck 2")) << emu.output();
  const std::string out = emu.output();
  const auto at = out.find("robot 0: tcp://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << out;
  const std::string address = out.substr(at + 9, out.find('\n', at) - at - 9);
  const auto r = test::runCommand(test::binaryPath("morepucks-cli") + " link --port " + address +
                                  " --speed 300 300 --seconds 1 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(Wi-Fi, TCP)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("moved:     left"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wheels:    stopped (confirmed at t = "), std::string::npos) << r.output;
  emu.signal(SIGINT);
  ASSERT_TRUE(emu.wait().has_value());
}

TEST(WifiLinkTest, TheGuardianStopsAWifiRobotWhenTheHostIsKilled) {
  EmulatedWifiEpuck robot;
  test::ChildProcess child({test::binaryPath("morepucks-cli"), "link", "--port", robot.address(), "--speed", "400",
                            "400", "--seconds", "600"});
  ASSERT_TRUE(child.waitForOutput("spinning:")) << child.output();
  ASSERT_TRUE(waitFor([&] { return robot.status().left_command == 400; })) << child.output();
  const auto killed = std::chrono::steady_clock::now();
  child.signal(SIGKILL);
  ASSERT_TRUE(child.wait().has_value());
  ASSERT_TRUE(waitFor([&] { return robot.status().left_command == 0; })) << "the robot drove on";
  std::printf("guardian (Wi-Fi): wheels at zero within %.1f ms of SIGKILL of link (upper bound: polled)\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - killed).count());
}

}  // namespace
}  // namespace morepucks::comm
