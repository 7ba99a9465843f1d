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

#include "morepucks/comm/codec.hpp"
#include "morepucks/comm/port.hpp"
#include "morepucks/comm/sensor_aggregator.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::comm {

enum class LinkState {
  connecting,    ///< opening the port / resynchronising / checking the version
  ready,         ///< requests flow normally
  degraded,      ///< a request failed; resynchronising on the open port
  disconnected,  ///< port closed or unusable; reconnecting with backoff (if enabled)
  stopped,       ///< stop() was called or reconnecting is disabled and the link died
};
const char* toString(LinkState s);
std::ostream& operator<<(std::ostream& os, LinkState s);

struct LinkConfig {
  std::string name = "epuck";    ///< for logs
  int reply_timeout_ms = 500;    ///< per request (Bluetooth clients use 0.5 .. 10 s)
  int drain_ms = 300;            ///< resync: how long incoming bytes are discarded
  int sync_attempts = 3;         ///< V tries per resync; a failed resync reopens the port
  int backoff_initial_ms = 100;  ///< reconnect delay, doubled per failure ...
  int backoff_max_ms = 2000;     ///< ... up to this
  bool reconnect = true;         ///< reconnect automatically after the port died
  int poll_period_ms = 0;        ///< sensor poll period; 0 = back to back; < 0 = no polling
  std::vector<Getter> poll = {Getter::proximity, Getter::steps};
  int heartbeat_ms = 500;         ///< probe (Q) when nothing else was received for this long
  int min_motor_interval_ms = 5;  ///< minimum spacing of motor-only writes
  int max_setters_in_flight = 4;  ///< motor-only writes (6 B each) allowed while a getter is outstanding
  bool use_streaming = true;      ///< negotiate the MORE-pucks streaming extension
  int stream_period_ms = 20;      ///< minimum spacing of streamed updates per sensor
  /// Ask an extended robot (version >= 2) to stop its wheels when no command reached it for this
  /// long (0: don't). While armed the link sends a command at least every third of it.
  int motor_watchdog_ms = 600;
  double max_speed_steps_s = 1000;  ///< commands are clamped to this
  /// A stop (the commanded speed going to 0/0) that the robot has not confirmed within this long is
  /// reported (RobotLink::onStop, confirmed = false); the link keeps stopping it and reports again
  /// once the robot confirms.
  int stop_confirm_ms = 1500;
};

/// A pair of wheel speeds, steps/s (left, right).
using WheelPair = std::pair<int, int>;

/// What the link knows of the robot's wheels.
struct WheelState {
  WheelPair commanded{0, 0};  ///< what the host asks for now (0/0 after a stop or a resync)
  /// The last speed the robot reported executing: its `E` echo, or 0/0 proved by a stop followed by
  /// a reply (the robot runs bytes in order). nullopt until the first report.
  std::optional<WheelPair> confirmed;
  Timestamp confirmed_at{0};  ///< steadyNow() when that report arrived
  bool current = false;       ///< the report answered a request sent after the last speed write
  /// The robot confirmed the commanded speed after the last speed the link wrote.
  bool matches() const { return current && confirmed && *confirmed == commanded; }
  bool stopConfirmed() const { return matches() && commanded == WheelPair{0, 0}; }
};

/// The outcome of a stop: confirmed by the robot, or not (the robot may still be moving).
struct StopReport {
  bool confirmed = false;
  /// steadyNow() of the robot's confirmation (confirmed), or of the report (not confirmed).
  Timestamp at{0};
  std::optional<WheelPair> last_confirmed;  ///< the last speed the robot confirmed, if any
};

/// Link statistics; copied out by RobotLink::stats().
struct LinkStats {
  std::uint64_t requests = 0;  ///< reply-bearing requests sent
  std::uint64_t replies = 0;   ///< complete, valid replies
  std::uint64_t timeouts = 0;
  std::uint64_t protocol_errors = 0;  ///< malformed / unexpected replies
  std::uint64_t io_errors = 0;
  std::uint64_t connects = 0;  ///< times the link became ready (connections and resyncs)
  std::uint64_t connect_failures = 0;
  std::uint64_t motor_commands = 0;  ///< setSpeed() calls
  std::uint64_t motor_writes = 0;    ///< speed commands really sent (only when the speed changes)
  std::uint64_t stops_sent = 0;      ///< stop sequences written (every connect and resync, stop())
  std::uint64_t speed_resends = 0;   ///< speeds sent again because the robot reported another one
  /// Seconds during which the robot had not confirmed the commanded speed: its report differed, or
  /// none had come since the last speed write (so every change counts about one round trip).
  double unconfirmed_s = 0.0;
  std::uint64_t stream_frames = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_received = 0;
  double rtt_last_ms = 0.0;
  double rtt_mean_ms = 0.0;
  std::vector<double> rtt_recent_ms;  ///< last up to 4096 round-trip times
  /// Percentile (0..100) of rtt_recent_ms; 0 if empty.
  double rttPercentile(double p) const;
};

