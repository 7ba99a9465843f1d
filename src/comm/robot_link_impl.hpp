// SPDX-License-Identifier: GPL-3.0-or-later
// The inside of a RobotLink, shared by its three source files: the state behind the link's one
// mutex (LinkShared), the io-thread state of the session (connection, handshake, the request in
// flight) and of the scheduler (what to send next, the write queue). link_session.cpp holds the
// session, link_scheduler.cpp the scheduler, robot_link.cpp the public facade and its callbacks.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio/steady_timer.hpp>

#include "morepucks/comm/robot_link.hpp"
#include "morepucks/comm/sensor_aggregator.hpp"
#include "morepucks/model/guarded.hpp"

namespace morepucks::comm {

using LinkClock = std::chrono::steady_clock;

/// A one-off ASCII query queued by RobotLink::queryAscii.
struct LinkQuery {
  std::string line;
  char letter = 0;
  std::function<void(std::optional<std::string>)> done;
  int lines = 1;       // reply lines to collect (K sends two)
  int timeout_ms = 0;  // 0: the link's reply timeout
  std::string collected;
  int got = 0;
};

/// Everything both the public API and the io thread touch.
struct LinkShared {
  LinkState state = LinkState::disconnected;
  LinkStats stats;
  SensorAggregator sensors;
  std::string version;
  FirmwareVariant firmware = FirmwareVariant::unknown;
  std::string last_error;
  bool streaming = false;
  int watchdog_ms = 0;  // the robot's motor watchdog timeout, 0 when it has none
  // The wheels: what the host commands, what the link last wrote (nullopt: unknown, e.g. the robot
  // reported another speed, so the write was lost) and what the robot confirmed. A speed equal to
  // the one written is not sent again: on e-puck 1 every D restarts the step period.
  WheelState wheels;
  std::optional<WheelPair> written{WheelPair{0, 0}};
  std::uint64_t speed_writes = 0;                          // speeds written (D or stop), to tell which reply is current
  bool last_write_stop = false;                            // the last speed write was a stop sequence
  std::optional<LinkClock::time_point> unconfirmed_since;  // for stats.unconfirmed_s
  bool accounting = false;                                 // from start() to the end of stop()
  std::optional<LinkClock::time_point> stop_wanted_since;  // a stop not yet confirmed
  bool stop_reported = false;                              // ... and already reported unconfirmed
  std::optional<StopReport> stop_outcome;                  // stop()'s
  /// A speed command is waiting to be written.
  bool motorPending() const { return !written || *written != wheels.commanded; }
  /// The commanded speed becomes `m`; true when that starts a stop.
  bool command(WheelPair m, LinkClock::time_point now);
  /// Brings stats.unconfirmed_s up to `now` (call after every change of the wheels).
  void account(LinkClock::time_point now);
  /// A confirmed stop to report, if one is waiting (clears it).
  std::optional<StopReport> takeConfirmedStop();
  /// start(): the speed is unconfirmed until the robot reports (a previous host may have left it driving).
  void begin(LinkClock::time_point now);
  /// The stop wanted since `since` is still not confirmed: its report, once (nullopt otherwise).
  std::optional<StopReport> takeLateStop(std::optional<LinkClock::time_point> since);
  /// The end of stop(): the outcome (kept in stop_outcome); `report` says whether it still has to be
  /// reported (a confirmed stop was reported when it came).
  StopReport finish(LinkClock::time_point now, bool& report);
  /// The statistics with the time still unconfirmed up to `now`.
  LinkStats statsAt(LinkClock::time_point now) const;
  /// What stop() returns: the outcome, or what is known so far.
  StopReport outcome() const;
  std::deque<LinkQuery> queries;
  bool stop_requested = false;
  bool started = false;
  bool stop_delivered = false;  // the stopped callback has returned
  RobotLink::StateCallback state_cb;
  RobotLink::SensorCallback sensor_cb;
  RobotLink::StopCallback stop_cb;
};

/// LinkShared behind its mutex, with the condition that announces state changes.
class GuardedLinkState : public Guarded<LinkShared> {
 public:
  void count(std::uint64_t LinkStats::*field, std::uint64_t n = 1) {
    with([&](LinkShared& s) { s.stats.*field += n; });
  }
};

struct RobotLink::Impl : std::enable_shared_from_this<RobotLink::Impl> {
  enum class Phase { idle, draining, version, capability, subscribe, watchdog, init, running, stopping };
  enum class Purpose { version, capability, subscribe, watchdog, init, poll, heartbeat, query, stop };
  struct Inflight {
    Purpose purpose;
    bool binary = false;
    BinaryRequest request;
    char letter = 0;
    LinkClock::time_point sent;
    std::uint64_t seq = 0;             // a timer completion already queued for an older request is ignored
    std::uint64_t speed_writes = 0;    // LinkShared::speed_writes when it was sent
    std::optional<WheelPair> written;  // the speed the robot should run when it answers
  };
  struct PendingWrite {
    std::vector<std::uint8_t> bytes;
    std::function<void()> done;
  };

