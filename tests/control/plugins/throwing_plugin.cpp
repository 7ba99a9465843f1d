// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: its registration throws; the loader must refuse it with the exception's message.
#include <stdexcept>

#include "morepucks/control/plugin.hpp"

extern "C" __attribute__((visibility("default"))) int morepucks_controller_abi_version() {
  return MOREPUCKS_CONTROLLER_ABI_VERSION;
}
extern "C" __attribute__((visibility("default"))) void morepucks_register_controllers(
    morepucks::control::PluginControllers* /*out*/) {
  throw std::runtime_error("plugin configuration is broken");
}
