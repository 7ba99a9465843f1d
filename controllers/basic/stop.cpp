// SPDX-License-Identifier: GPL-3.0-or-later
// stop: keeps the robot still. The safe default for a robot that has no job.
#include "morepucks/control/registry.hpp"

namespace morepucks::controllers {

class Stop final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit Stop(const Params& /*params*/) {}
  static control::ControllerDescription describe() {
    return {"stop", "basic", "Zero wheel speeds: the robot stays where it is.", control::ViewScope::neighbourhood,
            control::CommandKind::wheel_speeds};
  }
  control::ControlOutput step(const control::ControlInput& /*input*/) override {
    return {control::Command::stop(), {}, {}};
  }
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::Stop);
