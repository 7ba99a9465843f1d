// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/comm/robot_link.hpp"

#include <algorithm>
#include <cctype>
#include <deque>
#include <ostream>

#include <boost/asio/steady_timer.hpp>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/epuck.hpp"

namespace morepucks::comm {
namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::ostream& operator<<(std::ostream& os, LinkState s) {
  return os << toString(s);
}

const char* toString(LinkState s) {
  switch (s) {
    case LinkState::connecting: return "connecting";
    case LinkState::ready: return "ready";
    case LinkState::degraded: return "degraded";
    case LinkState::disconnected: return "disconnected";
    case LinkState::stopped: return "stopped";
  }
  return "?";
}

Timestamp steadyNow() {
  return std::chrono::duration_cast<Timestamp>(Clock::now().time_since_epoch());
}

double LinkStats::rttPercentile(double p) const {
  if (rtt_recent_ms.empty()) return 0.0;
  std::vector<double> v = rtt_recent_ms;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  return v[static_cast<std::size_t>(pos + 0.5)];
}

namespace {
std::vector<std::uint8_t> bytesOf(const std::string& s) {
  return {s.begin(), s.end()};
}
constexpr std::size_t kRttWindow = 4096;
}  // namespace

struct RobotLink::Impl : std::enable_shared_from_this<RobotLink::Impl> {
  enum class Phase { idle, draining, version, capability, subscribe, watchdog, init, running };
  enum class Purpose { version, capability, subscribe, watchdog, init, poll, heartbeat, query };
  struct Query {
    std::string line;
    char letter;
    std::function<void(std::optional<std::string>)> done;
    int lines = 1;       // reply lines to collect (K sends two)
    int timeout_ms = 0;  // 0: the link's reply timeout
    std::string collected;
    int got = 0;
  };

  struct Inflight {
    Purpose purpose;
    bool binary = false;
    BinaryRequest request;
    char letter = 0;
    Clock::time_point sent;
    std::uint64_t seq = 0;  // a timer completion already queued for an older request is ignored
  };
  struct PendingWrite {
    std::vector<std::uint8_t> bytes;
    std::function<void()> done;
  };

  Impl(IoThread& io, PortFactory factory, LinkConfig config)
      : io_(io),
        factory_(std::move(factory)),
        cfg_(std::move(config)),
        request_timer_(io.context()),
        phase_timer_(io.context()),
        pump_timer_(io.context()),
        reconnect_timer_(io.context()) {}

  // ---- shared state (mutex) ----
  mutable std::mutex m_;
  mutable std::condition_variable cv_;
  LinkState state_ = LinkState::disconnected;
  LinkStats stats_;
  SensorSnapshot sensors_;
  std::string version_;
  FirmwareVariant firmware_ = FirmwareVariant::unknown;
  std::string last_error_;
  bool streaming_ = false;
  int watchdog_ms_ = 0;  // the robot's motor watchdog timeout, 0 when it has none
  std::optional<std::pair<int, int>> pending_motor_;
  // The speed the robot was last told (a D, or 0 by a stop). setSpeed() with this value sends
  // nothing: on e-puck 1 every D restarts the step period, so re-sending slows the wheels.
  std::pair<int, int> last_motor_sent_{0, 0};
  std::deque<Query> queries_;
  bool stop_requested_ = false;
  bool started_ = false;
  StateCallback state_cb_;
  SensorCallback sensor_cb_;
  // Held while a callback runs, so that ~RobotLink can clear the callbacks and be sure none is
  // still running afterwards (recursive: a callback may destroy the link on the io thread).
  std::recursive_mutex cb_m_;

  // ---- io-thread state ----
  IoThread& io_;
  PortFactory factory_;
  LinkConfig cfg_;
  std::unique_ptr<Port> port_;
  std::uint64_t gen_ = 0;
  ReplyReader reader_;
  Phase phase_ = Phase::idle;
  std::optional<Inflight> inflight_;
  std::deque<PendingWrite> writes_;
  bool writing_ = false;
  asio::steady_timer request_timer_;
  asio::steady_timer phase_timer_;
  asio::steady_timer pump_timer_;
  asio::steady_timer reconnect_timer_;
  int sync_attempt_ = 0;
  int failed_rounds_ = 0;  // connection sequences that failed after V
  int backoff_ms_ = 0;
  int setters_in_flight_ = 0;
  bool have_steps_ = false;
  std::int16_t last_left_ = 0;
  std::int16_t last_right_ = 0;
  Clock::time_point last_rx_{};
  Clock::time_point last_request_{};
  Clock::time_point last_poll_{};
  Clock::time_point last_motor_write_{};
  bool stream_active_ = false;   // io-thread copy of streaming_
  bool stop_delivered_ = false;  // guarded by m_: the stopped callback has returned

