// SPDX-License-Identifier: GPL-3.0-or-later
// The byte interpreter of the GCtronic e-puck firmware's main loop as its public source behaves
// (docs/protocol.md, "How the firmware reads bytes"): advanced sercom 1.2.2 on the e-puck 1, or
// advanced sercom v2 on the e-puck 2 (docs/protocol.md §10.3: +-1100 clamp, a silent R, 32-bit text
// counters, its version text, the all-sensors and all-actuators packets, the camera). The CR rule,
// binary setters acting as their argument bytes arrive, getters answered after the terminator, E
// echoing the last D as parsed, P keeping missing arguments — plus the MORE-pucks streaming
// extension when enabled. No clock and no I/O: the emulator feeds it the bytes its main
// loop reads and schedules what it answers; tests can drive it directly.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "morepucks/model/epuck_body.hpp"

namespace morepucks::comm {

/// Where the firmware's parser stands between two bytes.
enum class ParserState {
  idle,         ///< top level: 0x00 is ignored, a negative byte starts binary, any other byte text
  after_cr,     ///< text mode entered on a bare CR/LF: CR/LF are skipped, then the next byte,
                ///< whatever its value, is the first letter of a line
  mid_line,     ///< inside a text line, which runs to the next CR/LF
  binary,       ///< inside a binary sequence, which runs to its 0x00 terminator
  binary_args,  ///< a binary setter waits for its argument bytes
};
const char* toString(ParserState s);

/// Which robot's firmware: the e-puck 1 with GCtronic advanced sercom 1.2.2, or the e-puck 2 with
/// advanced sercom v2 (its main processor's Bluetooth/USB interpreter).
enum class FirmwareModel { epuck1, epuck2 };
/// "gctronic" (e-puck 1) or "epuck2", the names experiments and `emulate --variant` use.
const char* toString(FirmwareModel m);
std::optional<FirmwareModel> firmwareModelNamed(std::string_view name);
/// The speed clamp of a model's motor library: 1000 (e-puck 1) or 1100 steps/s (e-puck 2).
int maxSpeedSteps(FirmwareModel m);

/// What the firmware did for the bytes fed since the output was last cleared.
struct FirmwareOutput {
  struct Chunk {
    std::chrono::milliseconds pause_before{0};  ///< time the firmware is busy first (K, R)
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Chunk> replies;                   ///< in order
  std::vector<std::pair<int, int>> speeds_set;  ///< motor speeds applied (D, S, binary D, R), in order
  bool empty() const { return replies.empty() && speeds_set.empty(); }
  void clear() {
    replies.clear();
    speeds_set.clear();
  }
};

class EpuckFirmware {
 public:
  /// `body` (motors and step counters) must outlive the firmware; its geometry's speed clamp should
  /// be maxSpeedSteps(model).
  EpuckFirmware(EpuckBody& body, bool streaming_extension, FirmwareModel model = FirmwareModel::epuck1);
  FirmwareModel model() const { return model_; }

  /// One byte read by the main loop.
  void feed(std::uint8_t b, FirmwareOutput& out);
  ParserState parserState() const { return state_; }
  /// Puts the parser where a previous host could have left it: idle; after a bare CR; mid_line
  /// with a stray byte received (the line will be answered "z,Command not found"); binary with an
  /// open sequence; binary_args with -'D' and one of its four argument bytes received.
  void leaveParserIn(ParserState s);

  /// Wheel speeds set from outside the protocol (the RC5 TV remote): E then reports them. The
  /// e-puck 2's remote moves nothing over Bluetooth.
  void remoteControl(int left_steps_s, int right_steps_s, FirmwareOutput& out);
  /// What a previous host left: a D it sent before this connection (speeds and the E echo).
  void driveAsPreviousHost(int left_steps_s, int right_steps_s, FirmwareOutput& out);
  void setProximity(const std::array<std::int16_t, 8>& v) { proximity_ = v; }
  /// What N reports now.
  const std::array<std::int16_t, 8>& proximity() const { return proximity_; }

  /// Streaming extension: frames that are due at `now` (only while the parser is idle).
  void streamUpdates(std::chrono::steady_clock::time_point now, FirmwareOutput& out);
  bool streaming() const { return sub_mask_ != 0; }
  /// The extension's own rule: a subscription ends when the host hangs up.
  void endSubscription() { sub_mask_ = 0; }
  /// Motor watchdog (extension version 2): when armed and no complete command has been executed
  /// for its timeout, the wheels stop (once per silence). Call regularly, hung up or not: the
  /// robot's timer runs whatever happened to the host. Returns true when it stopped the wheels.
  bool checkWatchdog(std::chrono::steady_clock::time_point now, FirmwareOutput& out);
  int watchdogMs() const { return watchdog_ms_; }
  std::uint64_t watchdogStops() const { return watchdog_stops_; }

  std::uint64_t commands() const { return commands_; }  ///< complete commands executed
  std::uint64_t speedCommands() const { return speed_commands_; }

 private:
  void startLine(std::uint8_t first);
  void executeText(const std::string& line, FirmwareOutput& out);
  void executeTextSensor(char c, FirmwareOutput& out);
  bool executeTextEpuck2(char c, const std::vector<int>& args, FirmwareOutput& out);
  bool executeBinaryEpuck2(std::uint8_t c);
  std::vector<std::uint8_t> allSensors() const;
  void setAllActuators();
  std::string echoText() const;
  void executeStreaming(const std::string& line, FirmwareOutput& out);
  void beginBinaryCommand(std::uint8_t c, FirmwareOutput& out);
  void executeBinary(std::uint8_t c, FirmwareOutput& out);
  void setSpeed(int left, int right, FirmwareOutput& out);
  void reboot(FirmwareOutput& out);
  static void reply(FirmwareOutput& out, const std::string& s, std::chrono::milliseconds pause = {});

  EpuckBody& body_;
  bool streaming_extension_;
  FirmwareModel model_;
  bool echo_binary_ = false;  ///< the echo was set by a binary command (e-puck 2 prints it unsigned)
  int cam_mode_ = 1;          ///< e-puck 2 camera: 0 grey, 1 RGB565
  int cam_width_ = 40;
  int cam_height_ = 40;
  int cam_zoom_ = 8;
  ParserState state_ = ParserState::idle;
  std::string line_;
  std::uint8_t bin_cmd_ = 0;
  std::vector<std::uint8_t> bin_args_;
  std::size_t bin_need_ = 0;
  std::vector<std::uint8_t> bin_reply_;
  int echo_left_ = 0;  ///< the last D as parsed (E reports these, even after S)
  int echo_right_ = 0;
  std::array<std::int16_t, 8> proximity_{{30, 12, 6, 3, 3, 6, 12, 30}};
  std::array<std::int16_t, 8> ambient_{{3890, 3901, 3912, 3895, 3880, 3899, 3905, 3893}};
  std::uint64_t commands_ = 0;
  std::uint64_t speed_commands_ = 0;
  // streaming extension
  unsigned sub_mask_ = 0;
  int sub_period_ms_ = 0;
  struct Sent {
    std::vector<int> v;
    std::chrono::steady_clock::time_point t{};
  };
  std::array<Sent, 5> last_sent_{};
  // motor watchdog
  int watchdog_ms_ = 0;                       ///< 0: disarmed
  std::uint64_t watchdog_seen_commands_ = 0;  ///< commands_ when the silence started
  std::chrono::steady_clock::time_point watchdog_since_{};
  bool watchdog_tripped_ = false;  ///< stopped for the current silence
  std::uint64_t watchdog_stops_ = 0;
};

}  // namespace morepucks::comm
