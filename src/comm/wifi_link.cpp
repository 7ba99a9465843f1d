// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck 2's Wi-Fi link (see wifi_link.hpp): connecting, commands, the sensor stream and the
// speeds its step counters confirm, silence and reconnects, the confirmed stop.
#include "morepucks/comm/wifi_link.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <fmt/format.h>

#include "morepucks/comm/guardian.hpp"
#include "morepucks/comm/wifi_codec.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/epuck.hpp"

#include "robot_link_impl.hpp"

namespace morepucks::comm {
namespace asio = boost::asio;
using asio::ip::tcp;
using std::chrono::milliseconds;

namespace {
/// A sensor packet's step counters and when it came.
struct Sample {
  LinkClock::time_point t;
  std::int16_t left;
  std::int16_t right;
};
/// Packets sent before the robot took the command can still be in flight: only those that arrive
/// this long after the write count towards its confirmation (TCP delivery plus the robot's cycle).
constexpr milliseconds kTakeOver{60};
}  // namespace

struct WifiLink::Impl : std::enable_shared_from_this<WifiLink::Impl> {
  Impl(IoThread& io_thread, std::string h, int p, LinkConfig c)
      : io(io_thread),
        host(std::move(h)),
        port(p),
        cfg(std::move(c)),
        socket(io.context()),
        resolver(io.context()),
        silence(io.context()),
        reconnect_timer(io.context()),
        stop_timer(io.context()),
        stop_check(io.context()) {}

  IoThread& io;
  std::string host;
  int port;
  const LinkConfig cfg;
  GuardedLinkState shared;
  std::recursive_mutex cb_m;

  // io thread only
  tcp::socket socket;
  tcp::resolver resolver;
  asio::steady_timer silence;
  asio::steady_timer reconnect_timer;
  asio::steady_timer stop_timer;
  asio::steady_timer stop_check;
  std::uint64_t gen = 0;
  bool connected = false;
  bool writing = false;
  bool write_again = false;
  std::array<std::uint8_t, 2048> rx{};
  wifi::PacketReader reader;
  std::deque<Sample> samples;
  LinkClock::time_point written_at{};
  std::uint32_t guard_token = 0;
  int backoff_ms = 0;
  bool stopping = false;
  bool finished = false;
  LinkClock::time_point stop_deadline{};

  // ---- callbacks -------------------------------------------------------------------------------
  void stateCb(LinkState s) {
    std::lock_guard<std::recursive_mutex> l(cb_m);
    const auto cb = shared.with([](const LinkShared& sh) { return sh.state_cb; });
    if (cb) cb(s);
  }
  void stopCb(const StopReport& r) {
    std::lock_guard<std::recursive_mutex> l(cb_m);
    const auto cb = shared.with([](const LinkShared& sh) { return sh.stop_cb; });
    if (cb) cb(r);
  }
  void sensorCb(const SensorSnapshot& s) {
    std::lock_guard<std::recursive_mutex> l(cb_m);
    const auto cb = shared.with([](const LinkShared& sh) { return sh.sensor_cb; });
    if (cb) cb(s);
  }
  void setState(LinkState s) {
    const bool changed = shared.with([&](LinkShared& sh) {
      if (sh.state == s || sh.state == LinkState::stopped) return false;
      sh.state = s;
      return true;
    });
    if (!changed) return;
    shared.notify();
    log::logger()->debug("wifi link {}: {}", cfg.name, toString(s));
    stateCb(s);
    if (s == LinkState::stopped) {
      shared.with([](LinkShared& sh) { sh.stop_delivered = true; });
      shared.notify();
    }
  }
  void reportConfirmedStop() {
    const auto r = shared.with([](LinkShared& sh) { return sh.takeConfirmedStop(); });
    if (r) stopCb(*r);
  }

  // ---- connection ----------------------------------------------------------------------------
  void connect() {
    if (shared.with([](const LinkShared& sh) { return sh.stop_requested; })) return;
    setState(LinkState::connecting);
    const std::uint64_t g = ++gen;
    resolver.async_resolve(host, std::to_string(port),
                           [self = shared_from_this(), g](const boost::system::error_code& ec,
                                                          const tcp::resolver::results_type& results) {
                             if (g != self->gen) return;
                             if (ec) {
                               self->fail("cannot resolve " + self->host + ": " + ec.message());
                               return;
                             }
                             self->connectTo(results, g);
                           });
  }

