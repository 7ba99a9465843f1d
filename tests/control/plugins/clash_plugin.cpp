// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: a new controller and one named like the built-in "stop"; the loader must refuse the
// plugin as a whole (neither is registered).
#include "morepucks/control/plugin.hpp"

namespace {

using namespace morepucks::control;

template <int kIndex>
class Named final : public ControlFunction {
 public:
  using Params = NoParams;
  explicit Named(const Params& /*p*/) {}
  static ControllerDescription describe() {
    return {kIndex == 0 ? "clash_plugin_unique" : "stop", "test", "clash test", ViewScope::neighbourhood,
            CommandKind::velocity};
  }
  ControlOutput step(const ControlInput& /*in*/) override { return {}; }
};

}  // namespace

MOREPUCKS_CONTROLLER_PLUGIN(Named<0>, Named<1>);