/// Current steady-clock time as a Timestamp.
Timestamp steadyNow();

class RobotLink {
 public:
  using StateCallback = std::function<void(LinkState)>;
  using SensorCallback = std::function<void(const SensorSnapshot&)>;
  using StopCallback = std::function<void(const StopReport&)>;

  /// Creates the link (not started). The IoThread must outlive the link.
  /// @throws InvalidArgument for a bad config or an empty factory.
  static std::shared_ptr<RobotLink> create(IoThread& io, PortFactory factory, LinkConfig config = {});
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Starts connecting. Thread-safe.
  void start();
  /// Stops the robot and the link: writes confirmedStopSequence() (after an unsubscribe when
  /// streaming; the port is reopened for it if the link was down) and repeats it every reply
  /// timeout until the robot answers `e,0,0` or `timeout_ms` (0: one reply timeout) has passed, then
  /// closes the port and stays stopped. A stop not confirmed is handed to the guardian, which goes
  /// on repeating it. Returns the outcome (waiting at most timeout_ms + 0.5 s; from the io thread it
  /// does not wait and returns what is known now). Thread-safe; idempotent.
  StopReport stop(int timeout_ms = 1000);
  /// Sets wheel speeds (steps/s, clamped). Coalesced: only the latest command is sent, and only if
  /// it differs from the speed the link last wrote, or when the robot reports another speed (a
  /// lost write, the TV remote): on e-puck 1 every D restarts the step period.
  void setSpeed(double left_steps_s, double right_steps_s);
  /// The commanded and the confirmed speed.
  WheelState wheels() const;
  /// Blocks until no speed command is pending (the last setSpeed() was handed to the port, or
  /// dropped by a stop or resync) or the link is not ready, at most `timeout_ms`; true if so.
  bool waitMotorCommandSent(int timeout_ms) const;

  /// Queues a one-off ASCII command line (e.g. ascii::battery()) whose reply lines start with the
  /// lower-case `letter` (or is "z,Command not found"). `done` runs on the io thread with the reply
  /// (`lines` lines joined by '\n'; K sends 2), or nullopt if it timed out (timeout_ms; 0 = the
  /// link's reply timeout) or the link went down first. A timeout is handled like any other
  /// (wheels stopped, resync). Thread-safe. @throws InvalidArgument for lines < 1.
  void queryAscii(std::string line, char letter, std::function<void(std::optional<std::string>)> done, int lines = 1,
                  int timeout_ms = 0);

  LinkState state() const;
  /// Blocks until the state is `s` or timeout; returns true if reached.
  bool waitFor(LinkState s, int timeout_ms) const;
  LinkStats stats() const;
  SensorSnapshot sensors() const;
  /// Firmware version text from the V reply ("" until connected).
  std::string version() const;
  /// Firmware recognised from the V reply (unknown until connected).
  FirmwareVariant firmware() const;
  /// True if the robot accepted the streaming extension on the current connection.
  bool streaming() const;
  /// The timeout of the robot's motor watchdog (extension version 2) while ready, 0 when the robot
  /// has none (stock firmware): only then does a host that dies leave the robot driving.
  int motorWatchdogMs() const;
  /// Last error message (for operators).
  std::string lastError() const;
  const LinkConfig& config() const;

  /// Callbacks run on the io thread; they must be quick and must not call stop(). The destructor
  /// clears them first and waits for a running one to return, so none runs after ~RobotLink.
  void onStateChange(StateCallback cb);
  void onSensors(SensorCallback cb);
  /// Every stop's outcome: confirmed (the robot reported 0/0 after the commanded speed went to 0/0,
  /// at connect, after a resync, at stop()) or not confirmed within stop_confirm_ms (reported once;
  /// a later confirmation is reported too).
  void onStop(StopCallback cb);

 private:
  RobotLink(IoThread& io, PortFactory factory, LinkConfig config);
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
