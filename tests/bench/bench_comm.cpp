// SPDX-License-Identifier: GPL-3.0-or-later
// Communication benchmark (plain program, prints a Markdown table): 1, 4, 8, 16 emulated e-pucks
// at 115200 baud with 30 ms one-way latency. For each N:
//  - async: one RobotLink per robot on ONE shared io thread, sensor polls (N + Q) back to back,
//    motor commands from a control thread at 50 Hz per robot (coalesced by the link);
//  - blocking baseline in the same run: one thread serving the robots one at a time, each cycle
//    "D + N + Q" then a blocking read of the 20 reply bytes.
//  - streaming: the same with the MORE-pucks extension (robot pushes step-counter frames at most
//    every 20 ms; the "polls" column then counts stream frames).
//  - Wi-Fi: N emulated e-puck 2s on loopback TCP (no added latency: the radio firmware's 20 ms
//    cycle is the delay), one WifiLink each on the same io thread; the sensor column counts sensor
//    packets.
// Then, for the same N, a constant command (300 steps/s) at 50 Hz: how many D commands reach the
// robot, and what that does to the wheel speed on e-puck 1 (firmwareRealSpeed with re-sends).
// Usage: bench_comm [seconds_per_case=3] [latency_ms=30] [max_robots=16] [streaming=1]
//        bench_comm faults [repetitions=20]
// The second form times the fault paths whose durations the tests no longer assert (they assert the
// behaviour, see docs/testing.md): a silent robot given up, a killed robot noticed, stop() reaching
// the wheels, and the poll round trip at 1 ms latency.
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/robot_link.hpp"
#include "morepucks/comm/wifi_emulator.hpp"
#include "morepucks/comm/wifi_link.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/epuck.hpp"

using namespace morepucks;
using namespace morepucks::comm;
using Clock = std::chrono::steady_clock;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(p / 100.0 * static_cast<double>(v.size() - 1)))];
}

struct Result {
  double poll_hz_per_robot = 0;   // mean over robots
  double poll_hz_min = 0;         // slowest robot
  double motor_hz_per_robot = 0;  // speed commands applied on the robot, mean
  double motor_hz_min = 0;
  double rtt_p50_ms = 0, rtt_p99_ms = 0;
  double cmd_p50_ms = 0, cmd_p99_ms = 0;  // setSpeed() -> applied on the robot
  std::uint64_t timeouts = 0;
};

/// Records when each commanded value was issued and when the robot applied it.
struct LatencyProbe {
  std::mutex m;
  std::map<int, Clock::time_point> issued;  // left speed value -> issue time
  std::vector<double> latencies_ms;
  std::uint64_t applied = 0;
  void issue(int v) {
    std::lock_guard<std::mutex> l(m);
    issued[v] = Clock::now();
  }
  void applied_at(int v, Clock::time_point t) {
    std::lock_guard<std::mutex> l(m);
    ++applied;
    auto it = issued.find(v);
    if (it == issued.end()) return;
    latencies_ms.push_back(std::chrono::duration<double, std::milli>(t - it->second).count());
    issued.erase(it);
  }
};

