// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: a controller that loads fine but breaks the rules: from its third step on it commands
// a NaN velocity (the conformance suite must say so, the safety gate must stop its robot).
#include <limits>

#include "morepucks/control/plugin.hpp"

namespace {

using namespace morepucks;
using namespace morepucks::control;

class PluginNanAfterStart final : public ControlFunction {
 public:
  using Params = NoParams;
  explicit PluginNanAfterStart(const Params& /*p*/) {}
  static ControllerDescription describe() {
    return {"plugin_nan_after_start", "test", "NaN velocity from step 2 on", ViewScope::neighbourhood,
            CommandKind::velocity};
  }
  ControlOutput step(const ControlInput& in) override {
    ControlOutput out;
    const double v = in.step >= 2 ? std::numeric_limits<double>::quiet_NaN() : 0.01;
    out.command = Command::velocity({v, 0.0});
    return out;
  }
};

}  // namespace

MOREPUCKS_CONTROLLER_PLUGIN(PluginNanAfterStart);
