// SPDX-License-Identifier: GPL-3.0-or-later
// An emulated e-puck 2 on Wi-Fi: a TCP server on the loopback interface that behaves as the robot's
// radio firmware does (docs/protocol.md §10.2): one client at a time; nothing is sent until the first
// valid 21-byte command; then one packet per cycle (20 ms) whatever the PC does — sensors, the image,
// or the empty packet, as the last command's request bits say — with the last command re-applied
// every cycle; a backlog of 5 commands or more is cut to the newest. Stock behaviour: no watchdog, a
// dropped connection leaves the wheels at their last speed. Faults: a radio blackout (the stream
// stalls both ways; the robot keeps driving), kill(). Its own thread; thread-safe.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "morepucks/model/types.hpp"

namespace morepucks::comm {

struct WifiEmulatorConfig {
  double cycle_ms = 20.0;  ///< one packet per cycle (the firmware's ~50 packets/s at most)
  Pose2D pose{};
  double left_wheel_scale = 1.0;  ///< EpuckBody::setWheelScales
  double right_wheel_scale = 1.0;
  /// A radio blackout `blackout_for_s` long, `blackout_at_s` after the emulator was made.
  double blackout_at_s = 0.0;
  double blackout_for_s = 0.0;
};

class EmulatedWifiEpuck {
 public:
  /// Listens on 127.0.0.1 on a free port. @throws IoError when it cannot.
  explicit EmulatedWifiEpuck(WifiEmulatorConfig config = {});
  ~EmulatedWifiEpuck();
  EmulatedWifiEpuck(const EmulatedWifiEpuck&) = delete;
  EmulatedWifiEpuck& operator=(const EmulatedWifiEpuck&) = delete;

  int port() const;
  /// "tcp://127.0.0.1:PORT", what a link opens.
  std::string address() const;
  /// The robot is switched off: the server and any connection close. Idempotent.
  void kill();
  /// From now for `seconds`: nothing is read or sent (TCP holds the bytes; the stream stalls).
  void blackout(double seconds);
  bool inBlackout() const;

  struct Status {
    int left_command = 0;  ///< steps/s
    int right_command = 0;
    Pose2D pose{};
    std::int16_t left_steps = 0;
    std::int16_t right_steps = 0;
    std::uint64_t commands = 0;      ///< command packets taken
    std::uint64_t packets_sent = 0;  ///< sensor, image and empty packets
    std::uint64_t sensor_packets = 0;
    std::uint64_t backlog_flushes = 0;  ///< times 5 or more waiting commands were cut to the newest
    int connects = 0;
    bool connected = false;
  };
  Status status() const;
  /// What the sensor packets report as proximity from now on.
  void setProximity(const std::array<std::int16_t, 8>& values);
  /// Moves the body by `by_m` without turning its wheels (EmulatedEpuck::push).
  void push(Vec2 by_m);

  using SpeedCallback = std::function<void(int left, int right, std::chrono::steady_clock::time_point t)>;
  /// Called on the emulator thread when the wheel speeds change.
  void onSpeedApplied(SpeedCallback cb);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
