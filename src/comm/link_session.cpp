// SPDX-License-Identifier: GPL-3.0-or-later
// The session of a RobotLink (io thread): opening the port, the connection and resync sequence
// (stop, drain, V, streaming capability, subscription, motor watchdog, first step counters), the
// replies to the request in flight and the speeds they confirm, timeouts and resyncs, reconnecting
// with backoff, and the confirmed stop.
#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "morepucks/comm/guardian.hpp"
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
  guardPort();
  startRead();
  beginSync();
}

void RobotLink::Impl::guardPort() {
  guard_token_ = Guardian::instance().guard(port_->nativeHandle(), confirmedStopSequence(), "e,0,0\r", cfg_.name);
}

/// Stops the wheels and resynchronises: the stop that works from any parser state (it also
/// closes a half line or an open binary sequence) ending in the speed 0/0, then a drain, then V.
/// Runs at every connect, reconnect, resync and before every V retry: stock firmware has no
/// watchdog, so a robot keeps the last speed it got until the host stops it, and a stop lost on the
/// radio must be sent again. The V reply then proves the stop arrived.
void RobotLink::Impl::beginSync(bool retry) {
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
  writeStop(stopSequence());
  if (!retry) sync_attempt_ = 0;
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
  if (guard_token_ != 0) {
    const bool stopped = guarded_state_.with([](const LinkShared& sh) { return sh.wheels.stopConfirmed(); });
    if (stopped) {
      Guardian::instance().release(guard_token_);
    } else {
      Guardian::instance().handOver(guard_token_);  // it goes on stopping the robot
    }
    guard_token_ = 0;
  }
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
  if (stopRequested()) {
    finishStop();
    return;
  }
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
        if (phase_ == Phase::stopping) {  // lines after the reply to a poll that was in flight
          if (inflight_ && inflight_->purpose == Purpose::stop) onStopLine(e.line);
          break;
        }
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
  if (v.speed_steps_s) onSpeedReport(*v.speed_steps_s);
  const Timestamp sampled = requestMidpoint();
  completeRequest();
  publish(v, sampled);
  if (phase_ == Phase::stopping) {
    awaitStopReply();  // the poll in flight when the stop was written has been answered
    return;
  }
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
    case Purpose::stop: onStopLine(line); return;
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
    onStopProved();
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
  if (v.speed_steps_s) onSpeedReport(*v.speed_steps_s);
  const Timestamp sampled = requestMidpoint();
  completeRequest();
  publish(v, sampled);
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
  publish(v, std::nullopt);
}

Timestamp RobotLink::Impl::requestMidpoint() const {
  const auto now = LinkClock::now();
  const auto mid = inflight_->sent + (now - inflight_->sent) / 2;
  return std::chrono::duration_cast<Timestamp>(mid.time_since_epoch());
}

