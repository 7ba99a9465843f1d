// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <atomic>
#include <string>

namespace morepucks::cli {

/// Set by SIGINT/SIGTERM; long-running commands poll it and shut down cleanly.
std::atomic<bool>& interruptRequested();
/// Installs the SIGINT/SIGTERM handlers that set interruptRequested().
void installInterruptHandlers();

}  // namespace morepucks::cli
