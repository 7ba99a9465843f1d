// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck 2's Bluetooth interpreter (advanced sercom v2) against the byte examples of
// docs/protocol.md §10.4.2, which were taken from the firmware's source and GCtronic's clients, not
// from this code; the filtered accelerometer of both robots; the emulator's reply delivery (radio
// packets or single bytes); and the project's links on both robots and both delivery modes.
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/comm/codec.hpp"
#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/firmware.hpp"
#include "morepucks/comm/robot_link.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using Bytes = std::vector<std::uint8_t>;
using test::waitFor;

Bytes bytesOf(const std::string& s) {
  return {s.begin(), s.end()};
}

EpuckGeometry geometryOf(FirmwareModel m) {
  EpuckGeometry g;
  g.max_speed_steps_s = maxSpeedSteps(m);
  return g;
}

/// A firmware of `model` on its own body, fed byte strings; collects what it answers.
struct Robot {
  explicit Robot(FirmwareModel m = FirmwareModel::epuck2) : body(geometryOf(m)), fw(body, false, m) {}
  void feed(const Bytes& b) {
    for (std::uint8_t c : b) fw.feed(c, out);
  }
  void feed(const std::string& s) { feed(bytesOf(s)); }
  Bytes replyBytes() {
    Bytes all;
    for (const auto& c : out.replies) all.insert(all.end(), c.bytes.begin(), c.bytes.end());
    out.clear();
    return all;
  }
  std::string replies() {
    const Bytes b = replyBytes();
    return {b.begin(), b.end()};
  }
  EpuckBody body;
  EpuckFirmware fw;
  FirmwareOutput out;
};

TEST(Epuck2Firmware, VersionTextAndHardwareLine) {  // oracle 7
  Robot r;
  r.feed("V\r");
  EXPECT_EQ(r.replies(), "v,Version 2.0 January 2018 GCtronic\r\nHW version: FFF7\r\n");
  EXPECT_EQ(detectFirmware("Version 2.0 January 2018 GCtronic"), FirmwareVariant::epuck2);
  EXPECT_TRUE(isHardwareVersionLine("HW version: FFF7"));
}

TEST(Epuck2Firmware, CameraSettingsAndTheBinaryImage) {  // oracle 8
  Robot r;
  r.feed("I\r");
  EXPECT_EQ(r.replies(), "i,1,40,40,8,3200\r\n");
  r.feed(Bytes{0xB7, 0x00});
  const Bytes img = r.replyBytes();
  ASSERT_EQ(img.size(), 3203U);
  EXPECT_EQ(img[0], 0x01);
  EXPECT_EQ(img[1], 0x28);
  EXPECT_EQ(img[2], 0x28);
  r.feed("J,0,20,10,2\r");  // grey, 20 x 10: 200 bytes
  EXPECT_EQ(r.replies(), "j\r\n");
  r.feed("I\r");
  EXPECT_EQ(r.replies(), "i,0,20,10,2,200\r\n");
}

TEST(Epuck2Firmware, AllSensorsIs103BytesInTheDocumentedLayout) {  // oracle 9
  Robot r;
  r.fw.setProximity({{11, 22, 33, 44, 55, 66, 77, 88}});
  r.body.setStepCounters(1234, -5);
  r.feed(Bytes{0xF8, 0x00});
  const Bytes b = r.replyBytes();
  ASSERT_EQ(b.size(), 103U);
  EXPECT_EQ(readInt16(&b[37]), 11);  // proximity 0 at offset 37 (§10.2.4)
  EXPECT_EQ(readInt16(&b[37 + 14]), 88);
  EXPECT_EQ(readInt16(&b[79]), 1234);  // step counters at 79 and 81
  EXPECT_EQ(readInt16(&b[81]), -5);
  float magnitude = 0;
  std::memcpy(&magnitude, &b[6], 4);
  EXPECT_FLOAT_EQ(magnitude, 800.0F);
  EXPECT_EQ(b[102], 0);  // spare: over Bluetooth there is no button byte
}

