// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli_common.hpp"

#include <pthread.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::cli {
namespace {
std::atomic<bool> g_interrupt{false};
}  // namespace

std::atomic<bool>& interruptRequested() {
  return g_interrupt;
}

void installInterruptHandlers() {
  // SIGINT and SIGTERM are blocked here, before the command starts any thread (threads inherit the
  // mask), and taken by one thread that waits for them. A handler would run on whichever thread the
  // kernel picks, and under ThreadSanitizer a signal that lands on a worker blocked in a read is
  // handled only when that thread next wakes: `emulate` once missed a SIGINT for a minute that way.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::thread([signals]() {
    int received = 0;
    while (sigwait(&signals, &received) == 0) {
      g_interrupt.store(true);
    }
  }).detach();
}

CLI::Validator inputFile() {
  return CLI::Validator(
      [](const std::string& path) -> std::string {
        std::error_code ec;
        const auto status = std::filesystem::status(path, ec);
        if (!std::filesystem::exists(status)) {
          throw IoError(fmt::format("{}: no such file", path));
        }
        if (std::filesystem::is_directory(status)) {
          throw IoError(fmt::format("{}: is a folder, not a file", path));
        }
        if (!std::ifstream(path).is_open()) {
          throw IoError(fmt::format("{}: cannot be read: {}", path, std::strerror(errno)));
        }
        return {};
      },
      "FILE");
}

CLI::Validator inputFolder() {
  return CLI::Validator(
      [](const std::string& path) -> std::string {
        std::error_code ec;
        if (!std::filesystem::is_directory(path, ec)) {
          throw IoError(
              fmt::format(std::filesystem::exists(path, ec) ? "{}: not a folder" : "{}: no such folder", path));
        }
        return {};
      },
      "DIR");
}

std::function<void()> addPluginsOption(CLI::App& command) {
  auto paths = std::make_shared<std::vector<std::string>>();
  command.add_option("--plugins", *paths, "Load controller plugins: a .so file or a folder of them; repeatable");
  return [paths]() {
    for (const auto& path : *paths) {
      for (const auto& plugin : control::loadPlugins(path)) {
        log::logger()->info("plugin {}: {}", plugin.file, fmt::join(plugin.controllers, ", "));
      }
    }
  };
}

}  // namespace morepucks::cli
