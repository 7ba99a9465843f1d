// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the e-puck 2's Wi-Fi codec (comm::wifi): the robot's stream split into
// packets by PacketReader in input-driven fragments, every sensor packet decoded, and any 21 bytes
// decoded as a command. Invariants: a packet's payload has its id's length, a decoded sensor packet
// re-encodes to its bytes, a decoded command re-encodes to its bytes but the request and settings
// bits the firmware ignores, and nothing throws but ProtocolError for a wrong length.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "morepucks/comm/codec.hpp"
#include "morepucks/comm/wifi_codec.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  using namespace morepucks::comm;
  if (size < 1) return 0;
  const std::size_t fragment = 1 + data[0] % 64;
  wifi::PacketReader reader;
  std::vector<wifi::PacketReader::Packet> packets;
  bool in_step = true;
  for (std::size_t at = 1; at < size && in_step; at += fragment) {
    in_step = reader.feed(data + at, std::min(fragment, size - at), packets);
  }
  for (const auto& p : packets) {
    const std::size_t want = p.id == wifi::kImageId     ? wifi::kImageBytes
                             : p.id == wifi::kSensorsId ? wifi::kSensorBytes
                                                        : 0;
    fuzz::check(p.id == wifi::kImageId || p.id == wifi::kSensorsId || p.id == wifi::kEmptyId);
    fuzz::check(p.payload.size() == want);
    if (p.id == wifi::kSensorsId) {
      const wifi::Sensors s = wifi::decodeSensors(p.payload.data(), p.payload.size());
      std::vector<std::uint8_t> back = wifi::encodeSensors(s);
      back[103] = p.payload[103];  // the spare byte is written as 0
      fuzz::check(back == p.payload);
    }
  }
  try {
    (void)wifi::decodeSensors(data, size);
    fuzz::check(size == wifi::kSensorBytes);
  } catch (const ProtocolError&) {
    fuzz::check(size != wifi::kSensorBytes);
  }
  if (size >= 1 + wifi::kCommandBytes) {
    if (const auto c = wifi::decodeCommand(data + 1, wifi::kCommandBytes)) {
      const auto b = wifi::encodeCommand(*c);
      fuzz::check(b[0] == 0x80 && (b[1] & ~3U) == 0 && (b[2] & ~7U) == 0);
      for (std::size_t i = 3; i < wifi::kCommandBytes; ++i) fuzz::check(b[i] == data[1 + i]);
    } else {
      fuzz::check(data[1] != wifi::kCommandId);
    }
  }
  return 0;
}