  void connectTo(const tcp::resolver::results_type& results, std::uint64_t g) {
    armSilence(cfg.reply_timeout_ms * 2, "no TCP connection");
    asio::async_connect(
        socket, results, [self = shared_from_this(), g](const boost::system::error_code& ec, const tcp::endpoint&) {
          if (g != self->gen) return;
          if (ec) {
            self->shared.count(&LinkStats::connect_failures);
            self->fail("cannot connect to " + self->host + ":" + std::to_string(self->port) + ": " + ec.message());
            return;
          }
          self->onConnected();
        });
  }

  void onConnected() {
    connected = true;
    socket.set_option(tcp::no_delay(true));
    reader.clear();
    samples.clear();
    wifi::Command stop_packet;
    stop_packet.sensor_stream = false;
    const auto sp = wifi::encodeCommand(stop_packet);
    guard_token = Guardian::instance().guard(socket.native_handle(), {sp.begin(), sp.end()}, "", cfg.name);
    const auto now = LinkClock::now();
    const bool begins = shared.with([&](LinkShared& sh) {
      ++sh.stats.stops_sent;
      return sh.command({0, 0}, now);  // the connection's first command stops the robot
    });
    if (begins) armStopCheck();
    sendCommand();
    armSilence(cfg.reply_timeout_ms, "no packet from the robot");
    read();
  }

  void read() {
    socket.async_read_some(asio::buffer(rx),
                           [self = shared_from_this(), g = gen](const boost::system::error_code& ec, std::size_t n) {
                             if (g != self->gen) return;
                             if (ec) {
                               if (ec == asio::error::operation_aborted) return;
                               self->shared.count(&LinkStats::io_errors);
                               self->fail("connection lost (" + ec.message() + ")");
                               return;
                             }
                             self->onBytes(n);
                             if (self->connected) self->read();
                           });
  }

  void onBytes(std::size_t n) {
    shared.count(&LinkStats::bytes_received, n);
    std::vector<wifi::PacketReader::Packet> packets;
    if (!reader.feed(rx.data(), n, packets)) {
      shared.count(&LinkStats::protocol_errors);
      fail("a byte that starts no Wi-Fi packet: out of step with the robot");
      return;
    }
    for (const auto& p : packets) onPacket(p);
  }

  void onPacket(const wifi::PacketReader::Packet& p) {
    shared.count(&LinkStats::replies);
    armSilence(cfg.reply_timeout_ms, "no packet from the robot");
    if (p.id != wifi::kSensorsId) return;  // images and empty packets: alive
    wifi::Sensors s;
    try {
      s = wifi::decodeSensors(p.payload.data(), p.payload.size());
    } catch (const ProtocolError& e) {
      shared.count(&LinkStats::protocol_errors);
      return;
    }
    shared.count(&LinkStats::stream_frames);
    publish(s);
    confirm(s.steps);
    if (!stopping && state() != LinkState::ready) {
      shared.with([](LinkShared& sh) {
        ++sh.stats.connects;
        sh.version = "e-puck2 Wi-Fi (TCP)";
        sh.firmware = FirmwareVariant::epuck2;
      });
      backoff_ms = 0;
      log::logger()->info("wifi link {}: ready ({}:{})", cfg.name, host, port);
      setState(LinkState::ready);
    }
  }

  void publish(const wifi::Sensors& s) {
    SensorValues v;
    std::array<std::int16_t, 8> prox{};
    std::array<std::int16_t, 8> amb{};
    for (std::size_t i = 0; i < 8; ++i) {
      prox[i] = static_cast<std::int16_t>(std::min<int>(s.proximity[i], 32767));
      amb[i] = static_cast<std::int16_t>(std::min<int>(s.ambient[i], 32767));
    }
    v.proximity = prox;
    v.ambient = amb;
    v.steps = s.steps;
    v.accel = s.accel;
    v.battery_raw = s.battery_raw;
    v.selector = s.selector;
    const SensorSnapshot snap = shared.with([&](LinkShared& sh) { return sh.sensors.update(v, steadyNow()); });
    sensorCb(snap);
  }

