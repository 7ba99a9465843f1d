// SPDX-License-Identifier: GPL-3.0-or-later
// Codec of the e-puck "BTcom / advanced sercom" serial protocol (ASCII and binary modes) and of the
// MORE-pucks streaming extension. Pure functions and small value types: no I/O, no clocks.
// Byte layouts and their sources are documented in docs/protocol.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "morepucks/model/error.hpp"

namespace morepucks::comm {

/// A reply from the robot violates the protocol (wrong length, malformed line ...).
class ProtocolError : public Error {
 public:
  using Error::Error;
};

/// A serial port could not be opened or configured.
class PortError : public Error {
 public:
  using Error::Error;
};

/// Binary-mode command byte of a letter: the letter negated as a signed char ('D' -> 0xBC).
constexpr std::uint8_t binaryCommandByte(char letter) {
  return static_cast<std::uint8_t>(256 - static_cast<int>(static_cast<unsigned char>(letter)));
}

/// Sensor values a request can carry; every field is set only if the reply contained it.
struct SensorValues {
  std::optional<std::array<std::int16_t, 8>> proximity;      ///< N: offset-calibrated IR values
  std::optional<std::array<std::int16_t, 8>> ambient;        ///< O: ambient light
  std::optional<std::array<std::int16_t, 2>> speed_steps_s;  ///< E: last commanded speeds
  std::optional<std::array<std::int16_t, 2>> steps;          ///< Q: raw 16-bit step counters (l, r)
  std::optional<std::array<std::int16_t, 3>> accel;          ///< a: accelerometer x, y, z (ADC counts)
  std::optional<std::array<std::int16_t, 3>> microphone;     ///< u: microphone amplitudes
  std::optional<int> battery_raw;                            ///< b: raw value or ok flag (HW < 1.3)
  std::optional<int> selector;                               ///< C: selector 0..15
};

// ---- ASCII mode -------------------------------------------------------------------------------

namespace ascii {
/// One ASCII command line: the letter, ",arg" per argument, ended by a single CR (never CR LF, see
/// docs/protocol.md "first command lost"). @throws InvalidArgument for a letter outside 0x21..0x7E.
std::string command(char letter, const std::vector<int>& args = {});
inline std::string setSpeed(int left_steps_s, int right_steps_s) {
  return command('D', {left_steps_s, right_steps_s});
}
inline std::string getSpeed() {
  return command('E');
}
/// state: 0 off, 1 on, 2 toggle.
inline std::string setLed(int led, int state) {
  return command('L', {led, state});
}
inline std::string bodyLed(int state) {
  return command('B', {state});
}
inline std::string frontLed(int state) {
  return command('F', {state});
}
inline std::string proximity() {
  return command('N');
}
inline std::string ambient() {
  return command('O');
}
inline std::string setStepCounters(int left, int right) {
  return command('P', {left, right});
}
inline std::string getStepCounters() {
  return command('Q');
}
inline std::string stop() {
  return command('S');
}
inline std::string version() {
  return command('V');
}
inline std::string accelerometer() {
  return command('A');
}
inline std::string selector() {
  return command('C');
}
inline std::string reset() {
  return command('R');
}
/// Lower-case b: battery (GCtronic 1.2.2 / e-puck2 only; others answer z,Command not found).
inline std::string battery() {
  return command('b');
}
/// IR calibration (keep objects away); two reply lines, the second when done (takes a while).
inline std::string calibrateProximity() {
  return command('K');
}
}  // namespace ascii

/// The stop that works whatever state the firmware's parser is in (docs/protocol.md, "How the
/// firmware reads bytes"): six 0x00 complete a binary setter's missing argument bytes and close an
/// open binary sequence (at top level they are ignored), a CR ends a half-received text line (or
/// enters text mode), and the text command "S\r" then stops the wheels. A binary stop must never
/// follow a bare CR: the firmware would take it as the first letter of a text line. The robot
/// answers with at most one line for the stray state, then "s".
std::vector<std::uint8_t> stopFromAnyState();

/// The stop the link and the guardian send (docs/protocol.md §4.4): stopFromAnyState() followed by
/// the binary speed command 0/0 (`BC 00 00 00 00 00`, 15 bytes in all). `S` zeroes the motors but
/// leaves the speed that `E` echoes at the last `D`; the trailing 0/0 makes `E` report the stop, so
/// a later `E` reply can confirm it. The `S` line leaves the parser at top level, where the binary
/// command is read as binary.
std::vector<std::uint8_t> stopSequence();
/// stopSequence() then the text query `E\r`: the robot's `e,0,0` reply confirms the stop (the bytes
/// run in order). What the link's stop() and the guardian repeat until the robot answers.
std::vector<std::uint8_t> confirmedStopSequence();

/// Splits a byte stream into lines ended by CR, LF or CR LF (empty lines are dropped). Lines
/// longer than max_line bytes are discarded and counted as overflows. Not thread-safe.
class LineSplitter {
 public:
  explicit LineSplitter(std::size_t max_line = 256) : max_line_(max_line) {}
  /// Appends complete lines (without terminators) to `out`.
  void feed(const std::uint8_t* data, std::size_t size, std::vector<std::string>& out);
  std::size_t pendingBytes() const { return partial_.size(); }
  const std::string& partial() const { return partial_; }
  std::size_t overflows() const { return overflows_; }
  /// True if the last byte fed was a CR (its LF may still follow).
  bool lastWasCr() const { return last_cr_; }
  void reset() {
    partial_.clear();
    discarding_ = false;
    last_cr_ = false;
  }

