// SPDX-License-Identifier: GPL-3.0-or-later
// One e-puck link: connection/resync sequence (each one stops the wheels), a single outstanding
// request, coalesced motor commands sent only when the speed changes, sensor polling or streaming (MORE-pucks
// extension), timeouts, retries, reconnect with backoff and statistics. All protocol work runs on a shared IoThread;
// the public API is thread-safe and never blocks on the robot (except stop(), which waits a bounded time).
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

  /// Creates the link (not started). The IoThread must outlive the link.
  /// @throws InvalidArgument for a bad config or an empty factory.
  static std::shared_ptr<RobotLink> create(IoThread& io, PortFactory factory, LinkConfig config = {});
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Starts connecting. Thread-safe.
  void start();
  /// Sends a stop that works whatever state the robot's parser is in (stopFromAnyState(), after an
  /// unsubscribe when streaming) if the port is open, closes the port and stays stopped. Waits up to
  /// timeout_ms for the stop to be written. Thread-safe; idempotent. Must not be called on the io
  /// thread with a non-zero timeout.
  void stop(int timeout_ms = 500);
  /// Sets wheel speeds (steps/s, clamped). Coalesced: only the latest pending command is sent, and
  /// only if it differs from the speed the robot was last told (a D, or 0 by a stop).
  void setSpeed(double left_steps_s, double right_steps_s);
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

 private:
  RobotLink(IoThread& io, PortFactory factory, LinkConfig config);
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
