// SPDX-License-Identifier: GPL-3.0-or-later
// The session of a RobotLink (io thread): opening the port, the connection and resync sequence
// (stop, drain, V, streaming capability, subscription, motor watchdog, first step counters), the
// replies to the request in flight, timeouts and resyncs, reconnecting with backoff, and stopping.
#include <algorithm>
#include <cctype>

#include "morepucks/log/logging.hpp"

#include "robot_link_impl.hpp"

namespace morepucks::comm {
using std::chrono::milliseconds;

// ---- connection -----------------------------------------------------------------------------

void RobotLink::Impl::connect() {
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
    guarded_state_.count(&LinkStats::connect_failures);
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
void RobotLink::Impl::beginSync() {
  phase_ = Phase::draining;
  inflight_.reset();
  request_timer_.cancel();
  stream_active_ = false;
  watchdog_active_ = false;
  guarded_state_.with([](LinkShared& sh) {
    sh.streaming = false;
    sh.watchdog_ms = 0;
  });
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

void RobotLink::Impl::sendVersion() {
  phase_ = Phase::version;
  ++sync_attempt_;
  sendAscii(ascii::version(), 'V', Purpose::version);
}

void RobotLink::Impl::afterVersion() {
  if (cfg_.use_streaming) {
    phase_ = Phase::capability;
    sendAscii(stream::capabilityQuery(), '#', Purpose::capability);
  } else {
    startInit();
  }
}

/// Extension version 2: ask the robot to stop its own wheels when the host falls silent.
void RobotLink::Impl::armWatchdogOrInit() {
  if (cap_version_ < stream::kWatchdogVersion || cfg_.motor_watchdog_ms <= 0) {
    startInit();
    return;
  }
  phase_ = Phase::watchdog;
  sendAscii(stream::armWatchdog(cfg_.motor_watchdog_ms), '#', Purpose::watchdog);
}

void RobotLink::Impl::startInit() {
  phase_ = Phase::init;
  sendAscii(ascii::getStepCounters(), 'Q', Purpose::init);
}

void RobotLink::Impl::goReady() {
  phase_ = Phase::running;
  backoff_ms_ = 0;
  failed_rounds_ = 0;
  guarded_state_.with([this](LinkShared& sh) {
    ++sh.stats.connects;
    sh.streaming = stream_active_;
    sh.watchdog_ms = watchdog_active_ ? cfg_.motor_watchdog_ms : 0;
  });
  log::logger()->info("link {}: ready ({}{})", cfg_.name, version(), stream_active_ ? ", streaming extension" : "");
  setState(LinkState::ready);
  pump();
}

void RobotLink::Impl::closePort() {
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

void RobotLink::Impl::failConnection(const std::string& msg) {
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

// ---- replies ----------------------------------------------------------------------------------

void RobotLink::Impl::startRead() {
  if (!port_) return;
  port_->asyncReadSome(guarded([this](const std::error_code& ec, const std::uint8_t* data, std::size_t n) {
    if (ec) {
      if (ec == std::errc::operation_canceled) return;
      guarded_state_.count(&LinkStats::io_errors);
      failConnection("serial read failed (" + ec.message() + "); robot or port gone");
      return;
    }
    onBytes(data, n);
    startRead();
  }));
}

void RobotLink::Impl::onBytes(const std::uint8_t* data, std::size_t n) {
  last_rx_ = LinkClock::now();
  guarded_state_.count(&LinkStats::bytes_received, n);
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

void RobotLink::Impl::countProtocolError(const std::string& what) {
  guarded_state_.count(&LinkStats::protocol_errors);
  log::logger()->debug("link {}: {}", cfg_.name, what);
}

void RobotLink::Impl::onBinaryReply(const std::vector<std::uint8_t>& bytes) {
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

void RobotLink::Impl::onLine(const std::string& line) {
  if (!inflight_ || inflight_->binary) {
    if (!isHardwareVersionLine(line)) countProtocolError("unexpected line '" + escapeBytes(line) + "'");
    return;
  }
  if (isHardwareVersionLine(line)) return;
  const Purpose p = inflight_->purpose;
  switch (p) {
    case Purpose::version: onVersionLine(line); return;
    case Purpose::capability: onCapabilityLine(line); return;
    case Purpose::subscribe: onSubscribeLine(line); return;
    case Purpose::watchdog: onWatchdogLine(line); return;
    case Purpose::query: onQueryLine(line); return;
    case Purpose::init:
    case Purpose::heartbeat:
    case Purpose::poll: onValuesLine(line, p); return;
  }
}

void RobotLink::Impl::onVersionLine(const std::string& line) {
  AsciiReply r = parseAsciiLine(line, 'V');
  if (r.status == LineStatus::ok && r.text.rfind("Version", 0) == 0) {
    const FirmwareVariant fw = detectFirmware(r.text);
    guarded_state_.with([&](LinkShared& sh) {
      sh.version = r.text;
      sh.firmware = fw;
    });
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
  } else if (parseAsciiLine(line, 'S').status == LineStatus::ok) {
    // The reply to the resync's own stop, later than the drain (a slow radio, a loaded host): the
    // robot answering what we sent, not noise. Keep waiting for the V reply.
    log::logger()->debug("link {}: the reply to the resync's stop came after the drain", cfg_.name);
  } else {
    countProtocolError("bad V reply '" + escapeBytes(line) + "'");
  }
}

void RobotLink::Impl::onCapabilityLine(const std::string& line) {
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
}

void RobotLink::Impl::onSubscribeLine(const std::string& line) {
  onOptionalConfirmation(line, stream::isSubscribeConfirmation(line, subscribe_mask_), "subscribe", [this]() {
    stream_active_ = true;
    armWatchdogOrInit();
  });
}

void RobotLink::Impl::onWatchdogLine(const std::string& line) {
  onOptionalConfirmation(line, stream::isWatchdogConfirmation(line, cfg_.motor_watchdog_ms), "watchdog", [this]() {
    watchdog_active_ = true;
    startInit();
  });
}

void RobotLink::Impl::onOptionalConfirmation(const std::string& line, bool confirmed, const char* what,
                                             const std::function<void()>& accepted) {
  if (confirmed) {
    completeRequest();
    accepted();
  } else if (parseAsciiLine(line, '#').status == LineStatus::not_found) {
    completeRequest();  // the robot lacks the feature: go on without it
    startInit();
  } else {
    countProtocolError(std::string("bad ") + what + " reply '" + escapeBytes(line) + "'");
  }
}

void RobotLink::Impl::onQueryLine(const std::string& line) {
  const char want = static_cast<char>(std::tolower(static_cast<unsigned char>(inflight_->letter)));
  const bool not_found = parseAsciiLine(line, inflight_->letter).status == LineStatus::not_found;
  if (line.front() != want && !not_found) {
    countProtocolError("bad reply '" + escapeBytes(line) + "'");
    return;
  }
  bool complete = true;
  std::string reply = line;
  guarded_state_.with([&](LinkShared& sh) {
    if (!sh.queries.empty() && !not_found) {
      LinkQuery& q = sh.queries.front();
      q.collected += (q.got++ > 0 ? "\n" : "") + line;
      complete = q.got >= q.lines;
      reply = q.collected;
    }
  });
  if (!complete) return;  // more lines of a multi-line reply (e.g. K) to come
  completeRequest();
  finishQuery(reply);
  pump();
}

void RobotLink::Impl::onValuesLine(const std::string& line, Purpose p) {
  AsciiReply r = parseAsciiLine(line, inflight_->letter, 2);
  SensorValues v;
  if (!storeAsciiValues(inflight_->letter, r, v)) {
    countProtocolError("bad reply '" + escapeBytes(line) + "'");
    return;
  }
  completeRequest();
  publish(v);
  if (p == Purpose::init) {
    goReady();
  } else {
    pump();
  }
}

unsigned RobotLink::Impl::streamMask() const {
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

void RobotLink::Impl::onStreamFrame(const std::string& line) {
  SensorValues v;
  if (!stream::parseStreamFrame(line, v)) {
    countProtocolError("bad stream frame '" + escapeBytes(line) + "'");
    return;
  }
  guarded_state_.count(&LinkStats::stream_frames);
  publish(v);
}

void RobotLink::Impl::publish(const SensorValues& v) {
  const Timestamp now = steadyNow();
  bool has_callback = false;
  const SensorSnapshot copy = guarded_state_.with([&](LinkShared& sh) {
    has_callback = static_cast<bool>(sh.sensor_cb);
    return sh.sensors.update(v, now);
  });
  if (has_callback) invokeSensorCallback(copy);
}

void RobotLink::Impl::finishQuery(std::optional<std::string> reply) {
  std::optional<LinkQuery> q = guarded_state_.with([](LinkShared& sh) -> std::optional<LinkQuery> {
    if (sh.queries.empty()) return std::nullopt;
    LinkQuery front = std::move(sh.queries.front());
    sh.queries.pop_front();
    return front;
  });
  if (q && q->done) q->done(std::move(reply));
}

void RobotLink::Impl::failAllQueries() {
  std::deque<LinkQuery> qs;
  guarded_state_.with([&](LinkShared& sh) { qs.swap(sh.queries); });
  for (auto& q : qs) {
    if (q.done) q.done(std::nullopt);
  }
}

// ---- timeouts and resync ----------------------------------------------------------------------

void RobotLink::Impl::onTimeout() {
  if (!inflight_) return;
  const Purpose p = inflight_->purpose;
  if (p == Purpose::query) finishQuery(std::nullopt);
  inflight_.reset();
  reader_.expectNothing();
  guarded_state_.count(&LinkStats::timeouts);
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
  guarded_state_.with([](LinkShared& sh) { sh.pending_motor.reset(); });  // safety: the stop wins over older commands
  guarded_state_.notify();
  setState(LinkState::degraded);
  beginSync();
}

void RobotLink::Impl::desync(const std::string& why) {
  log::logger()->warn("link {}: {}; stopping the wheels and resynchronising", cfg_.name, why);
  setError(why);
  guarded_state_.with([](LinkShared& sh) { sh.pending_motor.reset(); });
  guarded_state_.notify();
  request_timer_.cancel();
  inflight_.reset();
  setState(LinkState::degraded);
  beginSync();
}

void RobotLink::Impl::requestStop() {
  guarded_state_.with([](LinkShared& sh) {
    sh.stop_requested = true;
    sh.pending_motor.reset();
  });
  guarded_state_.notify();
  reconnect_timer_.cancel();
  auto finish = [self = shared_from_this()] {
    self->closePort();
    self->failAllQueries();
    self->setState(LinkState::stopped);
  };
  if (!port_ || phase_ == Phase::idle) {
    finish();
    return;
  }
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
}

}  // namespace morepucks::comm
