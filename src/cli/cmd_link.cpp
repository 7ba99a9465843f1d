// SPDX-License-Identifier: GPL-3.0-or-later
// `morepucks-cli link`: a lab operator's check of one e-puck over its serial port.
#include <chrono>
#include <filesystem>
#include <future>
#include <thread>

#include <fmt/format.h>

#include "morepucks/comm/guardian.hpp"
#include "morepucks/comm/link.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {
namespace {
using comm::Guardian;

struct LinkOptions {
  std::string port;
  unsigned baud = 115200;
  std::vector<double> speed;  // empty or {left, right}
  double seconds = 2.0;
  int timeout_ms = 500;
  bool no_streaming = false;
};

template <class A>
std::string formatArray(const A& a) {
  std::string s;
  for (std::size_t i = 0; i < a.size(); ++i) s += (i ? " " : "") + std::to_string(a[i]);
  return s;
}

std::string batteryText(const std::optional<std::string>& line) {
  if (!line) return "no reply";
  const comm::AsciiReply r = comm::parseAsciiLine(*line, 'b');
  if (r.status == comm::LineStatus::not_found) return "not reported by this firmware";
  if (r.status != comm::LineStatus::ok || r.values.empty()) {
    return "unreadable reply '" + comm::escapeBytes(*line) + "'";
  }
  if (r.text.find('(') != std::string::npos) return "raw " + r.text;  // "3650 (87%)"
  return r.values[0] != 0 ? "ok" : "LOW (below about 3.4 V)";
}

/// The stop's line: what the robot confirmed, never what was only written.
std::string stopText(const comm::StopReport& r, Timestamp t0) {
  if (r.confirmed) return fmt::format("stopped (confirmed at t = {:.3f} s)", toSeconds(r.at - t0));
  if (!r.last_confirmed) return "stop NOT confirmed: the robot never reported its speed";
  return fmt::format("stop NOT confirmed: last confirmed speed {} {}", r.last_confirmed->first,
                     r.last_confirmed->second);
}

int runLink(const LinkOptions& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool wifi = o.port.rfind("tcp://", 0) == 0;
  if (!wifi && !fs::exists(o.port, ec)) throw Error("serial port " + o.port + " does not exist");
  MOREPUCKS_THROW_UNLESS(o.seconds >= 0 && o.seconds < 86400, "--seconds must be between 0 and 86400");
  MOREPUCKS_THROW_UNLESS(o.speed.empty() || o.speed.size() == 2, "--speed takes LEFT RIGHT");

  comm::IoThread io;
  comm::LinkConfig cfg;
  cfg.name = o.port;
  cfg.reconnect = false;  // an operator check fails fast instead of retrying forever
  cfg.reply_timeout_ms = o.timeout_ms;
  cfg.drain_ms = 200;
  cfg.poll_period_ms = 50;
  cfg.use_streaming = !o.no_streaming;
  const std::shared_ptr<comm::Link> link = comm::openLink(io, o.port, cfg, o.baud);
  const Timestamp t0 = comm::steadyNow();
  // The closing stop is repeated until the robot confirms it, for at most this long.
  const int stop_budget_ms = std::max(2000, 4 * o.timeout_ms);
  link->start();

  // Connection: resync + V (+ extension), bounded by the configured timeouts.
  const int connect_budget_ms = cfg.drain_ms * 3 + cfg.reply_timeout_ms * (cfg.sync_attempts + 3) + 500;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(connect_budget_ms);
  while (link->state() != comm::LinkState::ready) {
    if (link->state() == comm::LinkState::disconnected || std::chrono::steady_clock::now() > deadline) {
      const std::string why = link->lastError().empty() ? "no answer" : link->lastError();
      const comm::StopReport r = link->stop(0);
      throw Error("robot on " + o.port + " did not connect: " + why + " (" + stopText(r, t0) + ")");
    }
    if (interruptRequested()) {
      const comm::StopReport r = link->stop(stop_budget_ms);
      fmt::print(stderr, "interrupted; {}\n", stopText(r, t0));
      return r.confirmed ? 130 : 4;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (wifi) {
    fmt::print("port:      {} (Wi-Fi, TCP)\n", o.port);
  } else {
    fmt::print("port:      {} ({} baud)\n", o.port, o.baud);
  }
  fmt::print("firmware:  {} ({}){}\n", link->version(), comm::toString(link->firmware()),
             link->streaming() ? " [MORE-pucks streaming extension]" : "");
  if (link->motorWatchdogMs() > 0) {
    fmt::print("watchdog:  the robot stops its wheels after {} ms without a command\n", link->motorWatchdogMs());
  } else {
    fmt::print("watchdog:  none (stock firmware): if this program dies, the robot keeps its last speed\n");
  }

  std::promise<std::optional<std::string>> battery;
  link->queryAscii(comm::ascii::battery(), 'b',
                   [&battery](const std::optional<std::string>& l) { battery.set_value(l); });
  auto battery_future = battery.get_future();
  const auto sensors_deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(3 * o.timeout_ms + 500);
  comm::SensorSnapshot s = link->sensors();
  while ((!s.values.proximity || !s.values.steps) && std::chrono::steady_clock::now() < sensors_deadline &&
         link->state() != comm::LinkState::disconnected) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    s = link->sensors();
  }
  if (!s.values.proximity || !s.values.steps) {
    const std::string why = link->lastError();
    link->stop(stop_budget_ms);
    throw Error("robot on " + o.port + " stopped answering sensor requests" + (why.empty() ? "" : ": " + why));
  }
  fmt::print("proximity: {}\n", formatArray(*s.values.proximity));
  fmt::print("steps:     left {} right {}\n", (*s.values.steps)[0], (*s.values.steps)[1]);
  const auto bstatus = battery_future.wait_for(std::chrono::milliseconds(3 * o.timeout_ms + 500));
  fmt::print("battery:   {}\n", bstatus == std::future_status::ready ? batteryText(battery_future.get()) : "no reply");
  std::fflush(stdout);

  int code = 0;
  if (!o.speed.empty()) {
    fmt::print("spinning:  left {} right {} steps/s for {} s\n", o.speed[0], o.speed[1], o.seconds);
    std::fflush(stdout);
    const auto spin_start = std::chrono::steady_clock::now();
    const auto end = spin_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(o.seconds));
    const std::int64_t l0 = s.left_steps_total;
    const std::int64_t r0 = s.right_steps_total;
    while (std::chrono::steady_clock::now() < end) {
      if (interruptRequested()) {
        code = kExitInterrupted;
        break;
      }
      const auto st = link->state();
      if (st == comm::LinkState::disconnected || st == comm::LinkState::stopped) {
        code = kExitFailed;  // the link died (exit 2 until the exit codes became one contract)
        break;
      }
      link->setSpeed(o.speed[0], o.speed[1]);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    link->setSpeed(0, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(200, 2 * o.timeout_ms)));
    s = link->sensors();
    if (code == 0) {
      fmt::print("moved:     left {} right {} steps\n", s.left_steps_total - l0, s.right_steps_total - r0);
    }
  }
  const std::string why = link->lastError();
  const comm::StopReport stop = link->stop(stop_budget_ms);  // repeated until the robot confirms it
  const comm::LinkStats st = link->stats();
  if (code == kExitFailed) {
    fmt::print(stderr, "morepucks-cli link: error: link to {} died mid-run: {}\n", o.port,
               why.empty() ? "port closed" : why);
  }
  if (code == kExitInterrupted) fmt::print(stderr, "interrupted; {}\n", stopText(stop, t0));
  fmt::print("link:      {} requests, {} replies, {} timeouts, rtt mean {:.1f} ms p99 {:.1f} ms, {} B out, {} B in\n",
             st.requests, st.replies, st.timeouts, st.rtt_mean_ms, st.rttPercentile(99), st.bytes_sent,
             st.bytes_received);
  fmt::print("confirm:   speed unconfirmed {:.2f} s in all, {} speeds sent again\n", st.unconfirmed_s,
             st.speed_resends);
  fmt::print("wheels:    {}\n", stopText(stop, t0));
  std::fflush(stdout);
  if (!stop.confirmed) {
    fmt::print(stderr, "morepucks-cli link: the robot on {} did not confirm its stop: it may still be moving{}\n",
               o.port, Guardian::instance().pid() > 0 ? " (the guardian process goes on stopping it)" : "");
    return kExitUnconfirmed;
  }
  return code;
}

}  // namespace

void addLinkCommand(CLI::App& app, CommandList& commands) {
  auto opts = std::make_shared<LinkOptions>();
  auto* sub = app.add_subcommand("link", "Check one e-puck: version, proximity, step counters, battery, spin wheels");
  sub->add_option("--port", opts->port, "Serial device (/dev/rfcommN, /dev/ttyUSB0, an emulator's /dev/pts/N)")
      ->required();
  sub->add_option("--baud", opts->baud, "Baud rate (8N1, no flow control)")->capture_default_str();
  sub->add_option("--speed", opts->speed, "Wheel speeds LEFT RIGHT in steps/s (clamped to +-1000)")->expected(2);
  sub->add_option("--seconds", opts->seconds, "How long to spin the wheels")->capture_default_str();
  sub->add_option("--timeout-ms", opts->timeout_ms, "Reply timeout per request")
      ->capture_default_str()
      ->check(CLI::Range(20, 10000));
  sub->add_flag("--no-streaming", opts->no_streaming, "Do not negotiate the MORE-pucks streaming extension");
  commands.push_back({sub, [opts] { return runLink(*opts); }});
}

}  // namespace morepucks::cli
