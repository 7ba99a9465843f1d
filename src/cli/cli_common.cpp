// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli_common.hpp"

#include <csignal>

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

}  // namespace morepucks::cli
