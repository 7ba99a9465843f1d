// SPDX-License-Identifier: GPL-3.0-or-later
// Test plugin: one conforming controller (a constant velocity), plus the address of the registry the
// plugin sees, so a test can check it is the host's.
#include "morepucks/control/plugin.hpp"

namespace {

using namespace morepucks;
using namespace morepucks::control;

class PluginDrift final : public ControlFunction {
 public:
  struct Params {
    double speed_m_s;
    void fields(ParamFields& f) { f.real(speed_m_s, "speed_m_s", 0.05, 0.0, 0.2, "m/s", "speed along +x"); }
  };
  explicit PluginDrift(const Params& p) : speed_m_s_(p.speed_m_s) {}
  static ControllerDescription describe() {
    return {"plugin_drift", "test", "drifts along +x at a constant speed", ViewScope::neighbourhood,
            CommandKind::velocity};
  }
  ControlOutput step(const ControlInput& /*in*/) override {
    ControlOutput out;
    out.command = Command::velocity({speed_m_s_, 0.0});
    return out;
  }

 private:
  double speed_m_s_;
};

}  // namespace

MOREPUCKS_CONTROLLER_PLUGIN(PluginDrift);

extern "C" __attribute__((visibility("default"))) const void* morepucks_test_registry_address() {
  return &ControllerRegistry::instance();
}
