// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/comm/emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/epuck_body.hpp"
#include "morepucks/model/error.hpp"

#include "blackout_window.hpp"

namespace morepucks::comm {
namespace {
using Clock = std::chrono::steady_clock;

struct Timed {
  Clock::time_point t;
  std::uint8_t b;
};

/// The firmware's 64-byte UART receive ring. The interrupt writes without checking for room and
/// the main loop reads while its count says bytes are waiting, so once more than 64 bytes wait,
/// the reader meets bytes that newer ones overwrote, some of them twice: overflow does not just
/// drop the oldest bytes, it re-reads stale ones.
///
/// The e-puck 2's main processor reads through a 128-byte ChibiOS input queue instead, which drops
/// a byte that arrives when it is full (drop_new).
class RxRing {
 public:
  static constexpr std::size_t kBytes = 128;
  explicit RxRing(bool epuck2) : size_(epuck2 ? 128 : 64), drop_new_(epuck2) {}
  bool empty() const { return read_ == written_; }
  void push(std::uint8_t b) {
    if (written_ - read_ >= size_) {
      ++overflows_;
      if (drop_new_) return;
    }
    buf_[written_ % size_] = b;
    ++written_;
  }
  std::uint8_t pop() { return buf_[read_++ % size_]; }
  std::uint64_t overflows() const { return overflows_; }
  std::size_t pending() const { return static_cast<std::size_t>(written_ - read_); }
  void clear() { read_ = written_; }

 private:
  std::array<std::uint8_t, kBytes> buf_{};
  std::size_t size_;
  bool drop_new_;
  std::uint64_t written_ = 0;
  std::uint64_t read_ = 0;
  std::uint64_t overflows_ = 0;
};

}  // namespace

struct EmulatedEpuck::Impl {
  explicit Impl(EmulatorConfig c)
      : cfg(std::move(c)),
        rng(cfg.seed),
        body(geometryOf(cfg.firmware), cfg.pose),
        firmware(body, cfg.streaming_extension, cfg.firmware),
        ring(cfg.firmware == FirmwareModel::epuck2) {
    firmware.leaveParserIn(cfg.initial_parser);
    body.setWheelScales(cfg.left_wheel_scale, cfg.right_wheel_scale);
    if (cfg.blackout_for_s > 0) {
      blackout.set(Clock::now() + seconds(std::max(0.0, cfg.blackout_at_s)), cfg.blackout_for_s);
    }
  }
  static EpuckGeometry geometryOf(FirmwareModel m) {
    EpuckGeometry g;
    g.max_speed_steps_s = maxSpeedSteps(m);
    return g;
  }
  static Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  /// Whether the radio is out at `t`.
  bool dark(Clock::time_point t) const { return blackout.dark(t); }
  BlackoutWindow blackout;

  EmulatorConfig cfg;
  mutable std::mutex m;
  std::mt19937 rng;
  EpuckBody body;
  EpuckFirmware firmware;
  FirmwareOutput fw_out;
  int master = -1;
  std::string pts;
  std::string private_dir;  ///< the folder of a private link (removed with it)
  std::thread thread;
  std::atomic<bool> quit{false};
  bool silent = false;
  int lose_replies = 0;
  SpeedCallback speed_cb;
  Status st;

  // link model
  std::deque<Timed> to_robot;  // bytes in the air / UART towards the robot
  std::deque<Timed> to_pc;     // reply bytes scheduled for the PC
  Clock::time_point last_rx_avail{};
  Clock::time_point last_tx_deliver{};
  Clock::time_point busy_until{};
  RxRing ring;
  std::vector<std::uint8_t> packet;  // reply bytes gathered for the next write to the PC
  Clock::time_point packet_since{};  // when its first byte arrived
  bool hup = true;