  /// The speed the counters show since the last command was taken over `settle`.
  void confirm(const std::array<std::int16_t, 2>& steps) {
    const auto now = LinkClock::now();
    if (now < written_at + kTakeOver) return;
    samples.push_back({now, steps[0], steps[1]});
    while (samples.size() > 2 && now - samples[1].t >= milliseconds(kSettleMs)) samples.pop_front();
    const double span_s = std::chrono::duration<double>(now - samples.front().t).count();
    if (span_s * 1000.0 < kSettleMs) return;
    const int dl = unwrapStepDelta(samples.front().left, steps[0]);
    const int dr = unwrapStepDelta(samples.front().right, steps[1]);
    const bool resend = shared.with([&](LinkShared& sh) {
      if (!sh.written) return false;
      const WheelPair w = *sh.written;
      auto close = [&](int delta, int cmd) {
        if (cmd == 0) return delta == 0;
        return std::abs(delta / span_s - cmd) <= std::max(20.0, 0.1 * std::abs(cmd));
      };
      const bool ok = close(dl, w.first) && close(dr, w.second);
      sh.wheels.confirmed =
          ok ? w : WheelPair{static_cast<int>(std::lround(dl / span_s)), static_cast<int>(std::lround(dr / span_s))};
      sh.wheels.confirmed_at = steadyNow();
      sh.wheels.current = true;
      sh.account(now);
      if (!ok) ++sh.stats.speed_resends;
      return !ok;
    });
    shared.notify();
    reportConfirmedStop();
    if (resend) {
      sendCommand();  // the robot does not run what was written: again
    } else if (stopping && shared.with([](const LinkShared& sh) { return sh.wheels.stopConfirmed(); })) {
      finishStop();
    }
  }

  void sendCommand() {
    if (!connected) return;
    if (writing) {
      write_again = true;
      return;
    }
    const auto now = LinkClock::now();
    wifi::Command c;
    const WheelPair m = shared.with([&](LinkShared& sh) {
      sh.written = sh.wheels.commanded;
      ++sh.speed_writes;
      sh.wheels.current = false;
      ++sh.stats.motor_writes;
      ++sh.stats.requests;
      sh.account(now);
      return sh.wheels.commanded;
    });
    shared.notify();
    c.left = m.first;
    c.right = m.second;
    written_at = now;
    samples.clear();
    auto bytes = std::make_shared<std::array<std::uint8_t, wifi::kCommandBytes>>(wifi::encodeCommand(c));
    writing = true;
    asio::async_write(
        socket, asio::buffer(*bytes),
        [self = shared_from_this(), bytes, g = gen](const boost::system::error_code& ec, std::size_t n) {
          if (g != self->gen) return;
          self->writing = false;
          if (ec) {
            self->shared.count(&LinkStats::io_errors);
            self->fail("write failed (" + ec.message() + ")");
            return;
          }
          self->shared.count(&LinkStats::bytes_sent, n);
          if (self->write_again || self->shared.with([](const LinkShared& sh) { return sh.motorPending(); })) {
            self->write_again = false;
            self->sendCommand();
          }
        });
  }

  void armSilence(int ms, const char* what) {
    silence.expires_after(milliseconds(ms));
    silence.async_wait([self = shared_from_this(), g = gen, what, ms](const boost::system::error_code& ec) {
      if (ec || g != self->gen) return;
      self->shared.count(&LinkStats::timeouts);
      if (self->stopping) return;  // the stop's own deadline decides
      self->fail(std::string(what) + " within " + std::to_string(ms) + " ms");
    });
  }

  void closeSocket() {
    if (guard_token != 0) {
      const bool stopped = shared.with([](const LinkShared& sh) { return sh.wheels.stopConfirmed(); });
      if (stopped) {
        Guardian::instance().release(guard_token);
      } else {
        Guardian::instance().handOver(guard_token);
      }
      guard_token = 0;
    }
    ++gen;
    connected = false;
    writing = false;
    write_again = false;
    silence.cancel();
    boost::system::error_code ignore;
    socket.close(ignore);  // no shutdown: a guardian given the connection must still be able to write
  }

