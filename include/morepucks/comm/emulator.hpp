// SPDX-License-Identifier: GPL-3.0-or-later
// An emulated e-puck on a pseudo-terminal: the firmware's byte interpreter (EpuckFirmware: GCtronic
// "advanced sercom" 1.2.2 on the e-puck 1, or advanced sercom v2 on the e-puck 2) driving a
// EpuckBody, behind a model of the radio and the robot's UART: Bluetooth latency and jitter,
// replies delivered in radio packets (or byte by byte, to stress clients), the 115200-baud byte rate
// in both directions, the receive buffer the firmware does not read while it transmits (e-puck 1: a
// 64-byte ring that re-reads stale bytes when flooded; e-puck 2: a 128-byte queue that drops new
// ones), a parser that keeps its state across connections, lost replies, line noise, radio
// blackouts (every byte lost both ways) and the MORE-pucks streaming extension.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "morepucks/comm/firmware.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::comm {

/// How reply bytes reach the PC: gathered into radio packets (what a Bluetooth link does), or
/// written to the device one by one as they leave the robot's UART (a stress test for clients that
/// read "at least N bytes").
enum class ReplyDelivery { packets, bytes };

struct EmulatorConfig {
  FirmwareModel firmware = FirmwareModel::epuck1;  ///< which robot's interpreter
  ReplyDelivery delivery = ReplyDelivery::packets;
  double packet_ms = 3.0;   ///< packets: bytes gathered for at most this long (a burst that ends sooner goes at once)
  double latency_ms = 0.0;  ///< one-way delay added in each direction
  double jitter_ms = 0.0;   ///< uniform extra delay 0..jitter per burst (order kept)
  unsigned baud = 115200;   ///< byte pacing (10 bits per byte); 0 = no pacing
  /// Where a previous host left the parser before the first connect (later connects find what the
  /// previous one left: the firmware never resets it). mid_line is what clients meet as "the first
  /// command after connecting is lost": it ends in the stale line, answered "z,Command not found".
  ParserState initial_parser = ParserState::mid_line;
  double reply_loss_probability = 0.0;  ///< per reply burst: lost on the way to the PC
  double noise_probability = 0.0;       ///< per outgoing byte: replaced by a random byte
  bool streaming_extension = false;     ///< answer the MORE-pucks '#' commands (else stock firmware)
  std::uint32_t seed = 1;
  std::string link_path;  ///< if set, a symlink to the device is created there
  /// Without link_path: the device is still given as a symlink, in a new folder of its own under the
  /// temporary directory, and the symlink goes before the terminal closes. A host reopening it after
  /// kill() then finds no device, never the /dev/pts/N the system has meanwhile handed to another
  /// emulator (a concurrent test or study run). false: devicePath() is the /dev/pts/N itself.
  bool private_link = true;
  Pose2D pose{};  ///< initial pose of the body
  /// The wheels' true size relative to the nominal diameter (EpuckBody::setWheelScales): the body
  /// moves by this much more per step than the counters say.
  double left_wheel_scale = 1.0;
  double right_wheel_scale = 1.0;
  /// A two-way radio blackout `blackout_for_s` long, starting `blackout_at_s` after the emulator
  /// was made (none when blackout_for_s <= 0): every byte either way is lost meanwhile.
  double blackout_at_s = 0.0;
  double blackout_for_s = 0.0;
};

/// One emulated robot with its own thread. Thread-safe.
class EmulatedEpuck {
 public:
  /// Opens the pseudo-terminal and starts serving. @throws IoError if openpty fails.
  explicit EmulatedEpuck(EmulatorConfig config = {});
  /// Stops serving and closes the terminal (the device disappears).
  ~EmulatedEpuck();
  EmulatedEpuck(const EmulatedEpuck&) = delete;
  EmulatedEpuck& operator=(const EmulatedEpuck&) = delete;

  /// Device the PC side opens: link_path, the private link, or /dev/pts/N (private_link false).
  std::string devicePath() const;
  /// Kills the robot: the thread stops and the terminal is closed (port vanishes). Idempotent.
  void kill();
  /// A hung robot: keeps the port open but never answers (incoming bytes are discarded).
  void setSilent(bool silent);
  /// Changes the one-way latency at run time.
  void setLatency(double latency_ms, double jitter_ms = 0.0);
  void setNoiseProbability(double p);
  /// Sends `n` random bytes to the PC now.
  void injectNoise(std::size_t n);
  /// The next `n` reply bursts (a line, a binary reply) are lost on the way to the PC.
  void loseReplies(int n);
  /// A two-way radio blackout from now for `seconds`: every byte the PC sends and every byte the
  /// robot sends meanwhile is lost (the robot keeps running what it last received). 0 ends one.
  void blackout(double seconds);
  /// True while a blackout lasts.
  bool inBlackout() const;
  /// Puts the firmware's parser in `s` now, as stray or lost bytes could have left it.
  void leaveParserIn(ParserState s);
  /// Wheel speeds set by the RC5 TV remote (no message to the PC; nothing on the e-puck 2).
  void remoteControl(int left_steps_s, int right_steps_s);
  /// The robot drives at these speeds, as a previous host's D left it (speeds and the E echo).
  void driveAsPreviousHost(int left_steps_s, int right_steps_s);
  void setProximity(const std::array<std::int16_t, 8>& values);
  /// Moves the body by `by_m` without turning its wheels (a push: a collision, a wall); the
  /// counters keep what the motors did, so the robot's odometry sees a slip.
  void push(Vec2 by_m);

  struct Status {
    int left_command = 0;  ///< steps/s
    int right_command = 0;
    Pose2D pose{};
    std::int16_t left_steps = 0;
    std::int16_t right_steps = 0;
    std::uint64_t commands = 0;        ///< complete commands executed
    std::uint64_t speed_commands = 0;  ///< D commands executed (ASCII or binary)
    int watchdog_ms = 0;               ///< motor watchdog timeout armed by the host (0: disarmed)
    std::uint64_t watchdog_stops = 0;  ///< times the watchdog stopped the wheels
    std::uint64_t bytes_in = 0;
    std::uint64_t bytes_out = 0;
    std::uint64_t ring_overflows = 0;  ///< bytes overwritten (e-puck 1) or dropped (e-puck 2) in a full receive buffer
    std::uint64_t writes_to_pc = 0;    ///< write() calls to the device: how the replies were packed
    std::uint64_t replies_lost = 0;    ///< reply bursts lost (loseReplies, reply_loss_probability)
    std::uint64_t blackout_bytes_lost = 0;  ///< bytes lost either way in blackouts
    std::size_t rx_pending = 0;             ///< bytes received from the PC that the firmware has not read yet
    ParserState parser = ParserState::idle;
    int connects = 0;  ///< times a client opened the device
    bool connected = false;
    bool streaming = false;                   ///< a subscription is active
    std::array<std::int16_t, 8> proximity{};  ///< what N reports now (setProximity)
  };
  Status status() const;

  /// Called on the emulator thread when a speed command takes effect (steps/s, steady time).
  using SpeedCallback = std::function<void(int left, int right, std::chrono::steady_clock::time_point t)>;
  void onSpeedApplied(SpeedCallback cb);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
