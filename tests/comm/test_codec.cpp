// SPDX-License-Identifier: GPL-3.0-or-later
// Golden bytes of every command the codec implements (docs/protocol.md), and the reply parsers on
// garbage, truncated and fragmented input.
#include <gtest/gtest.h>

#include "morepucks/comm/codec.hpp"

#include "support/test_support.hpp"

namespace morepucks::comm {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(AsciiCodec, GoldenCommandBytes) {
  EXPECT_EQ(ascii::setSpeed(300, -300), "D,300,-300\r");
  EXPECT_EQ(ascii::getSpeed(), "E\r");
  EXPECT_EQ(ascii::setLed(3, 1), "L,3,1\r");
  EXPECT_EQ(ascii::bodyLed(2), "B,2\r");
  EXPECT_EQ(ascii::frontLed(0), "F,0\r");
  EXPECT_EQ(ascii::proximity(), "N\r");
  EXPECT_EQ(ascii::ambient(), "O\r");
  EXPECT_EQ(ascii::setStepCounters(0, 0), "P,0,0\r");
  EXPECT_EQ(ascii::getStepCounters(), "Q\r");
  EXPECT_EQ(ascii::stop(), "S\r");
  EXPECT_EQ(ascii::version(), "V\r");
  EXPECT_EQ(ascii::accelerometer(), "A\r");
  EXPECT_EQ(ascii::selector(), "C\r");
  EXPECT_EQ(ascii::reset(), "R\r");
  EXPECT_EQ(ascii::battery(), "b\r");
  EXPECT_EQ(ascii::calibrateProximity(), "K\r");
  // Never CR LF: the LF would start a phantom command on the robot (§5.2).
  EXPECT_EQ(ascii::command('D', {1, 2}).find('\n'), std::string::npos);
  MOREPUCKS_EXPECT_THROW_WITH(ascii::command('\xE4'), InvalidArgument, "printable");
}

TEST(AsciiCodec, ParsesRepliesOfEveryCommand) {
  SensorValues v;
  EXPECT_EQ(parseAsciiLine("d", 'D', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("l", 'L', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("b", 'B', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("f", 'F', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("p", 'P', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("s", 'S', 0).status, LineStatus::ok);
  EXPECT_EQ(parseAsciiLine("r", 'R', 0).status, LineStatus::ok);

  ASSERT_TRUE(storeAsciiValues('E', parseAsciiLine("e,300,-300", 'E', 2), v));
  EXPECT_EQ((*v.speed_steps_s)[0], 300);
  EXPECT_EQ((*v.speed_steps_s)[1], -300);
  ASSERT_TRUE(storeAsciiValues('N', parseAsciiLine("n,1,2,3,4,5,6,7,4095", 'N', 8), v));
  EXPECT_EQ((*v.proximity)[7], 4095);
  ASSERT_TRUE(storeAsciiValues('O', parseAsciiLine("o,3900,3901,3902,3903,3904,3905,3906,3907", 'O', 8), v));
  EXPECT_EQ((*v.ambient)[0], 3900);
  ASSERT_TRUE(storeAsciiValues('Q', parseAsciiLine("q,-32768,32767", 'Q', 2), v));
  EXPECT_EQ((*v.steps)[0], -32768);
  EXPECT_EQ((*v.steps)[1], 32767);
  ASSERT_TRUE(storeAsciiValues('A', parseAsciiLine("a,2001,2300,1890", 'A', 3), v));
  EXPECT_EQ((*v.accel)[2], 1890);
  ASSERT_TRUE(storeAsciiValues('C', parseAsciiLine("c,3", 'C', 1), v));
  EXPECT_EQ(*v.selector, 3);
  // Battery: both firmware forms.
  ASSERT_TRUE(storeAsciiValues('b', parseAsciiLine("b,1", 'b'), v));
  EXPECT_EQ(*v.battery_raw, 1);
  ASSERT_TRUE(storeAsciiValues('b', parseAsciiLine("b,3650 (87%)", 'b'), v));
  EXPECT_EQ(*v.battery_raw, 3650);

  const AsciiReply ver = parseAsciiLine("v,Version 1.2.2 August 2008 GCtronic", 'V');
  EXPECT_EQ(ver.status, LineStatus::ok);
  EXPECT_EQ(ver.text, "Version 1.2.2 August 2008 GCtronic");
  EXPECT_TRUE(isHardwareVersionLine("HW version: 1300"));
  EXPECT_FALSE(isHardwareVersionLine("v,Version 2.0.0 January 2008"));
}

TEST(AsciiCodec, RejectsGarbageAndWrongReplies) {
  SensorValues v;
  EXPECT_EQ(parseAsciiLine("z,Command not found", 'N').status, LineStatus::not_found);
  EXPECT_EQ(parseAsciiLine("q,1,2", 'N').status, LineStatus::wrong_letter);
  EXPECT_EQ(parseAsciiLine("n,1,2,3", 'N', 8).status, LineStatus::malformed);  // truncated
  EXPECT_EQ(parseAsciiLine("n,1,2,x,4,5,6,7,8", 'N', 8).status, LineStatus::malformed);
  EXPECT_EQ(parseAsciiLine("n1,2", 'N').status, LineStatus::malformed);
  EXPECT_EQ(parseAsciiLine("q,1,,2", 'Q').status, LineStatus::malformed);
  EXPECT_EQ(parseAsciiLine("", 'Q').status, LineStatus::malformed);
  EXPECT_FALSE(storeAsciiValues('C', parseAsciiLine("c,16", 'C', 1), v));
  EXPECT_FALSE(storeAsciiValues('b', parseAsciiLine("b,12 (87%", 'b'), v));
  EXPECT_FALSE(v.steps.has_value());
  EXPECT_FALSE(storeAsciiValues('Q', parseAsciiLine("q,1", 'Q'), v));  // one counter only
  EXPECT_FALSE(storeAsciiValues('Q', parseAsciiLine("q,1,2,3", 'Q'), v));
  EXPECT_FALSE(storeAsciiValues('Q', parseAsciiLine("q,99999999999,1", 'Q'), v));  // beyond 32 bits
}

TEST(AsciiCodec, TextCountersAre32BitWrappedTo16) {
  // e-puck2 prints its 32-bit motor positions; the link sees them as the 16-bit binary counters.
  SensorValues v;
  ASSERT_TRUE(storeAsciiValues('Q', parseAsciiLine("q,70000,-40000", 'Q', 2), v));
  EXPECT_EQ((*v.steps)[0], static_cast<std::int16_t>(70000 - 65536));
  EXPECT_EQ((*v.steps)[1], static_cast<std::int16_t>(-40000 + 65536));
  ASSERT_TRUE(storeAsciiValues('Q', parseAsciiLine("q,-2147483648,2147483647", 'Q', 2), v));
  EXPECT_EQ((*v.steps)[0], 0);
  EXPECT_EQ((*v.steps)[1], -1);
  ASSERT_TRUE(storeAsciiValues('E', parseAsciiLine("e,40000,-40000", 'E', 2), v));
  EXPECT_EQ((*v.speed_steps_s)[0], 32767);  // a speed echo saturates, it does not wrap
  EXPECT_EQ((*v.speed_steps_s)[1], -32768);
}

TEST(AsciiCodec, StopFromAnyStateEndsWithTheTextStop) {
  const std::vector<std::uint8_t> expected{0, 0, 0, 0, 0, 0, '\r', 'S', '\r'};
  EXPECT_EQ(stopFromAnyState(), expected);
}

TEST(LineSplitter, HandlesFragmentsMixedTerminatorsAndOverflow) {
  LineSplitter s(16);
  std::vector<std::string> lines;
  const std::string a = "q,1,2\r\nn,1";
  s.feed(reinterpret_cast<const std::uint8_t*>(a.data()), a.size(), lines);
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0], "q,1,2");
  EXPECT_EQ(s.partial(), "n,1");
  const std::string b = ",2\rx\n";
  s.feed(reinterpret_cast<const std::uint8_t*>(b.data()), b.size(), lines);
  ASSERT_EQ(lines.size(), 3U);
  EXPECT_EQ(lines[1], "n,1,2");
  EXPECT_EQ(lines[2], "x");
  const std::string c = "0123456789abcdefXYZ\r\nok\r\n";
  s.feed(reinterpret_cast<const std::uint8_t*>(c.data()), c.size(), lines);
  ASSERT_EQ(lines.size(), 4U);
  EXPECT_EQ(lines[3], "ok");
  EXPECT_EQ(s.overflows(), 1U);
}

TEST(BinaryCodec, GoldenCommandBytes) {
  EXPECT_EQ(binaryCommandByte('D'), 0xBC);
  // Fact sheet §4.2 worked example: D 300 -300 then the terminator.
  EXPECT_EQ(BinaryRequest().setSpeed(300, -300).encode(), (Bytes{0xBC, 0x2C, 0x01, 0xD4, 0xFE, 0x00}));
  EXPECT_EQ(BinaryRequest().setSpeed(0, 0).encode(), (Bytes{0xBC, 0, 0, 0, 0, 0x00}));
  EXPECT_EQ(BinaryRequest().getSpeed().encode(), (Bytes{0xBB, 0x00}));
  EXPECT_EQ(BinaryRequest().setLed(8, 1).encode(), (Bytes{0xB4, 0x08, 0x01, 0x00}));
  EXPECT_EQ(BinaryRequest().getProximity().encode(), (Bytes{0xB2, 0x00}));
  EXPECT_EQ(BinaryRequest().getAmbient().encode(), (Bytes{0xB1, 0x00}));
  EXPECT_EQ(BinaryRequest().getStepCounters().encode(), (Bytes{0xAF, 0x00}));
  EXPECT_EQ(BinaryRequest().setStepCounters(-1, 256).encode(), (Bytes{0xB0, 0xFF, 0xFF, 0x00, 0x01, 0x00}));
  EXPECT_EQ(BinaryRequest().getAccelerometer().encode(), (Bytes{0x9F, 0x00}));
  EXPECT_EQ(BinaryRequest().getMicrophones().encode(), (Bytes{0x8B, 0x00}));
  EXPECT_EQ(BinaryRequest().getBattery().encode(), (Bytes{0x9E, 0x00}));
  // §4.2: proximity + step counters in one sequence, 16 + 4 reply bytes.
  BinaryRequest r;
  r.setSpeed(100, 100).getProximity().getStepCounters();
  EXPECT_EQ(r.encode(), (Bytes{0xBC, 0x64, 0x00, 0x64, 0x00, 0xB2, 0xAF, 0x00}));
  EXPECT_EQ(r.replyLength(), 20U);
  EXPECT_EQ(BinaryRequest().setSpeed(1, 1).replyLength(), 0U);
  MOREPUCKS_EXPECT_THROW_WITH(BinaryRequest().setSpeed(40000, 0), InvalidArgument, "int16");
  MOREPUCKS_EXPECT_THROW_WITH(BinaryRequest().setLed(300, 0), InvalidArgument, "bytes");
}

TEST(BinaryCodec, DecodesLittleEndianReplies) {
  BinaryRequest r;
  r.getSpeed().getProximity().getStepCounters().getAccelerometer().getMicrophones().getBattery();
  ASSERT_EQ(r.replyLength(), 4U + 16U + 4U + 6U + 6U + 2U);
  Bytes reply;
  appendInt16(reply, 300);
  appendInt16(reply, -300);
  for (int i = 0; i < 8; ++i) appendInt16(reply, static_cast<std::int16_t>(100 * i));
  appendInt16(reply, -32768);
  appendInt16(reply, 32767);
  for (int v : {2048, 2048, 2848, 12, 15, 9}) appendInt16(reply, static_cast<std::int16_t>(v));
  appendInt16(reply, 3650);
  EXPECT_EQ(reply[0], 0x2C);  // low byte first
  EXPECT_EQ(reply[1], 0x01);
  const SensorValues v = decodeBinaryReply(r, reply.data(), reply.size());
  EXPECT_EQ((*v.speed_steps_s)[1], -300);
  EXPECT_EQ((*v.proximity)[7], 700);
  EXPECT_EQ((*v.steps)[0], -32768);
  EXPECT_EQ((*v.steps)[1], 32767);
  EXPECT_EQ((*v.accel)[2], 2848);
  EXPECT_EQ((*v.microphone)[1], 15);
  EXPECT_EQ(*v.battery_raw, 3650);
  // Truncated and over-long replies are protocol errors.
  MOREPUCKS_EXPECT_THROW_WITH(decodeBinaryReply(r, reply.data(), reply.size() - 1), ProtocolError, "expected 38");
  reply.push_back(0);
  MOREPUCKS_EXPECT_THROW_WITH(decodeBinaryReply(r, reply.data(), reply.size()), ProtocolError, "39 bytes");
}

TEST(FirmwareVariant, DetectedFromTheVersionLine) {
  EXPECT_EQ(detectFirmware("Version 2.0.0 January 2008"), FirmwareVariant::btcom);
  EXPECT_EQ(detectFirmware("Version 1.2.2 August 2008 GCtronic"), FirmwareVariant::gctronic);
  EXPECT_EQ(detectFirmware("Version 1.5.3 November 2016 (Webots)"), FirmwareVariant::webots);
  EXPECT_EQ(detectFirmware("Version 2.0 January 2018 GCtronic"), FirmwareVariant::epuck2);
  EXPECT_EQ(detectFirmware("Version 9"), FirmwareVariant::unknown);
  EXPECT_EQ(detectFirmware("hello"), FirmwareVariant::unknown);
  EXPECT_FALSE(supportsGetter(FirmwareVariant::btcom, Getter::battery));
  EXPECT_FALSE(supportsGetter(FirmwareVariant::unknown, Getter::battery));
  EXPECT_TRUE(supportsGetter(FirmwareVariant::gctronic, Getter::battery));
  EXPECT_TRUE(supportsGetter(FirmwareVariant::btcom, Getter::proximity));
}

TEST(StreamCodec, NegotiationAndFrames) {
  EXPECT_EQ(stream::capabilityQuery(), "#\r");
  EXPECT_EQ(stream::subscribe(stream::proximity | stream::steps, 20), "#,S,3,20\r");
  auto cap = stream::parseCapability("#,MP,1,31");
  ASSERT_TRUE(cap.has_value());
  EXPECT_EQ(cap->version, 1);
  EXPECT_EQ(cap->mask, 31U);
  EXPECT_FALSE(stream::parseCapability("z,Command not found").has_value());
  EXPECT_FALSE(stream::parseCapability("#,MP,x,1").has_value());
  EXPECT_TRUE(stream::isSubscribeConfirmation("#,s,3,20", 3));
  EXPECT_FALSE(stream::isSubscribeConfirmation("#,s,1,20", 3));
  EXPECT_EQ(stream::formatStreamFrame('q', {10, -20}), "!q,10,-20\r\n");
  SensorValues v;
  ASSERT_TRUE(stream::parseStreamFrame("!q,10,-20", v));
  EXPECT_EQ((*v.steps)[1], -20);
  ASSERT_TRUE(stream::parseStreamFrame("!n,1,2,3,4,5,6,7,8", v));
  EXPECT_EQ((*v.proximity)[0], 1);
  EXPECT_FALSE(stream::parseStreamFrame("!n,1,2", v));
  EXPECT_FALSE(stream::parseStreamFrame("!x,1", v));
  EXPECT_FALSE(stream::parseStreamFrame("q,1,2", v));
}

TEST(ReplyReader, BinaryThenLinesWithFragmentsAndStreamFrames) {
  ReplyReader rd;
  std::vector<ReplyReader::Event> ev;
  rd.expectBinary(4);
  const Bytes part1{0x01, 0x02};
  rd.feed(part1.data(), part1.size(), ev);
  EXPECT_TRUE(ev.empty());
  const std::string rest = "\x03\x04!q,1,2\r\nq,5";
  rd.feed(reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size(), ev);
  ASSERT_EQ(ev.size(), 2U);
  EXPECT_EQ(ev[0].kind, ReplyReader::Event::Kind::binary_reply);
  EXPECT_EQ(ev[0].bytes, (Bytes{1, 2, 3, 4}));
  EXPECT_EQ(ev[1].kind, ReplyReader::Event::Kind::stream_frame);
  EXPECT_EQ(ev[1].line, "!q,1,2");
  ev.clear();
  rd.expectLines();
  const std::string tail = ",6\r\n";
  rd.feed(reinterpret_cast<const std::uint8_t*>(tail.data()), tail.size(), ev);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].kind, ReplyReader::Event::Kind::line);
  EXPECT_EQ(ev[0].line, "q,5,6");
  ev.clear();
  rd.expectNothing();
  const std::string junk = "garbage\r\n";
  rd.feed(reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size(), ev);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].kind, ReplyReader::Event::Kind::unexpected_line);
}

