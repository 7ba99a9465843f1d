// SPDX-License-Identifier: GPL-3.0-or-later
// constant_wheel_speeds: open-loop wheel speeds, for checking motors, odometry and the tracker.
#include "morepucks/control/registry.hpp"

namespace morepucks::controllers {

class ConstantWheelSpeeds final : public control::ControlFunction {
 public:
  explicit ConstantWheelSpeeds(const control::ParamSet& p)
      : left_(p.real("left_steps_s")), right_(p.real("right_steps_s")) {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"constant_wheel_speeds",
            "basic",
            "Open loop: both wheels at fixed speeds (steps/s, firmware-quantised).",
            {ParamSpec::real("left_steps_s", 200.0, -1000.0, 1000.0, "steps/s", "left wheel speed"),
             ParamSpec::real("right_steps_s", 200.0, -1000.0, 1000.0, "steps/s", "right wheel speed")},
            control::ViewScope::neighbourhood,
            control::CommandKind::wheel_speeds};
  }

  control::ControlOutput step(const control::ControlInput& /*input*/) override {
    return {control::Command::wheels(left_, right_), {}, {}};
  }

 private:
  double left_;
  double right_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConstantWheelSpeeds);
