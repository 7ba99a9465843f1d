// SPDX-License-Identifier: GPL-3.0-or-later
// Robot model names, the Lagrangian example's terms and the command kinds each model accepts.
#include "morepucks/control/robot_model.hpp"

#include <vector>

#include <fmt/format.h>

namespace morepucks::control {

const char* toString(ModelKind kind) {
  switch (kind) {
    case ModelKind::single_integrator: return "single_integrator";
    case ModelKind::double_integrator: return "double_integrator";
    case ModelKind::lagrangian: return "lagrangian";
    case ModelKind::epuck: return "epuck";
  }
  return "?";
}

Vec2 LagrangianParams::coriolis(Vec2 v, double mass_kg) const {
  // 2 m nu' J v with J the rotation by +90 degrees.
  return Vec2{-v.y, v.x} * (2.0 * mass_kg * nu_dot_rad_s);
}

Vec2 LagrangianParams::gravity(Vec2 position_m) const {
  const Vec2 x = position_m - origin_m;
  const double a = mu_over_r3_1_s2 - nu_dot_rad_s * nu_dot_rad_s;
  const double b = nu_ddot_rad_s2;
  return Vec2{a * x.x - b * x.y, b * x.x + a * x.y} * gravity_mass_kg;
}

bool accepts(ModelKind model, CommandKind command) {
  switch (command) {
    case CommandKind::velocity:
    case CommandKind::acceleration: return true;
    case CommandKind::unicycle:
    case CommandKind::wheel_speeds: return model != ModelKind::lagrangian;
    case CommandKind::force: return model == ModelKind::double_integrator || model == ModelKind::lagrangian;
  }
  return false;
}

std::string acceptedCommands(ModelKind model) {
  std::vector<const char*> names;
  for (CommandKind k : {CommandKind::velocity, CommandKind::acceleration, CommandKind::unicycle,
                        CommandKind::wheel_speeds, CommandKind::force}) {
    if (accepts(model, k)) {
      names.push_back(toString(k));
    }
  }
  return fmt::format("{}", fmt::join(names, ", "));
}

}  // namespace morepucks::control
