// SPDX-License-Identifier: GPL-3.0-or-later
// go_to_goal: proportional approach of a fixed point, u = k (goal - p), saturated. The reference
// controller of docs/writing-a-controller.md.
#include <cmath>

#include "morepucks/control/registry.hpp"

namespace morepucks::controllers {

class GoToGoal final : public control::ControlFunction {
 public:
  explicit GoToGoal(const control::ParamSet& p)
      : goal_{p.real("goal_x_m"), p.real("goal_y_m")},
        gain_(p.real("gain_1_s")),
        max_speed_(p.real("max_speed_m_s")),
        tolerance_(p.real("tolerance_m")) {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"go_to_goal",
            "basic",
            "Drive to a goal point: u = k (goal - p), saturated, stops within a tolerance.",
            {ParamSpec::real("goal_x_m", 1.0, -10.0, 10.0, "m", "goal x in the arena frame"),
             ParamSpec::real("goal_y_m", 0.75, -10.0, 10.0, "m", "goal y in the arena frame"),
             ParamSpec::real("gain_1_s", 1.0, 0.0, 100.0, "1/s", "proportional gain"),
             ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit of the commanded point"),
             ParamSpec::real("tolerance_m", 0.01, 0.0, 1.0, "m", "stop when this close to the goal")},
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 error = goal_ - in.controlledPoint();
    const double dist = norm(error);
    control::ControlOutput out;
    out.diagnostics.push_back({"distance_to_goal_m", dist});
    out.diagnostics.push_back({"target_x_m", goal_.x});
    out.diagnostics.push_back({"target_y_m", goal_.y});
    if (dist <= tolerance_) {
      out.command = control::Command::velocity({0.0, 0.0});
      return out;
    }
    Vec2 u = error * gain_;
    const double speed = norm(u);
    if (speed > max_speed_) {
      u = u * (max_speed_ / speed);
    }
    out.command = control::Command::velocity(u);
    return out;
  }

 private:
  Vec2 goal_;
  double gain_;
  double max_speed_;
  double tolerance_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::GoToGoal);
