// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for everything that parses bytes coming from a robot: the incremental
// ReplyReader (binary/line switching, CR LF handling), ASCII reply lines, binary replies, stream
// frames and the extension's negotiation replies. Invariants are checked with __builtin_trap:
// binary replies come only at the expected length, lines without CR or LF, values are stored only
// from lines that parse, stream frames only from stream lines, and after any input the reader
// reads a reply line that follows a line break whole (it resynchronises).
// Build and run: .ci/fuzz.sh (docs/testing.md, Fuzzing).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "morepucks/comm/codec.hpp"

using namespace morepucks::comm;

namespace {
void check(bool ok) {
  if (!ok) __builtin_trap();
}

BinaryRequest requestFromMask(std::uint8_t mask) {
  BinaryRequest r;
  const Getter all[] = {Getter::speed, Getter::proximity,  Getter::ambient, Getter::steps,
                        Getter::accel, Getter::microphone, Getter::battery};
  for (int i = 0; i < 7; ++i) {
    if (mask & (1U << i)) r.get(all[i]);
  }
  return r;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t mode = data[0];
  const std::uint8_t mask = data[1];
  const BinaryRequest req = requestFromMask(mask);
  data += 2;
  size -= 2;

  // 1. The incremental reader, fed in fragments whose sizes come from the input itself.
  ReplyReader reader;
  std::vector<ReplyReader::Event> events;
  std::size_t i = 0;
  int step = 0;
  while (i < size) {
    const std::size_t chunk = 1 + (data[i] % 17);
    const std::size_t n = std::min(chunk, size - i);
    switch ((mode >> (step % 4 * 2)) & 3U) {
      case 0: reader.expectNothing(); break;
      case 1: reader.expectLines(); break;
      case 2:
        if (req.replyLength() > 0) reader.expectBinary(req.replyLength());
        break;
      default: break;
    }
    reader.feed(data + i, n, events);
    i += n;
    ++step;
  }
  for (const auto& e : events) {
    if (e.kind == ReplyReader::Event::Kind::binary_reply) {
      check(e.bytes.size() == req.replyLength());
      const SensorValues v = decodeBinaryReply(req, e.bytes.data(), e.bytes.size());
      check(v.steps.has_value() == ((mask & 8U) != 0));
    } else {
      check(!e.line.empty());
      check(e.line.find('\r') == std::string::npos && e.line.find('\n') == std::string::npos);
      for (char c : std::string("ABCDEFLNOPQRSVb#")) {
        const AsciiReply r = parseAsciiLine(e.line, c, (mode & 1U) ? -1 : 2);
        SensorValues v;
        if (storeAsciiValues(c, r, v)) check(r.status == LineStatus::ok);
      }
      SensorValues sv;
      if (stream::parseStreamFrame(e.line, sv)) check(stream::isStreamFrame(e.line));
      (void)stream::parseCapability(e.line);
      (void)stream::isSubscribeConfirmation(e.line, mode & stream::kAllSensors);
      (void)isHardwareVersionLine(e.line);
      (void)escapeBytes(e.line);
    }
  }

  // Resynchronisation: whatever the input left in the reader, a line break and then a reply line
  // read as that line (what the link relies on after garbage on the radio).
  reader.expectLines();
  events.clear();
  const std::string good = "\r\nq,123,-45\r\n";
  reader.feed(reinterpret_cast<const std::uint8_t*>(good.data()), good.size(), events);
  check(!events.empty() && events.back().kind == ReplyReader::Event::Kind::line && events.back().line == "q,123,-45");
  SensorValues resync;
  check(storeAsciiValues('Q', parseAsciiLine(events.back().line, 'Q', 2), resync) && resync.steps &&
        (*resync.steps)[0] == 123 && (*resync.steps)[1] == -45);

  // 2. A whole buffer as one binary reply: exactly the expected length decodes, others throw.
  try {
    (void)decodeBinaryReply(req, data, size);
    check(size == req.replyLength());
  } catch (const ProtocolError&) {
    check(size != req.replyLength());
  }

  // 3. The whole buffer as one line.
  const std::string line(reinterpret_cast<const char*>(data), size);
  (void)parseAsciiLine(line, 'N', 8);
  (void)parseAsciiLine(line, 'b');
  (void)parseAsciiLine(line, 'V');
  SensorValues sv;
  (void)stream::parseStreamFrame(line, sv);
  return 0;
}