  double byteSeconds() const { return cfg.baud == 0 ? 0.0 : 10.0 / static_cast<double>(cfg.baud); }
  Clock::duration byteTime() const {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(byteSeconds()));
  }
  Clock::duration oneWay() {
    double ms = cfg.latency_ms;
    if (cfg.jitter_ms > 0) ms += std::uniform_real_distribution<double>(0.0, cfg.jitter_ms)(rng);
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(ms));
  }

  // ---- replies --------------------------------------------------------------------------------
  /// Schedules one reply burst: the firmware transmits it byte by byte (and reads nothing
  /// meanwhile); the radio may lose it whole.
  void send(const std::vector<std::uint8_t>& bytes) {
    if (bytes.empty()) return;
    const auto now = Clock::now();
    const auto start = std::max(now, busy_until);
    const auto bt = byteTime();
    busy_until = start + bt * static_cast<long>(bytes.size());  // the firmware waits for the TX
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const bool lost = lose_replies > 0 || (cfg.reply_loss_probability > 0 && u(rng) < cfg.reply_loss_probability);
    if (lost) {
      lose_replies = std::max(0, lose_replies - 1);
      ++st.replies_lost;
      return;
    }
    const auto air = oneWay();
    for (std::size_t j = 0; j < bytes.size(); ++j) {
      const auto leaves = start + bt * static_cast<long>(j + 1);
      auto arrive = std::max(leaves + air, last_tx_deliver);
      last_tx_deliver = arrive;
      std::uint8_t b = bytes[j];
      if (cfg.noise_probability > 0 && u(rng) < cfg.noise_probability) b = static_cast<std::uint8_t>(rng());
      to_pc.push_back({arrive, b});
    }
  }

  /// Carries out what the firmware did: replies scheduled (after any busy time), speed callbacks.
  void drainFirmwareOutput() {
    if (fw_out.empty()) return;
    for (const auto& [l, r] : fw_out.speeds_set) {
      if (speed_cb) speed_cb(l, r, Clock::now());
    }
    for (const auto& chunk : fw_out.replies) {
      if (chunk.pause_before.count() > 0) busy_until = std::max(busy_until, Clock::now()) + chunk.pause_before;
      send(chunk.bytes);
    }
    fw_out.clear();
  }

  // ---- main loop ------------------------------------------------------------------------------
  void run() {
    auto last = Clock::now();
    std::vector<std::uint8_t> buf(1024);
    while (!quit.load()) {
      // Sleep until the next due event (at most 2 ms; keeps the body integration smooth).
      Clock::duration wait = std::chrono::milliseconds(2);
      {
        std::lock_guard<std::mutex> lock(m);
        const auto now = Clock::now();
        auto consider = [&](Clock::time_point t) {
          if (t > now) {
            wait = std::min(wait, t - now);
          } else {
            wait = Clock::duration::zero();
          }
        };
        if (!to_pc.empty()) consider(to_pc.front().t);
        if (!to_robot.empty()) consider(to_robot.front().t);
        if (!ring.empty()) consider(busy_until);
        if (!packet.empty()) consider(packet_since + packetTime());
      }
      pollfd pfd{master, POLLIN, 0};
      timespec ts{0, static_cast<long>(std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count())};
      const int pr = ppoll(&pfd, 1, &ts, nullptr);
      std::lock_guard<std::mutex> lock(m);
      const auto now = Clock::now();
      body.advance(std::chrono::duration<double>(now - last).count());
      last = now;
      if (pr < 0 && errno != EINTR) break;
      const bool hup_now = pr > 0 && (pfd.revents & POLLHUP) && !(pfd.revents & POLLIN);
      if (hup_now) {
        if (!hup) {
          // The client closed the device. Bytes it sent before closing still reach the robot
          // (the radio already has them); replies have nobody to go to.
          st.connected = false;
          to_pc.clear();
        }
        hup = true;
        processFirmware(now);
        to_pc.clear();
        if (to_robot.empty() && ring.empty()) {
          firmware.endSubscription();
          lockedSleep();
        }
        continue;
      }
      if (hup) {  // a client opened the device: the firmware does not notice (its parser keeps its state)
        hup = false;
        st.connected = true;
        ++st.connects;
        to_pc.clear();
        busy_until = last_rx_avail = last_tx_deliver = Clock::time_point{};
      }
      if (pr > 0 && (pfd.revents & POLLIN)) {
        const ssize_t n = ::read(master, buf.data(), buf.size());
        if (n > 0) {
          st.bytes_in += static_cast<std::uint64_t>(n);
          if (dark(now)) {
            st.blackout_bytes_lost += static_cast<std::uint64_t>(n);
          } else if (!silent) {
            auto t = std::max(now + oneWay(), last_rx_avail);
            for (ssize_t i = 0; i < n; ++i) {
              t = std::max(t, last_rx_avail + byteTime());
              last_rx_avail = t;
              to_robot.push_back({t, buf[static_cast<std::size_t>(i)]});
            }
          }
        } else if (n < 0 && errno == EIO) {
          if (!hup) {
            st.connected = false;
            to_pc.clear();
          }
          hup = true;
          continue;
        }
      }
      processFirmware(now);
      flushToPc(now);
    }
  }

  void processFirmware(Clock::time_point now) {
    // UART interrupt: bytes that arrived go into the 64-byte ring.
    while (!to_robot.empty() && to_robot.front().t <= now) {
      if (dark(to_robot.front().t)) {
        ++st.blackout_bytes_lost;  // in the air when the radio went out
      } else {
        ring.push(to_robot.front().b);
      }
      to_robot.pop_front();
    }
    // Firmware main loop: reads only when it is not transmitting.
    while (!ring.empty() && now >= busy_until) {
      firmware.feed(ring.pop(), fw_out);
      drainFirmwareOutput();
    }
    if (ring.empty() && now >= busy_until) firmware.streamUpdates(now, fw_out);
    if (firmware.checkWatchdog(now, fw_out)) {
      log::logger()->warn("emulated e-puck {}: motor watchdog: no command for {} ms, wheels stopped",
                          cfg.link_path.empty() ? pts : cfg.link_path, firmware.watchdogMs());
    }
    drainFirmwareOutput();
  }

  void lockedSleep() {
    m.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    m.lock();
  }

  Clock::duration packetTime() const { return seconds(cfg.packet_ms / 1000.0); }

  /// Bytes that reached the PC's side of the radio go to the device: at once one by one (bytes), or
  /// gathered until the burst ends or packet_ms has passed since its first byte (packets).
  void flushToPc(Clock::time_point now) {
    while (!to_pc.empty() && to_pc.front().t <= now) {
      if (dark(to_pc.front().t)) {
        ++st.blackout_bytes_lost;
      } else {
        if (packet.empty()) packet_since = now;
        packet.push_back(to_pc.front().b);
      }
      to_pc.pop_front();
    }
    if (packet.empty()) return;
    if (hup) {
      packet.clear();
      return;
    }
    const bool burst_over = to_pc.empty() || to_pc.front().t > now + packetTime();
    if (cfg.delivery == ReplyDelivery::packets && !burst_over && now - packet_since < packetTime()) return;
    std::size_t off = 0;
    while (off < packet.size()) {
      const std::size_t n = cfg.delivery == ReplyDelivery::bytes ? 1 : packet.size() - off;
      const ssize_t w = ::write(master, packet.data() + off, n);
      if (w <= 0) break;  // buffer full or hung up: the bytes are lost, like on a real radio link
      off += static_cast<std::size_t>(w);
      ++st.writes_to_pc;
    }
    st.bytes_out += off;
    packet.clear();
  }
};