TEST(ReplyReader, LfOfALineEndingIsNotTakenAsBinaryData) {
  ReplyReader rd;
  std::vector<ReplyReader::Event> ev;
  rd.expectLines();
  const std::string l = "q,1,2\r";
  rd.feed(reinterpret_cast<const std::uint8_t*>(l.data()), l.size(), ev);
  ASSERT_EQ(ev.size(), 1U);
  rd.expectBinary(2);  // the LF of "q,1,2\r\n" arrives after the switch
  const Bytes b{'\n', 0x0A, 0x0B};
  rd.feed(b.data(), b.size(), ev);
  ASSERT_EQ(ev.size(), 2U);
  EXPECT_EQ(ev[1].bytes, (Bytes{0x0A, 0x0B}));
}

TEST(ReplyReader, ByteAtATimeBinaryReply) {
  ReplyReader rd;
  std::vector<ReplyReader::Event> ev;
  rd.expectBinary(20);
  for (std::uint8_t i = 0; i < 20; ++i) rd.feed(&i, 1, ev);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0].bytes.size(), 20U);
  EXPECT_EQ(ev[0].bytes[19], 19);
  EXPECT_EQ(rd.bufferedBytes(), 0U);
}

TEST(Codec, EscapeBytes) {
  EXPECT_EQ(escapeBytes(std::string("q,1\r\n\xBC")), "q,1\\x0D\\x0A\\xBC");
}

}  // namespace
}  // namespace morepucks::comm