  // ------------------------------------------------------------------------------------------
  void setState(LinkState s) {
    StateCallback cb;
    {
      std::lock_guard<std::mutex> lock(m_);
      if (state_ == s) return;
      if (state_ == LinkState::stopped) return;  // terminal
      state_ = s;
      cb = state_cb_;
    }
    if (s != LinkState::stopped) cv_.notify_all();
    log::logger()->debug("link {}: {}", cfg_.name, toString(s));
    if (cb) invokeStateCallback(s);
    if (s == LinkState::stopped) {
      // stop() returns only once the owner has heard "stopped", so nothing it logs next can be
      // overtaken by this link's last state change.
      {
        std::lock_guard<std::mutex> lock(m_);
        stop_delivered_ = true;
      }
      cv_.notify_all();
    }
  }
  void invokeStateCallback(LinkState s) {
    std::lock_guard<std::recursive_mutex> cl(cb_m_);
    StateCallback cb;
    {
      std::lock_guard<std::mutex> lock(m_);
      cb = state_cb_;  // may have been cleared by ~RobotLink meanwhile
    }
    if (cb) cb(s);
  }
  void invokeSensorCallback(const SensorSnapshot& snap) {
    std::lock_guard<std::recursive_mutex> cl(cb_m_);
    SensorCallback cb;
    {
      std::lock_guard<std::mutex> lock(m_);
      cb = sensor_cb_;
    }
    if (cb) cb(snap);
  }
  void clearCallbacks() {
    std::lock_guard<std::recursive_mutex> cl(cb_m_);
    std::lock_guard<std::mutex> lock(m_);
    state_cb_ = nullptr;
    sensor_cb_ = nullptr;
  }

  void setError(const std::string& msg) {
    std::lock_guard<std::mutex> lock(m_);
    last_error_ = msg;
  }
  bool stopRequested() const {
    std::lock_guard<std::mutex> lock(m_);
    return stop_requested_;
  }
  template <class F>
  auto guarded(F&& f) {  // handler wrapper: holds the impl alive and ignores stale generations
    return [self = shared_from_this(), g = gen_, f = std::forward<F>(f)](auto&&... args) mutable {
      if (g != self->gen_) return;
      f(std::forward<decltype(args)>(args)...);
    };
  }

  // ---- connection -----------------------------------------------------------------------------
  void connect() {
    if (stopRequested()) return;
    setState(LinkState::connecting);
    std::string err;
    std::unique_ptr<Port> port;
    try {
      port = factory_(io_.context(), err);
    } catch (const std::exception& e) {
      err = e.what();
    }
    if (!port) {
      {
        std::lock_guard<std::mutex> lock(m_);
        ++stats_.connect_failures;
      }
      failConnection(err.empty() ? "cannot open port" : err);
      return;
    }
    port_ = std::move(port);
    ++gen_;
    failed_rounds_ = 0;
    writes_.clear();
    writing_ = false;
    startRead();
    beginSync();
  }

  /// Stops the wheels and resynchronises: the stop that works from any parser state (it also
  /// closes a half line or an open binary sequence), then a drain, then V. Runs at every connect,
  /// reconnect and resync: stock firmware has no watchdog, so a robot keeps the last speed it got
  /// until the host stops it.
  void beginSync() {
    phase_ = Phase::draining;
    inflight_.reset();
    request_timer_.cancel();
    stream_active_ = false;
    watchdog_active_ = false;
    {
      std::lock_guard<std::mutex> lock(m_);
      streaming_ = false;
      watchdog_ms_ = 0;
    }
    reader_.clear();
    reader_.expectNothing();
    writeStop(stopFromAnyState());
    sync_attempt_ = 0;
    phase_timer_.expires_after(milliseconds(cfg_.drain_ms));
    phase_timer_.async_wait(guarded([this, seq = ++sync_seq_](const boost::system::error_code& ec) {
      if (ec || seq != sync_seq_ || phase_ != Phase::draining) return;
      reader_.clear();
      sendVersion();
    }));
  }

  void sendVersion() {
    phase_ = Phase::version;
    ++sync_attempt_;
    sendAscii(ascii::version(), 'V', Purpose::version);
  }

  void afterVersion() {
    if (cfg_.use_streaming) {
      phase_ = Phase::capability;
      sendAscii(stream::capabilityQuery(), '#', Purpose::capability);
    } else {
      startInit();
    }
  }