/// Waits for every link to be ready, then drives them from a control thread at 50 Hz per robot (a
/// new value every time, or 300 steps/s when `constant`) for `seconds`: sensor updates (stream
/// frames or replies), speeds applied on the robots, round trips and command latencies.
Result measure(const std::vector<std::shared_ptr<Link>>& links, std::vector<std::unique_ptr<LatencyProbe>>& probes,
               double seconds, bool constant, bool frames) {
  for (auto& l : links) {
    if (!l->waitFor(LinkState::ready, 5000)) {
      std::fprintf(stderr, "link did not connect: %s\n", l->lastError().c_str());
      std::exit(2);
    }
  }
  const int n = static_cast<int>(links.size());
  const bool streaming = frames;
  std::vector<LinkStats> s0;
  std::vector<std::uint64_t> a0;
  for (int i = 0; i < n; ++i) {
    s0.push_back(links[i]->stats());
    std::lock_guard<std::mutex> l(probes[i]->m);
    probes[i]->latencies_ms.clear();
    a0.push_back(probes[i]->applied);
  }
  // Control thread: 50 Hz per robot, a new value every time.
  std::atomic<bool> run{true};
  std::thread control([&] {
    int k = 0;
    auto next = Clock::now();
    while (run.load()) {
      for (int i = 0; i < n; ++i) {
        const int v = constant ? 300 : 100 + (k * 7 + i) % 800;
        probes[i]->issue(v);
        links[i]->setSpeed(v, -v);
      }
      ++k;
      next += std::chrono::milliseconds(20);
      std::this_thread::sleep_until(next);
    }
  });
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
  run = false;
  control.join();
  Result r;
  std::vector<double> rtts, cmds;
  r.poll_hz_min = r.motor_hz_min = 1e9;
  for (int i = 0; i < n; ++i) {
    const LinkStats s = links[i]->stats();
    const double hz = streaming ? static_cast<double>(s.stream_frames - s0[i].stream_frames) / dt
                                : static_cast<double>(s.replies - s0[i].replies) / dt;
    std::uint64_t applied;
    {
      std::lock_guard<std::mutex> l(probes[i]->m);
      applied = probes[i]->applied - a0[i];
      cmds.insert(cmds.end(), probes[i]->latencies_ms.begin(), probes[i]->latencies_ms.end());
    }
    const double mhz = static_cast<double>(applied) / dt;
    r.poll_hz_per_robot += hz / n;
    r.poll_hz_min = std::min(r.poll_hz_min, hz);
    r.motor_hz_per_robot += mhz / n;
    r.motor_hz_min = std::min(r.motor_hz_min, mhz);
    const auto tail = s.rtt_recent_ms.size() > 2000 ? s.rtt_recent_ms.end() - 2000 : s.rtt_recent_ms.begin();
    rtts.insert(rtts.end(), tail, s.rtt_recent_ms.end());
    r.timeouts += s.timeouts - s0[i].timeouts;
  }
  r.rtt_p50_ms = percentile(rtts, 50);
  r.rtt_p99_ms = percentile(rtts, 99);
  r.cmd_p50_ms = percentile(cmds, 50);
  r.cmd_p99_ms = percentile(cmds, 99);
  for (auto& l : links) l->stop(1000);
  return r;
}

/// `constant`: the control thread commands the same speed every time (a robot holding its course).
Result runAsync(int n, double seconds, double latency_ms, bool streaming = false, bool constant = false) {
  std::vector<std::unique_ptr<LatencyProbe>> probes;  // outlives the emulators that call it
  std::vector<std::unique_ptr<EmulatedEpuck>> emus;
  for (int i = 0; i < n; ++i) {
    EmulatorConfig c;
    c.latency_ms = latency_ms;
    c.seed = static_cast<std::uint32_t>(i + 1);
    c.streaming_extension = streaming;
    emus.push_back(std::make_unique<EmulatedEpuck>(c));
    probes.push_back(std::make_unique<LatencyProbe>());
    LatencyProbe* p = probes.back().get();
    emus.back()->onSpeedApplied([p](int l, int, Clock::time_point t) { p->applied_at(l, t); });
  }
  IoThread io;
  std::vector<std::shared_ptr<Link>> links;
  for (int i = 0; i < n; ++i) {
    LinkConfig cfg;
    cfg.name = "bench" + std::to_string(i);
    cfg.reply_timeout_ms = 500;
    cfg.drain_ms = 100;
    cfg.use_streaming = streaming;  // false: stock firmware, request/response
    links.push_back(RobotLink::create(io, serialPortFactory(emus[i]->devicePath()), cfg));
    links.back()->start();
  }
  return measure(links, probes, seconds, constant, streaming);
}