 private:
  std::size_t max_line_;
  std::string partial_;
  bool discarding_ = false;
  bool last_cr_ = false;
  std::size_t overflows_ = 0;
};

enum class LineStatus {
  ok,            ///< starts with the expected letter; values parsed
  not_found,     ///< "z,Command not found"
  wrong_letter,  ///< some other reply (desynchronised)
  malformed,     ///< expected letter but the values do not parse / wrong count
};

struct AsciiReply {
  LineStatus status = LineStatus::malformed;
  char letter = 0;
  std::vector<int> values;  ///< the comma-separated integers after the letter
  std::string text;         ///< everything after "x," (for V: the version text)
};

/// Parses one reply line to a command with letter `command` (reply letter = lower case).
/// expected_values < 0: any number of integers (or free text, for V). For `b` (battery) the
/// "raw (pct%)" form is accepted. Never throws.
AsciiReply parseAsciiLine(std::string_view line, char command, int expected_values = -1);

/// Fills `values` from a parsed ASCII reply to `command` (A, C, E, N, O, Q, b). Returns false if the
/// reply does not carry values for that command.
bool storeAsciiValues(char command, const AsciiReply& reply, SensorValues& values);

/// True if `line` is the second line of a V reply ("HW version: XXXX").
bool isHardwareVersionLine(std::string_view line);

// ---- binary mode ------------------------------------------------------------------------------

enum class Getter : std::uint8_t { speed, proximity, ambient, steps, accel, microphone, battery };

/// Firmware that speaks this protocol (FS §2), recognised from the V reply.
enum class FirmwareVariant { unknown, btcom, gctronic, webots, epuck2 };
const char* toString(FirmwareVariant v);
/// Recognises the variant from the V reply text ("Version 1.2.2 August 2008 GCtronic" ...).
FirmwareVariant detectFirmware(std::string_view version_text);
/// Whether the variant answers binary getter `g` with replyBytes(g) bytes (FS §4.2, §4.3): the
/// battery exists only on GCtronic and e-puck2 firmware; an unknown variant gets everything but
/// the battery. A getter a firmware ignores returns no bytes and would desynchronise the link.
bool supportsGetter(FirmwareVariant v, Getter g);

/// Reply size in bytes of one binary getter (e-puck 1 firmware, docs/protocol.md §binary).
std::size_t replyBytes(Getter g);
/// Command byte of one binary getter.
std::uint8_t getterByte(Getter g);

/// A binary request: setters (acting immediately) and getters (answered after the 0x00
/// terminator, concatenated in request order). Arguments are little-endian int16.
class BinaryRequest {
 public:
  /// -'D' left right (steps/s). @throws InvalidArgument outside int16.
  BinaryRequest& setSpeed(int left_steps_s, int right_steps_s);
  /// -'L' led state; led 8 = body, 9 = front. @throws InvalidArgument outside 0..255.
  BinaryRequest& setLed(int led, int state);
  /// -'P' sets the step counters. @throws InvalidArgument outside int16.
  BinaryRequest& setStepCounters(int left, int right);
  BinaryRequest& get(Getter g);
  BinaryRequest& getSpeed() { return get(Getter::speed); }
  BinaryRequest& getProximity() { return get(Getter::proximity); }
  BinaryRequest& getAmbient() { return get(Getter::ambient); }
  BinaryRequest& getStepCounters() { return get(Getter::steps); }
  BinaryRequest& getAccelerometer() { return get(Getter::accel); }
  BinaryRequest& getMicrophones() { return get(Getter::microphone); }
  BinaryRequest& getBattery() { return get(Getter::battery); }

