// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/comm/emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "morepucks/comm/codec.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/epuck_model.hpp"

namespace morepucks::comm {
namespace {
using Clock = std::chrono::steady_clock;
constexpr std::size_t kRingBytes = 64;
constexpr const char* kVersion = "Version 1.2.2 August 2008 GCtronic";
constexpr const char* kHwVersion = "HW version: 1300";

struct Timed {
  Clock::time_point t;
  std::uint8_t b;
};

std::vector<int> parseArgs(const std::string& line) {
  // "X,1,-2,3": integers after the commas; unparsable fields count as 0 (sscanf-like).
  std::vector<int> out;
  std::size_t pos = line.find(',');
  while (pos != std::string::npos) {
    const std::size_t next = line.find(',', pos + 1);
    const std::string f = line.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    char* end = nullptr;
    const long v = std::strtol(f.c_str(), &end, 10);
    out.push_back(static_cast<int>(v));
    pos = next;
  }
  return out;
}

// Help text in the shape of the firmware's (a bare LF first, no 'h' echo, one line per command);
// wording is the emulator's own.
std::string helpText() {
  static const char* const kLines[] = {"\"A\"               Accelerometer",
                                       "\"B,#\"             Body led 0=off 1=on 2=inverse",
                                       "\"b\"               Battery state",
                                       "\"C\"               Selector position",
                                       "\"D,#,#\"           Set motor speed left,right",
                                       "\"E\"               Get motor speed left,right",
                                       "\"F,#\"             Front led 0=off 1=on 2=inverse",
                                       "\"H\"               Help",
                                       "\"L,#,#\"           Led number,0=off 1=on 2=inverse",
                                       "\"N\"               Proximity",
                                       "\"O\"               Light sensors",
                                       "\"P,#,#\"           Set motor position left,right",
                                       "\"Q\"               Get motor position left,right",
                                       "\"R\"               Reset e-puck",
                                       "\"S\"               Stop e-puck and turn off leds",
                                       "\"T,#\"             Play sound 1-5 else stop",
                                       "\"U\"               Microphone amplitudes",
                                       "\"V\"               Version of the firmware",
                                       "\"#\"               MORE-pucks streaming extension (emulator only)"};
  std::string s = "\n";
  for (const char* l : kLines) s += std::string(l) + "\r\n";
  return s;
}

std::string joinInts(char letter, const std::vector<int>& v) {
  std::string s(1, letter);
  for (int x : v) s += "," + std::to_string(x);
  return s + "\r\n";
}

}  // namespace

struct EmulatedEpuck::Impl {
  explicit Impl(EmulatorConfig c) : cfg(std::move(c)), rng(cfg.seed), body({}, cfg.pose) {}

  EmulatorConfig cfg;
  mutable std::mutex m;
  std::mt19937 rng;
  sim::EpuckBody body;
  int master = -1;
  std::string pts;
  std::thread thread;
  std::atomic<bool> quit{false};
  bool silent = false;
  SpeedCallback speed_cb;
  std::array<std::int16_t, 8> proximity{{30, 12, 6, 3, 3, 6, 12, 30}};
  std::array<std::int16_t, 8> ambient{{3890, 3901, 3912, 3895, 3880, 3899, 3905, 3893}};
  Status st;

  // link model
  std::deque<Timed> to_robot;  // bytes in the air / UART towards the robot
  std::deque<Timed> to_pc;     // reply bytes scheduled for the PC
  Clock::time_point last_rx_avail{};
  Clock::time_point last_tx_deliver{};
  Clock::time_point busy_until{};
  std::deque<std::uint8_t> ring;
  bool hup = true;

  // firmware parser
  enum class P { top, ascii, bin_cmd, bin_args } ps = P::top;
  bool drop_until_eol = false;
  std::string line;
  std::uint8_t bin_cmd = 0;
  std::vector<std::uint8_t> bin_args;
  std::size_t bin_need = 0;
  std::vector<std::uint8_t> bin_reply;

