// SPDX-License-Identifier: GPL-3.0-or-later
// The RobotLink facade: its thread-safe public API over the shared state, the lifetime of its
// callbacks, and the state changes it announces (the session and scheduler are in link_session.cpp
// and link_scheduler.cpp).
#include "morepucks/comm/robot_link.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/epuck.hpp"

#include "robot_link_impl.hpp"

namespace morepucks::comm {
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
  return std::chrono::duration_cast<Timestamp>(LinkClock::now().time_since_epoch());
}

double LinkStats::rttPercentile(double p) const {
  if (rtt_recent_ms.empty()) return 0.0;
  std::vector<double> v = rtt_recent_ms;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  return v[static_cast<std::size_t>(std::lround(pos))];
}

// ---- Impl: state changes and callbacks ----------------------------------------------------------

RobotLink::Impl::Impl(IoThread& io, PortFactory factory, LinkConfig config)
    : io_(io),
      factory_(std::move(factory)),
      cfg_(std::move(config)),
      request_timer_(io.context()),
      phase_timer_(io.context()),
      reconnect_timer_(io.context()),
      stop_check_timer_(io.context()),
      pump_timer_(io.context()) {}

// ---- LinkShared: the wheels ---------------------------------------------------------------------

bool LinkShared::command(WheelPair m, LinkClock::time_point now) {
  const WheelPair before = wheels.commanded;
  wheels.commanded = m;
  bool begins = false;
  if (m == WheelPair{0, 0}) {
    if (before != m) {
      stop_wanted_since = now;
      stop_reported = false;
      begins = true;
    }
  } else {
    stop_wanted_since.reset();
    stop_reported = false;
  }
  account(now);
  return begins;
}

void LinkShared::account(LinkClock::time_point now) {
  if (!accounting) return;
  if (!wheels.matches()) {
    if (!unconfirmed_since) unconfirmed_since = now;
  } else if (unconfirmed_since) {
    stats.unconfirmed_s += std::chrono::duration<double>(now - *unconfirmed_since).count();
    unconfirmed_since.reset();
  }
}

void LinkShared::begin(LinkClock::time_point now) {
  started = true;
  state = LinkState::connecting;  // so that waitFor(disconnected) means a failure
  accounting = true;
  stop_wanted_since = now;
  account(now);
}

std::optional<StopReport> LinkShared::takeLateStop(std::optional<LinkClock::time_point> since) {
  if (stop_wanted_since != since || stop_reported || wheels.stopConfirmed()) return std::nullopt;
  stop_reported = true;
  return StopReport{false, steadyNow(), wheels.confirmed};
}

StopReport LinkShared::finish(LinkClock::time_point now, bool& report) {
  account(now);
  if (accounting && unconfirmed_since) {  // the time still unconfirmed counts up to the end
    stats.unconfirmed_s += std::chrono::duration<double>(now - *unconfirmed_since).count();
    unconfirmed_since.reset();
  }
  accounting = false;
  StopReport out{wheels.stopConfirmed(), steadyNow(), wheels.confirmed};
  if (out.confirmed) out.at = wheels.confirmed_at;
  report = !out.confirmed || stop_wanted_since.has_value();
  stop_wanted_since.reset();
  stop_outcome = out;
  return out;
}

LinkStats LinkShared::statsAt(LinkClock::time_point now) const {
  LinkStats st = stats;
  if (accounting && unconfirmed_since) {
    st.unconfirmed_s += std::chrono::duration<double>(now - *unconfirmed_since).count();
  }
  return st;
}

StopReport LinkShared::outcome() const {
  if (stop_outcome) return *stop_outcome;
  return StopReport{wheels.stopConfirmed(), steadyNow(), wheels.confirmed};
}

std::optional<StopReport> LinkShared::takeConfirmedStop() {
  if (!stop_wanted_since || !wheels.stopConfirmed()) return std::nullopt;
  stop_wanted_since.reset();
  stop_reported = false;
  return StopReport{true, wheels.confirmed_at, wheels.confirmed};
}

void RobotLink::Impl::setState(LinkState s) {
  bool has_callback = false;
  const bool changed = guarded_state_.with([&](LinkShared& sh) {
    if (sh.state == s || sh.state == LinkState::stopped) return false;  // stopped is terminal
    sh.state = s;
    has_callback = static_cast<bool>(sh.state_cb);
    return true;
  });
  if (!changed) return;
  if (s != LinkState::stopped) guarded_state_.notify();
  log::logger()->debug("link {}: {}", cfg_.name, toString(s));
  if (has_callback) invokeStateCallback(s);
  if (s == LinkState::stopped) {
    // stop() returns only once the owner has heard "stopped", so nothing it logs next can be
    // overtaken by this link's last state change.
    guarded_state_.with([](LinkShared& sh) { sh.stop_delivered = true; });
    guarded_state_.notify();
  }
}

void RobotLink::Impl::invokeStateCallback(LinkState s) {
  std::lock_guard<std::recursive_mutex> cl(cb_m_);
  // Read under the lock: ~RobotLink may have cleared it meanwhile.
  const StateCallback cb = guarded_state_.with([](const LinkShared& sh) { return sh.state_cb; });
  if (cb) cb(s);
}

void RobotLink::Impl::invokeSensorCallback(const SensorSnapshot& snap) {
  std::lock_guard<std::recursive_mutex> cl(cb_m_);
  const SensorCallback cb = guarded_state_.with([](const LinkShared& sh) { return sh.sensor_cb; });
  if (cb) cb(snap);
}

