// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <atomic>
#include <functional>
#include <string>

namespace CLI {
class App;
class Validator;
}  // namespace CLI

namespace morepucks::cli {

/// Set by SIGINT/SIGTERM; long-running commands poll it and shut down cleanly.
std::atomic<bool>& interruptRequested();
/// Blocks SIGINT/SIGTERM in the calling thread (and so in every thread started after) and starts the
/// one thread that takes them and sets interruptRequested(). Call before starting any thread.
void installInterruptHandlers();

/// The exit codes of every command (README, "Exit codes").
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;    ///< the run failed or its input is bad (a missing or unreadable file included)
inline constexpr int kExitUsage = 2;     ///< unknown flag, missing or malformed option
inline constexpr int kExitInternal = 3;  ///< a bug: the message asks for a report
inline constexpr int kExitUnconfirmed = 4;    ///< a robot's stop could not be confirmed
inline constexpr int kExitInterrupted = 130;  ///< SIGINT or SIGTERM

/// Option checks for input paths: a path that does not name an existing, readable file (folder) is
/// bad input, not a usage error, so they throw morepucks::IoError ("PATH: no such file") out of the
/// parse instead of CLI11's validation error, and the command exits kExitFailed.
CLI::Validator inputFile();
CLI::Validator inputFolder();

/// Adds the repeatable `--plugins PATH` option (a controller plugin file or a folder of them) to a
/// command that runs controllers. The returned function loads what was given; call it first in the
/// command's action. @throws control::PluginError from the returned function
std::function<void()> addPluginsOption(CLI::App& command);

}  // namespace morepucks::cli
