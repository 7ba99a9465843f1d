// SPDX-License-Identifier: GPL-3.0-or-later
// Project-wide logging on top of spdlog: one logger named "morepucks" writing to stderr and,
// optionally, to a log file in a run's output folder.
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace morepucks::log {

/// The project logger (created on first use, stderr only, level "info").
std::shared_ptr<spdlog::logger> logger();
/// A logger of one run's own: writes `path` (every level) and, when `console`, the project's stderr
/// sink too. Not the project logger and not registered anywhere, so runs on parallel threads never
/// touch each other's files; the file closes with the last reference. @throws IoError
std::shared_ptr<spdlog::logger> runLogger(const std::string& path, bool console);
/// Adds a file sink (flushed on every warning and every second). @throws IoError
void addLogFile(const std::string& path);
/// Removes file sinks and flushes. Safe to call more than once.
void closeLogFiles();
/// "trace" | "debug" | "info" | "warn" | "error" | "off". @throws InvalidArgument
void setLevel(const std::string& level);

}  // namespace morepucks::log