namespace {

constexpr const char* kPrivatePrefix = "morepucks-epuck-";

/// Removes the private link folders of processes that are gone (killed before their emulators
/// could remove them): morepucks-epuck-<pid>-XXXXXX.
void sweepDeadFolders(const std::filesystem::path& tmp) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(tmp, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(kPrivatePrefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + std::strlen(kPrivatePrefix), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      std::filesystem::remove_all(e.path(), ignored);
    }
  }
}

/// A new empty folder of this process's own under the temporary directory; empty on failure.
std::string privateFolder() {
  std::error_code ec;
  std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  sweepDeadFolders(tmp);
  std::string pattern = (tmp / (kPrivatePrefix + std::to_string(::getpid()) + "-XXXXXX")).string();
  return ::mkdtemp(pattern.data()) == nullptr ? std::string() : pattern;
}

}  // namespace

EmulatedEpuck::EmulatedEpuck(EmulatorConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    throw IoError(std::string("emulator: openpty failed: ") + std::strerror(errno));
  }
  termios t{};
  if (tcgetattr(slave, &t) == 0) {
    cfmakeraw(&t);
    cfsetispeed(&t, B115200);
    cfsetospeed(&t, B115200);
    tcsetattr(slave, TCSANOW, &t);
  }
  ::close(slave);  // the master now sees a hang-up until a client opens the device
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  impl_->master = master;
  impl_->pts = name;
  if (impl_->cfg.link_path.empty() && impl_->cfg.private_link) {
    impl_->private_dir = privateFolder();
    if (impl_->private_dir.empty()) {
      ::close(master);
      throw IoError(std::string("emulator: cannot create a folder for its device link: ") + std::strerror(errno));
    }
    impl_->cfg.link_path = impl_->private_dir + "/epuck";
  }
  if (!impl_->cfg.link_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(impl_->cfg.link_path, ec);
    std::filesystem::create_symlink(impl_->pts, impl_->cfg.link_path, ec);
    if (ec) {
      ::close(master);
      if (!impl_->private_dir.empty()) {
        std::error_code ignored;
        std::filesystem::remove(impl_->private_dir, ignored);
      }
      throw IoError("emulator: cannot create link " + impl_->cfg.link_path + ": " + ec.message());
    }
  }
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