  /// Extension version 2: ask the robot to stop its own wheels when the host falls silent.
  void armWatchdogOrInit() {
    if (cap_version_ < stream::kWatchdogVersion || cfg_.motor_watchdog_ms <= 0) {
      startInit();
      return;
    }
    phase_ = Phase::watchdog;
    sendAscii(stream::armWatchdog(cfg_.motor_watchdog_ms), '#', Purpose::watchdog);
  }

  void startInit() {
    phase_ = Phase::init;
    sendAscii(ascii::getStepCounters(), 'Q', Purpose::init);
  }

  void goReady() {
    phase_ = Phase::running;
    backoff_ms_ = 0;
    failed_rounds_ = 0;
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.connects;
      streaming_ = stream_active_;
      watchdog_ms_ = watchdog_active_ ? cfg_.motor_watchdog_ms : 0;
    }
    log::logger()->info("link {}: ready ({}{})", cfg_.name, version(), stream_active_ ? ", streaming extension" : "");
    setState(LinkState::ready);
    pump();
  }

  std::string version() const {
    std::lock_guard<std::mutex> lock(m_);
    return version_;
  }

  void closePort() {
    ++gen_;
    request_timer_.cancel();
    phase_timer_.cancel();
    pump_timer_.cancel();
    inflight_.reset();
    writes_.clear();
    writing_ = false;
    phase_ = Phase::idle;
    stream_active_ = false;
    watchdog_active_ = false;
    if (port_) {
      port_->close();
      port_.reset();
    }
  }

