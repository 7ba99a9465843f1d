// SPDX-License-Identifier: GPL-3.0-or-later
// connectivity_lagrangian: connectivity maintenance for fully actuated Lagrangian agents
// (thesis §4.4, on the framework's `lagrangian` model M p'' + C p' + D p' + g(p) = u):
// u_i = g(p_i) + u_i^c + u_i^d (Eqs. 4.105, 4.114), u_i^c the connectivity term (Eq. 4.106, as a
// force), u_i^d = -dU/dp_i the rendezvous potential's gradient -K_r sum_j (p_i - p_j) (Eqs. 4.115,
// 4.129), plus a damping injection -K_d p'_i (the remedy: with D = 0, as in the thesis, the
// conservative closed loop never settles) and a bounded obstacle repulsion.
#include <cmath>

#include "morepucks/control/registry.hpp"
#include "morepucks/control/robot_model.hpp"

#include "connectivity/connectivity_math.hpp"
#include "connectivity/connectivity_term.hpp"

namespace morepucks::controllers {

class ConnectivityLagrangian final : public control::ControlFunction {
 public:
  struct Params {
    connectivity::TermConfig term;
    double rendezvous_gain_n_m;
    double damping_n_s_m;
    bool gravity_compensation;
    double obstacle_influence_m;
    double obstacle_force_n;
    double max_force_n;
    void fields(control::ParamFields& f) {
      term.fields(f, 0.1, "N m");
      f.real(rendezvous_gain_n_m, "rendezvous_gain_n_m", 0.3, 0.0, 1e4, "N/m",
             "K_r of Eq. 4.129: -K_r sum_j (p_i - p_j)");
      f.real(damping_n_s_m, "damping_n_s_m", 1.0, 0.0, 1e4, "N s/m",
             "K_d of the damping injection -K_d p'_i (0: the thesis's law, which never settles with D = 0)");
      f.boolean(gravity_compensation, "gravity_compensation", true, "add g(p_i) of the model (Eq. 4.105)");
      f.real(obstacle_influence_m, "obstacle_influence_m", 0.12, 0.0, 1.0, "m", "obstacles closer than this push back");
      f.real(obstacle_force_n, "obstacle_force_n", 0.2, 0.0, 1e4, "N", "largest push of the obstacles (bounded)");
      f.real(max_force_n, "max_force_n", 1.0, 0.0, 1e6, "N", "cap of the connectivity term and of the whole force");
    }
  };

  explicit ConnectivityLagrangian(const Params& p) : p_(p), term_(p.term.limitedTo(p.max_force_n)) {}

  static control::ControllerDescription describe() {
    return {"connectivity_lagrangian", "connectivity",
            "Connectivity maintenance for Lagrangian agents with gravity compensation and a rendezvous potential "
            "(thesis §4.4, Eqs. 4.105-4.106, 4.114-4.115).",
            control::ViewScope::neighbourhood, control::CommandKind::force};
  }

  void reset(const control::ResetContext& ctx) override { term_.reset(ctx); }

  control::ControlOutput step(const control::ControlInput& in) override {
    control::ControlOutput out;
    const auto term = term_.step(in, out);
    const Vec2 p = in.controlledPoint();
    Vec2 u = term.uc - in.point_velocity * p_.damping_n_s_m;
    for (const auto& e : term.edges) {
      u -= (p - e.position) * p_.rendezvous_gain_n_m;
    }
    if (in.arena != nullptr) {
      u += connectivity::obstacleRepulsion(*in.arena, p, p_.obstacle_influence_m, p_.obstacle_force_n);
    }
    if (p_.gravity_compensation && in.model != nullptr && in.model->kind == control::ModelKind::lagrangian) {
      u += in.model->lagrangian.gravity(p);
    }
    const double f = norm(u);
    if (f > p_.max_force_n) {
      u = u * (p_.max_force_n / f);
    }
    out.command = control::Command::force(u);
    return out;
  }

 private:
  Params p_;
  connectivity::ConnectivityTerm term_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConnectivityLagrangian);