  // streaming extension
  unsigned sub_mask = 0;
  int sub_period_ms = 0;
  struct Sent {
    std::vector<int> v;
    Clock::time_point t{};
  };
  std::array<Sent, 5> last_sent{};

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
  void send(const std::string& s) { send(std::vector<std::uint8_t>(s.begin(), s.end())); }
  void send(const std::vector<std::uint8_t>& bytes) {
    if (bytes.empty()) return;
    const auto now = Clock::now();
    const auto start = std::max(now, busy_until);
    const auto bt = byteTime();
    const auto air = oneWay();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t j = 0; j < bytes.size(); ++j) {
      const auto leaves = start + bt * static_cast<long>(j + 1);
      auto arrive = std::max(leaves + air, last_tx_deliver);
      last_tx_deliver = arrive;
      std::uint8_t b = bytes[j];
      if (cfg.noise_probability > 0 && u(rng) < cfg.noise_probability) b = static_cast<std::uint8_t>(rng());
      to_pc.push_back({arrive, b});
    }
    busy_until = start + bt * static_cast<long>(bytes.size());  // the firmware waits for the TX
  }

  // ---- firmware -------------------------------------------------------------------------------
  void applySpeed(int l, int r) {
    body.setSpeedCommand(l, r);
    ++st.speed_commands;
    if (speed_cb) speed_cb(body.leftCommand(), body.rightCommand(), Clock::now());
  }

  std::vector<int> sensorValues(unsigned bit) const {
    switch (bit) {
      case stream::proximity: return {proximity.begin(), proximity.end()};
      case stream::steps: return {body.leftSteps(), body.rightSteps()};
      case stream::ambient: return {ambient.begin(), ambient.end()};
      case stream::speed: return {body.leftCommand(), body.rightCommand()};
      case stream::accel: return {2048, 2048, 2848};
      default: return {};
    }
  }
  static char streamLetter(unsigned bit) {
    switch (bit) {
      case stream::proximity: return 'n';
      case stream::steps: return 'q';
      case stream::ambient: return 'o';
      case stream::speed: return 'e';
      default: return 'a';
    }
  }

  void executeAscii(const std::string& l) {
    ++st.commands;
    char c = l[0];
    if (c != 'b' && c != 'g') c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const std::vector<int> a = parseArgs(l);
    auto arg = [&](std::size_t i, int def) { return i < a.size() ? a[i] : def; };
    switch (c) {
      case 'A': send(joinInts('a', {2048, 2048, 2848})); break;
      case 'B': send("b\r\n"); break;
      case 'b': send("b,3650 (87%)\r\n"); break;
      case 'C': send("c,3\r\n"); break;
      case 'D':
        applySpeed(arg(0, body.leftCommand()), arg(1, body.rightCommand()));
        send("d\r\n");
        break;
      case 'E': send(joinInts('e', {body.leftCommand(), body.rightCommand()})); break;
      case 'F': send("f\r\n"); break;
      case 'H': send(helpText()); break;
      case 'K':
        send("k, Starting calibration - Remove any object in sensors range\r\n");
        busy_until = std::max(busy_until, Clock::now()) + std::chrono::milliseconds(150);  // sampling
        send("k, Calibration finished\r\n");
        break;
      case 'L': send("l\r\n"); break;
      case 'N': send(joinInts('n', {proximity.begin(), proximity.end()})); break;
      case 'O': send(joinInts('o', {ambient.begin(), ambient.end()})); break;
      case 'P':
        body.setStepCounters(static_cast<std::int16_t>(arg(0, 0)), static_cast<std::int16_t>(arg(1, 0)));
        send("p\r\n");
        break;
      case 'Q': send(joinInts('q', {body.leftSteps(), body.rightSteps()})); break;
      case 'R':
        send("r\r\n");
        body.setSpeedCommand(0, 0);
        body.setStepCounters(0, 0);
        sub_mask = 0;
        send("\f\aWELCOME to the SerCom protocol on e-Puck\r\nthe EPFL education robot type \"H\" for help\r\n");
        break;
      case 'S':
        applySpeed(0, 0);
        send("s\r\n");
        break;
      case 'T': send("t\r\n"); break;
      case 'U': send("u,12,15,9\r\n"); break;
      case 'V': send(std::string("v,") + kVersion + "\r\n" + kHwVersion + "\r\n"); break;
      case '#':
        if (!cfg.streaming_extension) {
          send("z,Command not found\r\n");
        } else if (l.rfind("#,S,", 0) == 0) {
          sub_mask = static_cast<unsigned>(arg(1, 0)) & stream::all_sensors;
          sub_period_ms = std::max(0, arg(2, 20));
          for (auto& s : last_sent) s = Sent{};
          send("#,s," + std::to_string(sub_mask) + "," + std::to_string(sub_period_ms) + "\r\n");
        } else {
          send("#,MP,1," + std::to_string(stream::all_sensors) + "\r\n");
        }
        break;
      default: send("z,Command not found\r\n"); break;
    }
  }

