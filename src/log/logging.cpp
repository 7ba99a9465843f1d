// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/logging.hpp"

#include <algorithm>
#include <mutex>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "morepucks/model/error.hpp"

namespace morepucks::log {
namespace {

struct State {
  std::mutex mutex;
  std::shared_ptr<spdlog::sinks::sink> console;
  std::shared_ptr<spdlog::logger> logger;
};

State& state() {
  static State s;
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.logger) {
    s.console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    s.console->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    s.logger = std::make_shared<spdlog::logger>("morepucks", s.console);
    s.logger->set_level(spdlog::level::info);
    s.logger->flush_on(spdlog::level::warn);
  }
  return s;
}

std::shared_ptr<spdlog::sinks::sink> fileSink(const std::string& path) {
  std::shared_ptr<spdlog::sinks::sink> file;
  try {
    file = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path, false);
  } catch (const spdlog::spdlog_ex& e) {
    throw IoError(path + ": cannot open log file: " + e.what());
  }
  file->set_pattern("%Y-%m-%dT%H:%M:%S.%f %l %v");
  file->set_level(spdlog::level::trace);
  return file;
}

}  // namespace

std::shared_ptr<spdlog::logger> logger() {
  return state().logger;
}

void addLogFile(const std::string& path) {
  auto& s = state();
  auto file = fileSink(path);
  std::lock_guard<std::mutex> lock(s.mutex);
  s.logger->sinks().push_back(file);
  s.logger->flush_on(spdlog::level::trace);  // every line reaches the file as it is logged: a killed run keeps them
}

std::shared_ptr<spdlog::logger> runLogger(const std::string& path, bool console) {
  auto& s = state();
  std::vector<spdlog::sink_ptr> sinks{fileSink(path)};
  if (console) {
    sinks.push_back(s.console);
  }
  auto l = std::make_shared<spdlog::logger>("run", sinks.begin(), sinks.end());
  l->set_level(s.logger->level());
  l->flush_on(spdlog::level::trace);  // every line reaches log.txt as it is logged: a killed run keeps them
  return l;
}

void closeLogFiles() {
  auto& s = state();
  std::lock_guard<std::mutex> lock(s.mutex);
  s.logger->flush();
  auto& sinks = s.logger->sinks();
  sinks.erase(std::remove_if(sinks.begin(), sinks.end(), [&](const auto& k) { return k != s.console; }), sinks.end());
}

void setLevel(const std::string& level) {
  const auto l = spdlog::level::from_str(level);
  if (l == spdlog::level::off && level != "off") {
    throw InvalidArgument("unknown log level \"" + level + "\" (trace, debug, info, warn, error, off)");
  }
  logger()->set_level(l);
}

}  // namespace morepucks::log