  Impl(IoThread& io, PortFactory factory, LinkConfig config);

  // ---- shared state (one mutex) ----
  GuardedLinkState guarded_state_;
  // Held while a callback runs, so that ~RobotLink can clear the callbacks and be sure none is
  // still running afterwards (recursive: a callback may destroy the link on the io thread).
  std::recursive_mutex cb_m_;

  // ---- session (io thread): connection, handshake, the request in flight ----
  IoThread& io_;
  PortFactory factory_;
  const LinkConfig cfg_;
  std::unique_ptr<Port> port_;
  std::uint64_t gen_ = 0;
  ReplyReader reader_;
  Phase phase_ = Phase::idle;
  std::optional<Inflight> inflight_;
  boost::asio::steady_timer request_timer_;
  boost::asio::steady_timer phase_timer_;
  boost::asio::steady_timer reconnect_timer_;
  std::uint64_t req_seq_ = 0;
  std::uint64_t sync_seq_ = 0;
  int sync_attempt_ = 0;
  int failed_rounds_ = 0;  // connection sequences that failed after V
  int backoff_ms_ = 0;
  unsigned subscribe_mask_ = 0;
  int cap_version_ = 0;           // extension version the robot reported (0: stock)
  bool stream_active_ = false;    // io-thread copy of streaming
  bool watchdog_active_ = false;  // the robot confirmed the motor watchdog
  LinkClock::time_point last_rx_{};
  std::uint32_t guard_token_ = 0;  // the port's registration with the guardian
  LinkClock::time_point stop_deadline_{};
  bool stop_finished_ = false;
  boost::asio::steady_timer stop_check_timer_;

  // ---- scheduler (io thread): what to send next, the write queue ----
  std::deque<PendingWrite> writes_;
  bool writing_ = false;
  boost::asio::steady_timer pump_timer_;
  int setters_in_flight_ = 0;
  std::vector<Getter> poll_getters_;  // cfg_.poll minus what the firmware does not answer
  LinkClock::time_point last_request_{};
  LinkClock::time_point last_poll_{};
  LinkClock::time_point last_motor_write_{};

  // ---- facade helpers (robot_link.cpp) ----
  void setState(LinkState s);
  void invokeStateCallback(LinkState s);
  void invokeSensorCallback(const SensorSnapshot& snap);
  void invokeStopCallback(const StopReport& report);
  /// Reports a confirmed stop if one is waiting.
  void reportConfirmedStop();
  /// Arms the check that reports a stop not confirmed in time.
  void armStopCheck();
  void clearCallbacks();
  void setError(const std::string& msg);
  bool stopRequested() const;
  std::string version() const;
  template <class F>
  auto guarded(F&& f) {  // handler wrapper: holds the impl alive and ignores stale generations
    return [self = shared_from_this(), g = gen_, f = std::forward<F>(f)](auto&&... args) mutable {
      if (g != self->gen_) return;
      f(std::forward<decltype(args)>(args)...);
    };
  }

