// SPDX-License-Identifier: GPL-3.0-or-later
// One e-puck link: connection/resync sequence (each one stops the wheels), a single outstanding
// request, coalesced motor commands sent only when the speed changes, sensor polling or streaming (MORE-pucks
// extension), timeouts, retries, reconnect with backoff and statistics. Every speed is what the robot
// confirms: each poll reads back the speed it executes (-'E'), a speed it did not take is sent again,
// and a stop is reported confirmed or not. All protocol work runs on a shared IoThread; the public
// API is thread-safe and never blocks on the robot (except stop(), which waits a bounded time).
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/comm/link.hpp"

namespace morepucks::comm {

class RobotLink final : public Link {
 public:
  /// Creates the link (not started). The IoThread must outlive the link.
  /// @throws InvalidArgument for a bad config or an empty factory.
  static std::shared_ptr<RobotLink> create(IoThread& io, PortFactory factory, LinkConfig config = {});
  ~RobotLink() override;
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Starts connecting. Thread-safe.
  void start() override;
  /// Stops the robot and the link: writes confirmedStopSequence() (after an unsubscribe when
  /// streaming; the port is reopened for it if the link was down) and repeats it every reply
  /// timeout until the robot answers `e,0,0` or `timeout_ms` (0: one reply timeout) has passed, then
  /// closes the port and stays stopped. A stop not confirmed is handed to the guardian, which goes
  /// on repeating it. Returns the outcome (waiting at most timeout_ms + 0.5 s; from the io thread it
  /// does not wait and returns what is known now). Thread-safe; idempotent.
  StopReport stop(int timeout_ms) override;
  using Link::stop;
  /// Sets wheel speeds (steps/s, clamped). Coalesced: only the latest command is sent, and only if
  /// it differs from the speed the link last wrote, or when the robot reports another speed (a
  /// lost write, the TV remote): on e-puck 1 every D restarts the step period.
  void setSpeed(double left_steps_s, double right_steps_s) override;
  /// The commanded and the confirmed speed.
  WheelState wheels() const override;
  /// Blocks until no speed command is pending (the last setSpeed() was handed to the port, or
  /// dropped by a stop or resync) or the link is not ready, at most `timeout_ms`; true if so.
  bool waitMotorCommandSent(int timeout_ms) const override;

  /// Queues a one-off ASCII command line (e.g. ascii::battery()) whose reply lines start with the
  /// lower-case `letter` (or is "z,Command not found"). `done` runs on the io thread with the reply
  /// (`lines` lines joined by '\n'; K sends 2), or nullopt if it timed out (timeout_ms; 0 = the
  /// link's reply timeout) or the link went down first. A timeout is handled like any other
  /// (wheels stopped, resync). Thread-safe. @throws InvalidArgument for lines < 1.
  void queryAscii(std::string line, char letter, QueryDone done, int lines, int timeout_ms) override;
  using Link::queryAscii;

  LinkState state() const override;
  /// Blocks until the state is `s` or timeout; returns true if reached.
  bool waitFor(LinkState s, int timeout_ms) const override;
  LinkStats stats() const override;
  SensorSnapshot sensors() const override;
  /// Firmware version text from the V reply ("" until connected).
  std::string version() const override;
  /// Firmware recognised from the V reply (unknown until connected).
  FirmwareVariant firmware() const override;
  /// True if the robot accepted the streaming extension on the current connection.
  bool streaming() const override;
  /// The timeout of the robot's motor watchdog (extension version 2) while ready, 0 when the robot
  /// has none (stock firmware): only then does a host that dies leave the robot driving.
  int motorWatchdogMs() const override;
  /// Last error message (for operators).
  std::string lastError() const override;
  const LinkConfig& config() const override;

  /// Callbacks run on the io thread; they must be quick and must not call stop(). The destructor
  /// clears them first and waits for a running one to return, so none runs after ~RobotLink.
  void onStateChange(StateCallback cb) override;
  void onSensors(SensorCallback cb) override;
  /// Every stop's outcome: confirmed (the robot reported 0/0 after the commanded speed went to 0/0,
  /// at connect, after a resync, at stop()) or not confirmed within stop_confirm_ms (reported once;
  /// a later confirmation is reported too).
  void onStop(StopCallback cb) override;

 private:
  RobotLink(IoThread& io, PortFactory factory, LinkConfig config);
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
