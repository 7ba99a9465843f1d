// SPDX-License-Identifier: GPL-3.0-or-later
// events.csv rows from typed events.
#include "morepucks/log/event_log.hpp"

#include <fmt/format.h>

namespace morepucks::log {

std::string formatEventRow(const Event& e) {
  return fmt::format("{:.6f},{},{},{}", toSeconds(e.stamp), e.robot.value, toString(e.kind), csvField(e.message));
}

EventLog::EventLog(const std::string& path, bool overwrite, std::chrono::milliseconds max_delay)
    : csv_(path, kEventsHeader, overwrite, 1, max_delay) {}

void EventLog::write(const Event& event) {
  csv_.writeRow(formatEventRow(event));
  csv_.flush();
}

}  // namespace morepucks::log