  // ---- session (link_session.cpp) ----
  void connect();
  /// Stop, drain, V. `retry`: another V attempt of the same resync (the stop precedes every V, so
  /// its reply proves the stop arrived).
  void beginSync(bool retry = false);
  void sendVersion();
  void afterVersion();
  void armWatchdogOrInit();
  void startInit();
  void goReady();
  /// Closes the port; the guardian keeps stopping the robot unless its stop was confirmed.
  void closePort();
  void guardPort();
  void failConnection(const std::string& msg);
  void startRead();
  void onBytes(const std::uint8_t* data, std::size_t n);
  void countProtocolError(const std::string& what);
  void onBinaryReply(const std::vector<std::uint8_t>& bytes);
  void onLine(const std::string& line);
  void onVersionLine(const std::string& line);
  void onCapabilityLine(const std::string& line);
  void onSubscribeLine(const std::string& line);
  void onWatchdogLine(const std::string& line);
  /// A reply to an optional extension request: `accepted` when confirmed, plain init when the
  /// robot does not know the request, a protocol error otherwise.
  void onOptionalConfirmation(const std::string& line, bool confirmed, const char* what,
                              const std::function<void()>& accepted);
  void onQueryLine(const std::string& line);
  void onStopLine(const std::string& line);
  /// The robot reported the speed it executes (the E echo) in reply to the request in flight.
  void onSpeedReport(const std::array<std::int16_t, 2>& echo);
  /// The stop written before the V in flight reached the robot (its reply came).
  void onStopProved();
  void onValuesLine(const std::string& line, Purpose p);
  unsigned streamMask() const;
  void onStreamFrame(const std::string& line);
  /// Merges `v` into the sensors; `sampled`: when the robot read them (nullopt: a streamed frame).
  void publish(const SensorValues& v, std::optional<Timestamp> sampled);
  /// The middle of the in-flight request's round trip (steadyNow() time).
  Timestamp requestMidpoint() const;
  void finishQuery(std::optional<std::string> reply);
  void failAllQueries();
  void onTimeout();
  void desync(const std::string& why);
  void requestStop(int budget_ms);
  void stopRound();
  void awaitStopReply();
  void finishStop();

  // ---- scheduler (link_scheduler.cpp) ----
  void write(std::vector<std::uint8_t> bytes, std::function<void()> done = {});
  /// Writes a stop sequence; from then on the robot's wheels are at 0 as far as the link knows.
  void writeStop(std::vector<std::uint8_t> bytes, std::function<void()> done = {});
  void doWrite();
  void startRequestTimer(int timeout_ms = 0);
  void sendAscii(const std::string& text, char letter, Purpose purpose, int timeout_ms = 0);
  void sendBinary(BinaryRequest req, Purpose purpose);
  void completeRequest();
  void pump();
  /// The next query, heartbeat or poll when no request is in flight.
  void pumpIdle(LinkClock::time_point now, const std::optional<std::pair<int, int>>& motor, bool motor_ok);
  void armPump(LinkClock::time_point when);
  void takeMotor(const std::pair<int, int>& m, LinkClock::time_point now);
  void sendMotorOnly(const std::pair<int, int>& m, LinkClock::time_point now);
  /// Fills the in-flight request's view of the speeds written.
  void stampSpeedWrites();
  /// A request that reads back the speed (binary -'E' with the pending D, or text E when streaming).
  void sendSpeedCheck(const std::optional<WheelPair>& motor, LinkClock::time_point now);
};

/// The bytes of a text.
inline std::vector<std::uint8_t> bytesOf(const std::string& s) {
  return {s.begin(), s.end()};
}

}  // namespace morepucks::comm
