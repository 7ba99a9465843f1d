// SPDX-License-Identifier: GPL-3.0-or-later
// The firmware's byte interpreter on its own, byte by byte: the CR rule, what each stop does from
// every parser state, and the smaller facts of docs/protocol.md ("How the firmware reads bytes").
#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/comm/codec.hpp"
#include "morepucks/comm/firmware.hpp"

namespace morepucks::comm {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytesOf(const std::string& s) {
  return {s.begin(), s.end()};
}

/// A firmware on its own body, fed whole byte strings; collects what it answers.
struct Robot {
  EpuckBody body;
  EpuckFirmware fw{body, false};
  FirmwareOutput out;

  void feed(const Bytes& b) {
    for (std::uint8_t c : b) fw.feed(c, out);
  }
  void feed(const std::string& s) { feed(bytesOf(s)); }
  /// Everything answered since the last call, as one string.
  std::string replies() {
    std::string s;
    for (const auto& c : out.replies) s.append(c.bytes.begin(), c.bytes.end());
    out.clear();
    return s;
  }
  bool driving() const { return body.leftCommand() != 0 || body.rightCommand() != 0; }
};

const ParserState kAllStates[] = {ParserState::idle, ParserState::after_cr, ParserState::mid_line, ParserState::binary,
                                  ParserState::binary_args};

TEST(Firmware, BinaryStopAfterABareCrIsAPhantomTextLine) {
  Robot r;
  r.feed("D,300,-300\r");
  ASSERT_EQ(r.replies(), "d\r\n");
  r.feed("\r");  // a bare CR: text mode, waiting for the first letter of a line
  EXPECT_EQ(r.fw.parserState(), ParserState::after_cr);
  r.feed(BinaryRequest().setSpeed(0, 0).encode());  // BC 00 00 00 00 00: the first letter is 0xBC
  EXPECT_EQ(r.fw.parserState(), ParserState::mid_line);
  r.feed("V\r");  // swallowed into the same line
  EXPECT_EQ(r.replies(), "z,Command not found\r\n");
  EXPECT_EQ(r.body.leftCommand(), 300) << "the wheels keep turning";
  EXPECT_EQ(r.body.rightCommand(), -300);
}

TEST(Firmware, CrLfThenBinaryIsSwallowedButSingleCrIsNot) {
  Robot r;
  r.feed("V\r\n");  // the LF opens text mode
  r.replies();
  r.feed(Bytes{0xB2, 0x00});  // -'N' then the terminator: taken as a text line
  EXPECT_TRUE(r.replies().empty());
  EXPECT_EQ(r.fw.parserState(), ParserState::mid_line);
  Robot s;
  s.feed("V\r");
  s.replies();
  s.feed(Bytes{0xB2, 0x00});
  EXPECT_EQ(s.replies().size(), 16U);  // eight proximity values
}

TEST(Firmware, StopFromAnyStateStopsTheWheelsFromEveryParserState) {
  for (ParserState state : kAllStates) {
    Robot r;
    r.feed("D,300,-300\r");
    r.replies();
    r.fw.leaveParserIn(state);
    r.feed(stopFromAnyState());
    EXPECT_FALSE(r.driving()) << toString(state);
    EXPECT_EQ(r.fw.parserState(), ParserState::idle) << toString(state);
    const std::string replies = r.replies();
    ASSERT_GE(replies.size(), 3U) << toString(state);
    EXPECT_EQ(replies.substr(replies.size() - 3), "s\r\n") << toString(state) << ": " << replies;
    // Then the robot answers the next command normally.
    r.feed("V\r");
    EXPECT_EQ(r.replies().rfind("v,Version", 0), 0U) << toString(state);
  }
}

TEST(Firmware, TheOldResyncLeftTheWheelsTurningWheneverTheZerosEndedAtTopLevel) {
  // Zeros, CR, then the binary stop: what the link sent before it knew the CR rule. When the zeros
  // leave the parser at top level (it was idle, in a binary sequence or waiting for arguments),
  // the CR opens text mode and the stop becomes a phantom line; only a half line or a bare CR
  // before it made the CR end a line instead.
  Bytes old_resync(6, 0x00);
  old_resync.push_back('\r');
  const Bytes stop = BinaryRequest().setSpeed(0, 0).encode();
  old_resync.insert(old_resync.end(), stop.begin(), stop.end());
  for (ParserState state : kAllStates) {
    Robot r;
    r.feed("D,300,-300\r");
    r.fw.leaveParserIn(state);
    r.feed(old_resync);
    const bool line_was_open = state == ParserState::mid_line || state == ParserState::after_cr;
    EXPECT_EQ(r.driving(), !line_was_open) << toString(state);
  }
}

TEST(Firmware, TheBinaryStopAloneFailsAfterABareCrOnly) {
  for (ParserState state : {ParserState::idle, ParserState::binary}) {
    Robot r;
    r.feed("D,300,-300\r");
    r.fw.leaveParserIn(state);
    r.feed(BinaryRequest().setSpeed(0, 0).encode());
    EXPECT_FALSE(r.driving()) << toString(state);
  }
  Robot r;
  r.feed("D,300,-300\r");
  r.fw.leaveParserIn(ParserState::after_cr);
  r.feed(BinaryRequest().setSpeed(0, 0).encode());
  EXPECT_TRUE(r.driving());
}

TEST(Firmware, ASetterWaitingForArgumentsSwallowsTheNextBytes) {
  Robot r;
  r.feed(Bytes{0xBC, 0x2C});  // -'D' with 1 of 4 argument bytes
  EXPECT_EQ(r.fw.parserState(), ParserState::binary_args);
  r.feed("V\r");  // 'V', CR, and one more byte complete the arguments
  EXPECT_EQ(r.fw.parserState(), ParserState::binary_args);
  r.feed(Bytes{0x00});
  EXPECT_EQ(r.fw.parserState(), ParserState::binary);
  // left = 0x562C ('V' high, 0x2C low), clamped to 1000; right = 0x000D (the CR).
  EXPECT_EQ(r.body.leftCommand(), 1000);
  EXPECT_EQ(r.body.rightCommand(), 13);
  EXPECT_TRUE(r.replies().empty());
}

TEST(Firmware, EEchoesTheLastDAsParsedEvenAfterS) {
  Robot r;
  r.feed("D,1500,-40\r");
  EXPECT_EQ(r.body.leftCommand(), 1000);  // the motor library clamps
  r.feed("S\r");
  EXPECT_EQ(r.body.leftCommand(), 0);
  r.replies();
  r.feed("E\r");
  EXPECT_EQ(r.replies(), "e,1500,-40\r\n");
  r.feed(Bytes{0xBB, 0x00});  // binary -'E' reads the same variables
  const std::string e = r.replies();
  ASSERT_EQ(e.size(), 4U);
  EXPECT_EQ(readInt16(reinterpret_cast<const std::uint8_t*>(e.data())), 1500);
  r.feed("D,200\r");  // a missing argument keeps its previous value
  r.replies();
  r.feed("E\r");
  EXPECT_EQ(r.replies(), "e,200,-40\r\n");
}

TEST(Firmware, PWithMissingArgumentsKeepsThePreviousCounters) {
  Robot r;
  r.feed("P,120,-7\r");
  r.feed("P,5\r");
  r.replies();
  r.feed("Q\r");
  EXPECT_EQ(r.replies(), "q,5,-7\r\n");
}

TEST(Firmware, BinaryFloorSensorsAreTenBytes) {
  Robot r;
  r.feed(Bytes{binaryCommandByte('M'), 0x00});
  EXPECT_EQ(r.replies().size(), 10U);
}

TEST(Firmware, ResetPrintsTheSelectorThenTheBannerAndForgetsTheSpeed) {
  Robot r;
  r.feed("D,300,300\r");
  r.replies();
  r.feed("R\r");
  const std::string out = r.replies();
  EXPECT_EQ(out.rfind("r\r\nSelector pos 3\r\n\f\aWELCOME to the SerCom protocol on e-Puck\r\n", 0), 0U) << out;
  EXPECT_FALSE(r.driving());
  r.feed("E\r");
  EXPECT_EQ(r.replies(), "e,0,0\r\n");
}

TEST(Firmware, TheRemoteControlChangesSpeedsWithoutAMessage) {
  Robot r;
  r.fw.remoteControl(600, 600, r.out);
  EXPECT_TRUE(r.driving());
  EXPECT_TRUE(r.replies().empty());
  r.feed("E\r");
  EXPECT_EQ(r.replies(), "e,600,600\r\n");
}

/// The motor watchdog on its own clock: the test says what time it is.
TEST(Firmware, TheMotorWatchdogStopsTheWheelsAfterItsTimeoutOfSilence) {
  EpuckBody body;
  EpuckFirmware fw(body, true);
  FirmwareOutput out;
  auto send = [&](const std::string& s) {
    for (char c : s) fw.feed(static_cast<std::uint8_t>(c), out);
  };
  auto replies = [&] {
    std::string s;
    for (const auto& c : out.replies) s.append(c.bytes.begin(), c.bytes.end());
    out.clear();
    return s;
  };
  using std::chrono::milliseconds;
  const auto t0 = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  send("#\r");
  EXPECT_EQ(replies(), "#,MP,2,31\r\n") << "version 2: the watchdog";
  send("D,300,300\r");
  replies();
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(5000), out)) << "disarmed: never";
  send("#,W,500\r");
  EXPECT_EQ(replies(), "#,w,500\r\n");
  EXPECT_FALSE(fw.checkWatchdog(t0, out));  // the silence starts
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(499), out));
  send("Q\r");  // any complete command restarts it
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(600), out));
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(1099), out));
  EXPECT_EQ(body.leftCommand(), 300);
  EXPECT_TRUE(fw.checkWatchdog(t0 + milliseconds(1100), out));
  EXPECT_EQ(body.leftCommand(), 0);
  EXPECT_EQ(body.rightCommand(), 0);
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(1200), out)) << "once per silence";
  EXPECT_EQ(fw.watchdogStops(), 1U);
  replies();
  send("E\r");
  EXPECT_EQ(replies(), "e,300,300\r\n") << "like S: E echoes the last D";
  // Driving again, then disarmed: no more stops.
  send("D,200,200\r");
  send("#,W,0\r");
  EXPECT_NE(replies().find("#,w,0\r\n"), std::string::npos);
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(10000), out));
  EXPECT_EQ(body.leftCommand(), 200);
  // A reset disarms it too.
  send("#,W,100\r");
  send("R\r");
  EXPECT_FALSE(fw.checkWatchdog(t0 + milliseconds(20000), out));
  EXPECT_EQ(fw.watchdogMs(), 0);
}

TEST(Firmware, StockFirmwareHasNoWatchdog) {
  EpuckBody body;
  EpuckFirmware fw(body, false);
  FirmwareOutput out;
  for (char c : std::string("#,W,500\r")) fw.feed(static_cast<std::uint8_t>(c), out);
  std::string s;
  for (const auto& c : out.replies) s.append(c.bytes.begin(), c.bytes.end());
  EXPECT_EQ(s, "z,Command not found\r\n");
  EXPECT_EQ(fw.watchdogMs(), 0);
}

}  // namespace
}  // namespace morepucks::comm
