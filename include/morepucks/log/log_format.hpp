// SPDX-License-Identifier: GPL-3.0-or-later
// The run logs' file format, chosen by a run description's `"logging": {"format": ...}`: plain CSV
// (the default) or the same CSV compressed with gzip (`.csv.gz`), and how a reader finds a log in a
// run folder whichever format wrote it.
#pragma once

#include <string>
#include <string_view>

namespace morepucks::log {

enum class LogFormat {
  csv,     ///< trajectory.csv, diagnostics.csv, events.csv
  csv_gz,  ///< trajectory.csv.gz, ...: the same rows, gzip-compressed (zcat reads them)
};

/// "csv" or "csv.gz".
const char* toString(LogFormat format);
/// @throws InvalidArgument for any other name than "csv" and "csv.gz"
LogFormat logFormatFromString(std::string_view name);

/// The file name of log `csv_name` (e.g. "trajectory.csv") in `format`.
std::string logFileName(std::string_view csv_name, LogFormat format);

/// The path of log `csv_name` in `dir` as written: `dir/csv_name` when it exists, else
/// `dir/csv_name.gz` when that exists, else `dir/csv_name` (which the reader then fails to open).
std::string findLogFile(const std::string& dir, std::string_view csv_name);

}  // namespace morepucks::log
