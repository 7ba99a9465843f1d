// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the e-puck emulator's command parser (comm::EpuckFirmware, the e-puck 1's stock
// protocol and streaming extension, and the e-puck 2's advanced sercom v2): any byte stream is
// executed without a crash, the motor speeds it applies stay within the firmware's clamp (+-1000 or
// +-1100 steps/s), and no reply chunk is empty. The first input byte picks the streaming extension,
// the parser state a previous host left and the robot; the clock advances 1 ms a byte, so stream
// updates and the motor watchdog run too.
#include <chrono>
#include <cstdint>
#include <cstdlib>

#include "morepucks/comm/firmware.hpp"
#include "morepucks/model/epuck_body.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  if (size < 1) return 0;
  const auto model = (data[0] & 8U) != 0 ? comm::FirmwareModel::epuck2 : comm::FirmwareModel::epuck1;
  const int clamp = comm::maxSpeedSteps(model);
  EpuckGeometry geometry;
  geometry.max_speed_steps_s = clamp;
  EpuckBody body(geometry);
  comm::EpuckFirmware firmware(body, (data[0] & 1U) != 0, model);
  const comm::ParserState states[] = {comm::ParserState::idle, comm::ParserState::after_cr, comm::ParserState::mid_line,
                                      comm::ParserState::binary};
  firmware.leaveParserIn(states[(data[0] >> 1) % 4]);
  const auto t0 = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  comm::FirmwareOutput out;
  for (std::size_t i = 1; i < size; ++i) {
    firmware.feed(data[i], out);
    const auto now = t0 + std::chrono::milliseconds(i);
    firmware.streamUpdates(now, out);
    (void)firmware.checkWatchdog(now, out);
    for (const auto& [left, right] : out.speeds_set) {
      fuzz::check(std::abs(left) <= clamp && std::abs(right) <= clamp);
    }
    for (const auto& chunk : out.replies) fuzz::check(!chunk.bytes.empty());
    out.clear();
  }
  return 0;
}