TEST(Epuck2Firmware, SetAllActuatorsSetsTheSpeedsAndEchoesThemInBinary) {  // oracles 10 and 13
  Robot r;
  r.feed(Bytes{0xF7, 0x00, 0x2C, 0x01, 0xD4, 0xFE, 0x10, 0, 0, 0, 0x64, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x00});
  EXPECT_TRUE(r.replies().empty());
  EXPECT_EQ(r.body.leftCommand(), 300);
  EXPECT_EQ(r.body.rightCommand(), -300);
  r.feed(Bytes{0xBB, 0x00});
  EXPECT_EQ(r.replyBytes(), (Bytes{0x2C, 0x01, 0xD4, 0xFE}));
  r.feed("E\r");  // negatives set in binary print unsigned on the e-puck 2
  EXPECT_EQ(r.replies(), "e,300,65236\r\n");
}

TEST(Epuck2Firmware, SettingsCommandsAnswerOneZeroByte) {  // oracle 11
  Robot r;
  r.feed(Bytes{0xEF, 0x00, 0x00});  // the argument 00 is read by position, not as the terminator
  EXPECT_EQ(r.replyBytes(), (Bytes{0x00}));
  r.feed(Bytes{0xF0, 0x02, 0x00});
  EXPECT_EQ(r.replyBytes(), (Bytes{0x00}));
  r.feed(Bytes{0xF1, 0x01, 0x00});
  EXPECT_EQ(r.replyBytes(), (Bytes{0x00}));
}

TEST(Epuck2Firmware, SpeedsClampAt1100AndEchoAsParsed) {  // oracle 12
  Robot r;
  r.feed("D,2000,-2000\r");
  EXPECT_EQ(r.replies(), "d\r\n");
  EXPECT_EQ(r.body.leftCommand(), 1100);
  EXPECT_EQ(r.body.rightCommand(), -1100);
  r.feed("E\r");
  EXPECT_EQ(r.replies(), "e,2000,-2000\r\n");
  Robot e1(FirmwareModel::epuck1);
  e1.feed("D,2000,-2000\r");
  EXPECT_EQ(e1.body.leftCommand(), 1000);
}

TEST(Epuck2Firmware, ResetIsSilentAndDoesNothing) {  // oracle 14
  Robot r;
  r.feed("D,300,300\r");
  r.replies();
  r.feed("R\r");
  EXPECT_TRUE(r.replies().empty());
  EXPECT_EQ(r.body.leftCommand(), 300);
}

TEST(Epuck2Firmware, BatteryTextAndFloorSensorBytes) {  // oracles 16 and 17
  Robot r;
  r.feed("b\r");
  EXPECT_EQ(r.replies(), "b,3441 (100%)\r\n");
  r.feed(Bytes{0xB3, 0x00});
  EXPECT_EQ(r.replyBytes().size(), 8U);
  Robot e1(FirmwareModel::epuck1);
  e1.feed(Bytes{0xB3, 0x00});
  EXPECT_EQ(e1.replyBytes().size(), 10U);
}

TEST(Epuck2Firmware, TextStepCountersAre32Bit) {
  Robot r;
  r.feed("P,40000,-40000\r");
  EXPECT_EQ(r.replies(), "p\r\n");
  r.feed("Q\r");
  EXPECT_EQ(r.replies(), "q,40000,-40000\r\n");
  r.feed(Bytes{0xAF, 0x00});  // binary: the low 16 bits
  const Bytes b = r.replyBytes();
  ASSERT_EQ(b.size(), 4U);
  EXPECT_EQ(readInt16(&b[0]), wrapStepCounter(40000));
}

TEST(Epuck2Firmware, TheStopFromAnyStateStopsItFromEveryParserState) {
  for (ParserState s : {ParserState::idle, ParserState::after_cr, ParserState::mid_line, ParserState::binary,
                        ParserState::binary_args}) {
    SCOPED_TRACE(toString(s));
    Robot r;
    r.feed("D,500,-500\r");
    r.fw.leaveParserIn(s);
    r.feed(confirmedStopSequence());
    EXPECT_EQ(r.body.leftCommand(), 0);
    EXPECT_EQ(r.body.rightCommand(), 0);
    const std::string rep = r.replies();
    EXPECT_NE(rep.find("e,0,0\r\n"), std::string::npos) << escapeBytes(rep);  // the stop is confirmed
  }
}