  /// The bytes to send, ending with the 0x00 terminator.
  std::vector<std::uint8_t> encode() const;
  /// Exact number of reply bytes the robot sends back.
  std::size_t replyLength() const;
  const std::vector<Getter>& getters() const { return getters_; }
  bool empty() const { return body_.empty(); }

 private:
  std::vector<std::uint8_t> body_;
  std::vector<Getter> getters_;
};

/// Decodes the reply to `request`. @throws ProtocolError if size != request.replyLength().
SensorValues decodeBinaryReply(const BinaryRequest& request, const std::uint8_t* data, std::size_t size);

/// Appends `v` little-endian.
void appendInt16(std::vector<std::uint8_t>& out, std::int16_t v);
std::int16_t readInt16(const std::uint8_t* p);

// ---- MORE-pucks streaming extension (docs/protocol.md §extension) -----------------------------

namespace stream {
/// Sensor bits of a subscription mask.
enum Mask : unsigned { proximity = 1U, steps = 2U, ambient = 4U, speed = 8U, accel = 16U };
constexpr unsigned kAllSensors = proximity | steps | ambient | speed | accel;
/// Capability query "#\r". Extended firmware replies "#,MP,<version>,<mask>"; stock firmware
/// replies "z,Command not found".
std::string capabilityQuery();
/// Subscribe "#,S,<mask>,<period_ms>\r"; confirmed by "#,s,<mask>,<period_ms>". mask 0 = stop.
std::string subscribe(unsigned mask, int period_ms);

/// Extension version 2 adds the motor watchdog.
inline constexpr int kWatchdogVersion = 2;
/// Arm the motor watchdog "#,W,<timeout_ms>\r" (0 disarms); confirmed by "#,w,<timeout_ms>". An
/// armed robot stops its wheels when no complete command has arrived for timeout_ms.
std::string armWatchdog(int timeout_ms);
/// True if `line` confirms the watchdog with exactly `timeout_ms`.
bool isWatchdogConfirmation(std::string_view line, int timeout_ms);

struct Capability {
  int version = 0;
  unsigned mask = 0;
};
/// Parses the capability reply; nullopt for anything else (stock firmware).
std::optional<Capability> parseCapability(std::string_view line);
/// True if `line` confirms a subscription to `mask` (any period).
bool isSubscribeConfirmation(std::string_view line, unsigned mask);

/// An unsolicited frame "!<letter>,<values>" where letter is the lower-case getter letter
/// (n, q, o, e, a). Returns false for anything else.
bool isStreamFrame(std::string_view line);
/// Stores the values of a stream frame. Returns false if malformed.
bool parseStreamFrame(std::string_view line, SensorValues& values);
/// Formats a stream frame (used by the emulator): "!<letter>,v0,...\r\n".
std::string formatStreamFrame(char letter, const std::vector<int>& values);
}  // namespace stream

// ---- incremental reply reader used by the link -------------------------------------------------

/// Routes incoming bytes according to what the link is waiting for: an exact number of binary
/// bytes, ASCII lines, or nothing. Stream frames ("!...") are recognised whenever lines are being
/// read. Not thread-safe; never throws on any input.
class ReplyReader {
 public:
  struct Event {
    enum class Kind { binary_reply, line, stream_frame, unexpected_line };
    Kind kind;
    std::vector<std::uint8_t> bytes;  ///< binary_reply
    std::string line;                 ///< line kinds
  };

  /// Wait for exactly n raw bytes (n > 0); line bytes already buffered are reinterpreted as raw. If
  /// the last line ended with CR, a directly following LF is dropped (it belongs to the line).
  void expectBinary(std::size_t n);
  /// Wait for ASCII lines (reply lines become Kind::line).
  void expectLines();
  /// Idle: any complete line is Kind::unexpected_line (except stream frames).
  void expectNothing();
  void feed(const std::uint8_t* data, std::size_t size, std::vector<Event>& out);
  /// Drops buffered bytes (after a resync).
  void clear();
  std::size_t bufferedBytes() const { return raw_.size() + lines_.pendingBytes(); }

 private:
  enum class Mode { idle, lines, binary } mode_ = Mode::idle;
  std::size_t binary_needed_ = 0;
  bool skip_lf_ = false;  // the robot ends lines with CR LF: an LF right after a CR is not data
  std::vector<std::uint8_t> raw_;
  LineSplitter lines_;
};

/// Readable form of bytes for logs: printable ASCII as is, others as \xHH.
std::string escapeBytes(const std::uint8_t* data, std::size_t size);
inline std::string escapeBytes(const std::string& s) {
  return escapeBytes(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

}  // namespace morepucks::comm
