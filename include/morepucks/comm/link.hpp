// SPDX-License-Identifier: GPL-3.0-or-later
// A link to one robot, whatever its radio: the interface that the Bluetooth/serial link
// (RobotLink, the e-puck's BTCom protocol) and the e-puck 2's Wi-Fi link (WifiLink) share, with
// their states, settings, statistics and the speeds and stops the robot confirms; openLink() makes
// the right one for a port ("tcp://HOST[:PORT]" is Wi-Fi, anything else a serial device).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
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

/// One robot's link. Thread-safe; callbacks run on the link's io thread (they must be quick and
/// must not call stop()); none runs after the link is destroyed.
class Link {
 public:
  using StateCallback = std::function<void(LinkState)>;
  using SensorCallback = std::function<void(const SensorSnapshot&)>;
  using StopCallback = std::function<void(const StopReport&)>;
  using QueryDone = std::function<void(std::optional<std::string>)>;

  virtual ~Link() = default;
  /// Starts connecting.
  virtual void start() = 0;
  /// Stops the robot and the link: repeats the stop until the robot confirms it or `timeout_ms`
  /// (0: one reply timeout) has passed, then closes. Idempotent.
  virtual StopReport stop(int timeout_ms) = 0;
  StopReport stop() { return stop(1000); }
  /// Wheel speeds (steps/s, clamped); sent when they change or the robot runs another speed.
  virtual void setSpeed(double left_steps_s, double right_steps_s) = 0;
  /// The commanded and the confirmed speed.
  virtual WheelState wheels() const = 0;
  /// Blocks until no speed command is pending or the link is not ready, at most `timeout_ms`.
  virtual bool waitMotorCommandSent(int timeout_ms) const = 0;
  /// A one-off text query (RobotLink::queryAscii); links without text commands answer the battery
  /// `b` from their sensor stream and nothing else.
  virtual void queryAscii(std::string line, char letter, QueryDone done, int lines, int timeout_ms) = 0;
  void queryAscii(std::string line, char letter, QueryDone done) {
    queryAscii(std::move(line), letter, std::move(done), 1, 0);
  }
  virtual LinkState state() const = 0;
  /// Blocks until the state is `s` or timeout; true if reached.
  virtual bool waitFor(LinkState s, int timeout_ms) const = 0;
  virtual LinkStats stats() const = 0;
  virtual SensorSnapshot sensors() const = 0;
  /// What the robot says it runs ("Version 1.2.2 August 2008 GCtronic"; "" until connected).
  virtual std::string version() const = 0;
  virtual FirmwareVariant firmware() const = 0;
  /// The MORE-pucks streaming extension is active.
  virtual bool streaming() const = 0;
  /// The robot's own motor watchdog (ms), 0 when it has none.
  virtual int motorWatchdogMs() const = 0;
  virtual std::string lastError() const = 0;
  virtual const LinkConfig& config() const = 0;
  virtual void onStateChange(StateCallback cb) = 0;
  virtual void onSensors(SensorCallback cb) = 0;
  virtual void onStop(StopCallback cb) = 0;
};

/// The link for `port`: a WifiLink for "tcp://HOST[:PORT]", else a RobotLink on the serial device
/// (`baud`). Not started. @throws InvalidArgument for a bad config or port.
std::shared_ptr<Link> openLink(IoThread& io, const std::string& port, LinkConfig config, unsigned baud = 115200);

}  // namespace morepucks::comm
