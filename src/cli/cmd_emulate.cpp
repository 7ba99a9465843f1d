// SPDX-License-Identifier: GPL-3.0-or-later
// `morepucks-cli emulate`: emulated e-pucks on pseudo-terminals, served until SIGINT/SIGTERM.
#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include <fmt/core.h>

#include "morepucks/comm/emulator.hpp"
#include "morepucks/comm/wifi_emulator.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {
namespace {

struct EmulateOptions {
  int robots = 1;
  double latency_ms = 0.0;
  double jitter_ms = 0.0;
  double noise = 0.0;
  bool streaming = false;
  bool no_first_lost = false;
  std::string link_dir;
  double seconds = 0.0;
  double blackout_at_s = 0.0;
  double blackout_for_s = 0.0;
  std::string variant = "gctronic";
  bool wifi = false;
  std::string delivery = "packets";
  double packet_ms = 3.0;
};

/// Seconds from now as a steady-clock deadline (none for 0).
std::chrono::steady_clock::time_point deadlineIn(double seconds) {
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

/// `emulate --wifi`: e-puck 2s on loopback TCP servers.
int runWifi(const EmulateOptions& o) {
  std::vector<std::unique_ptr<comm::EmulatedWifiEpuck>> robots;
  for (int i = 0; i < o.robots; ++i) {
    comm::WifiEmulatorConfig c;
    c.blackout_at_s = o.blackout_at_s;
    c.blackout_for_s = o.blackout_for_s;
    robots.push_back(std::make_unique<comm::EmulatedWifiEpuck>(c));
    fmt::print("robot {}: {}\n", i, robots.back()->address());
  }
  fmt::print("serving {} emulated e-puck 2(s) on Wi-Fi (loopback TCP, stock firmware); Ctrl-C to stop\n", o.robots);
  std::fflush(stdout);
  const auto end = deadlineIn(o.seconds);
  while (!interruptRequested() && (o.seconds <= 0 || std::chrono::steady_clock::now() < end)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const auto s = robots[i]->status();
    fmt::print("robot {}: {} commands, {} packets sent, {} connections\n", i, s.commands, s.packets_sent, s.connects);
    robots[i]->kill();
  }
  return 0;
}

int runEmulate(const EmulateOptions& o) {
  MOREPUCKS_THROW_UNLESS(o.robots >= 1 && o.robots <= 64, "--robots must be between 1 and 64");
  MOREPUCKS_THROW_UNLESS(o.latency_ms >= 0 && o.jitter_ms >= 0, "latency and jitter must not be negative");
  MOREPUCKS_THROW_UNLESS(o.noise >= 0 && o.noise <= 1, "--noise is a probability per byte");
  if (o.wifi) {
    MOREPUCKS_THROW_UNLESS(!o.streaming, "--streaming is the e-puck 1 emulator's extension; the e-puck 2 has none");
    MOREPUCKS_THROW_UNLESS(o.blackout_at_s >= 0 && o.blackout_for_s >= 0,
                           "--blackout-at and --blackout-for must not be negative");
    return runWifi(o);
  }
  const auto model = comm::firmwareModelNamed(o.variant);
  MOREPUCKS_THROW_UNLESS(model.has_value(), "--variant is gctronic (e-puck 1) or epuck2");
  MOREPUCKS_THROW_UNLESS(o.delivery == "packets" || o.delivery == "bytes", "--delivery is packets or bytes");
  MOREPUCKS_THROW_UNLESS(o.packet_ms >= 0 && o.packet_ms <= 1000, "--packet-ms must be between 0 and 1000");
  MOREPUCKS_THROW_UNLESS(!(o.streaming && *model == comm::FirmwareModel::epuck2),
                         "--streaming is the e-puck 1 emulator's extension; the e-puck 2 has none");
  MOREPUCKS_THROW_UNLESS(o.blackout_at_s >= 0 && o.blackout_for_s >= 0,
                         "--blackout-at and --blackout-for must not be negative");
  if (!o.link_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.link_dir, ec);
    if (ec) throw IoError("cannot create " + o.link_dir + ": " + ec.message());
  }
  std::vector<std::unique_ptr<comm::EmulatedEpuck>> robots;
  for (int i = 0; i < o.robots; ++i) {
    comm::EmulatorConfig c;
    c.latency_ms = o.latency_ms;
    c.jitter_ms = o.jitter_ms;
    c.noise_probability = o.noise;
    c.streaming_extension = o.streaming;
    if (o.no_first_lost) c.initial_parser = comm::ParserState::idle;
    c.seed = static_cast<std::uint32_t>(i + 1);
    c.firmware = *model;
    c.delivery = o.delivery == "bytes" ? comm::ReplyDelivery::bytes : comm::ReplyDelivery::packets;
    c.packet_ms = o.packet_ms;
    c.blackout_at_s = o.blackout_at_s;
    c.blackout_for_s = o.blackout_for_s;
    c.private_link = false;  // it prints /dev/pts/N, or the --link-dir symlinks
    if (!o.link_dir.empty()) c.link_path = (std::filesystem::path(o.link_dir) / fmt::format("epuck{}", i)).string();
    robots.push_back(std::make_unique<comm::EmulatedEpuck>(c));
    fmt::print("robot {}: {}\n", i, robots.back()->devicePath());
  }
  fmt::print("serving {} emulated e-puck(s) ({} ms latency, {} firmware{}); Ctrl-C to stop\n", o.robots, o.latency_ms,
             o.streaming ? "extended" : "stock", *model == comm::FirmwareModel::epuck2 ? ", e-puck 2" : "");
  if (o.blackout_for_s > 0) {
    fmt::print("radio blackout: every byte lost both ways from t = {} s for {} s\n", o.blackout_at_s, o.blackout_for_s);
  }
  std::fflush(stdout);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                          std::chrono::duration<double>(o.seconds));
  while (!interruptRequested() && (o.seconds <= 0 || std::chrono::steady_clock::now() < end)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const auto s = robots[i]->status();
    fmt::print("robot {}: {} commands, {} bytes in, {} out, {} ring overflows, {} bytes lost in blackouts\n", i,
               s.commands, s.bytes_in, s.bytes_out, s.ring_overflows, s.blackout_bytes_lost);
    robots[i]->kill();
  }
  return 0;
}

}  // namespace

