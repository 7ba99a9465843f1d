// SPDX-License-Identifier: GPL-3.0-or-later
// go_to_goal: proportional approach of a fixed point, u = k (goal - p), saturated. The reference
// controller of docs/writing-a-controller.md.
#include <cmath>

#include "morepucks/control/registry.hpp"

namespace morepucks::controllers {

class GoToGoal final : public control::ControlFunction {
 public:
  struct Params {
    Vec2 goal_m;
    double gain_1_s;
    double max_speed_m_s;
    double tolerance_m;
    void fields(control::ParamFields& f) {
      f.real(goal_m.x, "goal_x_m", 1.0, -10.0, 10.0, "m", "goal x in the arena frame");
      f.real(goal_m.y, "goal_y_m", 0.75, -10.0, 10.0, "m", "goal y in the arena frame");
      f.real(gain_1_s, "gain_1_s", 1.0, 0.0, 100.0, "1/s", "proportional gain");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit of the commanded point");
      f.real(tolerance_m, "tolerance_m", 0.01, 0.0, 1.0, "m", "stop when this close to the goal");
    }
  };

  explicit GoToGoal(const Params& p) : p_(p) {}

  static control::ControllerDescription describe() {
    return {"go_to_goal", "basic", "Drive to a goal point: u = k (goal - p), saturated, stops within a tolerance.",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 error = p_.goal_m - in.controlledPoint();
    const double dist = norm(error);
    control::ControlOutput out;
    out.diagnostics.push_back({"distance_to_goal_m", dist});
    out.diagnostics.push_back({"target_x_m", p_.goal_m.x});
    out.diagnostics.push_back({"target_y_m", p_.goal_m.y});
    out.diagnostics.push_back({"goal_reached", dist <= p_.tolerance_m ? 1.0 : 0.0});
    if (dist <= p_.tolerance_m) {
      out.command = control::Command::velocity({0.0, 0.0});
      return out;
    }
    Vec2 u = error * p_.gain_1_s;
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) {
      u = u * (p_.max_speed_m_s / speed);
    }
    out.command = control::Command::velocity(u);
    return out;
  }

 private:
  Params p_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::GoToGoal);
