// SPDX-License-Identifier: GPL-3.0-or-later
// connectivity_maintenance: chapter 4's decentralised connectivity maintenance for single
// integrators (and e-pucks through their controlled point), p'_i = u_i^c + u_i^d (Eq. 4.52): the
// connectivity term of Eq. 4.46 (standard) or 4.67 (selective), combined with an external law u^d:
// none, the disconnecting law (Eq. 4.130), consensus rendezvous (Eq. 4.87) or consensus formation
// with the modified bias (Eqs. 4.90, 4.94-4.95) moving at a common velocity; plus a bounded
// repulsion from the arena's obstacles and an optional bounded short-range repulsion between robots.
// The formation law reports formation_error_m, its distance from p = p-bar + alpha 1.
#include <algorithm>
#include <cmath>
#include <vector>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "connectivity/connectivity_math.hpp"
#include "connectivity/connectivity_term.hpp"
#include "consensus/formation_shapes.hpp"

namespace morepucks::controllers {

using connectivity::ConnectivityTerm;

class ConnectivityMaintenance final : public control::ControlFunction {
 public:
  struct Params {
    connectivity::TermConfig term;
    std::string external;
    double disconnecting_speed_m_s;
    double consensus_gain_1_s;
    double formation_radius_m;
    double formation_phase_rad;
    std::vector<double> formation_velocity_m_s;
    double bias_k;
    double obstacle_influence_m;
    double obstacle_speed_m_s;
    bool obstacle_priority;
    double obstacle_margin_m;
    double separation_m;
    double separation_speed_m_s;
    double max_speed_m_s;
    void fields(control::ParamFields& f) {
      term.fields(f, 0.02, "m^2/s");
      f.text(external, "external", "rendezvous", {"none", "disconnecting", "rendezvous", "formation"},
             "the external law u^d: none, disconnecting (Eq. 4.130), rendezvous (Eq. 4.87), formation "
             "(Eqs. 4.90, 4.95)");
      f.real(disconnecting_speed_m_s, "disconnecting_speed_m_s", 0.05, 0.0, 1.0, "m/s", "k of Eq. 4.130");
      f.real(consensus_gain_1_s, "consensus_gain_1_s", 0.2, 0.0, 50.0, "1/s",
             "gain of the consensus term -L_* p of Eqs. 4.87 and 4.90 (the thesis: 1)");
      f.real(formation_radius_m, "formation_radius_m", 0.25, 0.0, 2.0, "m",
             "p-bar: a regular polygon (hexagon for 6) of this radius");
      f.real(formation_phase_rad, "formation_phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first robot's slot");
      f.realList(formation_velocity_m_s, "formation_velocity_m_s", {0.0, 0.0}, 2, 2, -1.0, 1.0, "m/s",
                 "common offset added to the formation law: the formation's velocity");
      f.real(bias_k, "bias_k", 2.0, 1.0, 100.0, "", "k > 1 of Eq. 4.95: below k eps~ the bias uses k eps~");
      f.real(obstacle_influence_m, "obstacle_influence_m", 0.12, 0.0, 1.0, "m", "obstacles closer than this push back");
      f.real(obstacle_speed_m_s, "obstacle_speed_m_s", 0.1, 0.0, 1.0, "m/s", "largest push of the obstacles (bounded)");
      f.boolean(obstacle_priority, "obstacle_priority", true,
                "within obstacle_influence_m the rest of the command loses its part towards the obstacle "
                "(all of it at the surface); false: the bounded push is only added, and a stronger pull "
                "drives the robot into the obstacle");
      f.real(obstacle_margin_m, "obstacle_margin_m", 0.0, 0.0, 0.5, "m",
             "the obstacles count as this much larger for the push and the priority (not in the thesis; 0: "
             "a point agent): the body's reach around the controlled point, lookahead + body radius = "
             "0.065 m for an e-puck, keeps the whole body out");
      f.real(separation_m, "separation_m", 0.0, 0.0, 1.0, "m",
             "robots whose centres are closer than this push apart (not in the thesis; 0: off): keeps "
             "bodies and camera markers apart at a rendezvous");
      f.real(separation_speed_m_s, "separation_speed_m_s", 0.05, 0.0, 1.0, "m/s",
             "largest push between robots (bounded)");
      f.real(max_speed_m_s, "max_speed_m_s", 0.2, 0.0, 1.0, "m/s",
             "cap of the connectivity term and of the whole command (direction kept)");
    }
  };