void RobotLink::Impl::publish(const SensorValues& v, std::optional<Timestamp> sampled) {
  const Timestamp now = steadyNow();
  bool has_callback = false;
  const SensorSnapshot copy = guarded_state_.with([&](LinkShared& sh) {
    has_callback = static_cast<bool>(sh.sensor_cb);
    // A streamed frame has no request: it left the robot about half a round trip ago.
    const Timestamp read_at = sampled
                                  ? *sampled
                                  : now - std::chrono::duration_cast<Timestamp>(
                                              std::chrono::duration<double, std::milli>(0.5 * sh.stats.rtt_mean_ms));
    return sh.sensors.update(v, now, read_at);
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
  if (phase_ == Phase::stopping) {
    if (LinkClock::now() < stop_deadline_) {
      stopRound();  // the stop or its reply was lost: again
    } else {
      finishStop();
    }
    return;
  }
  if (p == Purpose::version) {
    if (sync_attempt_ < cfg_.sync_attempts) {
      beginSync(true);  // the stop may have been lost too: stop, drain, V again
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
  setState(LinkState::degraded);  // the resync's stop wins over older commands
  beginSync();
}

void RobotLink::Impl::desync(const std::string& why) {
  log::logger()->warn("link {}: {}; stopping the wheels and resynchronising", cfg_.name, why);
  setError(why);
  request_timer_.cancel();
  inflight_.reset();
  setState(LinkState::degraded);
  beginSync();
}

// ---- speeds the robot confirms -----------------------------------------------------------------

void RobotLink::Impl::onSpeedReport(const std::array<std::int16_t, 2>& echo) {
  const WheelPair e{echo[0], echo[1]};
  const auto now = LinkClock::now();
  const bool resend = guarded_state_.with([&](LinkShared& sh) {
    sh.wheels.confirmed = e;
    sh.wheels.confirmed_at = steadyNow();
    sh.wheels.current = inflight_->speed_writes == sh.speed_writes;
    bool lost = false;
    if (sh.wheels.current && inflight_->written && *inflight_->written != e) {
      sh.written.reset();  // the robot did not take what was written (lost bytes, the TV remote): again
      ++sh.stats.speed_resends;
      lost = true;
    }
    sh.account(now);
    return lost;
  });
  guarded_state_.notify();
  if (resend) {
    log::logger()->debug("link {}: the robot runs {} {}, not the speed written; sending it again", cfg_.name, e.first,
                         e.second);
  }
  reportConfirmedStop();
}

void RobotLink::Impl::onStopProved() {
  const auto now = LinkClock::now();
  guarded_state_.with([&](LinkShared& sh) {
    if (inflight_->speed_writes != sh.speed_writes || !sh.last_write_stop) return;
    sh.wheels.confirmed = WheelPair{0, 0};  // the stop ran before the V that was answered
    sh.wheels.confirmed_at = steadyNow();
    sh.wheels.current = true;
    sh.account(now);
  });
  guarded_state_.notify();
  reportConfirmedStop();
}

void RobotLink::Impl::reportConfirmedStop() {
  const auto r = guarded_state_.with([](LinkShared& sh) { return sh.takeConfirmedStop(); });
  if (r) invokeStopCallback(*r);
}

void RobotLink::Impl::armStopCheck() {
  const auto since = guarded_state_.with([](const LinkShared& sh) { return sh.stop_wanted_since; });
  if (!since) return;
  stop_check_timer_.expires_at(*since + milliseconds(cfg_.stop_confirm_ms));
  stop_check_timer_.async_wait([self = shared_from_this(), at = *since](const boost::system::error_code& ec) {
    if (ec) return;
    const auto late = self->guarded_state_.with([&](LinkShared& sh) { return sh.takeLateStop(at); });
    if (!late) return;
    log::logger()->warn("link {}: stop not confirmed after {} ms; still stopping", self->cfg_.name,
                        self->cfg_.stop_confirm_ms);
    self->invokeStopCallback(*late);
  });
}

// ---- stop() -----------------------------------------------------------------------------------

void RobotLink::Impl::requestStop(int budget_ms) {
  const auto now = LinkClock::now();
  const bool first = guarded_state_.with([&](LinkShared& sh) {
    if (sh.stop_requested && (phase_ == Phase::stopping || stop_finished_)) return false;
    sh.stop_requested = true;
    sh.command({0, 0}, now);
    return true;
  });
  guarded_state_.notify();
  if (!first) return;
  reconnect_timer_.cancel();
  stop_deadline_ = now + milliseconds(std::max(1, budget_ms));
  if (!port_ && guarded_state_.with([](const LinkShared& sh) { return sh.started; })) {
    std::string err;
    try {
      port_ = factory_(io_.context(), err);  // the link was down: one more try to reach the robot
    } catch (const std::exception& e) {
      err = e.what();
    }
    if (port_) {
      ++gen_;
      writes_.clear();
      writing_ = false;
      guardPort();
      startRead();
    }
  }
  if (!port_) {
    finishStop();
    return;
  }
  ++sync_seq_;  // a queued drain completion must not start a V now
  phase_timer_.cancel();
  stopRound();
}

/// One try: (unsubscribe,) the stop from any state with 0/0, and E, whose reply confirms it. A
/// binary poll still in flight is answered first (the robot runs bytes in order).
void RobotLink::Impl::stopRound() {
  const bool poll_in_flight = phase_ == Phase::running && inflight_ && inflight_->binary;
  phase_ = Phase::stopping;
  pump_timer_.cancel();
  std::vector<std::uint8_t> b;
  if (stream_active_) b = bytesOf(stream::subscribe(0, 0));
  const auto s = confirmedStopSequence();
  b.insert(b.end(), s.begin(), s.end());
  writeStop(std::move(b));
  if (!poll_in_flight) awaitStopReply();
}

void RobotLink::Impl::awaitStopReply() {
  request_timer_.cancel();
  reader_.clear();
  inflight_ = Inflight{Purpose::stop, false, {}, 'E', LinkClock::now(), 0, 0, std::nullopt};
  stampSpeedWrites();
  reader_.expectLines();
  guarded_state_.count(&LinkStats::requests);
  const auto left = std::chrono::duration_cast<milliseconds>(stop_deadline_ - LinkClock::now()).count();
  startRequestTimer(static_cast<int>(std::clamp<std::int64_t>(left, 1, cfg_.reply_timeout_ms)));
}

void RobotLink::Impl::onStopLine(const std::string& line) {
  const AsciiReply r = parseAsciiLine(line, 'E', 2);
  if (r.status != LineStatus::ok || r.values.size() != 2 || r.values[0] != 0 || r.values[1] != 0) {
    return;  // "s", a "z" for a stale line, a late reply: the stop's own E answers 0,0
  }
  onSpeedReport({0, 0});
  completeRequest();
  finishStop();
}

void RobotLink::Impl::finishStop() {
  if (stop_finished_) return;
  stop_finished_ = true;
  request_timer_.cancel();
  stop_check_timer_.cancel();
  const auto now = LinkClock::now();
  bool report = true;
  const StopReport r = guarded_state_.with([&](LinkShared& sh) { return sh.finish(now, report); });
  if (r.confirmed) {
    log::logger()->info("link {}: stopped (confirmed by the robot)", cfg_.name);
  } else {
    log::logger()->warn("link {}: stop NOT confirmed{}", cfg_.name,
                        r.last_confirmed ? fmt::format("; last confirmed speed {} {}", r.last_confirmed->first,
                                                       r.last_confirmed->second)
                                         : std::string("; the robot never reported its speed"));
  }
  if (report) invokeStopCallback(r);
  closePort();
  failAllQueries();
  setState(LinkState::stopped);
}

}  // namespace morepucks::comm
