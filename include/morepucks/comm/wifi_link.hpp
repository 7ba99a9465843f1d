// SPDX-License-Identifier: GPL-3.0-or-later
// The e-puck 2's Wi-Fi link (docs/protocol.md §4.6, §10.2): a TCP connection to the robot's server,
// a 21-byte command whenever the speed changes (the robot re-applies the last one every cycle), the
// sensor stream decoded into the same snapshots as the Bluetooth link's, a link that falls silent
// reconnected with backoff, and speeds confirmed by what the robot's step counters show — it has
// no echo of the speed: a stop is confirmed once the counters stood still for `settle` after the
// stop was sent. The guardian holds the socket and writes a whole stop packet. All protocol work on
// the shared IoThread; the API is thread-safe.
#pragma once

#include <memory>
#include <string>

#include "morepucks/comm/link.hpp"

namespace morepucks::comm {

class WifiLink final : public Link {
 public:
  /// The robot's counters must stand still (or run at the commanded speed) for this long before a
  /// speed counts as confirmed.
  static constexpr int kSettleMs = 150;

  /// @throws InvalidArgument for a port that is not "tcp://HOST[:PORT]" or a bad config.
  static std::shared_ptr<WifiLink> create(IoThread& io, const std::string& port, LinkConfig config = {});
  ~WifiLink() override;
  WifiLink(const WifiLink&) = delete;
  WifiLink& operator=(const WifiLink&) = delete;

  void start() override;
  StopReport stop(int timeout_ms) override;
  using Link::stop;
  void setSpeed(double left_steps_s, double right_steps_s) override;
  WheelState wheels() const override;
  bool waitMotorCommandSent(int timeout_ms) const override;
  /// Only the battery `b` is answered (from the sensor stream: "b,RAW"); anything else gets nullopt.
  void queryAscii(std::string line, char letter, QueryDone done, int lines, int timeout_ms) override;
  using Link::queryAscii;
  LinkState state() const override;
  bool waitFor(LinkState s, int timeout_ms) const override;
  LinkStats stats() const override;
  SensorSnapshot sensors() const override;
  std::string version() const override;
  FirmwareVariant firmware() const override { return FirmwareVariant::epuck2; }
  bool streaming() const override { return false; }
  int motorWatchdogMs() const override { return 0; }
  std::string lastError() const override;
  const LinkConfig& config() const override;
  void onStateChange(StateCallback cb) override;
  void onSensors(SensorCallback cb) override;
  void onStop(StopCallback cb) override;

 private:
  WifiLink() = default;
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace morepucks::comm
