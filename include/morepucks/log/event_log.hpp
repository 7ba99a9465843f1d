// SPDX-License-Identifier: GPL-3.0-or-later
// events.csv: the one writer of typed events (columns t,robot,kind,message), for simulated and
// arena runs alike. Not thread-safe (one writer, or external locking).
#pragma once

#include <chrono>
#include <string>

#include "morepucks/log/csv_writer.hpp"
#include "morepucks/model/event.hpp"

namespace morepucks::log {

inline constexpr const char* kEventsHeader = "t,robot,kind,message";

/// One events.csv row: seconds with 6 decimals, robot id, kind name, message (CSV-escaped).
std::string formatEventRow(const Event& event);

class EventLog {
 public:
  /// Creates `path` with the header. @throws IoError
  explicit EventLog(const std::string& path, bool overwrite = false,
                    std::chrono::milliseconds max_delay = std::chrono::milliseconds(250));
  /// Appends the row and hands it to the kernel (events are rare and must survive a crash).
  void write(const Event& event);
  void flush() { csv_.flush(); }

 private:
  CsvWriter csv_;
};

}  // namespace morepucks::log
