// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: built for another controller ABI version; the loader must refuse it before calling
// its registration (which would otherwise register "bad_abi_controller").
#include "morepucks/control/plugin.hpp"

namespace {

class BadAbi final : public morepucks::control::ControlFunction {
 public:
  using Params = morepucks::control::NoParams;
  explicit BadAbi(const Params& /*p*/) {}
  static morepucks::control::ControllerDescription describe() {
    using namespace morepucks::control;
    return {"bad_abi_controller", "test", "never registered", ViewScope::neighbourhood, CommandKind::velocity};
  }
  morepucks::control::ControlOutput step(const morepucks::control::ControlInput& /*in*/) override { return {}; }
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int morepucks_controller_abi_version() {
  return MOREPUCKS_CONTROLLER_ABI_VERSION + 1;
}
extern "C" __attribute__((visibility("default"))) void morepucks_register_controllers(
    morepucks::control::PluginControllers* out) {
  out->add<BadAbi>();
}