EmulatedEpuck::~EmulatedEpuck() {
  kill();
}

std::string EmulatedEpuck::devicePath() const {
  return impl_->cfg.link_path.empty() ? impl_->pts : impl_->cfg.link_path;
}

void EmulatedEpuck::kill() {
  impl_->quit = true;
  if (impl_->thread.joinable()) impl_->thread.join();
  std::lock_guard<std::mutex> lock(impl_->m);
  if (impl_->master >= 0) {
    // The link goes before the terminal: once the master is closed the system may hand the same
    // /dev/pts/N to the next emulator, and a host reopening the link must find nothing.
    std::error_code ec;
    if (!impl_->cfg.link_path.empty()) {
      std::filesystem::remove(impl_->cfg.link_path, ec);
    }
    if (!impl_->private_dir.empty()) {
      std::filesystem::remove(impl_->private_dir, ec);
    }
    ::close(impl_->master);
    impl_->master = -1;
  }
}

void EmulatedEpuck::setSilent(bool silent) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->silent = silent;
  if (silent) {
    impl_->to_robot.clear();
    impl_->ring.clear();
  }
}

void EmulatedEpuck::setLatency(double latency_ms, double jitter_ms) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->cfg.latency_ms = latency_ms;
  impl_->cfg.jitter_ms = jitter_ms;
}

void EmulatedEpuck::setNoiseProbability(double p) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->cfg.noise_probability = p;
}

void EmulatedEpuck::injectNoise(std::size_t n) {
  std::lock_guard<std::mutex> lock(impl_->m);
  const auto now = Clock::now();
  for (std::size_t i = 0; i < n; ++i) impl_->to_pc.push_back({now, static_cast<std::uint8_t>(impl_->rng())});
}

void EmulatedEpuck::setProximity(const std::array<std::int16_t, 8>& values) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->firmware.setProximity(values);
}

void EmulatedEpuck::push(Vec2 by_m) {
  std::lock_guard<std::mutex> lock(impl_->m);
  Pose2D p = impl_->body.pose();
  p.x_m += by_m.x;
  p.y_m += by_m.y;
  impl_->body.setPose(p);
}

void EmulatedEpuck::loseReplies(int n) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->lose_replies = std::max(0, n);
}

void EmulatedEpuck::blackout(double seconds) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->blackout.set(Clock::now(), seconds);
}

bool EmulatedEpuck::inBlackout() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->dark(Clock::now());
}

void EmulatedEpuck::leaveParserIn(ParserState s) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->firmware.leaveParserIn(s);
}

void EmulatedEpuck::remoteControl(int left_steps_s, int right_steps_s) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->firmware.remoteControl(left_steps_s, right_steps_s, impl_->fw_out);
  impl_->drainFirmwareOutput();
}

void EmulatedEpuck::driveAsPreviousHost(int left_steps_s, int right_steps_s) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->firmware.driveAsPreviousHost(left_steps_s, right_steps_s, impl_->fw_out);
  impl_->drainFirmwareOutput();
}

EmulatedEpuck::Status EmulatedEpuck::status() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  Status s = impl_->st;
  s.left_command = impl_->body.leftCommand();
  s.right_command = impl_->body.rightCommand();
  s.pose = impl_->body.pose();
  s.left_steps = impl_->body.leftSteps();
  s.right_steps = impl_->body.rightSteps();
  s.streaming = impl_->firmware.streaming();
  s.proximity = impl_->firmware.proximity();
  s.commands = impl_->firmware.commands();
  s.speed_commands = impl_->firmware.speedCommands();
  s.watchdog_ms = impl_->firmware.watchdogMs();
  s.watchdog_stops = impl_->firmware.watchdogStops();
  s.ring_overflows = impl_->ring.overflows();
  s.parser = impl_->firmware.parserState();
  s.rx_pending = impl_->to_robot.size() + impl_->ring.pending();
  return s;
}

void EmulatedEpuck::onSpeedApplied(SpeedCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->speed_cb = std::move(cb);
}

}  // namespace morepucks::comm
