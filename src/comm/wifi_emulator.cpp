// SPDX-License-Identifier: GPL-3.0-or-later
// The emulated Wi-Fi e-puck 2 (see wifi_emulator.hpp).
#include "morepucks/comm/wifi_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include "morepucks/comm/firmware.hpp"
#include "morepucks/comm/wifi_codec.hpp"
#include "morepucks/model/epuck_body.hpp"
#include "morepucks/model/error.hpp"

#include "blackout_window.hpp"

namespace morepucks::comm {
namespace {
using Clock = std::chrono::steady_clock;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

EpuckGeometry epuck2Geometry() {
  EpuckGeometry g;
  g.max_speed_steps_s = maxSpeedSteps(FirmwareModel::epuck2);
  return g;
}

}  // namespace

struct EmulatedWifiEpuck::Impl {
  explicit Impl(WifiEmulatorConfig c) : cfg(c), body(epuck2Geometry(), c.pose) {
    body.setWheelScales(cfg.left_wheel_scale, cfg.right_wheel_scale);
    if (cfg.blackout_for_s > 0) {
      blackout.set(Clock::now() + seconds(std::max(0.0, cfg.blackout_at_s)), cfg.blackout_for_s);
    }
  }

  WifiEmulatorConfig cfg;
  mutable std::mutex m;
  EpuckBody body;
  int listener = -1;
  int client = -1;
  int port = 0;
  std::thread thread;
  std::atomic<bool> quit{false};
  std::vector<std::uint8_t> rx;          // bytes from the PC not yet taken
  std::optional<wifi::Command> command;  // the last valid command (none: not armed)
  Clock::time_point next_cycle{};
  BlackoutWindow blackout;
  SpeedCallback speed_cb;
  Status st;
  std::array<std::uint16_t, 8> proximity{{30, 12, 6, 3, 3, 6, 12, 30}};

  bool dark(Clock::time_point t) const { return blackout.dark(t); }

  void closeClient() {
    if (client >= 0) ::close(client);
    client = -1;
    st.connected = false;
    rx.clear();
    command.reset();  // the copy of the last command is zeroed; the wheels keep their speed
  }

  void acceptClient() {
    const int fd = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    if (client >= 0) {  // one client at a time: the firmware serves the first
      ::close(fd);
      return;
    }
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    client = fd;
    st.connected = true;
    ++st.connects;
    rx.clear();
    command.reset();
  }

  /// Takes what the PC sent: the newest complete command (a backlog of 5 or more is cut).
  void readCommands() {
    std::uint8_t buf[4096];
    for (;;) {
      const ssize_t n = ::recv(client, buf, sizeof buf, 0);
      if (n > 0) {
        rx.insert(rx.end(), buf, buf + n);
        continue;
      }
      if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) closeClient();
      break;
    }
    if (rx.size() >= 5 * wifi::kCommandBytes) ++st.backlog_flushes;
    std::optional<wifi::Command> newest;
    std::size_t at = 0;
    while (rx.size() - at >= wifi::kCommandBytes) {
      if (auto c = wifi::decodeCommand(rx.data() + at, wifi::kCommandBytes)) {
        newest = c;
        at += wifi::kCommandBytes;
      } else {
        ++at;  // out of step: look for the next packet start
      }
    }
    rx.erase(rx.begin(), rx.begin() + static_cast<std::ptrdiff_t>(at));
    if (newest) {
      ++st.commands;
      command = newest;
    }
  }

  void apply(const wifi::Command& c) {
    if (c.set_steps) {
      body.setStepTotals(static_cast<std::uint16_t>(c.left), static_cast<std::uint16_t>(c.right));
      return;
    }
    const int before_l = body.leftCommand();
    const int before_r = body.rightCommand();
    body.setSpeedCommand(c.left, c.right);
    if ((body.leftCommand() != before_l || body.rightCommand() != before_r) && speed_cb) {
      speed_cb(body.leftCommand(), body.rightCommand(), Clock::now());
    }
  }

  wifi::Sensors sensors() const {
    wifi::Sensors s;
    s.accel = {0, 0, 800};
    s.accel_magnitude = 800.0F;
    s.temperature_c = 25;
    s.proximity = proximity;
    s.ambient = {3890, 3901, 3912, 3895, 3880, 3899, 3905, 3893};
    s.tof_mm = 120;
    s.microphone = {12, 15, 9, 11};
    s.steps = {body.leftSteps(), body.rightSteps()};
    s.battery_raw = 3441;
    s.sd_card = 1;
    s.selector = 15;  // the Wi-Fi mode's selector position
    s.ground_proximity = {500, 500, 500};
    s.ground_ambient = {900, 900, 900};
    return s;
  }

