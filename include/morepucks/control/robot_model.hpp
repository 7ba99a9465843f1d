// SPDX-License-Identifier: GPL-3.0-or-later
// The robot models a control function may run on, their parameters and limits, and which command
// kinds each accepts. Shared by the simulator (which integrates the bodies), the experiment control
// loop (which drives e-pucks) and the control functions (which see their model in ControlInput).
#pragma once

#include <string>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::control {

enum class ModelKind {
  single_integrator,  ///< p' = u
  double_integrator,  ///< m p'' = f - m c p'  (point mass with viscous damping c)
  lagrangian,         ///< M p'' + C(p, p') p' + D p' + g(p) = u (thesis Eq. 4.103)
  epuck,              ///< differential drive, firmware-quantised wheel speeds
};

const char* toString(ModelKind kind);

/// The planar Lagrangian agent of thesis §4.4.3: the translational part of the spacecraft model of
/// Eqs. 4.125-4.127 in the arena plane, relative to `origin_m`:
///   M = m I,  C(p, p') p' = 2 m nu' J p',  D = d I,
///   g(p) = m_f [[mu/r^3 - nu'^2, -nu''], [nu'', mu/r^3 - nu'^2]] (p - origin),  J = [[0, -1], [1, 0]].
/// The thesis gives no numbers; the defaults make both terms matter at arena scale (a robot 0.5 m from
/// the origin feels 0.08 m/s^2 of "gravity", one moving at 0.1 m/s 0.06 m/s^2 of Coriolis
/// acceleration): see docs/configuration.md.
struct LagrangianParams {
  double gravity_mass_kg = 1.0;   ///< m_f
  double nu_dot_rad_s = 0.3;      ///< orbital rate nu'
  double nu_ddot_rad_s2 = 0.05;   ///< orbital angular acceleration nu''
  double mu_over_r3_1_s2 = 0.25;  ///< mu / r_s^3
  double damping_n_s_m = 0.0;     ///< D = d I (the thesis: D = 0)
  Vec2 origin_m{1.0, 0.75};       ///< where p - origin = 0 (the reference orbit)

  /// C(p, p') p' for a body of mass mass_kg.
  Vec2 coriolis(Vec2 velocity_m_s, double mass_kg) const;
  /// g(p).
  Vec2 gravity(Vec2 position_m) const;
  /// D p'.
  Vec2 dissipation(Vec2 velocity_m_s) const { return velocity_m_s * damping_n_s_m; }
};

struct ModelConfig {
  ModelKind kind = ModelKind::epuck;
  double max_speed_m_s = 0.13;     ///< speed limit of the integrator models
  double max_accel_m_s2 = 1.0;     ///< acceleration limit of the double integrator
  double max_force_n = 10.0;       ///< force limit of the Lagrangian model (per axis norm)
  double mass_kg = 1.0;            ///< double integrator and Lagrangian (M = m I)
  double damping_1_s = 1.0;        ///< viscous damping of the double integrator (and the e-puck's virtual one)
  double velocity_gain_1_s = 8.0;  ///< tracking gain when a dynamic model gets a velocity command
  double lookahead_m = 0.03;       ///< e-puck: feedback-linearised point ahead of the axle
  double body_radius_m = 0.035;    ///< for collisions
  EpuckGeometry epuck;
  LagrangianParams lagrangian;

  /// Distance of the point a Velocity/Acceleration command moves ahead of the pose (0 but for e-pucks).
  double controlledPointOffset_m() const { return kind == ModelKind::epuck ? lookahead_m : 0.0; }
};

/// Whether `model` gives a meaning to `command` (force: only the bodies with a mass; unicycle and
/// wheel speeds: only the models with a heading to steer).
bool accepts(ModelKind model, CommandKind command);
/// "velocity, acceleration, unicycle, wheel_speeds" for the kinds `model` accepts.
std::string acceptedCommands(ModelKind model);

}  // namespace morepucks::control