void RobotLink::Impl::invokeStopCallback(const StopReport& report) {
  std::lock_guard<std::recursive_mutex> cl(cb_m_);
  const StopCallback cb = guarded_state_.with([](const LinkShared& sh) { return sh.stop_cb; });
  if (cb) cb(report);
}

void RobotLink::Impl::clearCallbacks() {
  std::lock_guard<std::recursive_mutex> cl(cb_m_);
  guarded_state_.with([](LinkShared& sh) {
    sh.state_cb = nullptr;
    sh.sensor_cb = nullptr;
    sh.stop_cb = nullptr;
  });
}

void RobotLink::Impl::setError(const std::string& msg) {
  guarded_state_.with([&](LinkShared& sh) { sh.last_error = msg; });
}

bool RobotLink::Impl::stopRequested() const {
  return guarded_state_.with([](const LinkShared& sh) { return sh.stop_requested; });
}

std::string RobotLink::Impl::version() const {
  return guarded_state_.with([](const LinkShared& sh) { return sh.version; });
}

// ---- RobotLink --------------------------------------------------------------------------------

RobotLink::RobotLink(IoThread& io, PortFactory factory, LinkConfig config)
    : impl_(std::make_shared<Impl>(io, std::move(factory), std::move(config))) {}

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
    impl_->io_.post([impl = impl_] { impl->requestStop(300); });
  } else {
    stop(300);
  }
}

const LinkConfig& RobotLink::config() const {
  return impl_->cfg_;
}

void RobotLink::start() {
  const bool first = impl_->guarded_state_.with([](LinkShared& sh) {
    if (sh.started || sh.stop_requested) return false;
    sh.begin(LinkClock::now());
    return true;
  });
  if (first) impl_->io_.post([impl = impl_] { impl->connect(); });
}

StopReport RobotLink::stop(int timeout_ms) {
  const int budget = timeout_ms > 0 ? timeout_ms : impl_->cfg_.reply_timeout_ms;
  impl_->io_.post([impl = impl_, budget] { impl->requestStop(budget); });
  if (!impl_->io_.onIoThread()) {
    impl_->guarded_state_.waitFor([](const LinkShared& sh) { return sh.stop_delivered; }, milliseconds(budget + 500));
  }
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.outcome(); });
}

void RobotLink::setSpeed(double left_steps_s, double right_steps_s) {
  const int l = clampSpeedCommand(left_steps_s, impl_->cfg_.max_speed_steps_s);
  const int r = clampSpeedCommand(right_steps_s, impl_->cfg_.max_speed_steps_s);
  bool started = false;
  const bool send = impl_->guarded_state_.with([&](LinkShared& sh) {
    if (sh.stop_requested) return false;
    ++sh.stats.motor_commands;
    started = sh.command({l, r}, LinkClock::now());
    return sh.motorPending();
  });
  impl_->guarded_state_.notify();
  if (!send && !started) return;
  impl_->io_.post([impl = impl_, started] {
    if (started) impl->armStopCheck();
    impl->pump();
  });
}

WheelState RobotLink::wheels() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.wheels; });
}

bool RobotLink::waitMotorCommandSent(int timeout_ms) const {
  return impl_->guarded_state_.waitFor(
      [](const LinkShared& sh) { return !sh.motorPending() || sh.stop_requested || sh.state != LinkState::ready; },
      milliseconds(timeout_ms));
}

void RobotLink::queryAscii(std::string line, char letter, std::function<void(std::optional<std::string>)> done,
                           int lines, int timeout_ms) {
  MOREPUCKS_THROW_UNLESS(lines >= 1 && timeout_ms >= 0, "queryAscii needs lines >= 1 and timeout_ms >= 0");
  const bool queued = impl_->guarded_state_.with([&](LinkShared& sh) {
    if (sh.stop_requested) return false;
    sh.queries.push_back(LinkQuery{std::move(line), letter, done, lines, timeout_ms, {}, 0});
    return true;
  });
  if (!queued) {
    if (done) impl_->io_.post([done] { done(std::nullopt); });
    return;
  }
  impl_->io_.post([impl = impl_] { impl->pump(); });
}

LinkState RobotLink::state() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.state; });
}

bool RobotLink::waitFor(LinkState s, int timeout_ms) const {
  return impl_->guarded_state_.waitFor([s](const LinkShared& sh) { return sh.state == s; }, milliseconds(timeout_ms));
}

LinkStats RobotLink::stats() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.statsAt(LinkClock::now()); });
}

SensorSnapshot RobotLink::sensors() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.sensors.snapshot(); });
}

std::string RobotLink::version() const {
  return impl_->version();
}

FirmwareVariant RobotLink::firmware() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.firmware; });
}

int RobotLink::motorWatchdogMs() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.watchdog_ms; });
}

bool RobotLink::streaming() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.streaming; });
}

std::string RobotLink::lastError() const {
  return impl_->guarded_state_.with([](const LinkShared& sh) { return sh.last_error; });
}

void RobotLink::onStateChange(StateCallback cb) {
  std::lock_guard<std::recursive_mutex> cl(impl_->cb_m_);  // a running callback finishes first
  impl_->guarded_state_.with([&](LinkShared& sh) { sh.state_cb = std::move(cb); });
}

void RobotLink::onSensors(SensorCallback cb) {
  impl_->guarded_state_.with([&](LinkShared& sh) { sh.sensor_cb = std::move(cb); });
}

void RobotLink::onStop(StopCallback cb) {
  std::lock_guard<std::recursive_mutex> cl(impl_->cb_m_);
  impl_->guarded_state_.with([&](LinkShared& sh) { sh.stop_cb = std::move(cb); });
}

}  // namespace morepucks::comm