/// N Wi-Fi e-puck 2s, commands at 50 Hz with a new value each time.
Result runWifi(int n, double seconds) {
  std::vector<std::unique_ptr<LatencyProbe>> probes;
  std::vector<std::unique_ptr<EmulatedWifiEpuck>> emus;
  for (int i = 0; i < n; ++i) {
    emus.push_back(std::make_unique<EmulatedWifiEpuck>());
    probes.push_back(std::make_unique<LatencyProbe>());
    LatencyProbe* p = probes.back().get();
    emus.back()->onSpeedApplied([p](int l, int, Clock::time_point t) { p->applied_at(l, t); });
  }
  IoThread io;
  std::vector<std::shared_ptr<Link>> links;
  for (int i = 0; i < n; ++i) {
    LinkConfig cfg;
    cfg.name = "wifi" + std::to_string(i);
    links.push_back(WifiLink::create(io, emus[i]->address(), cfg));
    links.back()->start();
  }
  return measure(links, probes, seconds, false, true);  // sensor packets count as stream frames
}

/// Blocking baseline: one robot at a time.
Result runBlocking(int n, double seconds, double latency_ms) {
  std::vector<std::unique_ptr<EmulatedEpuck>> emus;
  std::vector<int> fds;
  for (int i = 0; i < n; ++i) {
    EmulatorConfig c;
    c.latency_ms = latency_ms;
    emus.push_back(std::make_unique<EmulatedEpuck>(c));
    const int fd = ::open(emus.back()->devicePath().c_str(), O_RDWR | O_NOCTTY);
    termios t{};
    tcgetattr(fd, &t);
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
    fds.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (int fd : fds) {  // the link's resync: ends any stale parser state, stops the wheels
    const auto sync = stopFromAnyState();
    if (::write(fd, sync.data(), sync.size()) != static_cast<ssize_t>(sync.size())) std::exit(2);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (int fd : fds) tcflush(fd, TCIFLUSH);  // the drain: the stop's "s" (and a stale line's "z")
  std::vector<std::uint64_t> cycles(static_cast<std::size_t>(n), 0);
  std::vector<double> rtts;
  std::uint64_t timeouts = 0;
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  int k = 0;
  while (Clock::now() < end) {
    for (int i = 0; i < n; ++i) {
      BinaryRequest req;
      req.setSpeed(100 + k % 800, -(100 + k % 800)).getProximity().getStepCounters();
      const auto bytes = req.encode();
      const auto ts = Clock::now();
      if (::write(fds[i], bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) std::exit(2);
      std::size_t got = 0;
      std::uint8_t buf[64];
      while (got < req.replyLength()) {
        pollfd p{fds[i], POLLIN, 0};
        if (::poll(&p, 1, 500) <= 0) {
          ++timeouts;
          break;
        }
        const ssize_t r = ::read(fds[i], buf, req.replyLength() - got);
        if (r <= 0) break;
        got += static_cast<std::size_t>(r);
      }
      rtts.push_back(std::chrono::duration<double, std::milli>(Clock::now() - ts).count());
      ++cycles[static_cast<std::size_t>(i)];
    }
    ++k;
  }
  const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
  Result r;
  r.poll_hz_min = 1e9;
  for (auto c : cycles) {
    const double hz = static_cast<double>(c) / dt;
    r.poll_hz_per_robot += hz / n;
    r.poll_hz_min = std::min(r.poll_hz_min, hz);
  }
  r.motor_hz_per_robot = r.poll_hz_per_robot;  // one D per cycle
  r.motor_hz_min = r.poll_hz_min;
  r.rtt_p50_ms = percentile(rtts, 50);
  r.rtt_p99_ms = percentile(rtts, 99);
  // Command latency: a command waits for its robot's turn (half a round on average) plus one way.
  r.cmd_p50_ms = r.cmd_p99_ms = 0;
  r.timeouts = timeouts;
  for (int fd : fds) ::close(fd);
  return r;
}

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

template <class Pred>
bool pollUntil(Pred p, std::chrono::seconds deadline = std::chrono::seconds(30)) {
  const auto end = Clock::now() + deadline;
  while (!p()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

void printRow(const char* what, const char* ideal, std::vector<double> v) {
  std::printf("| %s | %s | %zu | %.1f | %.1f | %.1f |\n", what, ideal, v.size(), percentile(v, 50), percentile(v, 99),
              v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
  std::fflush(stdout);
}

/// Fault-path durations, `reps` times each, with the link settings of the comm tests' timeout cases
/// (80 ms reply timeout, 10 ms drain) and 1 ms one-way latency.
int runFaults(int reps) {
  LinkConfig base;
  base.name = "fault";
  base.reply_timeout_ms = 80;
  base.drain_ms = 10;
  base.backoff_initial_ms = 20;
  base.backoff_max_ms = 80;
  base.heartbeat_ms = 200;
  EmulatorConfig ec;
  ec.latency_ms = 1.0;
  std::printf("# bench_comm faults: %d repetitions, reply timeout %d ms, drain %d ms, 1 ms one-way latency\n\n", reps,
              base.reply_timeout_ms, base.drain_ms);
  std::printf("| fault path | ideal | n | p50 ms | p99 ms | max ms |\n|---|---|---:|---:|---:|---:|\n");
  std::vector<double> silent, killed, stopped, rtt;
  IoThread io;
  for (int i = 0; i < reps; ++i) {
    {  // a robot that never answers: start() -> disconnected (3 V tries)
      EmulatedEpuck emu(ec);
      emu.setSilent(true);
      LinkConfig cfg = base;
      cfg.reconnect = false;
      auto link = RobotLink::create(io, serialPortFactory(emu.devicePath()), cfg);
      const auto t0 = Clock::now();
      link->start();
      if (pollUntil([&] {
            const auto s = link->state();
            return s == LinkState::disconnected || s == LinkState::stopped;
          })) {
        silent.push_back(msSince(t0));
      }
      link->stop(0);
    }
    {  // a robot switched off mid-run: kill() -> disconnected; then stop() -> wheels at 0
      auto emu = std::make_unique<EmulatedEpuck>(ec);
      EmulatedEpuck other(ec);
      auto link = RobotLink::create(io, serialPortFactory(emu->devicePath()), base);
      auto link2 = RobotLink::create(io, serialPortFactory(other.devicePath()), base);
      link->start();
      link2->start();
      if (!link->waitFor(LinkState::ready, 30000) || !link2->waitFor(LinkState::ready, 30000)) {
        std::fprintf(stderr, "link did not connect\n");
        return 2;
      }
      link2->setSpeed(300, 300);
      pollUntil([&] { return other.status().left_command == 300; });
      pollUntil([&] { return link2->stats().replies > 20; });
      const auto r = link2->stats().rtt_recent_ms;
      rtt.insert(rtt.end(), r.begin(), r.end());
      auto t0 = Clock::now();
      emu->kill();
      if (pollUntil([&] { return link->state() == LinkState::disconnected; })) killed.push_back(msSince(t0));
      t0 = Clock::now();
      link2->stop(30000);
      if (pollUntil([&] { return other.status().left_command == 0; })) stopped.push_back(msSince(t0));
      link->stop(0);
    }
  }
  printRow("silent robot: start() -> disconnected", "3 x 80 ms + drains", silent);
  printRow("robot killed: kill() -> link disconnected", "~0 (read error)", killed);
  printRow("stop(): call -> wheels at 0 on the robot", "1 ms + 6 bytes", stopped);
  printRow("poll round trip, 1 ms latency (all samples)", "2 + 2.4 ms", rtt);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "faults") {
    log::setLevel("error");
    return runFaults(argc > 2 ? std::atoi(argv[2]) : 20);
  }
  const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
  const double latency_ms = argc > 2 ? std::atof(argv[2]) : 30.0;
  const int max_robots = argc > 3 ? std::atoi(argv[3]) : 16;
  const bool with_streaming = argc > 4 ? std::atoi(argv[4]) != 0 : true;
  log::setLevel("warn");
  const double ideal_rtt_ms = 2 * latency_ms + (8 + 20) * 10.0 / 115.2;
  std::printf(
      "# bench_comm: %.1f s per case, %.0f ms one-way latency, 115200 baud; ideal RTT %.1f ms (1/RTT = %.1f Hz)\n\n",
      seconds, latency_ms, ideal_rtt_ms, 1000.0 / ideal_rtt_ms);
  std::printf(
      "| robots | mode | sensor polls/robot (mean / min Hz) | motor updates/robot (mean / min Hz) | poll RTT p50 / p99 "
      "ms | command latency p50 / p99 ms | total polls/s | timeouts |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (int n : {1, 4, 8, 16}) {
    if (n > max_robots) break;
    const Result a = runAsync(n, seconds, latency_ms);
    const Result b = runBlocking(n, seconds, latency_ms);
    std::printf("| %d | async (1 io thread) | %.1f / %.1f | %.1f / %.1f | %.1f / %.1f | %.1f / %.1f | %.0f | %llu |\n",
                n, a.poll_hz_per_robot, a.poll_hz_min, a.motor_hz_per_robot, a.motor_hz_min, a.rtt_p50_ms, a.rtt_p99_ms,
                a.cmd_p50_ms, a.cmd_p99_ms, a.poll_hz_per_robot * n, static_cast<unsigned long long>(a.timeouts));
    std::printf("| %d | blocking baseline | %.1f / %.1f | %.1f / %.1f | %.1f / %.1f | n/a | %.0f | %llu |\n", n,
                b.poll_hz_per_robot, b.poll_hz_min, b.motor_hz_per_robot, b.motor_hz_min, b.rtt_p50_ms, b.rtt_p99_ms,
                b.poll_hz_per_robot * n, static_cast<unsigned long long>(b.timeouts));
    if (with_streaming) {
      const Result c = runAsync(n, seconds, latency_ms, true);
      std::printf(
          "| %d | streaming extension | %.1f / %.1f (frames) | %.1f / %.1f | %.1f / %.1f (heartbeat) | %.1f / %.1f | "
          "%.0f | %llu |\n",
          n, c.poll_hz_per_robot, c.poll_hz_min, c.motor_hz_per_robot, c.motor_hz_min, c.rtt_p50_ms, c.rtt_p99_ms,
          c.cmd_p50_ms, c.cmd_p99_ms, c.poll_hz_per_robot * n, static_cast<unsigned long long>(c.timeouts));
    }
    const Result w = runWifi(n, seconds);
    std::printf(
        "| %d | Wi-Fi e-puck 2 (loopback TCP) | %.1f / %.1f (sensor packets) | %.1f / %.1f | n/a | %.1f / %.1f | "
        "%.0f | %llu |\n",
        n, w.poll_hz_per_robot, w.poll_hz_min, w.motor_hz_per_robot, w.motor_hz_min, w.cmd_p50_ms, w.cmd_p99_ms,
        w.poll_hz_per_robot * n, static_cast<unsigned long long>(w.timeouts));
    std::printf("| %d | ratio async/blocking | %.2fx | %.2fx | | | | |\n", n, a.poll_hz_per_robot / b.poll_hz_per_robot,
                a.motor_hz_per_robot / b.motor_hz_per_robot);
    std::fflush(stdout);
  }
  std::printf(
      "\n| robots | constant 300 steps/s at 50 Hz | setSpeed calls/robot/s | D executed on the robot/robot/s | wheel "
      "speed with that re-send rate (steps/s) |\n|---|---|---|---|---|\n");
  for (int n : {1, 16}) {
    if (n > max_robots) break;
    const Result k = runAsync(n, seconds, latency_ms, false, true);
    const double resend_s = k.motor_hz_per_robot > 1.0 ? 1.0 / k.motor_hz_per_robot : 0.0;
    std::printf("| %d | D only on change | 50 | %.2f | %.1f |\n", n, k.motor_hz_per_robot,
                firmwareRealSpeed(300, resend_s));
  }
  std::printf("| - | re-sent at 50 Hz (the previous link) | 50 | 50 | %.1f |\n", firmwareRealSpeed(300, 0.020));
  std::printf("| - | re-sent every 5 ms (min_motor_interval) | 200 | 200 | %.1f |\n", firmwareRealSpeed(300, 0.005));
  return 0;
}
