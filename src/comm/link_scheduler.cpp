// SPDX-License-Identifier: GPL-3.0-or-later
// The scheduler of a RobotLink (io thread): what to send next (one reply-bearing request at a
// time: a queued query, a sensor poll with the pending speed, a speed check, a heartbeat; coalesced
// motor-only writes behind it; every binary request reads back the speed with -'E'), the write
// queue to the port, and the request timer with the RTT statistics.
#include <algorithm>

#include "robot_link_impl.hpp"

namespace morepucks::comm {
using std::chrono::milliseconds;

namespace {
constexpr std::size_t kRttWindow = 4096;
}  // namespace

// ---- write queue ------------------------------------------------------------------------------

void RobotLink::Impl::write(std::vector<std::uint8_t> bytes, std::function<void()> done) {
  writes_.push_back(PendingWrite{std::move(bytes), std::move(done)});
  if (!writing_) doWrite();
}

void RobotLink::Impl::writeStop(std::vector<std::uint8_t> bytes, std::function<void()> done) {
  const auto now = LinkClock::now();
  const bool started = guarded_state_.with([&](LinkShared& sh) {
    ++sh.stats.stops_sent;
    sh.written = WheelPair{0, 0};
    ++sh.speed_writes;
    sh.last_write_stop = true;
    sh.wheels.current = false;
    const bool s = sh.command({0, 0}, now);  // the stop wins over older commands
    sh.account(now);
    return s;
  });
  guarded_state_.notify();
  if (started) armStopCheck();
  write(std::move(bytes), std::move(done));
}

void RobotLink::Impl::doWrite() {
  if (!port_ || writes_.empty()) return;
  writing_ = true;
  const std::size_t n = writes_.front().bytes.size();
  port_->asyncWrite(writes_.front().bytes, guarded([this, n](const std::error_code& ec) {
                      writing_ = false;
                      if (ec) {
                        guarded_state_.count(&LinkStats::io_errors);
                        failConnection("serial write failed (" + ec.message() + ")");
                        return;
                      }
                      guarded_state_.count(&LinkStats::bytes_sent, n);
                      auto done = std::move(writes_.front().done);
                      writes_.pop_front();
                      if (done) done();
                      if (!writes_.empty()) doWrite();
                    }));
}

// ---- requests ---------------------------------------------------------------------------------

void RobotLink::Impl::startRequestTimer(int timeout_ms) {
  inflight_->seq = ++req_seq_;
  request_timer_.expires_after(milliseconds(timeout_ms > 0 ? timeout_ms : cfg_.reply_timeout_ms));
  request_timer_.async_wait(guarded([this, seq = req_seq_](const boost::system::error_code& ec) {
    // cancel() cannot recall a completion that is already queued: check it is still ours.
    if (!ec && inflight_ && inflight_->seq == seq) onTimeout();
  }));
}

void RobotLink::Impl::sendAscii(const std::string& text, char letter, Purpose purpose, int timeout_ms) {
  Inflight f{purpose, false, {}, letter, LinkClock::now(), 0, 0, std::nullopt};
  inflight_ = f;
  stampSpeedWrites();
  reader_.expectLines();
  last_request_ = f.sent;
  setters_in_flight_ = 0;  // the motor-only writes allowed behind this request (streaming heartbeats too)
  guarded_state_.count(&LinkStats::requests);
  write(bytesOf(text));
  startRequestTimer(timeout_ms);
}

void RobotLink::Impl::stampSpeedWrites() {
  guarded_state_.with([this](const LinkShared& sh) {
    inflight_->speed_writes = sh.speed_writes;
    inflight_->written = sh.written;
  });
}

void RobotLink::Impl::sendBinary(BinaryRequest req, Purpose purpose) {
  if (req.replyLength() > 0 && reader_.bufferedBytes() > 0) {
    // Leftover bytes would shift the reply (FS §5.4: drain and resync on a bad read).
    countProtocolError(std::to_string(reader_.bufferedBytes()) + " stray bytes before a binary request");
    desync("stray bytes from the robot");
    return;
  }
  const std::size_t len = req.replyLength();
  Inflight f{purpose, true, std::move(req), 0, LinkClock::now(), 0, 0, std::nullopt};
  auto bytes = f.request.encode();
  inflight_ = std::move(f);
  stampSpeedWrites();
  reader_.expectBinary(len);
  last_request_ = inflight_->sent;
  setters_in_flight_ = 0;
  guarded_state_.count(&LinkStats::requests);
  write(std::move(bytes));
  startRequestTimer();
}

void RobotLink::Impl::completeRequest() {
  const double rtt_ms = std::chrono::duration<double, std::milli>(LinkClock::now() - inflight_->sent).count();
  guarded_state_.with([rtt_ms](LinkShared& sh) {
    LinkStats& st = sh.stats;
    ++st.replies;
    st.rtt_last_ms = rtt_ms;
    st.rtt_mean_ms += (rtt_ms - st.rtt_mean_ms) / static_cast<double>(st.replies);
    if (st.rtt_recent_ms.size() >= kRttWindow) st.rtt_recent_ms.erase(st.rtt_recent_ms.begin());
    st.rtt_recent_ms.push_back(rtt_ms);
  });
  request_timer_.cancel();
  inflight_.reset();
  reader_.expectNothing();
}

// ---- scheduling -------------------------------------------------------------------------------

void RobotLink::Impl::pump() {
  if (phase_ != Phase::running || !port_) return;
  const auto now = LinkClock::now();
  const std::optional<WheelPair> motor = guarded_state_.with([](const LinkShared& sh) {
    return sh.motorPending() ? std::optional<WheelPair>(sh.wheels.commanded) : std::nullopt;
  });
  const bool motor_ok = motor && (now - last_motor_write_ >= milliseconds(cfg_.min_motor_interval_ms));
  if (!inflight_) {
    pumpIdle(now, motor, motor_ok);
    return;
  }
  // One reply-bearing request at a time; a few tiny motor-only writes may follow it (they
  // queue in the robot's 64-byte ring while it answers and need no reply).
  if (motor_ok && setters_in_flight_ < cfg_.max_setters_in_flight) {
    ++setters_in_flight_;
    sendMotorOnly(*motor, now);
  } else if (motor && setters_in_flight_ < cfg_.max_setters_in_flight) {
    armPump(last_motor_write_ + milliseconds(cfg_.min_motor_interval_ms));
  }  // else: the reply's completion pumps again
}

void RobotLink::Impl::pumpIdle(LinkClock::time_point now, const std::optional<std::pair<int, int>>& motor,
                               bool motor_ok) {
  const std::optional<LinkQuery> query = guarded_state_.with([](const LinkShared& sh) -> std::optional<LinkQuery> {
    if (sh.queries.empty()) return std::nullopt;
    const LinkQuery& q = sh.queries.front();
    return LinkQuery{q.line, q.letter, {}, q.lines, q.timeout_ms, {}, 0};
  });
  if (query) {
    if (motor_ok) sendMotorOnly(*motor, now);
    sendAscii(query->line, query->letter, Purpose::query, query->timeout_ms);
    return;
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
    if (std::find(poll_getters_.begin(), poll_getters_.end(), Getter::speed) == poll_getters_.end()) {
      req.getSpeed();  // every poll reads back the speed the robot executes
    }
    last_poll_ = now;
    sendBinary(std::move(req), Purpose::poll);
    return;
  }
  // The robot has not confirmed the speed written last: ask it now rather than at the next poll.
  const bool unconfirmed = guarded_state_.with([](const LinkShared& sh) { return !sh.wheels.current; });
  const auto check_at = last_request_ + milliseconds(cfg_.min_motor_interval_ms);
  if (unconfirmed && now >= check_at) {
    sendSpeedCheck(motor, now);
    return;
  }
  if (motor_ok) {
    sendMotorOnly(*motor, now);
  }
  const auto since = std::max(last_rx_, last_request_);
  auto next_heartbeat = since + milliseconds(cfg_.heartbeat_ms);
  if (watchdog_active_) {  // the robot must hear a command well within its watchdog timeout
    next_heartbeat =
        std::min(next_heartbeat, std::max(last_request_, last_motor_write_) + milliseconds(cfg_.motor_watchdog_ms / 3));
  }
  if (now >= next_heartbeat) {
    sendSpeedCheck(std::nullopt, now);
    return;
  }
  auto next = next_heartbeat;
  if (polling) next = std::min(next, next_poll);
  if (unconfirmed) next = std::min(next, check_at);
  if (guarded_state_.with([](const LinkShared& sh) { return sh.motorPending(); })) {
    next = std::min(next, last_motor_write_ + milliseconds(cfg_.min_motor_interval_ms));
  }
  armPump(next);
}

void RobotLink::Impl::sendSpeedCheck(const std::optional<WheelPair>& motor, LinkClock::time_point now) {
  if (stream_active_) {  // lines flow: the text E answers "e,l,r"
    if (motor) sendMotorOnly(*motor, now);
    sendAscii(ascii::getSpeed(), 'E', Purpose::heartbeat);
    return;
  }
  BinaryRequest req;
  if (motor) {
    takeMotor(*motor, now);
    req.setSpeed(motor->first, motor->second);
  }
  req.getSpeed();
  sendBinary(std::move(req), Purpose::heartbeat);
}

void RobotLink::Impl::armPump(LinkClock::time_point when) {
  pump_timer_.expires_at(when);
  pump_timer_.async_wait(guarded([this](const boost::system::error_code& ec) {
    if (!ec) pump();
  }));
}

void RobotLink::Impl::takeMotor(const std::pair<int, int>& m, LinkClock::time_point now) {
  guarded_state_.with([&](LinkShared& sh) {
    sh.written = m;
    ++sh.speed_writes;
    sh.last_write_stop = false;
    sh.wheels.current = false;
    ++sh.stats.motor_writes;
    sh.account(now);
  });
  last_motor_write_ = now;
  guarded_state_.notify();
}

void RobotLink::Impl::sendMotorOnly(const std::pair<int, int>& m, LinkClock::time_point now) {
  takeMotor(m, now);
  write(BinaryRequest().setSpeed(m.first, m.second).encode());
}

}  // namespace morepucks::comm
