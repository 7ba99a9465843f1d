// SPDX-License-Identifier: GPL-3.0-or-later
// An emulated e-puck (GCtronic "advanced sercom" 1.2.2 behaviour, e-puck 1) serving the ASCII and
// binary protocol on a pseudo-terminal, driving a sim::EpuckBody. It models the Bluetooth latency
// and jitter, the 115200-baud byte rate in both directions, the robot's 64-byte receive ring that
// overwrites when flooded (the firmware does not read while it transmits), the "first command
// after connect is lost" behaviour, optional line noise and the MORE-pucks streaming extension.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "morepucks/model/types.hpp"

namespace morepucks::comm {

struct EmulatorConfig {
  double latency_ms = 0.0;           ///< one-way delay added in each direction
  double jitter_ms = 0.0;            ///< uniform extra delay 0..jitter per burst (order kept)
  unsigned baud = 115200;            ///< byte pacing (10 bits per byte); 0 = no pacing
  bool first_command_lost = true;    ///< after each connect, input up to the first CR/LF is dropped
  double noise_probability = 0.0;    ///< per outgoing byte: replaced by a random byte
  bool streaming_extension = false;  ///< answer the MORE-pucks '#' commands (else stock firmware)
  std::uint32_t seed = 1;
  std::string link_path;  ///< if set, a symlink to the device is created there
  Pose2D pose{};          ///< initial pose of the body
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

  /// Device the PC side opens (/dev/pts/N), or link_path if configured.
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
  void setProximity(const std::array<std::int16_t, 8>& values);

  struct Status {
    int left_command = 0;  ///< steps/s
    int right_command = 0;
    Pose2D pose{};
    std::int16_t left_steps = 0;
    std::int16_t right_steps = 0;
    std::uint64_t commands = 0;        ///< complete commands executed
    std::uint64_t speed_commands = 0;  ///< D commands executed (ASCII or binary)
    std::uint64_t bytes_in = 0;
    std::uint64_t bytes_out = 0;
    std::uint64_t ring_overflows = 0;  ///< bytes overwritten in the 64-byte ring
    std::uint64_t dropped_first = 0;   ///< bytes dropped by the first-command-lost quirk
    int connects = 0;                  ///< times a client opened the device
    bool connected = false;
    bool streaming = false;  ///< a subscription is active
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