  void failConnection(const std::string& msg) {
    setError(msg);
    log::logger()->warn("link {}: {}", cfg_.name, msg);
    closePort();
    failAllQueries();
    setState(LinkState::disconnected);
    if (stopRequested() || !cfg_.reconnect) return;
    backoff_ms_ = backoff_ms_ == 0 ? cfg_.backoff_initial_ms : std::min(cfg_.backoff_max_ms, backoff_ms_ * 2);
    reconnect_timer_.expires_after(milliseconds(backoff_ms_));
    reconnect_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      if (!ec) self->connect();
    });
  }

  // ---- I/O ------------------------------------------------------------------------------------
  void startRead() {
    if (!port_) return;
    port_->asyncReadSome(guarded([this](const std::error_code& ec, const std::uint8_t* data, std::size_t n) {
      if (ec) {
        if (ec == std::errc::operation_canceled) return;
        {
          std::lock_guard<std::mutex> lock(m_);
          ++stats_.io_errors;
        }
        failConnection("serial read failed (" + ec.message() + "); robot or port gone");
        return;
      }
      onBytes(data, n);
      startRead();
    }));
  }

  void write(std::vector<std::uint8_t> bytes, std::function<void()> done = {}) {
    writes_.push_back(PendingWrite{std::move(bytes), std::move(done)});
    if (!writing_) doWrite();
  }

  /// Writes a stop sequence; from then on the robot's wheels are at 0 as far as the link knows.
  void writeStop(std::vector<std::uint8_t> bytes, std::function<void()> done = {}) {
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.stops_sent;
      last_motor_sent_ = std::make_pair(0, 0);
    }
    write(std::move(bytes), std::move(done));
  }

  void doWrite() {
    if (!port_ || writes_.empty()) return;
    writing_ = true;
    const std::size_t n = writes_.front().bytes.size();
    port_->asyncWrite(writes_.front().bytes, guarded([this, n](const std::error_code& ec) {
                        writing_ = false;
                        if (ec) {
                          {
                            std::lock_guard<std::mutex> lock(m_);
                            ++stats_.io_errors;
                          }
                          failConnection("serial write failed (" + ec.message() + ")");
                          return;
                        }
                        {
                          std::lock_guard<std::mutex> lock(m_);
                          stats_.bytes_sent += n;
                        }
                        auto done = std::move(writes_.front().done);
                        writes_.pop_front();
                        if (done) done();
                        if (!writes_.empty()) doWrite();
                      }));
  }

  void startRequestTimer(int timeout_ms = 0) {
    inflight_->seq = ++req_seq_;
    request_timer_.expires_after(milliseconds(timeout_ms > 0 ? timeout_ms : cfg_.reply_timeout_ms));
    request_timer_.async_wait(guarded([this, seq = req_seq_](const boost::system::error_code& ec) {
      // cancel() cannot recall a completion that is already queued: check it is still ours.
      if (!ec && inflight_ && inflight_->seq == seq) onTimeout();
    }));
  }
  std::uint64_t req_seq_ = 0;
  std::uint64_t sync_seq_ = 0;

  void sendAscii(const std::string& text, char letter, Purpose purpose, int timeout_ms = 0) {
    Inflight f{purpose, false, {}, letter, Clock::now()};
    inflight_ = f;
    reader_.expectLines();
    last_request_ = f.sent;
    setters_in_flight_ = 0;  // the motor-only writes allowed behind this request (streaming heartbeats too)
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.requests;
    }
    write(bytesOf(text));
    startRequestTimer(timeout_ms);
  }

  void sendBinary(BinaryRequest req, Purpose purpose) {
    if (req.replyLength() > 0 && reader_.bufferedBytes() > 0) {
      // Leftover bytes would shift the reply (FS §5.4: drain and resync on a bad read).
      countProtocolError(std::to_string(reader_.bufferedBytes()) + " stray bytes before a binary request");
      desync("stray bytes from the robot");
      return;
    }
    const std::size_t len = req.replyLength();
    Inflight f{purpose, true, std::move(req), 0, Clock::now()};
    auto bytes = f.request.encode();
    inflight_ = std::move(f);
    reader_.expectBinary(len);
    last_request_ = inflight_->sent;
    setters_in_flight_ = 0;
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.requests;
    }
    write(std::move(bytes));
    startRequestTimer();
  }

  void onBytes(const std::uint8_t* data, std::size_t n) {
    last_rx_ = Clock::now();
    {
      std::lock_guard<std::mutex> lock(m_);
      stats_.bytes_received += n;
    }
    if (phase_ == Phase::draining) return;  // discarded
    std::vector<ReplyReader::Event> events;
    reader_.feed(data, n, events);
    for (auto& e : events) {
      if (!port_) return;  // a handler closed the port
      switch (e.kind) {
        case ReplyReader::Event::Kind::binary_reply: onBinaryReply(e.bytes); break;
        case ReplyReader::Event::Kind::line: onLine(e.line); break;
        case ReplyReader::Event::Kind::stream_frame: onStreamFrame(e.line); break;
        case ReplyReader::Event::Kind::unexpected_line:
          if (isHardwareVersionLine(e.line)) break;
          countProtocolError("unexpected line '" + escapeBytes(e.line) + "'");
          if (phase_ == Phase::running && !stream_active_) {
            // Text while we speak binary: line noise or a robot reboot banner. Binary replies have
            // no framing, so nothing after this can be trusted until a resync.
            desync("unexpected text from the robot");
            return;
          }
          break;
      }
      if (phase_ == Phase::draining) return;  // a handler started a resync: the rest is stale
    }
  }

  void countProtocolError(const std::string& what) {
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.protocol_errors;
    }
    log::logger()->debug("link {}: {}", cfg_.name, what);
  }

  void completeRequest() {
    const double rtt_ms = std::chrono::duration<double, std::milli>(Clock::now() - inflight_->sent).count();
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.replies;
      stats_.rtt_last_ms = rtt_ms;
      stats_.rtt_mean_ms += (rtt_ms - stats_.rtt_mean_ms) / static_cast<double>(stats_.replies);
      if (stats_.rtt_recent_ms.size() >= kRttWindow) stats_.rtt_recent_ms.erase(stats_.rtt_recent_ms.begin());
      stats_.rtt_recent_ms.push_back(rtt_ms);
    }
    request_timer_.cancel();
    inflight_.reset();
    reader_.expectNothing();
  }

  void onBinaryReply(const std::vector<std::uint8_t>& bytes) {
    if (!inflight_ || !inflight_->binary) {
      countProtocolError("binary bytes without a request");
      return;
    }
    SensorValues v;
    try {
      v = decodeBinaryReply(inflight_->request, bytes.data(), bytes.size());
    } catch (const ProtocolError& e) {
      countProtocolError(e.what());
      return;
    }
    completeRequest();
    publish(v);
    pump();
  }

  void onLine(const std::string& line) {
    if (!inflight_ || inflight_->binary) {
      if (!isHardwareVersionLine(line)) countProtocolError("unexpected line '" + escapeBytes(line) + "'");
      return;
    }
    if (isHardwareVersionLine(line)) return;
    const Purpose p = inflight_->purpose;
    switch (p) {
      case Purpose::version: {
        AsciiReply r = parseAsciiLine(line, 'V');
        if (r.status == LineStatus::ok && r.text.rfind("Version", 0) == 0) {
          const FirmwareVariant fw = detectFirmware(r.text);
          {
            std::lock_guard<std::mutex> lock(m_);
            version_ = r.text;
            firmware_ = fw;
          }
          poll_getters_.clear();
          for (Getter g : cfg_.poll) {
            if (supportsGetter(fw, g)) {
              poll_getters_.push_back(g);
            } else {
              log::logger()->warn("link {}: {} firmware has no binary getter {}; not polled", cfg_.name, toString(fw),
                                  static_cast<int>(g));
            }
          }
          completeRequest();
          afterVersion();
        } else if (r.status == LineStatus::not_found) {
          // The V was swallowed (first-command-lost, or it closed a half line): ask again.
          completeRequest();
          if (sync_attempt_ < cfg_.sync_attempts) {
            sendVersion();
          } else {
            failConnection("robot does not answer the version command");
          }
        } else {
          countProtocolError("bad V reply '" + escapeBytes(line) + "'");
        }
        return;
      }
      case Purpose::capability: {
        if (auto cap = stream::parseCapability(line)) {
          completeRequest();
          cap_version_ = cap->version;
          const unsigned mask = streamMask() & cap->mask;
          if (mask == 0) {
            armWatchdogOrInit();
            return;
          }
          phase_ = Phase::subscribe;
          subscribe_mask_ = mask;
          sendAscii(stream::subscribe(mask, cfg_.stream_period_ms), '#', Purpose::subscribe);
        } else if (parseAsciiLine(line, '#').status == LineStatus::not_found) {
          completeRequest();  // stock firmware: request/response
          startInit();
        } else {
          countProtocolError("bad capability reply '" + escapeBytes(line) + "'");
        }
        return;
      }
      case Purpose::subscribe: {
        if (stream::isSubscribeConfirmation(line, subscribe_mask_)) {
          completeRequest();
          stream_active_ = true;
          armWatchdogOrInit();
        } else if (parseAsciiLine(line, '#').status == LineStatus::not_found) {
          completeRequest();
          startInit();
        } else {
          countProtocolError("bad subscribe reply '" + escapeBytes(line) + "'");
        }
        return;
      }
      case Purpose::watchdog: {
        if (stream::isWatchdogConfirmation(line, cfg_.motor_watchdog_ms)) {
          completeRequest();
          watchdog_active_ = true;
          startInit();
        } else if (parseAsciiLine(line, '#').status == LineStatus::not_found) {
          completeRequest();
          startInit();
        } else {
          countProtocolError("bad watchdog reply '" + escapeBytes(line) + "'");
        }
        return;
      }
      case Purpose::query: {
        const char want = static_cast<char>(std::tolower(static_cast<unsigned char>(inflight_->letter)));
        const bool not_found = parseAsciiLine(line, inflight_->letter).status == LineStatus::not_found;
        if (line.front() == want || not_found) {
          bool complete = true;
          std::string reply = line;
          {
            std::lock_guard<std::mutex> lock(m_);
            if (!queries_.empty() && !not_found) {
              Query& q = queries_.front();
              q.collected += (q.got++ > 0 ? "\n" : "") + line;
              complete = q.got >= q.lines;
              reply = q.collected;
            }
          }
          if (!complete) return;  // more lines of a multi-line reply (e.g. K) to come
          completeRequest();
          finishQuery(reply);
          pump();
        } else {
          countProtocolError("bad reply '" + escapeBytes(line) + "'");
        }
        return;
      }
      case Purpose::init:
      case Purpose::heartbeat:
      case Purpose::poll: {
        AsciiReply r = parseAsciiLine(line, inflight_->letter, 2);
        SensorValues v;
        if (storeAsciiValues(inflight_->letter, r, v)) {
          completeRequest();
          publish(v);
          if (p == Purpose::init) {
            goReady();
          } else {
            pump();
          }
        } else {
          countProtocolError("bad reply '" + escapeBytes(line) + "'");
        }
        return;
      }
    }
  }

  unsigned streamMask() const {
    unsigned m = 0;
    for (Getter g : cfg_.poll) {
      switch (g) {
        case Getter::proximity: m |= stream::proximity; break;
        case Getter::steps: m |= stream::steps; break;
        case Getter::ambient: m |= stream::ambient; break;
        case Getter::speed: m |= stream::speed; break;
        case Getter::accel: m |= stream::accel; break;
        default: break;
      }
    }
    return m;
  }
  unsigned subscribe_mask_ = 0;
  int cap_version_ = 0;               // extension version the robot reported (0: stock)
  bool watchdog_active_ = false;      // the robot confirmed the motor watchdog (io thread)
  std::vector<Getter> poll_getters_;  // cfg_.poll minus what the firmware does not answer

  void onStreamFrame(const std::string& line) {
    SensorValues v;
    if (!stream::parseStreamFrame(line, v)) {
      countProtocolError("bad stream frame '" + escapeBytes(line) + "'");
      return;
    }
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.stream_frames;
    }
    publish(v);
  }

  void publish(const SensorValues& v) {
    const Timestamp now = steadyNow();
    SensorSnapshot copy;
    SensorCallback cb;
    {
      std::lock_guard<std::mutex> lock(m_);
      SensorSnapshot& s = sensors_;
      if (v.proximity) {
        s.values.proximity = v.proximity;
        s.proximity_time = now;
      }
      if (v.ambient) {
        s.values.ambient = v.ambient;
        s.ambient_time = now;
      }
      if (v.speed_steps_s) {
        s.values.speed_steps_s = v.speed_steps_s;
        s.speed_time = now;
      }
      if (v.accel) {
        s.values.accel = v.accel;
        s.accel_time = now;
      }
      if (v.microphone) s.values.microphone = v.microphone;
      if (v.battery_raw) {
        s.values.battery_raw = v.battery_raw;
        s.battery_time = now;
      }
      if (v.selector) s.values.selector = v.selector;
      if (v.steps) {
        const auto l = (*v.steps)[0];
        const auto r = (*v.steps)[1];
        if (!have_steps_) {
          s.left_steps_total = l;
          s.right_steps_total = r;
          have_steps_ = true;
        } else {
          s.left_steps_total += unwrapStepDelta(last_left_, l);
          s.right_steps_total += unwrapStepDelta(last_right_, r);
        }
        last_left_ = l;
        last_right_ = r;
        s.values.steps = v.steps;
        s.steps_time = now;
      }
      ++s.updates;
      copy = s;
      cb = sensor_cb_;
    }
    if (cb) invokeSensorCallback(copy);
  }

  void finishQuery(std::optional<std::string> reply) {
    Query q;
    {
      std::lock_guard<std::mutex> lock(m_);
      if (queries_.empty()) return;
      q = std::move(queries_.front());
      queries_.pop_front();
    }
    if (q.done) q.done(std::move(reply));
  }

  void failAllQueries() {
    std::deque<Query> qs;
    {
      std::lock_guard<std::mutex> lock(m_);
      qs.swap(queries_);
    }
    for (auto& q : qs) {
      if (q.done) q.done(std::nullopt);
    }
  }

  void onTimeout() {
    if (!inflight_) return;
    const Purpose p = inflight_->purpose;
    if (p == Purpose::query) finishQuery(std::nullopt);
    inflight_.reset();
    reader_.expectNothing();
    {
      std::lock_guard<std::mutex> lock(m_);
      ++stats_.timeouts;
    }
    if (p == Purpose::version) {
      if (sync_attempt_ < cfg_.sync_attempts) {
        write(bytesOf("\r"));
        sendVersion();
      } else {
        failConnection("no reply to the version command after " + std::to_string(cfg_.sync_attempts) +
                       " tries (robot silent or not an e-puck)");
      }
      return;
    }
    if (phase_ != Phase::running) {
      if (++failed_rounds_ < cfg_.sync_attempts) {
        beginSync();
      } else {
        failConnection("robot stopped answering during the connection sequence");
      }
      return;
    }
    log::logger()->warn("link {}: no reply within {} ms; stopping the wheels and resynchronising", cfg_.name,
                        cfg_.reply_timeout_ms);
    setError("no reply within " + std::to_string(cfg_.reply_timeout_ms) + " ms");
    {
      std::lock_guard<std::mutex> lock(m_);
      pending_motor_.reset();  // safety: the stop wins over older commands
    }
    setState(LinkState::degraded);
    beginSync();
  }

  void desync(const std::string& why) {
    log::logger()->warn("link {}: {}; stopping the wheels and resynchronising", cfg_.name, why);
    setError(why);
    {
      std::lock_guard<std::mutex> lock(m_);
      pending_motor_.reset();
    }
    request_timer_.cancel();
    inflight_.reset();
    setState(LinkState::degraded);
    beginSync();
  }

  // ---- scheduling -----------------------------------------------------------------------------
  void pump() {
    if (phase_ != Phase::running || !port_) return;
    const auto now = Clock::now();
    std::optional<std::pair<int, int>> motor;
    {
      std::lock_guard<std::mutex> lock(m_);
      motor = pending_motor_;
    }
    const bool motor_ok = motor && (now - last_motor_write_ >= milliseconds(cfg_.min_motor_interval_ms));
    if (inflight_) {
      // One reply-bearing request at a time; a few tiny motor-only writes may follow it (they
      // queue in the robot's 64-byte ring while it answers and need no reply).
      if (motor_ok && setters_in_flight_ < cfg_.max_setters_in_flight) {
        ++setters_in_flight_;
        sendMotorOnly(*motor, now);
      } else if (motor && setters_in_flight_ < cfg_.max_setters_in_flight) {
        armPump(last_motor_write_ + milliseconds(cfg_.min_motor_interval_ms));
      }  // else: the reply's completion pumps again
      return;
    }
    {
      std::unique_lock<std::mutex> lock(m_);
      if (!queries_.empty()) {
        const Query& q = queries_.front();
        const std::string line = q.line;
        const char letter = q.letter;
        const int timeout_ms = q.timeout_ms;
        lock.unlock();
        if (motor_ok) sendMotorOnly(*motor, now);
        sendAscii(line, letter, Purpose::query, timeout_ms);
        return;
      }
    }
    const bool polling = !stream_active_ && cfg_.poll_period_ms >= 0 && !poll_getters_.empty();
    const auto next_poll = last_poll_ + milliseconds(std::max(0, cfg_.poll_period_ms));
    if (polling && now >= next_poll) {
      BinaryRequest req;
      if (motor) {
        takeMotor(*motor, now);
        req.setSpeed(motor->first, motor->second);
      }
      for (Getter g : poll_getters_) req.get(g);
      last_poll_ = now;
      sendBinary(std::move(req), Purpose::poll);
      return;
    }
    if (motor_ok) {
      sendMotorOnly(*motor, now);
    }
    const auto since = std::max(last_rx_, last_request_);
    auto next_heartbeat = since + milliseconds(cfg_.heartbeat_ms);
    if (watchdog_active_) {  // the robot must hear a command well within its watchdog timeout
      next_heartbeat = std::min(next_heartbeat,
                                std::max(last_request_, last_motor_write_) + milliseconds(cfg_.motor_watchdog_ms / 3));
    }
    if (now >= next_heartbeat) {
      if (stream_active_) {
        sendAscii(ascii::getStepCounters(), 'Q', Purpose::heartbeat);
      } else {
        sendBinary(BinaryRequest().getStepCounters(), Purpose::heartbeat);
      }
      return;
    }
    auto next = next_heartbeat;
    if (polling) next = std::min(next, next_poll);
    {
      std::lock_guard<std::mutex> lock(m_);
      if (pending_motor_) next = std::min(next, last_motor_write_ + milliseconds(cfg_.min_motor_interval_ms));
    }
    armPump(next);
  }

  void armPump(Clock::time_point when) {
    pump_timer_.expires_at(when);
    pump_timer_.async_wait(guarded([this](const boost::system::error_code& ec) {
      if (!ec) pump();
    }));
  }

  void takeMotor(const std::pair<int, int>& m, Clock::time_point now) {
    std::lock_guard<std::mutex> lock(m_);
    if (pending_motor_ == m) pending_motor_.reset();
    last_motor_sent_ = m;
    ++stats_.motor_writes;
    last_motor_write_ = now;
  }

  void sendMotorOnly(const std::pair<int, int>& m, Clock::time_point now) {
    takeMotor(m, now);
    write(BinaryRequest().setSpeed(m.first, m.second).encode());
  }

  void requestStop(int /*unused*/) {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_requested_ = true;
      pending_motor_.reset();
    }
    reconnect_timer_.cancel();
    auto finish = [self = shared_from_this()] {
      self->closePort();
      self->failAllQueries();
      self->setState(LinkState::stopped);
    };
    if (port_ &&
        (phase_ == Phase::running || phase_ == Phase::init || phase_ == Phase::version || phase_ == Phase::capability ||
         phase_ == Phase::subscribe || phase_ == Phase::watchdog || phase_ == Phase::draining)) {
      std::vector<std::uint8_t> b;
      if (stream_active_) {
        const auto u = bytesOf(stream::subscribe(0, 0));
        b.insert(b.end(), u.begin(), u.end());
      }
      const auto s = stopFromAnyState();
      b.insert(b.end(), s.begin(), s.end());
      writeStop(std::move(b), finish);
      // If the write never completes (port wedged), close anyway.
      ++sync_seq_;  // a queued drain completion must not start a V now
      phase_timer_.expires_after(milliseconds(300));
      phase_timer_.async_wait(guarded([finish](const boost::system::error_code& ec) {
        if (!ec) finish();
      }));
    } else {
      finish();
    }
  }
};

