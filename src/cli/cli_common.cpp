// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli_common.hpp"

#include <csignal>
#include <memory>
#include <vector>

#include <CLI/CLI.hpp>

#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/log/logging.hpp"

namespace morepucks::cli {
namespace {
std::atomic<bool> g_interrupt{false};
extern "C" void onSignal(int /*signal*/) {
  g_interrupt.store(true);
}
}  // namespace

std::atomic<bool>& interruptRequested() {
  return g_interrupt;
}

void installInterruptHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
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
