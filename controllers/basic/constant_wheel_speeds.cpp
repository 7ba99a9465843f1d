// SPDX-License-Identifier: GPL-3.0-or-later
// constant_wheel_speeds: open-loop wheel speeds, for checking motors, odometry and the tracker.
#include "morepucks/control/registry.hpp"

namespace morepucks::controllers {

class ConstantWheelSpeeds final : public control::ControlFunction {
 public:
  struct Params {
    double left_steps_s;
    double right_steps_s;
    void fields(control::ParamFields& f) {
      f.real(left_steps_s, "left_steps_s", 200.0, -1000.0, 1000.0, "steps/s", "left wheel speed");
      f.real(right_steps_s, "right_steps_s", 200.0, -1000.0, 1000.0, "steps/s", "right wheel speed");
    }
  };

  explicit ConstantWheelSpeeds(const Params& p) : p_(p) {}

  static control::ControllerDescription describe() {
    return {"constant_wheel_speeds", "basic", "Open loop: both wheels at fixed speeds (steps/s, firmware-quantised).",
            control::ViewScope::neighbourhood, control::CommandKind::wheel_speeds};
  }

  control::ControlOutput step(const control::ControlInput& /*input*/) override {
    return {control::Command::wheels(p_.left_steps_s, p_.right_steps_s), {}, {}};
  }

 private:
  Params p_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConstantWheelSpeeds);
