// SPDX-License-Identifier: GPL-3.0-or-later
// The run logs' file format (see log_format.hpp).
#include "morepucks/log/log_format.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

const char* toString(LogFormat format) {
  return format == LogFormat::csv ? "csv" : "csv.gz";
}

LogFormat logFormatFromString(std::string_view name) {
  if (name == "csv") {
    return LogFormat::csv;
  }
  if (name == "csv.gz") {
    return LogFormat::csv_gz;
  }
  throw InvalidArgument(fmt::format("unknown log format \"{}\" (known: csv, csv.gz)", name));
}

std::string logFileName(std::string_view csv_name, LogFormat format) {
  std::string name(csv_name);
  if (format == LogFormat::csv_gz) {
    name += ".gz";
  }
  return name;
}

std::string findLogFile(const std::string& dir, std::string_view csv_name) {
  const std::filesystem::path plain = std::filesystem::path(dir) / std::string(csv_name);
  std::error_code ec;
  if (std::filesystem::exists(plain, ec)) {
    return plain.string();
  }
  std::filesystem::path gz = plain;
  gz += ".gz";
  return std::filesystem::exists(gz, ec) ? gz.string() : plain.string();
}

}  // namespace morepucks::log