TEST(BothFirmwares, TheFilteredAccelerometerIsThreeFloats) {  // oracle 5: 00 00 48 44 = 800.0
  for (FirmwareModel m : {FirmwareModel::epuck1, FirmwareModel::epuck2}) {
    SCOPED_TRACE(toString(m));
    Robot r(m);
    r.feed(Bytes{0xBF, 0x00});
    const Bytes b = r.replyBytes();
    ASSERT_EQ(b.size(), 12U);
    EXPECT_EQ(Bytes(b.begin(), b.begin() + 4), (Bytes{0x00, 0x00, 0x48, 0x44}));  // magnitude, flat
    EXPECT_EQ(Bytes(b.begin() + 4, b.end()), Bytes(8, 0x00));                     // orientation, inclination
  }
}

// ---- the emulator's reply delivery and the links on both robots --------------------------------

struct Case {
  FirmwareModel firmware;
  ReplyDelivery delivery;
};

std::string caseName(const ::testing::TestParamInfo<Case>& p) {
  return std::string(toString(p.param.firmware)) + (p.param.delivery == ReplyDelivery::bytes ? "_bytes" : "_packets");
}

class BothRobotsBothDeliveries : public ::testing::TestWithParam<Case> {
 protected:
  EmulatorConfig config() const {
    EmulatorConfig c;
    c.latency_ms = 5;
    c.firmware = GetParam().firmware;
    c.delivery = GetParam().delivery;
    return c;
  }
};

TEST_P(BothRobotsBothDeliveries, TheLinkConnectsDrivesAndConfirmsItsStop) {
  EmulatedEpuck emu(config());
  IoThread io;
  LinkConfig lc;
  lc.reply_timeout_ms = 1000;
  lc.drain_ms = 50;
  auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), lc);
  link->start();
  ASSERT_TRUE(link->waitFor(LinkState::ready, test::kDeadlineMs)) << link->lastError();
  EXPECT_EQ(link->firmware(),
            GetParam().firmware == FirmwareModel::epuck2 ? FirmwareVariant::epuck2 : FirmwareVariant::gctronic);
  link->setSpeed(300, -300);
  ASSERT_TRUE(waitFor([&] { return link->wheels().matches(); }));
  EXPECT_EQ(emu.status().left_command, 300);
  const auto before = link->sensors().left_steps_total;
  ASSERT_TRUE(waitFor([&] { return link->sensors().left_steps_total > before + 30; }));  // polls decode
  const StopReport r = link->stop(5000);
  EXPECT_TRUE(r.confirmed);
  EXPECT_EQ(emu.status().left_command, 0);
  EXPECT_EQ(link->stats().protocol_errors, 0U);
  // How the replies were packed: radio packets hold several bytes per write; bytes, one each.
  const auto s = emu.status();
  ASSERT_GT(s.writes_to_pc, 0U);
  const double per_write = static_cast<double>(s.bytes_out) / static_cast<double>(s.writes_to_pc);
  if (GetParam().delivery == ReplyDelivery::bytes) {
    EXPECT_DOUBLE_EQ(per_write, 1.0);
  } else {
    EXPECT_GT(per_write, 4.0) << "packets of a few milliseconds gather whole replies";
  }
}

INSTANTIATE_TEST_SUITE_P(Emulator, BothRobotsBothDeliveries,
                         ::testing::Values(Case{FirmwareModel::epuck1, ReplyDelivery::packets},
                                           Case{FirmwareModel::epuck1, ReplyDelivery::bytes},
                                           Case{FirmwareModel::epuck2, ReplyDelivery::packets},
                                           Case{FirmwareModel::epuck2, ReplyDelivery::bytes}),
                         caseName);

}  // namespace
}  // namespace morepucks::comm