  static std::size_t binaryArgBytes(std::uint8_t c) {
    if (c == binaryCommandByte('D') || c == binaryCommandByte('P')) return 4;
    if (c == binaryCommandByte('L')) return 2;
    if (c == binaryCommandByte('W')) return 3;
    return 0;
  }

  void appendInts(const std::vector<int>& v) {
    for (int x : v) appendInt16(bin_reply, static_cast<std::int16_t>(x));
  }

  void executeBinary(std::uint8_t c) {
    ++st.commands;
    if (c == binaryCommandByte('D')) {
      applySpeed(readInt16(bin_args.data()), readInt16(bin_args.data() + 2));
    } else if (c == binaryCommandByte('P')) {
      body.setStepCounters(readInt16(bin_args.data()), readInt16(bin_args.data() + 2));
    } else if (c == binaryCommandByte('L') || c == binaryCommandByte('W')) {
      // LEDs / I2C: no visible effect in the emulator
    } else if (c == binaryCommandByte('a')) {
      appendInts({2048, 2048, 2848});
    } else if (c == binaryCommandByte('A')) {
      bin_reply.insert(bin_reply.end(), 12, 0);
    } else if (c == binaryCommandByte('b')) {
      appendInts({3650});
    } else if (c == binaryCommandByte('E')) {
      appendInts({body.leftCommand(), body.rightCommand()});
    } else if (c == binaryCommandByte('M')) {
      bin_reply.insert(bin_reply.end(), 6, 0);
    } else if (c == binaryCommandByte('N')) {
      appendInts({proximity.begin(), proximity.end()});
    } else if (c == binaryCommandByte('O')) {
      appendInts({ambient.begin(), ambient.end()});
    } else if (c == binaryCommandByte('Q')) {
      appendInts({body.leftSteps(), body.rightSteps()});
    } else if (c == binaryCommandByte('u')) {
      appendInts({12, 15, 9});
    } else {
      --st.commands;  // unknown binary commands are silently ignored
    }
  }

  void firmwareByte(std::uint8_t b) {
    if (drop_until_eol) {
      ++st.dropped_first;
      if (b == '\r' || b == '\n') drop_until_eol = false;
      return;
    }
    switch (ps) {
      case P::top:
        if (b == 0 || b == '\r' || b == '\n') return;
        if (b & 0x80U) {
          ps = P::bin_cmd;
          bin_reply.clear();
          binaryCommand(b);
        } else {
          line.assign(1, static_cast<char>(b));
          ps = P::ascii;
        }
        return;
      case P::ascii:
        if (b == '\r' || b == '\n') {
          ps = P::top;
          executeAscii(line);
          line.clear();
        } else if (line.size() < 4096) {
          line += static_cast<char>(b);
        }
        return;
      case P::bin_cmd:
        if (b == 0) {
          ps = P::top;
          send(bin_reply);
          bin_reply.clear();
        } else if (b & 0x80U) {
          binaryCommand(b);
        }  // positive bytes inside a binary sequence are ignored
        return;
      case P::bin_args:
        bin_args.push_back(b);
        if (bin_args.size() >= bin_need) {
          ps = P::bin_cmd;
          executeBinary(bin_cmd);
        }
        return;
    }
  }

  void binaryCommand(std::uint8_t c) {
    bin_cmd = c;
    bin_need = binaryArgBytes(c);
    bin_args.clear();
    if (bin_need > 0) {
      ps = P::bin_args;
    } else {
      executeBinary(c);
    }
  }