  void fail(const std::string& msg) {
    shared.with([&](LinkShared& sh) { sh.last_error = msg; });
    log::logger()->warn("wifi link {}: {}", cfg.name, msg);
    if (stopping) {
      finishStop();
      return;
    }
    closeSocket();
    setState(LinkState::disconnected);
    if (!cfg.reconnect) return;
    backoff_ms = backoff_ms == 0 ? cfg.backoff_initial_ms : std::min(cfg.backoff_max_ms, backoff_ms * 2);
    reconnect_timer.expires_after(milliseconds(backoff_ms));
    reconnect_timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      if (!ec) self->connect();
    });
  }

  LinkState state() const {
    return shared.with([](const LinkShared& sh) { return sh.state; });
  }

  // ---- stops ---------------------------------------------------------------------------------
  void armStopCheck() {
    const auto since = shared.with([](const LinkShared& sh) { return sh.stop_wanted_since; });
    if (!since) return;
    stop_check.expires_at(*since + milliseconds(cfg.stop_confirm_ms));
    stop_check.async_wait([self = shared_from_this(), at = *since](const boost::system::error_code& ec) {
      if (ec) return;
      const auto late = self->shared.with([&](LinkShared& sh) { return sh.takeLateStop(at); });
      if (late) self->stopCb(*late);
    });
  }

  void requestStop(int budget_ms) {
    if (stopping || finished) return;
    stopping = true;
    const auto now = LinkClock::now();
    shared.with([&](LinkShared& sh) {
      sh.stop_requested = true;
      sh.command({0, 0}, now);
    });
    shared.notify();
    reconnect_timer.cancel();
    stop_deadline = now + milliseconds(std::max(1, budget_ms));
    if (!connected) {
      finishStop();
      return;
    }
    shared.count(&LinkStats::stops_sent);
    if (shared.with([](const LinkShared& sh) { return sh.motorPending(); })) sendCommand();
    if (shared.with([](const LinkShared& sh) { return sh.wheels.stopConfirmed(); })) {
      finishStop();
      return;
    }
    stop_timer.expires_at(stop_deadline);
    stop_timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      if (!ec) self->finishStop();
    });
  }

  void finishStop() {
    if (finished) return;
    finished = true;
    stop_timer.cancel();
    stop_check.cancel();
    const auto now = LinkClock::now();
    bool report = true;
    const StopReport r = shared.with([&](LinkShared& sh) { return sh.finish(now, report); });
    if (connected) {  // the last command: wheels at 0, no more sensor packets
      wifi::Command last;
      last.sensor_stream = false;
      const auto b = wifi::encodeCommand(last);
      boost::system::error_code ignore;
      asio::write(socket, asio::buffer(b), ignore);
    }
    log::logger()->info("wifi link {}: {}", cfg.name,
                        r.confirmed ? "stopped (confirmed by the robot's counters)" : "stop NOT confirmed");
    if (report) stopCb(r);
    closeSocket();
    setState(LinkState::stopped);
  }
};

// ---- WifiLink ---------------------------------------------------------------------------------

std::shared_ptr<WifiLink> WifiLink::create(IoThread& io, const std::string& port, LinkConfig config) {
  const auto hp = wifi::parseTcpPort(port);
  MOREPUCKS_THROW_UNLESS(hp.has_value(), "a Wi-Fi port is tcp://HOST[:PORT], not \"" + port + "\"");
  MOREPUCKS_THROW_UNLESS(config.reply_timeout_ms > 0 && config.backoff_initial_ms > 0 &&
                             config.backoff_max_ms >= config.backoff_initial_ms,
                         "link timeouts and backoff must be positive");
  std::shared_ptr<WifiLink> link(new WifiLink());
  link->impl_ = std::make_shared<Impl>(io, hp->first, hp->second, std::move(config));
  return link;
}

WifiLink::~WifiLink() {
  {
    std::lock_guard<std::recursive_mutex> l(impl_->cb_m);
    impl_->shared.with([](LinkShared& sh) {
      sh.state_cb = nullptr;
      sh.sensor_cb = nullptr;
      sh.stop_cb = nullptr;
    });
  }
  if (impl_->io.onIoThread()) {
    impl_->io.post([impl = impl_] { impl->requestStop(300); });
  } else {
    stop(300);
  }
}

void WifiLink::start() {
  const bool first = impl_->shared.with([](LinkShared& sh) {
    if (sh.started || sh.stop_requested) return false;
    sh.begin(LinkClock::now());
    return true;
  });
  if (first) impl_->io.post([impl = impl_] { impl->connect(); });
}

