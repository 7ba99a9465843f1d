// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck 2's Wi-Fi packets (see wifi_codec.hpp); layouts in docs/protocol.md §10.2.
#include "morepucks/comm/wifi_codec.hpp"

#include <cstring>

#include "morepucks/comm/codec.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::comm::wifi {
namespace {

bool inInt16(int v) {
  return v >= -32768 && v <= 32767;
}

/// Little-endian writes and reads, one field after the other.
struct Out {
  std::vector<std::uint8_t> b;
  void u8(std::uint8_t v) { b.push_back(v); }
  void u16(std::uint16_t v) {
    b.push_back(static_cast<std::uint8_t>(v & 0xFFU));
    b.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  void f32(float f) {
    std::uint32_t u = 0;
    std::memcpy(&u, &f, sizeof u);
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
  }
};

struct In {
  const std::uint8_t* p;
  std::uint8_t u8() { return *p++; }
  std::uint16_t u16() {
    const auto v = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
    p += 2;
    return v;
  }
  std::int16_t i16() { return static_cast<std::int16_t>(u16()); }
  float f32() {
    const std::uint32_t u = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                            (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
    p += 4;
    float f = 0.0F;
    std::memcpy(&f, &u, sizeof f);
    return f;
  }
};

std::size_t payloadBytes(std::uint8_t id) {
  switch (id) {
    case kImageId: return kImageBytes;
    case kSensorsId: return kSensorBytes;
    case kEmptyId: return 0;
    default: return static_cast<std::size_t>(-1);
  }
}

}  // namespace

bool Command::operator==(const Command& o) const {
  return encodeCommand(*this) == encodeCommand(o);
}

std::array<std::uint8_t, kCommandBytes> encodeCommand(const Command& c) {
  MOREPUCKS_THROW_UNLESS(inInt16(c.left) && inInt16(c.right), "Wi-Fi wheel speeds must fit int16");
  std::array<std::uint8_t, kCommandBytes> b{};
  b[0] = kCommandId;
  b[1] = static_cast<std::uint8_t>((c.image_stream ? 1U : 0U) | (c.sensor_stream ? 2U : 0U));
  b[2] = static_cast<std::uint8_t>((c.calibrate_ir ? 1U : 0U) | (c.obstacle_avoidance ? 2U : 0U) |
                                   (c.set_steps ? 4U : 0U));
  const auto l = static_cast<std::uint16_t>(static_cast<std::int16_t>(c.left));
  const auto r = static_cast<std::uint16_t>(static_cast<std::int16_t>(c.right));
  b[3] = static_cast<std::uint8_t>(l & 0xFFU);
  b[4] = static_cast<std::uint8_t>(l >> 8);
  b[5] = static_cast<std::uint8_t>(r & 0xFFU);
  b[6] = static_cast<std::uint8_t>(r >> 8);
  b[7] = c.small_leds;
  for (std::size_t i = 0; i < c.rgb.size(); ++i) b[8 + i] = c.rgb[i];
  b[20] = c.sound;
  return b;
}

std::optional<Command> decodeCommand(const std::uint8_t* bytes, std::size_t size) {
  if (size < kCommandBytes || bytes[0] != kCommandId) return std::nullopt;
  Command c;
  c.image_stream = (bytes[1] & 1U) != 0;
  c.sensor_stream = (bytes[1] & 2U) != 0;
  c.calibrate_ir = (bytes[2] & 1U) != 0;
  c.obstacle_avoidance = (bytes[2] & 2U) != 0;
  c.set_steps = (bytes[2] & 4U) != 0;
  c.left = static_cast<std::int16_t>(bytes[3] | (bytes[4] << 8));
  c.right = static_cast<std::int16_t>(bytes[5] | (bytes[6] << 8));
  c.small_leds = bytes[7];
  for (std::size_t i = 0; i < c.rgb.size(); ++i) c.rgb[i] = bytes[8 + i];
  c.sound = bytes[20];
  return c;
}

std::vector<std::uint8_t> encodeSensors(const Sensors& s) {
  Out o;
  for (auto v : s.accel) o.u16(static_cast<std::uint16_t>(v));
  o.f32(s.accel_magnitude);
  o.f32(s.orientation_deg);
  o.f32(s.inclination_deg);
  for (auto v : s.gyro) o.u16(static_cast<std::uint16_t>(v));
  for (auto v : s.magnetometer_ut) o.f32(v);
  o.u8(static_cast<std::uint8_t>(s.temperature_c));
  for (auto v : s.proximity) o.u16(v);
  for (auto v : s.ambient) o.u16(v);
  o.u16(s.tof_mm);
  for (auto v : s.microphone) o.u16(v);
  for (auto v : s.steps) o.u16(static_cast<std::uint16_t>(v));
  o.u16(s.battery_raw);
  o.u8(s.sd_card);
  for (auto v : s.rc5) o.u8(v);
  o.u8(s.selector);
  for (auto v : s.ground_proximity) o.u16(v);
  for (auto v : s.ground_ambient) o.u16(v);
  o.u8(s.button);
  o.u8(0);  // spare
  return o.b;
}

Sensors decodeSensors(const std::uint8_t* bytes, std::size_t size) {
  if (size != kSensorBytes) {
    throw ProtocolError("Wi-Fi sensor packet of " + std::to_string(size) + " bytes (expected 104)");
  }
  In in{bytes};
  Sensors s;
  for (auto& v : s.accel) v = in.i16();
  s.accel_magnitude = in.f32();
  s.orientation_deg = in.f32();
  s.inclination_deg = in.f32();
  for (auto& v : s.gyro) v = in.i16();
  for (auto& v : s.magnetometer_ut) v = in.f32();
  s.temperature_c = static_cast<std::int8_t>(in.u8());
  for (auto& v : s.proximity) v = in.u16();
  for (auto& v : s.ambient) v = in.u16();
  s.tof_mm = in.u16();
  for (auto& v : s.microphone) v = in.u16();
  for (auto& v : s.steps) v = in.i16();
  s.battery_raw = in.u16();
  s.sd_card = in.u8();
  for (auto& v : s.rc5) v = in.u8();
  s.selector = in.u8();
  for (auto& v : s.ground_proximity) v = in.u16();
  for (auto& v : s.ground_ambient) v = in.u16();
  s.button = in.u8();
  return s;
}

bool PacketReader::feed(const std::uint8_t* data, std::size_t size, std::vector<Packet>& out) {
  buf_.insert(buf_.end(), data, data + size);
  std::size_t at = 0;
  while (at < buf_.size()) {
    const std::size_t need = payloadBytes(buf_[at]);
    if (need == static_cast<std::size_t>(-1)) {
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(at));
      return false;
    }
    if (buf_.size() - at < need + 1) break;
    Packet p;
    p.id = buf_[at];
    p.payload.assign(buf_.begin() + static_cast<std::ptrdiff_t>(at + 1),
                     buf_.begin() + static_cast<std::ptrdiff_t>(at + 1 + need));
    out.push_back(std::move(p));
    at += need + 1;
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(at));
  return true;
}

void PacketReader::clear() {
  buf_.clear();
}

std::optional<std::pair<std::string, int>> parseTcpPort(const std::string& port) {
  const std::string scheme = "tcp://";
  if (port.rfind(scheme, 0) != 0) return std::nullopt;
  std::string rest = port.substr(scheme.size());
  int number = kDefaultPort;
  const auto colon = rest.rfind(':');
  if (colon != std::string::npos) {
    const std::string digits = rest.substr(colon + 1);
    if (digits.empty() || digits.size() > 5 || digits.find_first_not_of("0123456789") != std::string::npos) {
      return std::nullopt;
    }
    number = std::stoi(digits);
    if (number < 1 || number > 65535) return std::nullopt;
    rest = rest.substr(0, colon);
  }
  if (rest.empty()) return std::nullopt;
  return std::make_pair(rest, number);
}

}  // namespace morepucks::comm::wifi