// ---- RobotLink --------------------------------------------------------------------------------

RobotLink::RobotLink(IoThread& io, PortFactory factory, LinkConfig config)
    : impl_(std::make_shared<Impl>(io, std::move(factory), config)), config_(std::move(config)) {}

std::shared_ptr<RobotLink> RobotLink::create(IoThread& io, PortFactory factory, LinkConfig config) {
  MOREPUCKS_THROW_UNLESS(static_cast<bool>(factory), "RobotLink needs a port factory");
  MOREPUCKS_THROW_UNLESS(config.reply_timeout_ms > 0 && config.drain_ms >= 0 && config.sync_attempts > 0,
                         "link timeouts must be positive");
  MOREPUCKS_THROW_UNLESS(config.backoff_initial_ms > 0 && config.backoff_max_ms >= config.backoff_initial_ms,
                         "link backoff must be positive and max >= initial");
  MOREPUCKS_THROW_UNLESS(config.heartbeat_ms > 0 && config.min_motor_interval_ms >= 0 && config.stream_period_ms >= 0,
                         "link periods must not be negative");
  MOREPUCKS_THROW_UNLESS(config.motor_watchdog_ms == 0 || config.motor_watchdog_ms >= 60,
                         "the motor watchdog timeout must be 0 (off) or at least 60 ms");
  return std::shared_ptr<RobotLink>(new RobotLink(io, std::move(factory), std::move(config)));
}

