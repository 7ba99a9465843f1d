// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli_common.hpp"

#include <pthread.h>

#include <csignal>
#include <memory>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/log/logging.hpp"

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