void addEmulateCommand(CLI::App& app, CommandList& commands) {
  auto opts = std::make_shared<EmulateOptions>();
  auto* sub = app.add_subcommand("emulate", "Serve emulated e-pucks on pseudo-terminals until stopped");
  sub->add_option("--robots", opts->robots, "Number of robots")->capture_default_str();
  sub->add_option("--latency-ms", opts->latency_ms, "One-way Bluetooth-like latency")->capture_default_str();
  sub->add_option("--jitter-ms", opts->jitter_ms, "Extra random delay 0..J per burst")->capture_default_str();
  sub->add_option("--noise", opts->noise, "Probability that an outgoing byte is corrupted")->capture_default_str();
  sub->add_flag("--streaming", opts->streaming, "Answer the MORE-pucks streaming extension (default: stock firmware)");
  sub->add_flag("--no-first-command-lost", opts->no_first_lost,
                "Start with an idle parser (default: a stale half line left by a previous host, so the first command "
                "after connecting is answered z)");
  sub->add_option("--link-dir", opts->link_dir, "Also create symlinks DIR/epuck0, DIR/epuck1, ...");
  sub->add_option("--seconds", opts->seconds, "Stop after this long (0 = until SIGINT/SIGTERM)");
  sub->add_option("--variant", opts->variant, "Robot firmware: gctronic (e-puck 1, advanced sercom 1.2.2) or epuck2")
      ->capture_default_str();
  sub->add_flag("--wifi", opts->wifi,
                "e-puck 2s on Wi-Fi: loopback TCP servers (prints robot N: tcp://127.0.0.1:PORT); implies --variant "
                "epuck2");
  sub->add_option("--delivery", opts->delivery,
                  "Replies in radio packets (packets) or written one byte at a time (bytes: a stress test)")
      ->capture_default_str();
  sub->add_option("--packet-ms", opts->packet_ms, "packets: longest time bytes are gathered")->capture_default_str();
  sub->add_option("--blackout-at", opts->blackout_at_s,
                  "Start of a two-way radio blackout, seconds after the robots appear (with --blackout-for)");
  sub->add_option("--blackout-for", opts->blackout_for_s,
                  "Length of the blackout in seconds: every byte either way is lost meanwhile");
  commands.push_back({sub, [opts] { return runEmulate(*opts); }});
}

}  // namespace morepucks::cli