RobotLink::~RobotLink() {
  impl_->clearCallbacks();  // what they capture may be going away with the link's owner
  if (impl_->io_.onIoThread()) {
    impl_->io_.post([impl = impl_] { impl->requestStop(0); });
  } else {
    stop(300);
  }
}

void RobotLink::start() {
  {
    std::lock_guard<std::mutex> lock(impl_->m_);
    if (impl_->started_ || impl_->stop_requested_) return;
    impl_->started_ = true;
    impl_->state_ = LinkState::connecting;  // so that waitFor(disconnected) means a failure
  }
  impl_->io_.post([impl = impl_] { impl->connect(); });
}

void RobotLink::stop(int timeout_ms) {
  impl_->io_.post([impl = impl_] { impl->requestStop(0); });
  if (timeout_ms > 0 && !impl_->io_.onIoThread()) {
    std::unique_lock<std::mutex> lock(impl_->m_);
    impl_->cv_.wait_for(lock, milliseconds(timeout_ms), [&] { return impl_->stop_delivered_; });
  }
}

void RobotLink::setSpeed(double left_steps_s, double right_steps_s) {
  const int l = clampSpeedCommand(left_steps_s, config_.max_speed_steps_s);
  const int r = clampSpeedCommand(right_steps_s, config_.max_speed_steps_s);
  {
    std::lock_guard<std::mutex> lock(impl_->m_);
    if (impl_->stop_requested_) return;
    ++impl_->stats_.motor_commands;
    if (impl_->last_motor_sent_ == std::make_pair(l, r)) {
      impl_->pending_motor_.reset();  // the robot already runs at this speed
      return;
    }
    impl_->pending_motor_ = std::make_pair(l, r);
  }
  impl_->io_.post([impl = impl_] { impl->pump(); });
}

