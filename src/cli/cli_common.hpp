// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <atomic>
#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace morepucks::cli {

/// Set by SIGINT/SIGTERM; long-running commands poll it and shut down cleanly.
std::atomic<bool>& interruptRequested();
/// Blocks SIGINT/SIGTERM in the calling thread (and so in every thread started after) and starts the
/// one thread that takes them and sets interruptRequested(). Call before starting any thread.
void installInterruptHandlers();

/// Adds the repeatable `--plugins PATH` option (a controller plugin file or a folder of them) to a
/// command that runs controllers. The returned function loads what was given; call it first in the
/// command's action. @throws control::PluginError from the returned function
std::function<void()> addPluginsOption(CLI::App& command);

}  // namespace morepucks::cli
