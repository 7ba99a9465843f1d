// SPDX-License-Identifier: GPL-3.0-or-later
// Codec of the e-puck 2's Wi-Fi protocol (docs/protocol.md §10.2): the PC's 21-byte command packet
// (0x80), the robot's packets told apart by their first byte (0x01 image, 0x02 sensors, 0x03 empty),
// and a reader that splits the robot's TCP stream into packets. Pure: no I/O, no clocks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace morepucks::comm::wifi {

inline constexpr int kDefaultPort = 1000;  ///< the robot's TCP server
inline constexpr std::uint8_t kCommandId = 0x80;
inline constexpr std::uint8_t kImageId = 0x01;
inline constexpr std::uint8_t kSensorsId = 0x02;
inline constexpr std::uint8_t kEmptyId = 0x03;
inline constexpr std::size_t kCommandBytes = 21;   ///< with the id
inline constexpr std::size_t kSensorBytes = 104;   ///< after the id
inline constexpr std::size_t kImageBytes = 38400;  ///< after the id: 160 x 120 RGB565, high byte first

/// The PC's command (§10.2.2). The robot re-applies the last one on every cycle.
struct Command {
  bool image_stream = false;        ///< request bit 0
  bool sensor_stream = true;        ///< request bit 1
  bool calibrate_ir = false;        ///< settings bit 0 (one-shot: clear it in the next packet)
  bool obstacle_avoidance = false;  ///< settings bit 1
  bool set_steps = false;           ///< settings bit 2: left/right are step counter values, not speeds
  int left = 0;                     ///< steps/s (the firmware clamps to +-1100), or a counter value
  int right = 0;
  std::uint8_t small_leds = 0;         ///< bit 0 LED1, 1 LED3, 2 LED5, 3 LED7, 4 body, 5 front
  std::array<std::uint8_t, 12> rgb{};  ///< LED2, LED4, LED6, LED8 x (r, g, b), 0..100 %
  std::uint8_t sound = 0;              ///< one-shot bits (§10.2.2)
  bool operator==(const Command& o) const;
};

/// The 21 bytes of `c`. @throws InvalidArgument for left/right outside int16.
std::array<std::uint8_t, kCommandBytes> encodeCommand(const Command& c);
/// The command in 21 bytes; nullopt unless it starts with 0x80.
std::optional<Command> decodeCommand(const std::uint8_t* bytes, std::size_t size);

/// The sensor packet's fields (§10.2.4), in its units.
struct Sensors {
  std::array<std::int16_t, 3> accel{};  ///< raw, offset removed
  float accel_magnitude = 0.0F;
  float orientation_deg = 0.0F;
  float inclination_deg = 0.0F;
  std::array<std::int16_t, 3> gyro{};
  std::array<float, 3> magnetometer_ut{};
  std::int8_t temperature_c = 0;
  std::array<std::uint16_t, 8> proximity{};
  std::array<std::uint16_t, 8> ambient{};
  std::uint16_t tof_mm = 0;
  std::array<std::uint16_t, 4> microphone{};
  std::array<std::int16_t, 2> steps{};  ///< low 16 bits of the counters (left, right)
  std::uint16_t battery_raw = 0;
  std::uint8_t sd_card = 0;
  std::array<std::uint8_t, 3> rc5{};  ///< check, address, data
  std::uint8_t selector = 0;
  std::array<std::uint16_t, 3> ground_proximity{};
  std::array<std::uint16_t, 3> ground_ambient{};
  std::uint8_t button = 0;
};

/// The 104 bytes after the id. (Used by the emulator; the decoder is the oracle's other half.)
std::vector<std::uint8_t> encodeSensors(const Sensors& s);
/// @throws ProtocolError unless size == kSensorBytes.
Sensors decodeSensors(const std::uint8_t* bytes, std::size_t size);

/// Splits the robot's stream into packets. Never throws; an unknown first byte is an error (the
/// stream has no other framing, so nothing after it can be trusted).
class PacketReader {
 public:
  struct Packet {
    std::uint8_t id = 0;
    std::vector<std::uint8_t> payload;
  };
  /// Appends complete packets to `out`; false (and stops) at a byte that starts no packet.
  bool feed(const std::uint8_t* data, std::size_t size, std::vector<Packet>& out);
  void clear();
  std::size_t bufferedBytes() const { return buf_.size(); }

 private:
  std::vector<std::uint8_t> buf_;
};

/// "tcp://HOST[:PORT]" → host and port (kDefaultPort); nullopt for anything else.
std::optional<std::pair<std::string, int>> parseTcpPort(const std::string& port);

}  // namespace morepucks::comm::wifi