void RobotLink::queryAscii(std::string line, char letter, std::function<void(std::optional<std::string>)> done,
                           int lines, int timeout_ms) {
  MOREPUCKS_THROW_UNLESS(lines >= 1 && timeout_ms >= 0, "queryAscii needs lines >= 1 and timeout_ms >= 0");
  {
    std::lock_guard<std::mutex> lock(impl_->m_);
    if (impl_->stop_requested_) {
      if (done) impl_->io_.post([done] { done(std::nullopt); });
      return;
    }
    impl_->queries_.push_back(Impl::Query{std::move(line), letter, std::move(done), lines, timeout_ms, {}, 0});
  }
  impl_->io_.post([impl = impl_] { impl->pump(); });
}

LinkState RobotLink::state() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->state_;
}

bool RobotLink::waitFor(LinkState s, int timeout_ms) const {
  std::unique_lock<std::mutex> lock(impl_->m_);
  return impl_->cv_.wait_for(lock, milliseconds(timeout_ms), [&] { return impl_->state_ == s; });
}

LinkStats RobotLink::stats() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->stats_;
}

SensorSnapshot RobotLink::sensors() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->sensors_;
}

std::string RobotLink::version() const {
  return impl_->version();
}

FirmwareVariant RobotLink::firmware() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->firmware_;
}

int RobotLink::motorWatchdogMs() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->watchdog_ms_;
}

bool RobotLink::streaming() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->streaming_;
}

std::string RobotLink::lastError() const {
  std::lock_guard<std::mutex> lock(impl_->m_);
  return impl_->last_error_;
}

void RobotLink::onStateChange(StateCallback cb) {
  std::lock_guard<std::recursive_mutex> cl(impl_->cb_m_);  // a running callback finishes first
  std::lock_guard<std::mutex> lock(impl_->m_);
  impl_->state_cb_ = std::move(cb);
}

void RobotLink::onSensors(SensorCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->m_);
  impl_->sensor_cb_ = std::move(cb);
}

}  // namespace morepucks::comm