  explicit ConnectivityMaintenance(const Params& p) : p_(p), term_(p.term.limitedTo(p.max_speed_m_s)) {}

  static control::ControllerDescription describe() {
    return {
        "connectivity_maintenance", "connectivity",
        "Decentralised connectivity maintenance (lambda2 estimation, csch^2 gradient; standard or selective) with an "
        "external law: disconnecting, rendezvous or formation (thesis ch. 4).",
        control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    term_.reset(ctx);
    const auto it = std::find(ctx.group.begin(), ctx.group.end(), ctx.self);
    rank_ = static_cast<std::size_t>(it - ctx.group.begin());
    group_ = ctx.group;
    slots_ = formationOffsets("ring", std::max<std::size_t>(ctx.group.size(), 1), p_.formation_radius_m, 0.0,
                              p_.formation_phase_rad, {});
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    control::ControlOutput out;
    const auto term = term_.step(in, out);
    Vec2 u = term.uc + external(in, term);
    if (p_.separation_m > 0.0) {
      std::vector<Vec2> others;
      for (const auto& nb : in.neighbours) {
        others.push_back(nb.pose.position());
      }
      u += connectivity::separationRepulsion(in.pose.position(), others, p_.separation_m, p_.separation_speed_m_s);
    }
    if (in.arena != nullptr) {
      const Vec2 p = in.controlledPoint();
      if (p_.obstacle_priority) {
        u = connectivity::withoutApproach(*in.arena, p, p_.obstacle_influence_m, u, p_.obstacle_margin_m);
      }
      u += connectivity::obstacleRepulsion(*in.arena, p, p_.obstacle_influence_m, p_.obstacle_speed_m_s,
                                           p_.obstacle_margin_m);
    }
    if (p_.external == "formation") {
      out.diagnostics.push_back({"formation_error_m", formationError(in, term)});
    }
    const double s = norm(u);
    if (s > p_.max_speed_m_s) {
      u = u * (p_.max_speed_m_s / s);
    }
    out.command = control::Command::velocity(u);
    return out;
  }

 private:
  Vec2 slotOf(RobotId id) const {
    const auto it = std::find(group_.begin(), group_.end(), id);
    return it == group_.end() ? Vec2{} : slots_[static_cast<std::size_t>(it - group_.begin())];
  }

  /// The largest |(p_i - pbar_i) - (p_j - pbar_j)| over the neighbours: 0 exactly when every
  /// neighbour sits at its slot shifted by the same alpha as this robot (p = pbar + alpha 1 on a
  /// connected graph).
  double formationError(const control::ControlInput& in, const connectivity::TermResult& term) const {
    const Vec2 offset = in.controlledPoint() - slotOf(in.self);
    double worst = 0.0;
    for (const auto& e : term.edges) {
      worst = std::max(worst, distance(offset, e.position - slotOf(e.id)));
    }
    return worst;
  }

  Vec2 external(const control::ControlInput& in, const connectivity::TermResult& term) const {
    const Vec2 p = in.controlledPoint();
    if (p_.external == "disconnecting") {
      return connectivity::disconnectingVelocity(rank_ + 1, group_.size(), p_.disconnecting_speed_m_s);
    }
    if (p_.external == "rendezvous") {
      Vec2 u;
      for (const auto& e : term.edges) {
        u -= (p - e.position) * p_.consensus_gain_1_s;
      }
      return u;
    }
    if (p_.external == "formation") {
      // u^d = -L_* p + b with b_i = sum_j (1 + abar_ij(max(lambda2^i, k eps~))) (pbar_i - pbar_j).
      // The bias cancels the connectivity term at the formation, so it is scaled as that term was
      // capped: unscaled, a capped term left a steady formation error (up to 0.11 m).
      const std::vector<double> abar = term.abarAt(p_.bias_k * term.epsilon_tilde);
      const Vec2 mine = slotOf(in.self);
      Vec2 u{p_.formation_velocity_m_s[0], p_.formation_velocity_m_s[1]};
      for (std::size_t j = 0; j < term.edges.size(); ++j) {
        const auto& e = term.edges[j];
        u -= (p - e.position) * p_.consensus_gain_1_s;
        u += (mine - slotOf(e.id)) * (p_.consensus_gain_1_s + abar[j] * term.uc_scale);
      }
      return u;
    }
    return {};
  }

  Params p_;
  ConnectivityTerm term_;
  std::size_t rank_ = 0;
  std::vector<RobotId> group_;
  std::vector<Vec2> slots_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConnectivityMaintenance);