  void sendAll(const std::vector<std::uint8_t>& b) {
    std::size_t off = 0;
    while (off < b.size() && client >= 0) {
      const ssize_t w = ::send(client, b.data() + off, b.size() - off, MSG_NOSIGNAL);
      if (w > 0) {
        off += static_cast<std::size_t>(w);
      } else if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        pollfd p{client, POLLOUT, 0};
        ::poll(&p, 1, 50);
      } else {
        closeClient();
      }
    }
  }

  /// One cycle of the radio firmware: re-apply the last command, send what it requests.
  void cycle() {
    apply(*command);
    std::vector<std::uint8_t> out;
    if (command->image_stream) {
      out.push_back(wifi::kImageId);
      for (std::size_t i = 0; i < wifi::kImageBytes; ++i) out.push_back(static_cast<std::uint8_t>(i * 7));
      ++st.packets_sent;
    }
    if (command->sensor_stream) {
      out.push_back(wifi::kSensorsId);
      const auto p = wifi::encodeSensors(sensors());
      out.insert(out.end(), p.begin(), p.end());
      ++st.packets_sent;
      ++st.sensor_packets;
    }
    if (!command->image_stream && !command->sensor_stream) {
      out.push_back(wifi::kEmptyId);
      ++st.packets_sent;
    }
    sendAll(out);
  }

  void run() {
    auto last = Clock::now();
    while (!quit.load()) {
      pollfd fds[2] = {{listener, POLLIN, 0}, {client, POLLIN, 0}};
      int wait_ms = 2;
      ::poll(fds, client >= 0 ? 2 : 1, wait_ms);
      std::lock_guard<std::mutex> lock(m);
      const auto now = Clock::now();
      body.advance(std::chrono::duration<double>(now - last).count());
      last = now;
      if (fds[0].revents & POLLIN) acceptClient();
      if (client < 0 || dark(now)) continue;  // in a blackout TCP holds the bytes both ways
      readCommands();
      if (client < 0 || !command) continue;  // nothing is sent before the first valid command
      if (now >= next_cycle) {
        next_cycle = now + seconds(cfg.cycle_ms / 1000.0);
        cycle();
      }
    }
  }
};

EmulatedWifiEpuck::EmulatedWifiEpuck(WifiEmulatorConfig config) : impl_(std::make_unique<Impl>(config)) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw IoError(std::string("Wi-Fi emulator: socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 1) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw IoError("Wi-Fi emulator: cannot listen on 127.0.0.1: " + why);
  }
  impl_->listener = fd;
  impl_->port = ntohs(a.sin_port);
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

EmulatedWifiEpuck::~EmulatedWifiEpuck() {
  kill();
}

int EmulatedWifiEpuck::port() const {
  return impl_->port;
}

std::string EmulatedWifiEpuck::address() const {
  return "tcp://127.0.0.1:" + std::to_string(impl_->port);
}

void EmulatedWifiEpuck::kill() {
  impl_->quit = true;
  if (impl_->thread.joinable()) impl_->thread.join();
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->closeClient();
  if (impl_->listener >= 0) ::close(impl_->listener);
  impl_->listener = -1;
}

void EmulatedWifiEpuck::blackout(double s) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->blackout.set(Clock::now(), s);
}

bool EmulatedWifiEpuck::inBlackout() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->dark(Clock::now());
}

EmulatedWifiEpuck::Status EmulatedWifiEpuck::status() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  Status s = impl_->st;
  s.left_command = impl_->body.leftCommand();
  s.right_command = impl_->body.rightCommand();
  s.pose = impl_->body.pose();
  s.left_steps = impl_->body.leftSteps();
  s.right_steps = impl_->body.rightSteps();
  return s;
}

void EmulatedWifiEpuck::push(Vec2 by_m) {
  std::lock_guard<std::mutex> lock(impl_->m);
  Pose2D p = impl_->body.pose();
  p.x_m += by_m.x;
  p.y_m += by_m.y;
  impl_->body.setPose(p);
}

void EmulatedWifiEpuck::setProximity(const std::array<std::int16_t, 8>& values) {
  std::lock_guard<std::mutex> lock(impl_->m);
  for (std::size_t i = 0; i < values.size(); ++i) {
    impl_->proximity[i] = static_cast<std::uint16_t>(std::max<std::int16_t>(0, values[i]));
  }
}

void EmulatedWifiEpuck::onSpeedApplied(SpeedCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->speed_cb = std::move(cb);
}

}  // namespace morepucks::comm