StopReport WifiLink::stop(int timeout_ms) {
  const int budget = timeout_ms > 0 ? timeout_ms : impl_->cfg.reply_timeout_ms;
  impl_->io.post([impl = impl_, budget] { impl->requestStop(budget); });
  if (!impl_->io.onIoThread()) {
    impl_->shared.waitFor([](const LinkShared& sh) { return sh.stop_delivered || !sh.started; },
                          milliseconds(budget + 500));
  }
  return impl_->shared.with([](const LinkShared& sh) { return sh.outcome(); });
}

void WifiLink::setSpeed(double left_steps_s, double right_steps_s) {
  const int l = clampSpeedCommand(left_steps_s, impl_->cfg.max_speed_steps_s);
  const int r = clampSpeedCommand(right_steps_s, impl_->cfg.max_speed_steps_s);
  bool begins = false;
  const bool send = impl_->shared.with([&](LinkShared& sh) {
    if (sh.stop_requested) return false;
    ++sh.stats.motor_commands;
    begins = sh.command({l, r}, LinkClock::now());
    return sh.motorPending();
  });
  impl_->shared.notify();
  if (!send && !begins) return;
  impl_->io.post([impl = impl_, begins] {
    if (begins) impl->armStopCheck();
    impl->sendCommand();
  });
}

WheelState WifiLink::wheels() const {
  return impl_->shared.with([](const LinkShared& sh) { return sh.wheels; });
}

bool WifiLink::waitMotorCommandSent(int timeout_ms) const {
  return impl_->shared.waitFor(
      [](const LinkShared& sh) { return !sh.motorPending() || sh.stop_requested || sh.state != LinkState::ready; },
      milliseconds(timeout_ms));
}

void WifiLink::queryAscii(std::string line, char letter, QueryDone done, int /*lines*/, int /*timeout_ms*/) {
  std::optional<std::string> reply;
  if (line == ascii::battery() && letter == 'b') {
    const auto s = sensors();
    if (s.values.battery_raw) reply = "b," + std::to_string(*s.values.battery_raw);
  }
  if (done) impl_->io.post([done, reply] { done(reply); });
}

LinkState WifiLink::state() const {
  return impl_->state();
}

bool WifiLink::waitFor(LinkState s, int timeout_ms) const {
  return impl_->shared.waitFor([s](const LinkShared& sh) { return sh.state == s; }, milliseconds(timeout_ms));
}

LinkStats WifiLink::stats() const {
  return impl_->shared.with([](const LinkShared& sh) { return sh.statsAt(LinkClock::now()); });
}

SensorSnapshot WifiLink::sensors() const {
  return impl_->shared.with([](const LinkShared& sh) { return sh.sensors.snapshot(); });
}

std::string WifiLink::version() const {
  return impl_->shared.with([](const LinkShared& sh) { return sh.version; });
}

std::string WifiLink::lastError() const {
  return impl_->shared.with([](const LinkShared& sh) { return sh.last_error; });
}

const LinkConfig& WifiLink::config() const {
  return impl_->cfg;
}

void WifiLink::onStateChange(StateCallback cb) {
  std::lock_guard<std::recursive_mutex> l(impl_->cb_m);
  impl_->shared.with([&](LinkShared& sh) { sh.state_cb = std::move(cb); });
}

void WifiLink::onSensors(SensorCallback cb) {
  std::lock_guard<std::recursive_mutex> l(impl_->cb_m);
  impl_->shared.with([&](LinkShared& sh) { sh.sensor_cb = std::move(cb); });
}

void WifiLink::onStop(StopCallback cb) {
  std::lock_guard<std::recursive_mutex> l(impl_->cb_m);
  impl_->shared.with([&](LinkShared& sh) { sh.stop_cb = std::move(cb); });
}

// ---- openLink ---------------------------------------------------------------------------------

std::shared_ptr<Link> openLink(IoThread& io, const std::string& port, LinkConfig config, unsigned baud) {
  if (port.rfind("tcp://", 0) == 0) return WifiLink::create(io, port, std::move(config));
  return RobotLink::create(io, serialPortFactory(port, baud), std::move(config));
}

}  // namespace morepucks::comm