  void streamUpdates(Clock::time_point now) {
    if (sub_mask == 0 || ps != P::top || !ring.empty() || now < busy_until) return;
    for (unsigned i = 0; i < 5; ++i) {
      const unsigned bit = 1U << i;
      if (!(sub_mask & bit)) continue;
      Sent& s = last_sent[i];
      if (now - s.t < std::chrono::milliseconds(sub_period_ms)) continue;
      std::vector<int> v = sensorValues(bit);
      if (v == s.v && s.t != Clock::time_point{}) continue;
      send(stream::formatStreamFrame(streamLetter(bit), v));
      s.v = std::move(v);
      s.t = now;
    }
  }

  void resetConnection() {
    to_robot.clear();
    to_pc.clear();
    ring.clear();
    ps = P::top;
    line.clear();
    bin_reply.clear();
    sub_mask = 0;
    busy_until = last_rx_avail = last_tx_deliver = Clock::time_point{};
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
          if (t > now)
            wait = std::min(wait, t - now);
          else
            wait = Clock::duration::zero();
        };
        if (!to_pc.empty()) consider(to_pc.front().t);
        if (!to_robot.empty()) consider(to_robot.front().t);
        if (!ring.empty()) consider(busy_until);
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
          sub_mask = 0;
          lockedSleep();
        }
        continue;
      }
      if (hup) {  // a client opened the device
        hup = false;
        st.connected = true;
        ++st.connects;
        resetConnection();
        drop_until_eol = cfg.first_command_lost;
      }
      if (pr > 0 && (pfd.revents & POLLIN)) {
        const ssize_t n = ::read(master, buf.data(), buf.size());
        if (n > 0) {
          st.bytes_in += static_cast<std::uint64_t>(n);
          if (!silent) {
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
    // UART ISR: bytes that arrived go into the 64-byte ring (overwriting the oldest).
    while (!to_robot.empty() && to_robot.front().t <= now) {
      if (ring.size() >= kRingBytes) {
        ring.pop_front();
        ++st.ring_overflows;
      }
      ring.push_back(to_robot.front().b);
      to_robot.pop_front();
    }
    // Firmware main loop: reads only when it is not transmitting.
    while (!ring.empty() && now >= busy_until) {
      const std::uint8_t b = ring.front();
      ring.pop_front();
      firmwareByte(b);
    }
    streamUpdates(now);
  }

  void lockedSleep() {
    m.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    m.lock();
  }

  void flushToPc(Clock::time_point now) {
    std::vector<std::uint8_t> out;
    while (!to_pc.empty() && to_pc.front().t <= now) {
      out.push_back(to_pc.front().b);
      to_pc.pop_front();
    }
    if (out.empty() || hup) return;
    std::size_t off = 0;
    while (off < out.size()) {
      const ssize_t w = ::write(master, out.data() + off, out.size() - off);
      if (w <= 0) break;  // buffer full or hung up: the bytes are lost, like on a real radio link
      off += static_cast<std::size_t>(w);
    }
    st.bytes_out += off;
  }
};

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
  if (!impl_->cfg.link_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(impl_->cfg.link_path, ec);
    std::filesystem::create_symlink(impl_->pts, impl_->cfg.link_path, ec);
    if (ec) {
      ::close(master);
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
    ::close(impl_->master);
    impl_->master = -1;
    if (!impl_->cfg.link_path.empty()) {
      std::error_code ec;
      std::filesystem::remove(impl_->cfg.link_path, ec);
    }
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
  impl_->proximity = values;
}

EmulatedEpuck::Status EmulatedEpuck::status() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  Status s = impl_->st;
  s.left_command = impl_->body.leftCommand();
  s.right_command = impl_->body.rightCommand();
  s.pose = impl_->body.pose();
  s.left_steps = impl_->body.leftSteps();
  s.right_steps = impl_->body.rightSteps();
  s.streaming = impl_->sub_mask != 0;
  return s;
}

void EmulatedEpuck::onSpeedApplied(SpeedCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->speed_cb = std::move(cb);
}

}  // namespace morepucks::comm
