// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/output_dir.hpp"

#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::log {

namespace fs = std::filesystem;

std::string createUniqueRunDir(const std::string& parent, const std::string& stem) {
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    throw IoError(fmt::format("{}: cannot create folder: {}", parent, ec.message()));
  }
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  for (int k = 0; k < 1000; ++k) {
    const fs::path candidate =
        fs::path(parent) / (k == 0 ? fmt::format("{}-{}", stem, stamp) : fmt::format("{}-{}-{}", stem, stamp, k));
    if (fs::create_directory(candidate, ec)) {
      return candidate.string();
    }
    if (ec) {
      throw IoError(fmt::format("{}: cannot create folder: {}", candidate.string(), ec.message()));
    }
  }
  throw IoError(fmt::format("{}: could not find a free run folder name", parent));
}

void prepareOutputDir(const std::string& dir, const std::string& marker_file, bool overwrite) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw IoError(fmt::format("{}: cannot create output folder: {}", dir, ec.message()));
  }
  if (!fs::is_directory(dir)) {
    throw IoError(fmt::format("{}: exists and is not a folder", dir));
  }
  if (!overwrite && fs::exists(fs::path(dir) / marker_file)) {
    throw IoError(fmt::format("{}: already holds {} from an earlier run; choose another --out or pass --force", dir,
                              marker_file));
  }
}

RunningMarker::RunningMarker(const std::string& dir) : path_((fs::path(dir) / kFileName).string()) {
  std::error_code ec;
  fs::remove(fs::path(dir) / "metrics.json", ec);  // (an earlier run's: this run's comes at its end)
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &tm);
  writeFileAtomically(path_, fmt::format("pid {}\nstarted {}\n", ::getpid(), stamp));
}

void RunningMarker::finish() {
  std::error_code ec;
  fs::remove(path_, ec);
  if (ec) {
    throw IoError(fmt::format("{}: cannot remove the run's marker: {}", path_, ec.message()));
  }
}

}  // namespace morepucks::log
